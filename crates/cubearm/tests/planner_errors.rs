//! Every error names the field, the joint (1-based) or the index, and the offending value.
#![allow(clippy::needless_range_loop)] // index loops mirror the math in these checks

use cubearm::planner::{
    dense_check, CurrentMode, JointLimits, Limits, NoLoad, Options, PlanError, Problem, Weights,
};
use cubearm::spline::{Spline, SplineError};
use nalgebra::DMatrix;

fn joint() -> JointLimits {
    JointLimits {
        velocity: 2.6,
        acceleration: 10.4,
        jerk: 50.0,
        position_min: -3.1,
        position_max: 3.1,
        i_gap: 2.7754,
        kb: 0.0464,
        km: 10.228,
        gear: 161.0,
    }
}

fn msg<T: std::fmt::Debug, E: std::fmt::Display>(r: Result<T, E>) -> String {
    r.map(|_| ()).unwrap_err().to_string()
}

#[test]
fn spline_errors() {
    let via = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 1.0, 2.0, 2.0]);
    assert_eq!(
        msg(Spline::new(&via, &[1.0; 3])),
        "h: need 4 interval lengths (one per gap between knots: via-points + 1 in the paper's class), got 3"
    );
    assert_eq!(
        msg(Spline::new(&via, &[1.0, 1.0, 0.0, 1.0])),
        "h[2]: interval length must be finite and > 0 s, got 0"
    );
    assert_eq!(
        msg(Spline::new(&via, &[1.0, f64::NAN, 1.0, 1.0])),
        "h[1]: interval length must be finite and > 0 s, got NaN"
    );
    let one = DMatrix::from_row_slice(1, 2, &[0.0, 0.0]);
    assert_eq!(
        msg(Spline::new(&one, &[1.0; 2])),
        "via: need at least 2 via-points (rows), got 1"
    );
    let mut bad = via.clone();
    bad[(1, 1)] = f64::INFINITY;
    assert_eq!(
        Spline::new(&bad, &[1.0; 4]).unwrap_err(),
        SplineError::NonFiniteVia {
            point: 1,
            joint: 2,
            value: f64::INFINITY
        }
    );
    assert_eq!(
        msg(Spline::new(&bad, &[1.0; 4])),
        "via[1] joint 2: position must be finite, got inf"
    );
    let none = DMatrix::<f64>::zeros(3, 0);
    assert_eq!(
        msg(Spline::new(&none, &[1.0; 4])),
        "via: need at least 1 joint (column), got 0"
    );
    // rebuild rejects and leaves the spline unchanged
    let mut s = Spline::new(&via, &[1.0; 4]).unwrap();
    let before = s.clone().knot_accelerations().clone();
    assert!(s.rebuild(&[1.0, -2.0, 1.0, 1.0]).is_err());
    assert_eq!(s.knot_accelerations(), &before);
    assert_eq!(s.h(), &[1.0; 4]);
}

#[test]
fn limit_errors_name_joint_and_limit() {
    let j = joint();
    let case = |bad: JointLimits| msg(Limits::new(vec![j, j, bad], 25.0));
    assert_eq!(
        case(JointLimits {
            velocity: -1.0,
            ..j
        }),
        "joint 3: velocity limit VC must be finite and > 0 rad/s, got -1"
    );
    assert_eq!(
        case(JointLimits {
            acceleration: 0.0,
            ..j
        }),
        "joint 3: acceleration limit WC must be finite and > 0 rad/s^2, got 0"
    );
    assert_eq!(
        case(JointLimits {
            jerk: f64::NAN,
            ..j
        }),
        "joint 3: jerk limit JC must be finite and > 0 rad/s^3, got NaN"
    );
    assert_eq!(
        case(JointLimits { gear: 0.0, ..j }),
        "joint 3: gear ratio must be finite and > 0, got 0"
    );
    assert_eq!(
        case(JointLimits { kb: -0.1, ..j }),
        "joint 3: current coefficient KB must be finite and >= 0 A s/rad, got -0.1"
    );
    assert_eq!(
        case(JointLimits {
            km: f64::INFINITY,
            ..j
        }),
        "joint 3: current coefficient KM must be finite and >= 0 A/(N m), got inf"
    );
    assert_eq!(
        case(JointLimits { i_gap: -2.0, ..j }),
        "joint 3: current Igap must be finite and >= 0 A, got -2"
    );
    assert_eq!(
        case(JointLimits {
            position_min: 1.0,
            position_max: 1.0,
            ..j
        }),
        "joint 3: position limits need PCmin < PCmax, got PCmin 1 and PCmax 1"
    );
    assert_eq!(
        case(JointLimits {
            position_max: f64::NAN,
            ..j
        }),
        "joint 3: position limit PCmax must be finite rad, got NaN"
    );
    assert_eq!(
        msg(Limits::new(vec![j], 0.0)),
        "current limit Ilim must be finite and > 0 A, got 0"
    );
    assert!(matches!(
        Limits::new(
            vec![
                j,
                JointLimits {
                    velocity: -1.0,
                    ..j
                }
            ],
            25.0
        ),
        Err(PlanError::Limit {
            joint: 2,
            limit: "velocity limit VC",
            ..
        })
    ));
}

#[test]
fn problem_errors() {
    let j = joint();
    let via = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 3.5]);
    let lim2 = Limits::new(vec![j; 2], 25.0).unwrap();
    let w = Weights::default();
    let o = Options::default();
    let p = |lim: Limits, w: Weights, o: Options, n: usize| {
        msg(Problem::new(&via, lim, w, o, NoLoad { joints: n }))
    };
    assert_eq!(
        p(lim2.clone(), w, o, 2),
        "via[1] joint 2: position 3.5 rad outside the limits [-3.1, 3.1]"
    );
    let via_ok = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 1.5]);
    let q = |lim: Limits, w: Weights, o: Options, n: usize| {
        msg(Problem::new(&via_ok, lim, w, o, NoLoad { joints: n }))
    };
    assert_eq!(
        q(Limits::new(vec![j; 3], 25.0).unwrap(), w, o, 2),
        "limits: joint count 3 does not match the 2 columns of the via-points"
    );
    assert_eq!(
        q(lim2.clone(), w, o, 6),
        "dynamics: joint count 6 does not match the 2 columns of the via-points"
    );
    assert_eq!(
        q(
            lim2.clone(),
            Weights {
                k_t: -1.0,
                k_j: 1.0
            },
            o,
            2
        ),
        "k_t must be finite and >= 0, got -1"
    );
    let dense1 = Options {
        abs_torque: true,
        current: CurrentMode::Dense { samples: 1 },
        ..Default::default()
    };
    assert_eq!(
        q(lim2.clone(), w, dense1, 2),
        "current dense samples must be >= 2, got 1"
    );
    let mut prob = Problem::new(&via_ok, lim2.clone(), w, o, NoLoad { joints: 2 }).unwrap();
    assert_eq!(
        msg(prob.evaluate(&[1.0, 0.0, 1.0])),
        "h[1]: interval length must be finite and > 0 s, got 0"
    );
    let s = prob.spline().clone();
    assert_eq!(
        msg(dense_check(&s, &lim2, 0.0, &NoLoad { joints: 2 })),
        "rate_hz must be a finite number in [1, 100000] Hz, got 0"
    );
}
