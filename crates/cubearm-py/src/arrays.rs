//! Shape and finiteness checks, and conversions between NumPy arrays and the core's arrays.

use crate::errors::input;
use cubearm::MAX_DOF;
use numpy::ndarray::{Array, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

/// `numpy.asarray`, looked up once.
static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// A float64 array argument as Python passed it: the NumPy array itself when it is one (no
/// copy, no call into NumPy), else `numpy.asarray(x, dtype=float64)` (a list, an int or
/// float32 array, a scalar). A value that is not numbers is an `InputError` naming the
/// argument: `q: expected numbers, got str (could not convert ...)`.
///
/// (This replaced `np.require(np.asarray(x, float64), requirements="C")` in the Python
/// facade: 0.68 us per argument, twice the 6-joint FK kernel.)
pub fn f64_array<'a, 'py>(
    py: Python<'py>,
    name: &str,
    x: &'a Bound<'py, PyAny>,
) -> PyResult<std::borrow::Cow<'a, Bound<'py, PyArrayDyn<f64>>>> {
    use std::borrow::Cow;
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        return Ok(Cow::Borrowed(a));
    }
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    match asarray.call1((x, "float64")) {
        Ok(a) => Ok(Cow::Owned(a.cast_into::<PyArrayDyn<f64>>()?)),
        Err(e) if e.is_instance_of::<PyTypeError>(py) || e.is_instance_of::<PyValueError>(py) => {
            let kind = x.get_type().name()?;
            Err(input(
                py,
                format!("{name}: expected numbers, got {kind} ({})", e.value(py)),
            ))
        }
        Err(e) => Err(e),
    }
}

fn shape_str(s: &[usize]) -> String {
    match s.len() {
        1 => format!("({},)", s[0]),
        _ => format!(
            "({})",
            s.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The array's elements in row-major order: the buffer itself when it is C-contiguous, else a
/// copy. (Iterating a dynamic-dimension view element by element cost
/// about 250 ns per row of six, more than the kinematics.)
fn contiguous<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> std::borrow::Cow<'a, [f64]> {
    // `as_slice` also takes a Fortran-ordered buffer (column-major): C order is checked first
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => std::borrow::Cow::Borrowed(s),
        _ => std::borrow::Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// Whether shape `s` is `(n, dof)` (true) or `(dof,)` (false); else the error naming the
/// argument and both shapes: `q: expected shape (7,) or (n, 7), got (6,)`.
fn batch_shape(py: Python<'_>, name: &str, s: &[usize], dof: usize) -> PyResult<bool> {
    match s {
        [n] if *n == dof => Ok(false),
        [_, n] if *n == dof => Ok(true),
        _ => Err(input(
            py,
            format!(
                "{name}: expected shape ({dof},) or (n, {dof}), got {}",
                shape_str(s)
            ),
        )),
    }
}

/// The error for the first non-finite value of `flat`, if any: `q[2, 4] must be finite, got -inf`.
fn check_finite(
    py: Python<'_>,
    name: &str,
    flat: &[f64],
    dof: usize,
    batched: bool,
) -> PyResult<()> {
    match flat.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let (row, col) = (i / dof, i % dof);
            let at = if batched {
                format!("[{row}, {col}]")
            } else {
                format!("[{col}]")
            };
            Err(input(
                py,
                format!("{name}{at} must be finite, got {}", flat[i]),
            ))
        }
    }
}

/// Joint values of a `(dof,)` or `(n, dof)` array, row-major (the buffer itself when it is
/// C-contiguous), checked finite.
pub struct JointRows<'a> {
    /// The values, row after row.
    pub flat: std::borrow::Cow<'a, [f64]>,
    /// Values per row: the robot's dof.
    pub dof: usize,
    /// Whether the array was `(n, dof)`.
    pub batched: bool,
}

impl JointRows<'_> {
    /// Number of rows (1 for a `(dof,)` array).
    pub fn len(&self) -> usize {
        self.flat.len() / self.dof
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.flat[i * self.dof..(i + 1) * self.dof]
    }

    /// The shape as Python writes it.
    pub fn shape(&self) -> String {
        if self.batched {
            format!("({}, {})", self.len(), self.dof)
        } else {
            format!("({},)", self.dof)
        }
    }
}

/// The elements of a `(dof,)` or `(n, dof)` array in row-major order, checked finite (the
/// buffer itself when it is C-contiguous), and whether it was a batch. Errors name the argument
/// and both shapes: `q: expected shape (7,) or (n, 7), got (6,)`.
pub fn joint_slice<'a>(
    py: Python<'_>,
    name: &str,
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    dof: usize,
) -> PyResult<JointRows<'a>> {
    let batched = batch_shape(py, name, a.shape(), dof)?;
    let flat = contiguous(a);
    check_finite(py, name, &flat, dof, batched)?;
    Ok(JointRows { flat, dof, batched })
}

/// A joint argument read from Python (any array-like of shape `(dof,)` or `(n, dof)`, checked
/// finite): one configuration copied onto the stack, a batch borrowed from NumPy.
pub struct JointArg<'py> {
    values: Values<'py>,
    dof: usize,
    batched: bool,
}

enum Values<'py> {
    /// One configuration, copied.
    One([f64; MAX_DOF]),
    /// A batch: the C-contiguous NumPy buffer itself, borrowed through rust-numpy.
    Batch(PyReadonlyArrayDyn<'py, f64>),
    /// A copy of a strided array, row-major.
    Copy(Vec<f64>),
}

impl JointArg<'_> {
    /// The values as rows of the robot's dof (checked).
    pub fn rows(&self) -> JointRows<'_> {
        let flat = match &self.values {
            Values::One(v) => std::borrow::Cow::Borrowed(&v[..self.dof]),
            Values::Batch(a) => contiguous(a),
            Values::Copy(v) => std::borrow::Cow::Borrowed(v.as_slice()),
        };
        JointRows {
            flat,
            dof: self.dof,
            batched: self.batched,
        }
    }
}

/// Reads joint argument `name` of the robot's dof from any array-like: checks its shape
/// (`q: expected shape (7,) or (n, 7), got (6,)`) and finiteness (`q[2] must be finite, got
/// NaN`).
///
/// One configuration is copied out of its C-contiguous float64 array at once under the GIL
/// (what rust-numpy's safe `to_vec` does) instead of being borrowed through rust-numpy's
/// borrow registry: a borrow cost 80 ns per argument, more than half the 6-joint FK kernel
/// (measured with CPU time, 140 -> 58 ns per argument). Batches are borrowed (the GIL is
/// released while they are read).
pub fn joint_arg<'py>(
    py: Python<'py>,
    name: &str,
    x: &Bound<'py, PyAny>,
    dof: usize,
) -> PyResult<JointArg<'py>> {
    let a = f64_array(py, name, x)?;
    let batched = batch_shape(py, name, a.shape(), dof)?;
    if !batched && a.is_c_contiguous() {
        let mut v = [0.0; MAX_DOF];
        // SAFETY: the GIL is held from here to the end of the copy and no Python code runs in
        // between, so nothing writes the buffer while it is read; the slice does not outlive
        // the copy (as in rust-numpy's safe `PyArray::to_vec`).
        let src = unsafe { a.as_slice() }.map_err(|e| input(py, format!("{name}: {e}")))?;
        v[..dof].copy_from_slice(src);
        check_finite(py, name, &v[..dof], dof, false)?;
        return Ok(JointArg {
            values: Values::One(v),
            dof,
            batched,
        });
    }
    let r = a
        .try_readonly()
        .map_err(|e| input(py, format!("{name}: cannot read the array: {e}")))?;
    let values = match contiguous(&r) {
        std::borrow::Cow::Borrowed(flat) => {
            check_finite(py, name, flat, dof, batched)?;
            None
        }
        std::borrow::Cow::Owned(v) => {
            check_finite(py, name, &v, dof, batched)?;
            Some(v)
        }
    }
    .map_or(Values::Batch(r), Values::Copy);
    Ok(JointArg {
        values,
        dof,
        batched,
    })
}

/// A `(dof,)` vector (a list or array from Python), checked for its length and finiteness.
pub fn joint_vector(py: Python<'_>, name: &str, v: &[f64], dof: usize) -> PyResult<()> {
    if v.len() != dof {
        return Err(input(
            py,
            format!("{name}: expected shape ({dof},), got ({},)", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(input(
            py,
            format!("{name}[{i}] must be finite, got {}", v[i]),
        ));
    }
    Ok(())
}

/// Checks that several joint arrays have the same batch shape.
pub fn same_rows(py: Python<'_>, names: &[&str], rows: &[&JointRows<'_>]) -> PyResult<()> {
    let first = rows[0];
    for (k, r) in rows.iter().enumerate().skip(1) {
        if (r.len(), r.batched) != (first.len(), first.batched) {
            return Err(input(
                py,
                format!(
                    "{} and {} must have the same shape, got {} and {}",
                    names[0],
                    names[k],
                    first.shape(),
                    r.shape()
                ),
            ));
        }
    }
    Ok(())
}

/// Poses of a `(4, 4)` or `(n, 4, 4)` array (checked for finiteness), and whether it was a batch.
pub fn poses(
    py: Python<'_>,
    name: &str,
    a: &PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<(Vec<nalgebra::Matrix4<f64>>, bool)> {
    let batched = pose_shape(py, name, a.shape())?;
    let flat = contiguous(a);
    Ok((
        flat.chunks_exact(16)
            .map(nalgebra::Matrix4::from_row_slice)
            .collect(),
        batched,
    ))
}

/// Poses of any array-like of shape `(4, 4)` or `(n, 4, 4)` (copied out at once under the GIL,
/// without rust-numpy's borrow registry: 80 ns per argument), and whether it was a batch.
pub fn pose_arg(
    py: Python<'_>,
    name: &str,
    x: &Bound<'_, PyAny>,
) -> PyResult<(Vec<nalgebra::Matrix4<f64>>, bool)> {
    let a = f64_array(py, name, x)?;
    if a.is_c_contiguous() {
        let batched = pose_shape(py, name, a.shape())?;
        // SAFETY: the GIL is held from here to the end of the copy and no Python code runs in
        // between, so nothing writes the buffer while it is read; the slice does not outlive
        // the copy (as in rust-numpy's safe `PyArray::to_vec`).
        let flat = unsafe { a.as_slice() }.map_err(|e| input(py, format!("{name}: {e}")))?;
        let ms = flat
            .chunks_exact(16)
            .map(nalgebra::Matrix4::from_row_slice)
            .collect();
        return Ok((ms, batched));
    }
    let r = a
        .try_readonly()
        .map_err(|e| input(py, format!("{name}: cannot read the array: {e}")))?;
    poses(py, name, &r)
}

/// Whether shape `s` is `(n, 4, 4)` (true) or `(4, 4)` (false); else the error naming the
/// argument.
fn pose_shape(py: Python<'_>, name: &str, s: &[usize]) -> PyResult<bool> {
    match s {
        [4, 4] => Ok(false),
        [_, 4, 4] => Ok(true),
        _ => Err(input(
            py,
            format!(
                "{name}: expected shape (4, 4) or (n, 4, 4), got {}",
                shape_str(s)
            ),
        )),
    }
}

/// An output array of shape `(n, ...item)` or `item` when not batched, from row-major data.
pub fn output<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    n: usize,
    item: &[usize],
    batched: bool,
) -> Bound<'py, PyArrayDyn<f64>> {
    let mut shape: Vec<usize> = Vec::with_capacity(item.len() + 1);
    if batched {
        shape.push(n);
    }
    shape.extend_from_slice(item);
    let arr: ArrayD<f64> = Array::from_shape_vec(IxDyn(&shape), data).expect("shape matches data");
    arr.into_pyarray(py)
}

/// Batches at least this long are split over threads (rayon); shorter ones stay on one
/// thread, where the split would cost more than it saves.
const PARALLEL_MIN: usize = 256;

/// `f(i)` for `i in 0..n`, in order, on all cores for long batches.
pub fn map_rows<T: Send, F: Fn(usize) -> T + Sync + Send>(n: usize, f: F) -> Vec<T> {
    use rayon::prelude::*;
    if n >= PARALLEL_MIN {
        (0..n).into_par_iter().with_min_len(64).map(f).collect()
    } else {
        (0..n).map(f).collect()
    }
}

/// `f(range)` for consecutive ranges of `block` items covering `0..n`, in order, one range per
/// task on all cores for long batches (for results of varying size, e.g. IK solutions).
pub fn map_blocks<T: Send, F>(n: usize, block: usize, f: F) -> Vec<T>
where
    F: Fn(std::ops::Range<usize>) -> T + Sync + Send,
{
    use rayon::prelude::*;
    let range = |b: usize| b * block..((b + 1) * block).min(n);
    let blocks = n.div_ceil(block);
    if n >= PARALLEL_MIN {
        (0..blocks).into_par_iter().map(|b| f(range(b))).collect()
    } else {
        (0..blocks).map(|b| f(range(b))).collect()
    }
}

/// A new float64 array of shape `(n, ...item)` (or `item`), filled row by row by `f(i, row)` in
/// place, on all cores for long batches: no intermediate buffers between the core and NumPy.
pub fn fill_rows<'py, F>(
    py: Python<'py>,
    n: usize,
    item: &[usize],
    batched: bool,
    f: F,
) -> Bound<'py, PyArrayDyn<f64>>
where
    F: Fn(usize, &mut [f64]) + Sync + Send,
{
    fill_blocks(py, n, item, batched, 1, f)
}

/// [`fill_rows`] for a core function that takes many rows at once: `f(first, rows)` fills the
/// rows `first..first + block` (fewer in the last block), one block per task on all cores for
/// long batches.
pub fn fill_blocks<'py, F>(
    py: Python<'py>,
    n: usize,
    item: &[usize],
    batched: bool,
    block: usize,
    f: F,
) -> Bound<'py, PyArrayDyn<f64>>
where
    F: Fn(usize, &mut [f64]) + Sync + Send,
{
    use rayon::prelude::*;
    let mut shape: Vec<usize> = Vec::with_capacity(item.len() + 1);
    if batched {
        shape.push(n);
    }
    shape.extend_from_slice(item);
    let k: usize = item.iter().product();
    let chunk = (k * block).max(1);
    let arr = PyArrayDyn::<f64>::zeros(py, IxDyn(&shape), false);
    // SAFETY: the array was just created here, is C-contiguous and not yet shared with Python
    // code, so nothing else reads or writes it while it is filled (the GIL is released then).
    let out: &mut [f64] = unsafe { arr.as_slice_mut().expect("a new array is contiguous") };
    if !batched {
        // one configuration keeps the GIL: releasing and taking it back costs more than
        // the sub-microsecond kernels
        f(0, out);
        return arr;
    }
    py.detach(|| {
        if n >= PARALLEL_MIN {
            // tasks of at least 64 rows: shorter ones cost more to schedule than they save
            out.par_chunks_mut(chunk)
                .with_min_len((64 / block).max(1))
                .enumerate()
                .for_each(|(b, rows)| f(b * block, rows));
        } else {
            out.chunks_mut(chunk)
                .enumerate()
                .for_each(|(b, rows)| f(b * block, rows));
        }
    });
    arr
}

/// Writes a nalgebra matrix row-major into `out`.
pub fn write_matrix<const R: usize, const C: usize>(
    m: &nalgebra::SMatrix<f64, R, C>,
    out: &mut [f64],
) {
    for i in 0..R {
        for j in 0..C {
            out[i * C + j] = m[(i, j)];
        }
    }
}
