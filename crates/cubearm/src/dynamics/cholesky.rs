//! A Cholesky factorisation of a joint-space matrix on plain stack arrays: forward dynamics and
//! the arm's step solve with it. For the 6 x 6 mass matrix these loops are several times faster
//! than nalgebra's generic solves (0.09 us), they need no heap for a runtime size, and they are
//! const-generic over the joint count (dispatched once per call) so that they unroll.

use crate::model::{with_dof, JointVec, MAX_DOF};

/// `A = L L^T` for a symmetric positive definite `n x n` `A` (`n <= MAX_DOF`), kept for many
/// solves (the plant's step).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cholesky {
    n: usize,
    /// Lower triangle, row-major, `MAX_DOF` columns per row.
    l: [[f64; MAX_DOF]; MAX_DOF],
    /// `1 / L_ii`.
    inv_diag: [f64; MAX_DOF],
}

impl Cholesky {
    /// The factor of the `n x n` row-major `a` (only its lower triangle is read), or `None`
    /// unless positive definite.
    pub(crate) fn new(a: &[f64], n: usize) -> Option<Self> {
        assert!(n <= MAX_DOF && a.len() >= n * n);
        let mut c = Cholesky {
            n,
            l: [[0.0; MAX_DOF]; MAX_DOF],
            inv_diag: [0.0; MAX_DOF],
        };
        let ok = with_dof!(n, N => factor::<N, MAX_DOF>(a, &mut c.l, &mut c.inv_diag));
        ok.then_some(c)
    }

    /// `A^-1 x` by forward and back substitution (`x` has `n` entries; so has the result's
    /// front).
    pub(crate) fn solve(&self, x: &[f64]) -> [f64; MAX_DOF] {
        let mut y = [0.0; MAX_DOF];
        with_dof!(self.n, N => substitute::<N, MAX_DOF>(&self.l, &self.inv_diag, x, &mut y));
        y
    }
}

/// `A^-1 b` for the symmetric positive definite `n x n` row-major `a` (its lower triangle), or
/// `None` unless positive definite: one factorisation and solve on exact-size stack arrays (the
/// kept factor's 2 KB of storage, zeroed and moved, had cost as much as the solve).
pub(crate) fn solve_spd(a: &[f64], n: usize, b: &[f64]) -> Option<JointVec> {
    assert!(a.len() >= n * n && b.len() >= n);
    with_dof!(n, N => {
        let (mut l, mut d) = ([[0.0; N]; N], [0.0; N]);
        if !factor::<N, N>(a, &mut l, &mut d) {
            return None;
        }
        let mut y = [0.0; N];
        substitute::<N, N>(&l, &d, b, &mut y);
        Some(y.into_iter().collect())
    })
}

/// Factors the `N x N` row-major `a` into `l` (`S >= N` columns per row) and `1 / L_ii`;
/// false unless positive definite.
#[inline(always)]
fn factor<const N: usize, const S: usize>(
    a: &[f64],
    l: &mut [[f64; S]; S],
    inv_diag: &mut [f64; S],
) -> bool {
    let a = &a[..N * N];
    for i in 0..N {
        for k in 0..=i {
            let s: f64 = (0..k).map(|m| l[i][m] * l[k][m]).sum();
            if i == k {
                let d = a[i * N + i] - s;
                if d.is_nan() || d <= 0.0 {
                    return false;
                }
                l[i][i] = d.sqrt();
                inv_diag[i] = 1.0 / l[i][i];
            } else {
                l[i][k] = (a[i * N + k] - s) * inv_diag[k];
            }
        }
    }
    true
}

/// `y = (L L^T)^-1 x` for the first `N` entries.
#[inline(always)]
fn substitute<const N: usize, const S: usize>(
    l: &[[f64; S]; S],
    d: &[f64; S],
    x: &[f64],
    y: &mut [f64],
) {
    let (x, y) = (&x[..N], &mut y[..N]);
    for i in 0..N {
        let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
        y[i] = (x[i] - s) * d[i];
    }
    for i in (0..N).rev() {
        let s: f64 = (i + 1..N).map(|k| l[k][i] * y[k]).sum();
        y[i] = (y[i] - s) * d[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::mass_matrix;
    use crate::Robot;
    use nalgebra::DVector;

    #[test]
    fn solves_like_nalgebra_on_a_mass_matrix() {
        let m = mass_matrix(&Robot::powercube6(), &[0.3, -1.2, -0.8, 0.5, 0.9, -0.4]);
        let a: Vec<f64> = m.transpose().iter().copied().collect();
        let x = [1.0, -2.0, 0.5, 0.1, -0.3, 0.02];
        let ours = Cholesky::new(&a, 6).unwrap().solve(&x);
        let theirs = m.cholesky().unwrap().solve(&DVector::from_column_slice(&x));
        for i in 0..6 {
            assert!((ours[i] - theirs[i]).abs() <= 1e-10 * theirs[i].abs().max(1.0));
        }
    }

    #[test]
    fn refuses_matrices_that_are_not_positive_definite() {
        let mut a = [0.0; 36];
        for i in 0..6 {
            a[i * 6 + i] = 1.0;
        }
        a[3 * 6 + 3] = -1.0;
        assert!(Cholesky::new(&a, 6).is_none());
        a[3 * 6 + 3] = f64::NAN;
        assert!(Cholesky::new(&a, 6).is_none());
    }
}
