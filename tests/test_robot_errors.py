"""cubearm.robot validation errors, through the Python API: the exception class, its attributes
and the numbers its message names (shapes, indices, values, the file, key and joint)."""

from __future__ import annotations

import traceback

import numpy as np
import pytest

import cubearm
from cubearm import CubearmError, DynamicsError, IkError, InputError, ModelError
from _robot_text import set_joint_key, set_joint_keys

R = cubearm.Robot.powercube6()
PC6 = cubearm.builtin_toml("powercube6")
Z = np.zeros(6)


def test_hierarchy():
    for cls in (ModelError, InputError, IkError, DynamicsError, cubearm.KinematicsError, cubearm.PlanningError):
        assert issubclass(cls, CubearmError)
    assert issubclass(InputError, ValueError)
    assert issubclass(IkError, cubearm.KinematicsError)
    assert not issubclass(ModelError, ValueError)


# -- inputs --------------------------------------------------------------------------------------

ONE_Q = {
    "fk": lambda q: R.fk(q),
    "link_poses": lambda q: R.link_poses(q),
    "jacobian": lambda q: R.jacobian(q),
    "gravity": lambda q: R.gravity(q),
    "mass_matrix": lambda q: R.mass_matrix(q),
    "coriolis": lambda q: R.coriolis(q, Z),
    "nonlinear_effects": lambda q: R.nonlinear_effects(q, Z),
    "rnea": lambda q: R.rnea(q, Z, Z),
    "forward_dynamics": lambda q: R.forward_dynamics(q, Z, Z),
}


@pytest.mark.parametrize("method", sorted(ONE_Q))
@pytest.mark.parametrize(
    "shape, shown",
    [((5,), "(5,)"), ((7,), "(7,)"), ((3, 5), "(3, 5)"), ((2, 6, 1), "(2, 6, 1)"), ((0,), "(0,)"), ((0, 6, 6), "(0, 6, 6)")],
)
def test_wrong_shape(method, shape, shown):
    with pytest.raises(InputError) as e:
        ONE_Q[method](np.zeros(shape))
    assert str(e.value) == f"q: expected shape (6,) or (n, 6), got {shown}"
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("q", [np.float64(0.5), 0.5])
def test_scalar_q_reports_its_shape(q):
    with pytest.raises(InputError) as e:
        R.fk(q)
    assert str(e.value) == "q: expected shape (6,) or (n, 6), got ()"


def test_scalar_q_is_an_input_error():
    with pytest.raises(InputError, match=r"^q: expected shape \(6,\) or \(n, 6\)"):
        R.fk(0.5)


@pytest.mark.parametrize("method", sorted(ONE_Q))
def test_nan_and_inf_in_q_name_the_index(method):
    q = np.array([0.1, 0.2, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"^q\[2\] must be finite, got NaN$"):
        ONE_Q[method](q)
    qb = np.zeros((3, 6))
    qb[2, 4] = -np.inf
    with pytest.raises(InputError, match=r"^q\[2, 4\] must be finite, got -inf$"):
        ONE_Q[method](qb)


def test_other_arguments_are_named():
    with pytest.raises(InputError, match=r"^qd: expected shape \(6,\) or \(n, 6\), got \(4,\)$"):
        R.rnea(Z, np.zeros(4), Z)
    with pytest.raises(InputError, match=r"^qdd\[5\] must be finite, got NaN$"):
        R.rnea(Z, Z, [0, 0, 0, 0, 0, np.nan])
    with pytest.raises(InputError, match=r"^tau: expected shape \(6,\) or \(n, 6\), got \(7,\)$"):
        R.forward_dynamics(Z, Z, np.zeros(7))
    with pytest.raises(InputError, match=r"^q: expected numbers, got str"):
        R.fk("not a number")


def test_mismatched_batch_sizes():
    with pytest.raises(InputError) as e:
        R.rnea(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    assert str(e.value) == "q and qd must have the same shape, got (3, 6) and (2, 6)"
    with pytest.raises(InputError, match=r"^q and qdd must have the same shape, got \(4, 6\) and \(6,\)$"):
        R.rnea(np.zeros((4, 6)), np.zeros((4, 6)), Z)
    with pytest.raises(InputError, match=r"^q and tau must have the same shape, got \(2, 6\) and \(5, 6\)$"):
        R.forward_dynamics(np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((5, 6)))
    with pytest.raises(InputError, match=r"^q and qd must have the same shape"):
        R.coriolis(np.zeros((2, 6)), np.zeros((3, 6)))
    # a (1, 6) batch and a (6,) single do not mix either
    with pytest.raises(InputError, match=r"^q and qd must have the same shape"):
        R.rnea(Z, np.zeros((1, 6)), Z)


def test_mixed_single_and_batch_message_shows_the_difference():
    with pytest.raises(InputError) as e:
        R.rnea(Z, np.zeros((1, 6)), Z)
    assert str(e.value) == "q and qd must have the same shape, got (6,) and (1, 6)"


def _rigid(p=(0.3, 0.0, 0.5)):
    T = np.eye(4)
    T[:3, 3] = p
    return T


@pytest.mark.parametrize("call", ["ik", "ik_status", "ik_nearest"])
def test_non_rigid_pose(call):
    f = {
        "ik": lambda T: R.ik(T),
        "ik_status": lambda T: R.ik_status(T),
        "ik_nearest": lambda T: R.ik_nearest(T, Z),
    }[call]
    scaled = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(InputError, match=r"^T: pose's rotation must be orthonormal with det \+1 \(\|R\^T R - I\| = 3\.00e0, det = 2\.000000\)$"):
        f(scaled)
    mirrored = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InputError, match=r"det = -1\.000000"):
        f(mirrored)
    bottom = _rigid()
    bottom[3] = [0.0, 0.5, 0.0, 1.0]
    with pytest.raises(InputError, match=r"^T: pose's last row must be \[0, 0, 0, 1\], got \[0, 0\.5, 0, 1\]$"):
        f(bottom)
    nan = _rigid()
    nan[1, 3] = np.nan
    with pytest.raises(InputError, match=r"^T: pose must be finite$"):
        f(nan)
    with pytest.raises(InputError, match=r"^T: expected shape \(4, 4\) or \(n, 4, 4\), got \(3, 4\)$"):
        f(np.eye(4)[:3])
    # in a batch the message names the pose
    with pytest.raises(InputError, match=r"^T\[1\]: pose's rotation"):
        f(np.stack([_rigid(), scaled]))


def test_rotation_tolerance_is_1e_6():
    """A rotation off by 1e-7 (re-orthonormalisation noise) is accepted, 1e-5 is not."""
    for eps, ok in ((1e-7, True), (1e-5, False)):
        T = _rigid()
        T[0, 0] += eps
        if ok:
            R.ik_status(T)
        else:
            with pytest.raises(InputError):
                R.ik_status(T)


def test_ik_reference_and_weights():
    T = R.fk(np.array([0.3, -0.8, -1.1, 0.4, 0.9, -0.2]))
    with pytest.raises(InputError, match=r"^q_ref\[3\] must be finite, got NaN$"):
        R.ik(T, q_ref=[0, 0, 0, np.nan, 0, 0])
    with pytest.raises(InputError, match=r"^q_ref: expected 1 rows \(one per pose\), got 2$"):
        R.ik(T, q_ref=np.zeros((2, 6)))
    with pytest.raises(InputError, match=r"^q_ref: expected shape \(6,\) or \(n, 6\), got \(3,\)$"):
        R.ik_nearest(T, np.zeros(3))
    with pytest.raises(InputError, match=r"weights\[3\] must be finite and >= 0, got -1$"):
        R.ik_nearest(T, Z, weights=[1, 1, 1, -1, 1, 1])
    with pytest.raises(InputError, match=r"^weights: expected shape \(6,\), got \(5,\)$"):
        R.ik_nearest(T, Z, weights=[1, 1, 1, 1, 1])


def test_payload_arguments():
    with pytest.raises(InputError, match=r"^com: expected shape \(3,\), got \(2,\)$"):
        R.with_payload(1.0, [0, 0], np.eye(3) * 1e-3)
    with pytest.raises(InputError, match=r"^inertia: expected shape \(3, 3\), got \(3,\)$"):
        R.with_payload(1.0, [0, 0, 0], [1e-3, 1e-3, 1e-3])
    with pytest.raises(ModelError) as e:
        R.with_payload(-1.0, [0, 0, 0], np.eye(3) * 1e-3)
    assert e.value.key == "payload.mass" and "must be in [0, 1e5] kg, got -1 kg" in str(e.value)
    with pytest.raises(ModelError, match=r"payload: inertia breaks the triangle inequality: principal moments 1\.000000e-3 \+ 1\.000000e-3 < 3\.000000e-3"):
        R.with_payload(1.0, [0, 0, 0], np.diag([1e-3, 1e-3, 3e-3]))


def test_actuator_field_unknown():
    with pytest.raises(InputError, match=r"actuator field 'torque' unknown; known: max_velocity"):
        R.actuator("torque")


def test_singular_mass_matrix_is_a_dynamics_error():
    """A massless arm (allowed: mass 0 and a zero tensor are consistent) has M = 0: forward
    dynamics cannot be solved."""
    text = PC6
    for k in range(6):
        text = set_joint_keys(
            text, k, mass="0.0", inertia="{ xx = 0.0, yy = 0.0, zz = 0.0, xy = 0.0, xz = 0.0, yz = 0.0 }"
        )
    r = cubearm.Robot.from_toml(text, "massless.toml")
    assert np.array_equal(r.mass_matrix(Z), np.zeros((6, 6)))
    with pytest.raises(DynamicsError, match="mass matrix is not positive definite"):
        r.forward_dynamics(Z, Z, np.ones(6))


# -- robot files ---------------------------------------------------------------------------------


def model_error(text: str, origin: str = "bad.toml") -> ModelError:
    with pytest.raises(ModelError) as e:
        cubearm.Robot.from_toml(text, origin)
    assert str(e.value).startswith(f"{origin}: {e.value.key}: ")
    assert e.value.origin == origin
    return e.value


def test_builtin_files_load():
    # the files the error cases start from are valid
    for name in cubearm.builtin_names():
        assert cubearm.Robot.from_toml(cubearm.builtin_toml(name), name).name == name


def test_unknown_key():
    e = model_error(PC6.replace('name = "joint3"', 'name = "joint3"\nstiffness = 1.0'))
    assert e.key == "joint 3 (joint3) stiffness"
    assert "unknown key; known keys here: name, type, alpha(_deg), a(_cm|_mm)" in str(e)
    e = model_error(PC6.replace("gear_ratio = 161.0", "gear_ratio = 161.0\nratio = 1.0", 1))
    assert e.key == "joint 1 (joint1) motor.ratio"
    e = model_error(PC6.replace("max_jerk_deg_s3 = 2980.0", "max_jerk_deg_s3 = 2980.0\njerk = 1.0", 1))
    assert e.key == "joint 1 (joint1) limits.jerk"
    e = model_error(PC6 + "\n[extra]\nx = 1\n")
    assert e.key == "extra" and "known keys here: robot, joint, base, tool, payload, base_box" in str(e)


def test_missing_key():
    e = model_error(set_joint_key(PC6, 2, "d", None))
    assert e.key == "joint 3 (joint3) d"
    assert 'missing (give one of ["d", "d_cm", "d_mm"])' in str(e)
    e = model_error(set_joint_key(PC6, 4, "mass", None))
    assert e.key == "joint 5 (joint5) link.mass" and str(e).endswith(": missing")
    e = model_error(PC6.replace('name = "powercube6"\n', ""))
    assert e.key == "robot.name"


def test_two_units_for_one_key():
    e = model_error(PC6.replace("d = 0.27", "d = 0.27\nd_cm = 27.0"))
    assert e.key == "joint 1 (joint1) d" and "not several" in str(e)


@pytest.mark.parametrize("value, shown", [("nan", "NaN"), ("inf", "inf"), ("-inf", "-inf")])
def test_non_finite_number_in_file(value, shown):
    e = model_error(set_joint_key(PC6, 3, "d", value))
    assert e.key == "joint 4 (joint4) d"
    assert str(e).endswith(f"must be finite, got {shown}")
    e = model_error(PC6.replace("com_cm = [14.5, -0.167, 9.0]", f"com_cm = [14.5, {value}, 9.0]"))
    assert e.key == "joint 2 (joint2) link.com_cm[1]"


def test_wrong_type_in_file():
    e = model_error(set_joint_key(PC6, 0, "a", '"zero"'))
    assert e.key == "joint 1 (joint1) a" and "expected a number, got string" in str(e)
    e = model_error(PC6.replace("com_cm = [14.5, -0.167, 9.0]", "com_cm = [14.5, 9.0]"))
    assert "expected 3 numbers, got 2" in str(e)


def test_syntax_error():
    e = model_error(PC6.replace("d = 0.27", "d = = 0.27"))
    line = PC6.splitlines().index("d = 0.27") + 1
    assert e.key == "(syntax)" and f"line {line}" in str(e)


@pytest.mark.parametrize("lo, hi", [(10.0, 10.0), (20.0, -20.0)])
def test_q_min_not_below_q_max(lo, hi):
    text = set_joint_key(PC6, 1, "q_min", repr(lo), unit="_deg")
    e = model_error(set_joint_key(text, 1, "q_max", repr(hi), unit="_deg"))
    assert e.key == "joint 2 (joint2) q_min"
    assert f"q_min must be < q_max, got {lo:g} >= {hi:g} deg" in str(e)


def test_actuator_limits():
    e = model_error(PC6.replace("max_torque = 73.0", "max_torque = 0.0"))
    assert e.key == "joint 4 (joint4) limits.max_torque"
    assert str(e).endswith("must be in (0, 1e7] N m, got 0 N m")
    e = model_error(PC6.replace("kb = 0.0255", "kb = -0.0255"))
    assert e.key == "joint 4 (joint4) motor.kb"
    assert str(e).endswith("must be in [0, 1e3] s A/rad, got -0.0255 s A/rad")


@pytest.mark.parametrize(
    "old, new, key, needle",
    [
        ("d = 0.5", "d = 1e300", "joint 4 (joint4) d", "must be within +-100 m, got 1e300 m"),
        ("a = 0.29", "a = -150.0", "joint 3 (joint3) a", "must be within +-100 m, got -150 m"),
        ("alpha_deg = -90.0", "alpha_deg = 400.0", "joint 2 (joint2) alpha", "must be within +-2 pi rad, got 6.98"),
        ("q_max_deg = 180.0", "q_max_deg = 1000.0", "joint 1 (joint1) q_max", "must be within +-4 pi rad"),
        ("gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, 0.0, -1e308]", "robot.gravity[2]",
         "must be within +-100 m/s^2, got -1e308 m/s^2"),
        ("mass = 3.3", "mass = 1e200", "joint 1 (joint1) link.mass", "must be in [0, 1e5] kg, got 1e200 kg"),
        ("xx = 0.678036", "xx = 1e30", "joint 1 (joint1) link.inertia[0, 0]", "must be within +-1e5 kg m^2"),
        ("max_velocity_deg_s = 149.0", "max_velocity_deg_s = 1e9", "joint 1 (joint1) limits.max_velocity",
         "must be in (0, 1e4] rad/s"),
        ("max_acceleration_deg_s2 = 596.0", "max_acceleration_deg_s2 = -1.0", "joint 1 (joint1) limits.max_acceleration",
         "must be in (0, 1e6] rad/s^2"),
        ("max_jerk_deg_s3 = 2980.0", "max_jerk_deg_s3 = 1e300", "joint 1 (joint1) limits.max_jerk",
         "must be in (0, 1e9] rad/s^3"),
        ("max_current = 30.0", "max_current = 1e9", "joint 1 (joint1) motor.max_current", "must be in (0, 1e4] A"),
        ("gear_ratio = 161.0", "gear_ratio = 0.0", "joint 1 (joint1) motor.gear_ratio", "must be in [1e-3, 1e5]"),
        ("igap = 2.7754", "igap = 1e6", "joint 1 (joint1) motor.igap", "must be in [0, 1e4] A"),
        ("km = 10.2280", "km = 1e5", "joint 1 (joint1) motor.km", "must be in [0, 1e4] A/(N m)"),
        ("size_mm = [90.0, 90.0, 15.0]", "size_mm = [90.0, 1e9, 15.0]", "joint 1 (joint1) box 1.size",
         "every edge must be in (0, 100] m"),
        ("center_mm = [0.0, 0.0, -172.5]", "center_mm = [0.0, 0.0, -1e9]", "joint 1 (joint1) box 1.center[2]",
         "must be within +-100 m"),
    ],
)
def test_values_out_of_their_physical_range(old, new, key, needle):
    assert old in PC6
    e = model_error(PC6.replace(old, new, 1))
    assert e.key == key and needle in str(e), str(e)


def test_friction_and_frames_have_ranges():
    fr = PC6.replace("[joint.link]\nmass = 3.3", "[joint.friction]\nviscous = -1.0\n[joint.link]\nmass = 3.3", 1)
    e = model_error(fr)
    assert e.key == "joint 1 (joint1) friction.viscous" and "must be in [0, 1e6] N m s/rad" in str(e)
    e = model_error(PC6 + "\n[base]\nxyz = [0.0, 1e6, 0.0]\n")
    assert e.key == "base.xyz[1]" and "must be within +-100 m" in str(e)
    e = model_error(PC6 + "\n[tool]\nrpy = [0.0, 0.0, nan]\n")
    assert e.key == "tool.rpy[2]" and "must be finite" in str(e)


def test_dynamics_stay_finite_for_any_file_that_loads():
    """The largest values the ranges allow give finite torques and accelerations."""
    text = PC6
    for k in range(6):
        text = set_joint_keys(text, k, mass="1e5", d="100.0")
    r = cubearm.Robot.from_toml(text, "huge.toml")
    q = np.full(6, 0.3)
    v = np.full(6, 1e3)
    tau = r.rnea(q, v, v)
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(r.mass_matrix(q)))
    assert np.all(np.isfinite(r.forward_dynamics(q, v, tau)))


def test_negative_mass():
    e = model_error(set_joint_key(PC6, 2, "mass", "-2.55"))
    assert e.key == "joint 3 (joint3) link.mass"
    assert "must be in [0, 1e5] kg, got -2.55 kg" in str(e)


def test_inertia_not_positive_definite():
    # eigenvalues of [[1, 2, 0], [2, 1, 0], [0, 0, 1]] kg m^2 are -1, 1, 3
    e = model_error(
        set_joint_key(PC6, 3, "inertia", "{ xx = 1.0, yy = 1.0, zz = 1.0, xy = 2.0, xz = 0.0, yz = 0.0 }")
    )
    assert e.key == "joint 4 (joint4) link"
    assert "inertia must be positive definite" in str(e)
    moments = sorted(float(x) for x in str(e).split("are ")[1].replace(" kg m^2", "").split(", "))
    assert np.allclose(moments, [-1.0, 1.0, 3.0], atol=1e-9)


def test_inertia_triangle_inequality():
    # Armstrong-Khatib-Burdick's PUMA link 3: 0.066 + 0.0125 < 0.086
    e = model_error(
        set_joint_key(
            cubearm.builtin_toml("puma560"), 2, "inertia",
            "{ xx = 0.066, yy = 0.0125, zz = 0.086, xy = 0.0, xz = 0.0, yz = 0.0 }",
        ),
        "puma.toml",
    )
    assert e.key == "joint 3 (joint3) link"
    assert "triangle inequality: principal moments 6.600000e-2 + 1.250000e-2 < 8.600000e-2 kg m^2" in str(e)


def _joint_blocks(text: str) -> tuple[str, list[str], str]:
    """The header, the [[joint]] blocks and what follows the last one (the base boxes)."""
    head, *joints = text.split("[[joint]]")
    tail_at = joints[-1].find("[[base_box]]")
    tail = joints[-1][tail_at:]
    joints[-1] = joints[-1][:tail_at]
    return head, joints, tail


@pytest.mark.parametrize("keep", [1, 5])
def test_any_number_of_joints_loads(keep):
    head, joints, tail = _joint_blocks(PC6)
    r = cubearm.Robot.from_toml(head + "".join("[[joint]]" + j for j in joints[:keep]) + tail, "few.toml")
    assert r.dof == keep and r.ik_class == "numerical"
    assert r.fk(np.zeros(keep)).shape == (4, 4) and r.rnea(*[np.zeros(keep)] * 3).shape == (keep,)


def test_wrong_joint_count():
    head, joints, tail = _joint_blocks(PC6)
    e = model_error(head + tail)
    assert e.key == "joint" and str(e).endswith("expected 1 to 16 [[joint]] tables, got 0")
    many = "".join("[[joint]]" + joints[0].replace('name = "joint1"', f'name = "j{k}"') for k in range(17))
    e = model_error(head + many + tail)
    assert str(e).endswith("expected 1 to 16 [[joint]] tables, got 17")
    # a repeated name is refused (URDF and the Python API need unique names)
    e = model_error(head + "".join("[[joint]]" + j for j in joints) + "[[joint]]" + joints[0] + tail)
    assert e.key == "joint 7 name" and '"joint1" is already the name of joint 1' in str(e)


@pytest.mark.parametrize(
    "joint, key, value, unit, needle",
    [
        (1, "alpha", "0.0", "_deg", "alpha must be +-90 deg for the closed-form IK (joint 2 axis perpendicular to joint 1), got 0 deg"),
        (2, "alpha", "45.0", "_deg", "alpha must be 0 or 180 deg for the closed-form IK (joint 3 axis parallel to joint 2), got 45"),
        (4, "alpha", "60.0", "_deg", "alpha must be +-90 deg for the closed-form IK (spherical wrist), got 59.99"),
        (4, "d", "0.1", "", "d must be 0 for a spherical wrist (closed-form IK), got 0.1 m"),
        (5, "a", "0.02", "", "a must be 0 for a spherical wrist (closed-form IK), got 0.02 m"),
        (2, "a", "0.0", "", "a (the upper arm a_2) must be non-zero"),
    ],
)
def test_geometry_outside_the_ik_class(joint, key, value, unit, needle):
    """Such an arm loads, says why no closed form fits, and gets the numerical IK."""
    r = cubearm.Robot.from_toml(set_joint_key(PC6, joint, key, value, unit=unit), "other.toml")
    assert r.ik_class == "numerical"
    assert f"joint {joint + 1} (joint{joint + 1}): {needle}" in r.ik_no_closed_form, r.ik_no_closed_form
    assert cubearm.Robot.powercube6().ik_no_closed_form == ""
    q = np.array([0.1, -0.4, 0.3, 0.2, 0.5, -0.1])
    T = r.fk(q)
    sols = r.ik(T)
    st = r.ik_status(T)
    assert st.reason == "solved" and st.ok and st.count == len(sols) >= 1
    for s in sols:
        assert np.abs(r.fk(s) - T).max() < 1e-9
    # from nearby: a solution (a_2 = 0 makes joints 2 and 3 coaxial: a continuum); from the
    # configuration itself: that configuration
    near = r.ik_nearest(T, q + 0.01)
    assert np.abs(r.fk(near) - T).max() < 1e-9
    assert np.abs(r.ik_nearest(T, q) - q).max() < 1e-12
    assert r.rnea(q, Z, Z).shape == (6,) and isinstance(r.collides(q), bool)


def test_forearm_on_the_elbow_axis():
    r = cubearm.Robot.from_toml(set_joint_key(PC6, 3, "d", "0.0"), "elbow.toml")
    assert r.ik_class == "numerical"
    assert "joint 4 (joint4): a_3 and d_4 are both zero" in r.ik_no_closed_form
    # a pose inside the base, within the reach bound: the search says how close it came
    st = r.ik_status(np.eye(4))
    assert st.reason == "not_converged" and "the closest came to" in st.message, st.message


def test_from_file_missing(tmp_path):
    path = tmp_path / "no_such_robot.toml"
    with pytest.raises(ModelError) as e:
        cubearm.Robot.from_file(path)
    err = e.value
    assert str(err) == f"{path}: cannot read the robot file: No such file or directory"
    assert err.origin == str(path) and err.key == "(file)"
    # raised "from None": no OSError chained into the traceback
    assert err.__cause__ is None and err.__suppress_context__
    shown = "".join(traceback.format_exception(err))
    assert "FileNotFoundError" not in shown and "OSError" not in shown


def test_from_file_errors_name_the_file(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(set_joint_key(PC6, 2, "mass", "-1.0"), encoding="utf-8")
    with pytest.raises(ModelError) as e:
        cubearm.Robot.from_file(path)
    assert e.value.origin == str(path)
    assert str(e.value) == f"{path}: joint 3 (joint3) link.mass: must be in [0, 1e5] kg, got -1 kg"
    # a directory, and a file that is not UTF-8
    with pytest.raises(ModelError, match="cannot read the robot file"):
        cubearm.Robot.from_file(tmp_path)
    latin = tmp_path / "latin1.toml"
    latin.write_bytes(b"# \xe9\n")
    with pytest.raises(ModelError, match="not UTF-8") as e:
        cubearm.Robot.from_file(latin)
    assert e.value.__cause__ is None


def test_unknown_builtin():
    with pytest.raises(ModelError) as e:
        cubearm.Robot.builtin("ur5")
    assert e.value.key == "name" and 'no built-in robot "ur5"' in str(e.value)
    assert "powercube6" in str(e.value) and "puma560" in str(e.value)
