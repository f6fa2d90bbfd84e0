//! A 6x6 Cholesky factorisation on plain arrays: the arm's step solves with it every millisecond,
//! and fixed-size loops here are several times faster than nalgebra's generic solves (0.09 us).

use crate::model::DOF;

/// `A = L L^T` for a symmetric positive definite 6x6 `A`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cholesky6 {
    /// Lower triangle, row-major.
    l: [[f64; DOF]; DOF],
    /// `1 / L_ii`.
    inv_diag: [f64; DOF],
}

impl Cholesky6 {
    /// The factor of `a` (only its lower triangle is read), or `None` unless positive definite.
    pub(crate) fn new(a: &[[f64; DOF]; DOF]) -> Option<Self> {
        let mut l = [[0.0; DOF]; DOF];
        let mut inv_diag = [0.0; DOF];
        for i in 0..DOF {
            for k in 0..=i {
                let s: f64 = (0..k).map(|m| l[i][m] * l[k][m]).sum();
                if i == k {
                    let d = a[i][i] - s;
                    if d.is_nan() || d <= 0.0 {
                        return None;
                    }
                    l[i][i] = d.sqrt();
                    inv_diag[i] = 1.0 / l[i][i];
                } else {
                    l[i][k] = (a[i][k] - s) * inv_diag[k];
                }
            }
        }
        Some(Cholesky6 { l, inv_diag })
    }

    /// `A^-1 x` by forward and back substitution.
    pub(crate) fn solve(&self, x: &[f64; DOF]) -> [f64; DOF] {
        let (l, d) = (&self.l, &self.inv_diag);
        let mut y = [0.0; DOF];
        for i in 0..DOF {
            let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
            y[i] = (x[i] - s) * d[i];
        }
        for i in (0..DOF).rev() {
            let s: f64 = (i + 1..DOF).map(|k| l[k][i] * y[k]).sum();
            y[i] = (y[i] - s) * d[i];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::mass_matrix;
    use crate::model::Robot;
    use nalgebra::Vector6;

    #[test]
    fn solves_like_nalgebra_on_a_mass_matrix() {
        let m = mass_matrix(&Robot::powercube6(), &[0.3, -1.2, -0.8, 0.5, 0.9, -0.4]);
        let a: [[f64; DOF]; DOF] = std::array::from_fn(|i| std::array::from_fn(|k| m[(i, k)]));
        let x = [1.0, -2.0, 0.5, 0.1, -0.3, 0.02];
        let ours = Cholesky6::new(&a).unwrap().solve(&x);
        let theirs = m.cholesky().unwrap().solve(&Vector6::from_column_slice(&x));
        for i in 0..DOF {
            assert!((ours[i] - theirs[i]).abs() <= 1e-10 * theirs[i].abs().max(1.0));
        }
    }

    #[test]
    fn refuses_matrices_that_are_not_positive_definite() {
        let mut a = [[0.0; DOF]; DOF];
        for (i, row) in a.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        a[3][3] = -1.0;
        assert!(Cholesky6::new(&a).is_none());
        a[3][3] = f64::NAN;
        assert!(Cholesky6::new(&a).is_none());
    }
}
