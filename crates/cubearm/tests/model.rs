//! Robot file loading and every validation error.
use cubearm::{model::builtin_toml, Error, Robot};

fn pc6() -> String {
    builtin_toml("powercube6").unwrap().to_string()
}

fn load_err(text: &str) -> String {
    match Robot::from_toml(text, "test.toml") {
        Ok(_) => panic!("expected an error"),
        Err(e @ Error::Model { .. }) => e.to_string(),
        Err(e) => panic!("expected a model error, got {e}"),
    }
}

#[test]
fn builtins_load_in_si_units() {
    let r = Robot::powercube6();
    assert_eq!(r.name, "powercube6");
    assert!((r.joints[1].limits.q_min - (-240f64).to_radians()).abs() < 1e-15);
    assert!((r.joints[0].limits.velocity - 149f64.to_radians()).abs() < 1e-15);
    assert_eq!(r.motor(0).unwrap().gear_ratio, 161.0);
    assert!(r.has_motor_model());
    assert!((r.joints[3].link.inertia[(1, 2)] - (-11.5519e-4)).abs() < 1e-18);
    assert!((r.joints[1].link.com.x - 0.145).abs() < 1e-15);
    assert_eq!(r.joints[2].mdh.a, 0.29);
    let p = Robot::puma560();
    assert_eq!(p.joints[3].mdh.a, 0.0203);
}

#[test]
fn unknown_key_is_named() {
    let t = pc6().replacen("mass = 3.3", "mass = 3.3\nmas = 1.0", 1);
    let e = load_err(&t);
    assert!(
        e.contains("test.toml: joint 1 (joint1) link.mas: unknown key"),
        "{e}"
    );
}

#[test]
fn missing_key_is_named() {
    let t = pc6().replacen("kb = 0.0255\n", "", 1);
    let e = load_err(&t);
    assert!(e.contains("joint 4 (joint4) motor.kb: missing"), "{e}");
}

#[test]
fn both_unit_variants_rejected() {
    let t = pc6().replacen("d = 0.27", "d = 0.27\nd_cm = 27.0", 1);
    assert!(load_err(&t).contains("not several"));
}

#[test]
fn nan_and_inf_rejected() {
    let t = pc6().replacen("mass = 3.45", "mass = nan", 1);
    let e = load_err(&t);
    assert!(
        e.contains("joint 2 (joint2) link.mass: must be finite"),
        "{e}"
    );
    let t = pc6().replacen("d = 0.5", "d = inf", 1);
    let e = load_err(&t);
    assert!(e.contains("joint 4 (joint4) d: must be finite"), "{e}");
}

#[test]
fn wrong_count_of_joints() {
    let text = pc6();
    let cut = text.rfind("[[joint]]").unwrap();
    // any number of joints loads; none does not
    assert!(Robot::from_toml(&text[..cut], "test.toml").is_ok());
    let first = text.find("[[joint]]").unwrap();
    let e = load_err(&format!(
        "{}\n[[base_box]]\ncenter = [0, 0, 0]\nsize = [1, 1, 1]\n",
        &text[..first]
    ));
    assert!(
        e.contains("expected 1 to 16 [[joint]] tables, got 0"),
        "{e}"
    );
}

#[test]
fn limits_order_checked() {
    let t = pc6().replacen("q_min_deg = -115.0", "q_min_deg = 120.0", 1);
    let e = load_err(&t);
    assert!(
        e.contains("joint 5 (joint5) q_min: q_min must be < q_max"),
        "{e}"
    );
}

#[test]
fn negative_mass_and_bad_inertia() {
    let t = pc6().replacen("mass = 1.2", "mass = -1.2", 1);
    let e = load_err(&t);
    assert!(
        e.contains("joint 5 (joint5) link.mass: must be in [0, 1e5] kg, got -1.2 kg"),
        "{e}"
    );
    let t = pc6().replacen("xx = 23.225", "xx = 40.0", 1);
    assert!(load_err(&t).contains("triangle inequality"));
    let t = pc6().replacen("xx = 23.225", "xx = -1.0", 1);
    assert!(load_err(&t).contains("positive definite"));
}

#[test]
fn non_positive_actuator_limit() {
    let t = pc6().replacen("max_torque = 28.0", "max_torque = 0.0", 1);
    let e = load_err(&t);
    assert!(
        e.contains("joint 6 (joint6) limits.max_torque: must be in (0, 1e7] N m, got 0 N m"),
        "{e}"
    );
}

#[test]
fn geometry_outside_the_closed_forms_gets_the_numerical_ik() {
    let t = pc6().replacen("alpha_deg = 180.0", "alpha_deg = 45.0", 1);
    let r = Robot::from_toml(&t, "test.toml").unwrap();
    assert_eq!(r.ik_solver().name(), "numerical");
    let why = cubearm::ik::IkSolver::why_not_closed_form(&r);
    assert!(
        why.contains("joint 3 (joint3): alpha must be 0 or 180 deg"),
        "{why}"
    );
    let t = pc6().replacen(
        "name = \"joint5\"\nalpha_deg = -90.0\na = 0.0\nd = 0.0",
        "name = \"joint5\"\nalpha_deg = -90.0\na = 0.0\nd = 0.05",
        1,
    );
    let r = Robot::from_toml(&t, "test.toml").unwrap();
    let why = cubearm::ik::IkSolver::why_not_closed_form(&r);
    assert!(
        why.contains("joint 5 (joint5): d must be 0 for a spherical wrist"),
        "{why}"
    );
    // the numerical solver finds the configuration the pose came from (among others)
    let q = [0.1; 6];
    let t = cubearm::kinematics::fk(&r, &q);
    let (sols, status) = cubearm::ik::ik(&r, &t);
    assert_eq!(status.count(), sols.len(), "{status}");
    assert!(
        sols.iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-8)),
        "{sols:?}"
    );
}

#[test]
fn syntax_error_is_reported() {
    let e = load_err("[robot\nname=");
    assert!(e.starts_with("test.toml: (syntax):"), "{e}");
}

#[test]
fn wrong_types() {
    let t = pc6().replacen("mass = 3.3", "mass = \"heavy\"", 1);
    assert!(load_err(&t).contains("link.mass: expected a number, got string"));
    let t = pc6().replacen("com_cm = [-0.174, 0.0, -6.75]", "com_cm = [1.0, 2.0]", 1);
    assert!(load_err(&t).contains("com_cm: expected 3 numbers, got 2"));
}

#[test]
fn boxes_and_payload_parse() {
    let t = pc6()
        + "\n[payload]\nmass = 0.5\ncom = [0.0, 0.0, 0.05]\ninertia = { xx = 1e-3, yy = 1e-3, zz = 1e-3, xy = 0.0, xz = 0.0, yz = 0.0 }\n"
        + "\n[[base_box]]\ncenter_cm = [0.0, 0.0, 10.0]\nsize_cm = [30.0, 30.0, 20.0]\nrpy_deg = [0.0, 0.0, 45.0]\n";
    let r = Robot::from_toml(&t, "x").unwrap();
    assert_eq!(r.payload.unwrap().mass, 0.5);
    // the built-in file has its own base boxes; the one added here comes last
    let n = Robot::powercube6().base_boxes.len();
    assert_eq!(r.base_boxes.len(), n + 1);
    assert!((r.base_boxes[n].size.x - 0.3).abs() < 1e-15);
    let bad = t.replace(
        "size_cm = [30.0, 30.0, 20.0]",
        "size_cm = [30.0, 0.0, 20.0]",
    );
    let e = load_err(&bad);
    assert!(
        e.contains(&format!("base_box {}.size: every edge must be > 0", n + 1)),
        "{e}"
    );
}
