//! The planner's SQP on textbook problems with known optima (Hock & Schittkowski, "Test
//! Examples for Nonlinear Programming Codes", 1981): HS21, HS35, HS43, HS76, HS100, from their
//! standard (infeasible or feasible) starting points.

use cubearm::planner::sqp::{solve, Nlp, SqpSettings, SqpStatus};

type F = fn(&[f64]) -> f64;
type G = fn(&[f64], &mut [f64]);

/// A problem given by closures; gradients by central differences of high accuracy would hide
/// errors, so every problem supplies its analytic gradient and Jacobian.
struct Hs {
    n: usize,
    rows: usize,
    f: F,
    df: G,
    g: G,
    /// Jacobian row-major.
    dg: G,
}

impl Nlp for Hs {
    type Error = ();
    fn n_vars(&self) -> usize {
        self.n
    }
    fn n_rows(&self) -> usize {
        self.rows
    }
    fn eval(
        &mut self,
        x: &[f64],
        grad: &mut [f64],
        g: &mut [f64],
        jac: &mut [f64],
    ) -> Result<f64, ()> {
        (self.df)(x, grad);
        (self.g)(x, g);
        (self.dg)(x, jac);
        Ok((self.f)(x))
    }
}

const INF: f64 = 1e20;

fn run(name: &str, mut p: Hs, x0: &[f64], lo: &[f64], hi: &[f64], f_star: f64, x_star: &[f64]) {
    let scale = vec![1.0; p.n];
    let r = solve(&mut p, x0, lo, hi, Some(&scale), &SqpSettings::default()).unwrap();
    assert_eq!(
        r.status,
        SqpStatus::Converged,
        "{name}: {:?} after {}",
        r.status,
        r.iterations
    );
    assert!(
        (r.f - f_star).abs() <= 1e-6 * f_star.abs().max(1.0),
        "{name}: f {} vs {f_star}",
        r.f
    );
    for (k, (a, b)) in r.x.iter().zip(x_star).enumerate() {
        assert!(
            (a - b).abs() <= 1e-4 * b.abs().max(1.0),
            "{name}: x[{k}] {a} vs {b}"
        );
    }
    assert!(
        r.worst_row().0 <= 1e-9,
        "{name}: infeasible {:?}",
        r.worst_row()
    );
    eprintln!(
        "{name}: {} iterations, {} evaluations",
        r.iterations, r.evaluations
    );
}

#[test]
fn hs21() {
    let p = Hs {
        n: 2,
        rows: 1,
        f: |x| 0.01 * x[0] * x[0] + x[1] * x[1] - 100.0,
        df: |x, g| {
            g[0] = 0.02 * x[0];
            g[1] = 2.0 * x[1];
        },
        g: |x, g| g[0] = 10.0 * x[0] - x[1] - 10.0,
        dg: |_, j| {
            j[0] = 10.0;
            j[1] = -1.0;
        },
    };
    run(
        "HS21",
        p,
        &[-1.0, -1.0],
        &[2.0, -50.0],
        &[50.0, 50.0],
        -99.96,
        &[2.0, 0.0],
    );
}

#[test]
fn hs35() {
    let p = Hs {
        n: 3,
        rows: 1,
        f: |x| {
            9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                + 2.0 * x[0] * x[0]
                + 2.0 * x[1] * x[1]
                + x[2] * x[2]
                + 2.0 * x[0] * x[1]
                + 2.0 * x[0] * x[2]
        },
        df: |x, g| {
            g[0] = -8.0 + 4.0 * x[0] + 2.0 * x[1] + 2.0 * x[2];
            g[1] = -6.0 + 4.0 * x[1] + 2.0 * x[0];
            g[2] = -4.0 + 2.0 * x[2] + 2.0 * x[0];
        },
        g: |x, g| g[0] = 3.0 - x[0] - x[1] - 2.0 * x[2],
        dg: |_, j| j.copy_from_slice(&[-1.0, -1.0, -2.0]),
    };
    run(
        "HS35",
        p,
        &[0.5; 3],
        &[0.0; 3],
        &[INF; 3],
        1.0 / 9.0,
        &[4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0],
    );
}

#[test]
fn hs43_rosen_suzuki() {
    let p = Hs {
        n: 4,
        rows: 3,
        f: |x| {
            x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
                - 5.0 * x[0]
                - 5.0 * x[1]
                - 21.0 * x[2]
                + 7.0 * x[3]
        },
        df: |x, g| {
            g[0] = 2.0 * x[0] - 5.0;
            g[1] = 2.0 * x[1] - 5.0;
            g[2] = 4.0 * x[2] - 21.0;
            g[3] = 2.0 * x[3] + 7.0;
        },
        g: |x, g| {
            let s = |a: f64, b: f64, c: f64, d: f64| {
                a * x[0] * x[0] + b * x[1] * x[1] + c * x[2] * x[2] + d * x[3] * x[3]
            };
            g[0] = 8.0 - s(1.0, 1.0, 1.0, 1.0) - x[0] + x[1] - x[2] + x[3];
            g[1] = 10.0 - s(1.0, 2.0, 1.0, 2.0) + x[0] + x[3];
            g[2] = 5.0 - s(2.0, 1.0, 1.0, 0.0) - 2.0 * x[0] + x[1] + x[3];
        },
        dg: |x, j| {
            j[..4].copy_from_slice(&[
                -2.0 * x[0] - 1.0,
                -2.0 * x[1] + 1.0,
                -2.0 * x[2] - 1.0,
                -2.0 * x[3] + 1.0,
            ]);
            j[4..8].copy_from_slice(&[
                -2.0 * x[0] + 1.0,
                -4.0 * x[1],
                -2.0 * x[2],
                -4.0 * x[3] + 1.0,
            ]);
            j[8..].copy_from_slice(&[-4.0 * x[0] - 2.0, -2.0 * x[1] + 1.0, -2.0 * x[2], 1.0]);
        },
    };
    run(
        "HS43",
        p,
        &[0.0; 4],
        &[-INF; 4],
        &[INF; 4],
        -44.0,
        &[0.0, 1.0, 2.0, -1.0],
    );
}

#[test]
fn hs76() {
    let p = Hs {
        n: 4,
        rows: 3,
        f: |x| {
            x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3] - x[0] * x[2]
                + x[2] * x[3]
                - x[0]
                - 3.0 * x[1]
                + x[2]
                - x[3]
        },
        df: |x, g| {
            g[0] = 2.0 * x[0] - x[2] - 1.0;
            g[1] = x[1] - 3.0;
            g[2] = 2.0 * x[2] - x[0] + x[3] + 1.0;
            g[3] = x[3] + x[2] - 1.0;
        },
        g: |x, g| {
            g[0] = 5.0 - x[0] - 2.0 * x[1] - x[2] - x[3];
            g[1] = 4.0 - 3.0 * x[0] - x[1] - 2.0 * x[2] + x[3];
            g[2] = x[1] + 4.0 * x[2] - 1.5;
        },
        dg: |_, j| {
            j.copy_from_slice(&[
                -1.0, -2.0, -1.0, -1.0, -3.0, -1.0, -2.0, 1.0, 0.0, 1.0, 4.0, 0.0,
            ])
        },
    };
    run(
        "HS76",
        p,
        &[0.5; 4],
        &[0.0; 4],
        &[INF; 4],
        -4.681_818_181_818,
        &[0.272_727_3, 2.090_909, 0.0, 0.545_454_5],
    );
}

#[test]
fn hs100() {
    let p = Hs {
        n: 7,
        rows: 4,
        f: |x| {
            (x[0] - 10.0).powi(2)
                + 5.0 * (x[1] - 12.0).powi(2)
                + x[2].powi(4)
                + 3.0 * (x[3] - 11.0).powi(2)
                + 10.0 * x[4].powi(6)
                + 7.0 * x[5] * x[5]
                + x[6].powi(4)
                - 4.0 * x[5] * x[6]
                - 10.0 * x[5]
                - 8.0 * x[6]
        },
        df: |x, g| {
            g[0] = 2.0 * (x[0] - 10.0);
            g[1] = 10.0 * (x[1] - 12.0);
            g[2] = 4.0 * x[2].powi(3);
            g[3] = 6.0 * (x[3] - 11.0);
            g[4] = 60.0 * x[4].powi(5);
            g[5] = 14.0 * x[5] - 4.0 * x[6] - 10.0;
            g[6] = 4.0 * x[6].powi(3) - 4.0 * x[5] - 8.0;
        },
        g: |x, g| {
            g[0] = 127.0
                - 2.0 * x[0] * x[0]
                - 3.0 * x[1].powi(4)
                - x[2]
                - 4.0 * x[3] * x[3]
                - 5.0 * x[4];
            g[1] = 282.0 - 7.0 * x[0] - 3.0 * x[1] - 10.0 * x[2] * x[2] - x[3] + x[4];
            g[2] = 196.0 - 23.0 * x[0] - x[1] * x[1] - 6.0 * x[5] * x[5] + 8.0 * x[6];
            g[3] = -4.0 * x[0] * x[0] - x[1] * x[1] + 3.0 * x[0] * x[1]
                - 2.0 * x[2] * x[2]
                - 5.0 * x[5]
                + 11.0 * x[6];
        },
        dg: |x, j| {
            j.fill(0.0);
            j[0] = -4.0 * x[0];
            j[1] = -12.0 * x[1].powi(3);
            j[2] = -1.0;
            j[3] = -8.0 * x[3];
            j[4] = -5.0;
            j[7] = -7.0;
            j[8] = -3.0;
            j[9] = -20.0 * x[2];
            j[10] = -1.0;
            j[11] = 1.0;
            j[14] = -23.0;
            j[15] = -2.0 * x[1];
            j[19] = -12.0 * x[5];
            j[20] = 8.0;
            j[21] = -8.0 * x[0] + 3.0 * x[1];
            j[22] = -2.0 * x[1] + 3.0 * x[0];
            j[23] = -4.0 * x[2];
            j[26] = -5.0;
            j[27] = 11.0;
        },
    };
    run(
        "HS100",
        p,
        &[1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
        &[-INF; 7],
        &[INF; 7],
        680.630_057_3,
        &[
            2.330_499,
            1.951_372,
            -0.477_541_4,
            4.365_726,
            -0.624_487,
            1.038_131,
            1.594_227,
        ],
    );
}
