//! Shared helpers for the integration tests: random problems and finite differences.
#![allow(dead_code)]

use cubearm::spline::Spline;
use nalgebra::DMatrix;
use proptest::prelude::*;

/// A random problem: via-points (rows = points) and interval lengths.
#[derive(Debug, Clone)]
pub struct Case {
    pub via: DMatrix<f64>,
    pub h: Vec<f64>,
}

impl Case {
    pub fn spline(&self) -> Spline {
        Spline::new(&self.via, &self.h).unwrap()
    }
}

/// `m` in `m_range` (m + 1 real points), `joints` in `j_range`, positions in [-3, 3] rad,
/// interval lengths in [h_lo, h_hi] s.
pub fn case(
    m_range: std::ops::RangeInclusive<usize>,
    j_range: std::ops::RangeInclusive<usize>,
    h_lo: f64,
    h_hi: f64,
) -> impl Strategy<Value = Case> {
    (m_range, j_range).prop_flat_map(move |(m, nj)| {
        (
            proptest::collection::vec(-3.0..3.0f64, (m + 1) * nj),
            proptest::collection::vec(h_lo..h_hi, m + 2),
        )
            .prop_map(move |(v, h)| Case {
                via: DMatrix::from_row_slice(m + 1, nj, &v),
                h,
            })
    })
}

/// Small deterministic PRNG (xorshift64*) for non-proptest randomised tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Central difference of `f` w.r.t. component `l` of `h`, relative step.
pub fn fd<F: FnMut(&[f64]) -> f64>(h: &[f64], l: usize, mut f: F) -> f64 {
    let e = 1e-5 * h[l].max(1e-3);
    let mut hp = h.to_vec();
    hp[l] += e;
    let fp = f(&hp);
    hp[l] = h[l] - e;
    let fm = f(&hp);
    (fp - fm) / (2.0 * e)
}

/// Central difference of a vector function: returns rows x h.len() row-major.
pub fn fd_jacobian<F: FnMut(&[f64]) -> Vec<f64>>(h: &[f64], mut f: F) -> (usize, Vec<f64>) {
    let nh = h.len();
    let mut cols = Vec::with_capacity(nh);
    for l in 0..nh {
        let e = 1e-5 * h[l].max(1e-3);
        let mut hp = h.to_vec();
        hp[l] += e;
        let fp = f(&hp);
        hp[l] = h[l] - e;
        let fm = f(&hp);
        cols.push(
            fp.iter()
                .zip(&fm)
                .map(|(a, b)| (a - b) / (2.0 * e))
                .collect::<Vec<_>>(),
        );
    }
    let rows = cols[0].len();
    let mut out = vec![0.0; rows * nh];
    for (l, c) in cols.iter().enumerate() {
        for r in 0..rows {
            out[r * nh + l] = c[r];
        }
    }
    (rows, out)
}

/// Asserts two row-major Jacobians agree: per entry, |a - b| <= rel * max(|row of b|_inf, floor).
pub fn assert_rows_close(what: &str, a: &[f64], b: &[f64], cols: usize, rel: f64, floor: f64) {
    assert_eq!(a.len(), b.len(), "{what}: size");
    for (r, (ra, rb)) in a.chunks(cols).zip(b.chunks(cols)).enumerate() {
        let scale = rb.iter().fold(floor, |m, x| m.max(x.abs()));
        for l in 0..cols {
            assert!(
                (ra[l] - rb[l]).abs() <= rel * scale,
                "{what}: row {r} col {l}: analytic {} vs fd {} (scale {scale})",
                ra[l],
                rb[l]
            );
        }
    }
}

use cubearm::planner::{InverseDynamics, JointLimits, Limits};

/// A smooth nonlinear test dynamics, tau = M(q) qdd + c(q, qd) + g(q):
/// M_jk = delta_jk (1.5 + 0.5 cos q_j) + 0.2 cos(q_j - q_k),
/// c_j = 0.3 qd_j sum_k sin(q_k) qd_k, g_j = 3.924 cos(q_j + 0.3 q_{j+1 mod J}).
pub struct TestDyn(pub usize);

impl InverseDynamics for TestDyn {
    fn joints(&self) -> usize {
        self.0
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let n = self.0;
        let sv: f64 = (0..n).map(|k| q[k].sin() * qd[k]).sum();
        for j in 0..n {
            let mut t = 0.0;
            for k in 0..n {
                let mut m = 0.2 * (q[j] - q[k]).cos();
                if j == k {
                    m += 1.5 + 0.5 * q[j].cos();
                }
                t += m * qdd[k];
            }
            t += 0.3 * qd[j] * sv + 3.924 * (q[j] + 0.3 * q[(j + 1) % n]).cos();
            tau[j] = t;
        }
    }
}

/// Limits for tests; the current coefficients make the torque term comparable to the velocity
/// term.
pub fn test_limits(nj: usize) -> Limits {
    let j = JointLimits {
        velocity: 2.0,
        acceleration: 8.0,
        jerk: 40.0,
        position_min: -4.0,
        position_max: 4.5,
        i_gap: 1.0,
        kb: 0.05,
        km: 2.0,
        gear: 10.0,
    };
    Limits::new(vec![j; nj], 25.0).unwrap()
}
