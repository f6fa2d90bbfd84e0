//! The trajectory spline: built from via-points and interval lengths, sampled in batch.

use crate::arrays::output;
use crate::errors::{guard, input, to_py};
use cubearm::spline::{KnotLayout, Spline};
use nalgebra::DMatrix;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

/// A rest-to-rest C2 cubic spline per joint through via-points (two virtual knots inserted).
#[pyclass(name = "Spline", module = "cubearm._native", frozen)]
pub struct PySpline {
    pub inner: Spline,
}

/// Reads an `(m + 1, joints)` via-point array (rad), checked finite; `joints` 0 takes any
/// count of at least 1.
pub fn via_matrix(
    py: Python<'_>,
    via: &PyReadonlyArrayDyn<'_, f64>,
    joints: usize,
) -> PyResult<DMatrix<f64>> {
    let v = via.as_array();
    let s = v.shape();
    let ok = s.len() == 2 && s[1] >= 1 && (joints == 0 || s[1] == joints);
    if !ok {
        let want = if joints == 0 {
            "(m + 1, joints)".to_string()
        } else {
            format!("(m + 1, {joints})")
        };
        return Err(input(
            py,
            format!("via_points: expected shape {want}, got {s:?}"),
        ));
    }
    if s[0] < 2 {
        return Err(input(
            py,
            format!(
                "via_points: a trajectory needs at least 2 via-points, got {}",
                s[0]
            ),
        ));
    }
    if let Some((idx, x)) = v.indexed_iter().find(|(_, x)| !x.is_finite()) {
        return Err(input(
            py,
            format!("via_points[{}, {}] must be finite, got {x}", idx[0], idx[1]),
        ));
    }
    Ok(DMatrix::from_fn(s[0], s[1], |i, j| v[[i, j]]))
}

fn matrix_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArrayDyn<f64>> {
    let (r, c) = m.shape();
    let data: Vec<f64> = (0..r)
        .flat_map(|i| (0..c).map(move |j| m[(i, j)]))
        .collect();
    output(py, data, r, &[r, c], false)
}

#[pymethods]
impl PySpline {
    /// Builds the spline through `via_points` ((m + 1, joints), rad) with interval lengths `h`
    /// ((m + 2,), s in the paper's class). With `inserted` (knots per segment) the layout has
    /// free knots: `h` has one entry per gap between knots and `free` holds the free knot
    /// positions, joint-major (rad).
    #[new]
    #[pyo3(signature = (via_points, h, inserted = None, free = None))]
    fn new(
        py: Python<'_>,
        via_points: PyReadonlyArrayDyn<'_, f64>,
        h: Vec<f64>,
        inserted: Option<Vec<usize>>,
        free: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        guard(py, || {
            let via = via_matrix(py, &via_points, 0)?;
            let err = |e| to_py(py, cubearm::planner::PlanError::Spline(e).into());
            let built = match inserted {
                None => Spline::new(&via, &h),
                Some(ins) => KnotLayout::new(ins).and_then(|layout| {
                    Spline::with_layout(&via, layout, &h, &free.unwrap_or_default())
                }),
            };
            built.map(|inner| PySpline { inner }).map_err(err)
        })
    }

    /// Inserted knots per segment (the paper's class: 1 in the first and last segment).
    #[getter]
    fn inserted(&self, py: Python<'_>) -> PyResult<Vec<usize>> {
        guard(py, || Ok(self.inner.layout().inserted().to_vec()))
    }

    /// Free knot positions, joint-major, rad.
    #[getter]
    fn free(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        guard(py, || Ok(self.inner.free_positions()))
    }

    /// Knot index of every via-point.
    #[getter]
    fn via_knots(&self, py: Python<'_>) -> PyResult<Vec<usize>> {
        guard(py, || {
            Ok((0..self.inner.via().nrows())
                .map(|p| self.inner.knot_of_point(p))
                .collect())
        })
    }

    /// Knot times, s, (m + 3,).
    #[getter]
    fn knot_times(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        guard(py, || Ok(self.inner.knot_times().to_vec()))
    }

    /// Interval lengths, s, (m + 2,).
    #[getter]
    fn h(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        guard(py, || Ok(self.inner.h().to_vec()))
    }

    /// Total duration, s.
    #[getter]
    fn duration(&self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.inner.duration()))
    }

    /// Knot positions (virtual knots included), rad, (m + 3, joints).
    #[getter]
    fn knot_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        guard(py, || Ok(matrix_out(py, self.inner.knot_positions())))
    }

    /// Knot accelerations, rad/s^2, (m + 3, joints).
    #[getter]
    fn knot_accelerations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        guard(py, || Ok(matrix_out(py, self.inner.knot_accelerations())))
    }

    /// Integrated squared jerk of each joint, rad^2/s^5.
    fn squared_jerk(&self, py: Python<'_>) -> PyResult<Vec<f64>> {
        guard(py, || {
            Ok((0..self.inner.joints())
                .map(|j| self.inner.squared_jerk(j))
                .collect())
        })
    }

    /// Position, velocity, acceleration and jerk at times `t` (s, (k,)), each (k, joints). Times
    /// outside [0, duration] are at rest at the end positions.
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: Vec<f64>,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        guard(py, || {
            if let Some(i) = t.iter().position(|x| !x.is_finite()) {
                return Err(input(py, format!("t[{i}] must be finite, got {}", t[i])));
            }
            let s = py.detach(|| self.inner.sample(&t));
            Ok((
                matrix_out(py, &s.position),
                matrix_out(py, &s.velocity),
                matrix_out(py, &s.acceleration),
                matrix_out(py, &s.jerk),
            ))
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySpline>()?;
    Ok(())
}
