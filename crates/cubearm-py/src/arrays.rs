//! Shape and finiteness checks, and conversions between NumPy arrays and the core's arrays.

use crate::errors::input;
use cubearm::DOF;
use numpy::ndarray::{Array, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::prelude::*;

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

/// The array's elements in row-major order: the buffer itself when it is C-contiguous (the
/// facade makes sure), else a copy. (Iterating a dynamic-dimension view element by element cost
/// about 250 ns per row of six, more than the kinematics.)
fn contiguous<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> std::borrow::Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// The elements of a `(6,)` or `(n, 6)` array in row-major order, checked finite (the buffer
/// itself when it is C-contiguous), and whether it was a batch.
pub fn joint_slice<'a>(
    py: Python<'_>,
    name: &str,
    a: &'a PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<(std::borrow::Cow<'a, [f64]>, bool)> {
    let v = a.as_array();
    let s = v.shape();
    let batched = match s {
        [n] if *n == DOF => false,
        [_, n] if *n == DOF => true,
        _ => {
            return Err(input(
                py,
                format!(
                    "{name}: expected shape (6,) or (n, 6), got {}",
                    shape_str(s)
                ),
            ))
        }
    };
    let flat = contiguous(a);
    if let Some(i) = flat.iter().position(|x| !x.is_finite()) {
        let (row, col) = (i / DOF, i % DOF);
        let at = if batched {
            format!("[{row}, {col}]")
        } else {
            format!("[{col}]")
        };
        return Err(input(
            py,
            format!("{name}{at} must be finite, got {}", flat[i]),
        ));
    }
    Ok((flat, batched))
}

/// Rows of a `(6,)` or `(n, 6)` array, and whether it was a batch.
pub fn joint_rows(
    py: Python<'_>,
    name: &str,
    a: &PyReadonlyArrayDyn<'_, f64>,
) -> PyResult<(Vec<[f64; DOF]>, bool)> {
    let (flat, batched) = joint_slice(py, name, a)?;
    Ok((
        flat.chunks_exact(DOF)
            .map(|c| c.try_into().expect("6"))
            .collect(),
        batched,
    ))
}

/// Checks that several joint arrays have the same batch shape.
pub fn same_rows(py: Python<'_>, names: &[&str], lens: &[(usize, bool)]) -> PyResult<()> {
    let shape = |(n, b): (usize, bool)| {
        if b {
            format!("({n}, 6)")
        } else {
            "(6,)".to_string()
        }
    };
    let first = lens[0];
    for (k, &l) in lens.iter().enumerate().skip(1) {
        if l != first {
            return Err(input(
                py,
                format!(
                    "{} and {} must have the same shape, got {} and {}",
                    names[0],
                    names[k],
                    shape(first),
                    shape(l)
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
    let v = a.as_array();
    let s = v.shape();
    let batched = match s {
        [4, 4] => false,
        [_, 4, 4] => true,
        _ => {
            return Err(input(
                py,
                format!(
                    "{name}: expected shape (4, 4) or (n, 4, 4), got {}",
                    shape_str(s)
                ),
            ))
        }
    };
    let flat = contiguous(a);
    Ok((
        flat.chunks_exact(16)
            .map(nalgebra::Matrix4::from_row_slice)
            .collect(),
        batched,
    ))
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
