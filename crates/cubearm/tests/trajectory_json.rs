//! The trajectory file: an exact round trip (bit for bit, and the same text again), reading the
//! version-1 files, and an error naming the field for every kind of malformed file.

mod common;

use common::case;
use cubearm::spline::Spline;
use cubearm::trajectory::{Metadata, PlannedLimits, Trajectory, FORMAT};
use nalgebra::DMatrix;
use proptest::prelude::*;
use serde_json::{json, Map, Value};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn metadata(nj: usize, objective: Option<f64>, extra: f64) -> Metadata {
    let mut settings = Map::new();
    settings.insert("kT".into(), json!(10.0));
    settings.insert("kJ".into(), json!(1e-6));
    settings.insert("abs_torque".into(), json!(true));
    settings.insert("method".into(), json!("paper"));
    let mut stats = Map::new();
    stats.insert("iterations".into(), json!(17));
    stats.insert("solve_time_s".into(), json!(extra));
    stats.insert("t_star".into(), json!([0.1, 0.30000000000000004, 5e-324]));
    stats.insert(
        "nested".into(),
        json!({"a": [1, {"b": null}], "c": "quote \" and \\ and ü"}),
    );
    Metadata {
        robot: "power\"cube\" ü".into(),
        limits: Some(PlannedLimits {
            velocity: (0..nj).map(|j| 1.0 + 0.1 * j as f64).collect(),
            acceleration: vec![3.3; nj],
            jerk: vec![50.0; nj],
            position_min: vec![-3.1; nj],
            position_max: vec![2.9; nj],
            current: if nj % 2 == 0 { Some(25.0) } else { None },
        }),
        objective,
        settings,
        stats,
        environment: (nj % 3 == 0).then(|| {
            let mut e = Map::new();
            e.insert("margin".into(), json!(0.005));
            e.insert(
                "boxes".into(),
                json!([{"name": "table", "size": [0.5, 1.0, 0.04]}]),
            );
            e
        }),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    #[test]
    fn round_trip_is_exact(c in case(1..=9, 1..=7, 1e-3, 20.0), extra in -1e300..1e300f64, obj in proptest::option::of(any::<f64>())) {
        let s = c.spline();
        let nj = s.joints();
        let t = Trajectory::from(&s).with_metadata(metadata(nj, obj.filter(|x| x.is_finite()), extra));
        let text = t.to_json();
        let back = Trajectory::from_json(&text).unwrap();
        prop_assert_eq!(bits(back.knot_times()), bits(t.knot_times()));
        prop_assert_eq!(bits(back.knot_positions()), bits(t.knot_positions()));
        prop_assert_eq!(bits(back.knot_accelerations()), bits(t.knot_accelerations()));
        prop_assert_eq!(back.via_knots(), t.via_knots());
        prop_assert_eq!(back.metadata(), t.metadata());
        prop_assert_eq!(back.to_json(), text);
    }
}

#[test]
fn signed_zero_subnormal_and_no_metadata() {
    let via = DMatrix::from_row_slice(2, 2, &[-0.0, 5e-324, 1e-300, 3.0]);
    let t = Trajectory::from(&Spline::new(&via, &[0.1, 0.2, 0.30000000000000004]).unwrap());
    let text = t.to_json();
    let back = Trajectory::from_json(&text).unwrap();
    assert_eq!(bits(back.knot_positions()), bits(t.knot_positions()));
    assert_eq!(back.knot_positions()[0].to_bits(), (-0.0f64).to_bits());
    assert_eq!(back.metadata(), &Metadata::default());
    assert!(
        text.contains("\"limits\": null") && text.contains("\"objective\": null"),
        "{text}"
    );
}

/// A file as the Python package wrote it before (json.dumps, indent=1, NaN objective).
fn v1_text(objective: &str, current: &str) -> String {
    format!(
        r#"{{
 "format": "cubearm-trajectory-1",
 "robot": "powercube6",
 "via_points": [[0.0, 0.5], [1.0, -0.25], [0.3, 0.1]],
 "h": [0.4, 1.2, 0.9, 0.35],
 "knot_times": [0.0, 0.4, 1.6, 2.5, 2.85],
 "knot_positions": [[0.0, 0.5], [0.01, 0.49], [1.0, -0.25], [0.31, 0.1], [0.3, 0.1]],
 "duration": 2.85,
 "objective": {objective},
 "settings": {{"kT": 10.0, "kJ": 1.0, "current_limit": {current}, "abs_torque": true}},
 "limits": {{"velocity": [2.6, 2.6], "acceleration": [10.4, 10.4], "jerk": [50.0, 50.0],
            "position": [[-3.1, 3.1], [-2.0, 2.0]]}},
 "stats": {{"solver": "slsqp", "iterations": 12, "repair_scale": 1.0}}
}}"#
    )
}

#[test]
fn reads_version_1_files() {
    let via = DMatrix::from_row_slice(3, 2, &[0.0, 0.5, 1.0, -0.25, 0.3, 0.1]);
    let want = Trajectory::from(&Spline::new(&via, &[0.4, 1.2, 0.9, 0.35]).unwrap());
    for (objective, current, obj, cur) in [
        ("NaN", "25.0", None, Some(25.0)),
        ("123.25", "null", Some(123.25), None),
    ] {
        let t = Trajectory::from_json(&v1_text(objective, current)).unwrap();
        assert_eq!(bits(t.knot_positions()), bits(want.knot_positions()));
        assert_eq!(
            bits(t.knot_accelerations()),
            bits(want.knot_accelerations())
        );
        assert_eq!(bits(t.knot_times()), bits(want.knot_times()));
        assert_eq!(t.via_knots(), &[0, 2, 4]);
        let m = t.metadata();
        assert_eq!((m.robot.as_str(), m.objective), ("powercube6", obj));
        let l = m.limits.as_ref().unwrap();
        assert_eq!(
            (l.current, l.position_max.clone(), l.jerk.clone()),
            (cur, vec![3.1, 2.0], vec![50.0, 50.0])
        );
        assert_eq!(m.settings.get("kT"), Some(&json!(10.0)));
        assert_eq!(m.settings.get("current_limit"), None);
        assert_eq!(m.stats.get("iterations"), Some(&json!(12)));
        // written again, it is a version-2 file with the same knots
        let again = Trajectory::from_json(&t.to_json()).unwrap();
        assert_eq!(bits(again.knot_positions()), bits(t.knot_positions()));
        assert!(t.to_json().contains(FORMAT));
    }
}

fn error(text: &str) -> String {
    Trajectory::from_json(text).unwrap_err().to_string()
}

/// A valid version-2 document to break one field at a time.
fn good() -> Value {
    let via = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.5, -0.5]);
    let t = Trajectory::from(&Spline::new(&via, &[0.3, 1.0, 0.3]).unwrap())
        .with_metadata(metadata(2, Some(1.5), 0.25));
    serde_json::from_str(&t.to_json()).unwrap()
}

fn with(path: &[&str], v: Value) -> String {
    let mut d = good();
    let mut at = &mut d;
    for k in &path[..path.len() - 1] {
        at = match k.parse::<usize>() {
            Ok(i) => &mut at[i],
            Err(_) => &mut at[*k],
        };
    }
    let last = path[path.len() - 1];
    match last.parse::<usize>() {
        Ok(i) => at[i] = v,
        Err(_) => {
            at.as_object_mut().unwrap().insert(last.into(), v);
        }
    }
    d.to_string()
}

fn without(path: &[&str]) -> String {
    let mut d = good();
    let mut at = &mut d;
    for k in &path[..path.len() - 1] {
        at = &mut at[*k];
    }
    at.as_object_mut().unwrap().remove(path[path.len() - 1]);
    d.to_string()
}

#[test]
fn malformed_files_name_the_field() {
    let p = "trajectory JSON: ";
    assert!(Trajectory::from_json(&good().to_string()).is_ok());
    for (text, want) in [
        ("[1]".to_string(), "(top level): expected an object, got an array"),
        ("null".into(), "(top level): expected an object, got null"),
        ("\"x\"".into(), "(top level): expected an object, got a string"),
        ("{}".into(), "format: missing"),
        ("{\"format\": 2}".into(), "format: expected a string, got a number"),
        ("{\"format\": \"cubearm-trajectory-9\"}".into(),
         "format: expected \"cubearm-trajectory-2\" (or the older \"cubearm-trajectory-1\"), got \"cubearm-trajectory-9\""),
        (with(&["extra"], json!(1)), "extra: unknown key; known keys here: format, robot, dof, duration, knots, limits, objective, settings, stats, environment"),
        (without(&["robot"]), "robot: missing"),
        (with(&["robot"], json!(["a"])), "robot: expected a string, got an array"),
        (with(&["dof"], json!(0)), "dof: expected an integer in [1, 64], got 0"),
        (with(&["dof"], json!(2.5)), "dof: expected an integer in [1, 64], got a number"),
        (with(&["dof"], json!(3)), "knots.positions[0]: expected 3 numbers, got 2"),
        (with(&["knots"], json!([1])), "knots: expected an object, got an array"),
        (with(&["knots", "speed"], json!([1])), "knots.speed: unknown key; known keys here: times, positions, accelerations, via"),
        (without(&["knots", "times"]), "knots.times: missing"),
        (with(&["knots", "times"], json!(1.0)), "knots.times: expected an array, got a number"),
        (with(&["knots", "times", "1"], json!(null)), "knots.times[1]: expected a number, got null"),
        (with(&["knots", "times", "1"], json!("0.3")), "knots.times[1]: expected a number, got a string"),
        (with(&["knots", "times"], json!([0.0, 0.3, 1.3])), "knots.positions: expected 3 rows (one per knot time), got 4"),
        (with(&["knots", "positions", "2"], json!([0.5])), "knots.positions[2]: expected 2 numbers, got 1"),
        (with(&["knots", "positions", "2", "1"], json!(true)), "knots.positions[2][1]: expected a number, got a boolean"),
        (with(&["knots", "accelerations", "3"], json!({"a": 1})), "knots.accelerations[3]: expected an array, got an object"),
        (with(&["knots", "times", "2"], json!(0.2)),
         "knots: times[2]: knot times must increase strictly, but times[1] = 0.3 s, got 0.2"),
        (with(&["knots", "times", "0"], json!(0.1)), "knots: times[0]: the first knot time must be 0 s, got 0.1"),
        (with(&["knots", "via"], json!([0, 2])), "knots: via: the last via-point must be knot 3 (the end), got 2"),
        (with(&["knots", "via"], json!([0, -1])), "knots.via[1]: expected an integer in [0, 3], got a number"),
        (with(&["knots", "via"], json!([0, 9])), "knots.via[1]: expected an integer in [0, 3], got 9"),
        (with(&["duration"], json!(9.0)), "duration: 9 s differs from the last knot time 1.6 s"),
        (with(&["limits"], json!([1, 2])), "limits: expected an object, got an array"),
        (with(&["limits", "velocity"], json!([1.0])), "limits.velocity: expected 2 numbers, got 1"),
        (with(&["limits", "velocity", "1"], json!(-1.0)), "limits.velocity[1] (joint 2): must be finite and > 0 rad/s, got -1"),
        (with(&["limits", "position", "0"], json!([1.0, -1.0])),
         "limits.position[0] (joint 1): needs finite min < max rad, got [1, -1]"),
        (with(&["limits", "current"], json!(-3)), "limits.current: must be finite and > 0 A (or null for no limit), got -3"),
        (with(&["limits", "current"], json!("25")), "limits.current: expected a number or null, got a string"),
        (without(&["limits", "jerk"]), "limits.jerk: missing"),
        (with(&["objective"], json!("x")), "objective: expected a number or null, got a string"),
        (with(&["settings"], json!([])), "settings: expected an object, got an array"),
        (with(&["stats"], json!(1)), "stats: expected an object, got a number"),
        (with(&["environment"], json!([1])), "environment: expected an object, got an array"),
    ] {
        assert_eq!(error(&text), format!("{p}{want}"), "{text}");
    }
    // not JSON at all, NaN in a version-2 file, numbers beyond f64, deep nesting
    assert!(error("{\"format\": ")
        .starts_with("trajectory JSON: (top level): not valid JSON: EOF while parsing"));
    let obj = |x: &str| {
        with(&["objective"], json!(0.125))
            .replace("\"objective\":0.125", &format!("\"objective\":{x}"))
    };
    let nan = obj("NaN");
    assert_eq!(
        error(&nan),
        "trajectory JSON: (top level): not valid JSON: NaN and Infinity are not JSON numbers"
    );
    assert!(error(&obj("-Infinity")).ends_with("NaN and Infinity are not JSON numbers"));
    assert!(
        error(&obj("1e400")).contains("number out of range"),
        "{}",
        error(&obj("1e400"))
    );
    let deep = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
    assert!(
        error(&deep).contains("recursion limit exceeded"),
        "{}",
        error(&deep)
    );
    // a knot moved by hand breaks smoothness: named, not run
    let moved = with(&["knots", "positions", "1", "0"], json!(0.2));
    assert!(
        error(&moved).starts_with("trajectory JSON: knots: knot 0 joint 1: the start velocity"),
        "{}",
        error(&moved)
    );
    // version 1: its own fields
    let v1 = v1_text("1.0", "25.0");
    assert_eq!(
        error(&v1.replace("\"h\": [0.4, 1.2, 0.9, 0.35]", "\"h\": [0.4, 1.2, 0.9]")),
        "trajectory JSON: h: expected 4 numbers, got 3"
    );
    assert_eq!(
        error(&v1.replace("\"h\": [0.4, 1.2, 0.9, 0.35]", "\"h\": [0.4, -1.2, 0.9, 0.35]")),
        "trajectory JSON (cubearm-trajectory-1): h[1]: interval length must be finite and > 0 s, got -1.2"
    );
    assert_eq!(
        error(&v1.replace(
            "[0.0, 0.5], [1.0, -0.25], [0.3, 0.1]]",
            "[0.0, 0.5], [1.0, NaN], [0.3, 0.1]]"
        )),
        "trajectory JSON: via_points[1][1]: expected a number, got null"
    );
    assert_eq!(
        error(&v1.replace("\"current_limit\": 25.0", "\"current_limit\": 0")),
        "trajectory JSON: settings.current_limit: must be finite and > 0 A (or null for no limit), got 0"
    );
    assert_eq!(
        error(&v1.replace("\"via_points\": [[0.0, 0.5], [1.0, -0.25], [0.3, 0.1]]", "\"via_points\": [[0.0, 0.5]]")),
        "trajectory JSON: via_points: expected at least 2 rows of 1 to 64 joint positions, got 1 rows of 2"
    );
}
