"""The native module's boundary: every function and method of ``cubearm._native`` (found by
introspection, so a new entry point without a case here fails) takes bad input, NaN, infinities,
huge values, wrong shapes, empty arrays, wrong types, and answers with a clean Python error, never
a crash, a Rust panic (``PanicException``) or a foreign exception; and ``_native.pyi`` lists exactly
what the module holds, with the same parameter names.

The rules, per kind of bad value:

* non-finite numbers (NaN, +-inf) where a number or an array of them goes: a ``CubearmError``;
* an array of the wrong shape or an empty one: a ``CubearmError`` (an empty batch ``(0, 6)`` may
  also give an empty result);
* a wrong type (a string for a number, a list for an array, an int array, None, another object):
  a ``CubearmError``, or the ``TypeError``/``OverflowError`` of PyO3's argument conversion, which
  names the argument (a note "while processing 'q'"; the public API converts before it calls);
  where the native function itself takes any array-like (``ARRAY_LIKE``: kinematics, IK,
  dynamics and the collision check, which the facade calls directly), a list, an int or a float32 array gives the result
  of the float64 array;
* a huge finite value (1e300, 10**30): any of those, or a result; within the time of the call.
"""

from __future__ import annotations

import ast
import inspect
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import cubearm
from cubearm import _native
from cubearm.errors import CubearmError

from _robot_data import ROBOTS, urdf

R = _native.Robot.builtin("powercube6")
Q = np.radians([10.0, -60.0, -90.0, 10.0, -30.0, 10.0])
T = np.asarray(_native.fk(R, Q))
VIA = np.radians([[10.0, -60.0, -90.0, 10.0, -30.0, 10.0], [20.0, -70.0, -80.0, 20.0, -20.0, 20.0]])
_d = R.to_dict()["joints"]
LIM = tuple([j["limits"][k] for j in _d] for k in ("velocity", "acceleration", "jerk")) + (
    [j["q_min"] for j in _d], [j["q_max"] for j in _d])
ENV = (np.array([[2.0, 0.0, 0.0]]), np.eye(3)[None].copy(), np.array([[0.1, 0.1, 0.1]]))
PANDA = str(urdf("panda_description/urdf/panda.urdf"))
BOX = (np.zeros((1, 3)), np.eye(3)[None].copy(), np.full((1, 3), 0.1))


def spline() -> Any:
    return _native.Spline(VIA, [0.5, 0.5, 0.5])


def trajectory() -> Any:
    return _native.Trajectory.paper(VIA, [0.5, 0.5, 0.5])


_T = trajectory()
KNOTS = [_T.knot_times, np.asarray(_T.knot_positions), np.asarray(_T.knot_accelerations), _T.via_knots]
#: Sample times: a 1-d array of any length (a longer or an empty one is valid too).
TIMES = np.array([0.0, 0.3, 2.0])
TRAJECTORY_JSON = _T.to_json("powercube6", LIM, 25.0, 1.0, {}, {})


def problem() -> Any:
    return _native.PlanProblem(R, VIA, LIM, 25.0, 10.0, 1.0, "candidates", 8, True)


#: name -> (make the callable, valid arguments). Methods as "Class.method"; constructors as
#: "Class"; properties are read once (no arguments to vary).
CASES: dict[str, tuple[Callable[[], Callable[..., Any]], list[Any]]] = {
    "builtin_robot_names": (lambda: _native.builtin_robot_names, []),
    "builtin_robot_toml": (lambda: _native.builtin_robot_toml, ["powercube6"]),
    "fk": (lambda: _native.fk, [R, Q]),
    "link_poses": (lambda: _native.link_poses, [R, Q]),
    "jacobian": (lambda: _native.jacobian, [R, Q]),
    "ik": (lambda: _native.ik, [R, T]),
    "ik_batch": (lambda: _native.ik_batch, [R, T[None].copy()]),
    "ik_status": (lambda: _native.ik_status, [R, T]),
    "ik_nearest": (lambda: _native.ik_nearest, [R, T, Q]),
    "rnea": (lambda: _native.rnea, [R, Q, Q, Q]),
    "gravity": (lambda: _native.gravity, [R, Q]),
    "coriolis": (lambda: _native.coriolis, [R, Q, Q]),
    "nonlinear_effects": (lambda: _native.nonlinear_effects, [R, Q, Q]),
    "mass_matrix": (lambda: _native.mass_matrix, [R, Q]),
    "forward_dynamics": (lambda: _native.forward_dynamics, [R, Q, Q, Q]),
    "to_urdf": (lambda: _native.to_urdf, [R]),
    "import_urdf": (lambda: _native.import_urdf, [PANDA, "panda_link0", "panda_hand_tcp", {"panda_finger_joint1": 0.01}, [str(ROBOTS)], False,
                                                  str(ROBOTS / "panda_description/srdf/panda.srdf"), None, 3]),
    "obb_intersect": (lambda: _native.obb_intersect, [*BOX, *BOX, 0.0]),
    "spline_t_star": (lambda: _native.spline_t_star, [R, spline()]),
    "trajectory_current": (lambda: _native.trajectory_current, [R, trajectory(), TIMES, True]),
    "trajectory_check": (lambda: _native.trajectory_check, [R, trajectory(), LIM, 25.0, 1000.0]),
    "trajectory_t_star": (lambda: _native.trajectory_t_star, [R, trajectory()]),
    "design_gains": (lambda: _native.design_gains, [0.0164, (-8.0, -10.0)]),
    "simulate": (lambda: _native.simulate, [R, trajectory(), "ideal", 0.5, 0.0164, (-8.0, -10.0), [0.0] * 6, 0, False,
                                            False, False, (2.0, 3.0)]),
    "motor_currents": (lambda: _native.motor_currents, [R, Q, Q, [1.0] * 6, [0.05] * 6, [10.0] * 6]),
    "Robot.builtin": (lambda: _native.Robot.builtin, ["powercube6"]),
    "Robot.from_toml": (lambda: _native.Robot.from_toml, [_native.builtin_robot_toml("powercube6"), "x.toml"]),
    "Robot.with_payload": (lambda: R.with_payload, [1.0, [0.0, 0.0, 0.05], np.eye(3).tolist()]),
    "Robot.to_dict": (lambda: R.to_dict, []),
    "Spline": (lambda: _native.Spline, [VIA, [0.5, 0.5, 0.5]]),
    "Spline.sample": (lambda: spline().sample, [[0.0, 0.3, 2.0]]),
    "Spline.squared_jerk": (lambda: spline().squared_jerk, []),
    "CollisionModel": (lambda: _native.CollisionModel, [R, True, True, True, 0.05, 1e-4]),
    "CollisionModel.options": (lambda: _native.CollisionModel(R).options, []),
    "CollisionModel.box_ids": (lambda: _native.CollisionModel(R).box_ids, []),
    "CollisionModel.pairs": (lambda: _native.CollisionModel(R).pairs, []),
    "CollisionModel.skipped": (lambda: _native.CollisionModel(R).skipped, []),
    "CollisionModel.check": (lambda: _native.CollisionModel(R).check, [Q, ENV, 0.001]),
    "CollisionModel.collisions": (lambda: _native.CollisionModel(R).collisions, [Q, ENV, 0.001]),
    "CollisionModel.boxes": (lambda: _native.CollisionModel(R).boxes, [Q]),
    "CollisionModel.trajectory_step": (lambda: _native.CollisionModel(R).trajectory_step, [[1.0] * 6, 0.005]),
    "CollisionModel.max_point_speed": (lambda: _native.CollisionModel(R).max_point_speed, [[1.0] * 6]),
    "CollisionModel.first_collision_along_trajectory": (
        lambda: _native.CollisionModel(R).first_collision_along_trajectory, [trajectory(), [1.0] * 6, ENV, 0.005]),
    "Trajectory": (lambda: _native.Trajectory, KNOTS),
    "Trajectory.paper": (lambda: _native.Trajectory.paper, [VIA, [0.5, 0.5, 0.5]]),
    "Trajectory.from_spline": (lambda: _native.Trajectory.from_spline, [spline()]),
    "Trajectory.from_json": (lambda: _native.Trajectory.from_json, [TRAJECTORY_JSON]),
    "Trajectory.to_json": (lambda: trajectory().to_json, ["powercube6", LIM, 25.0, 1.0, {"kT": 10.0}, {"n": 1}]),
    "Trajectory.sample": (lambda: trajectory().sample, [TIMES]),
    "Trajectory.sample_times": (lambda: trajectory().sample_times, [1000.0]),
    "Trajectory.scaled": (lambda: trajectory().scaled, [2.0]),
    "Trajectory.squared_jerk": (lambda: trajectory().squared_jerk, []),
    "Trajectory.peak_speeds": (lambda: trajectory().peak_speeds, []),
    "PlanProblem": (lambda: _native.PlanProblem, [R, VIA, LIM, 25.0, 10.0, 1.0, "candidates", 8, True]),
    "PlanProblem.layout": (lambda: problem().layout, []),
    "PlanProblem.evaluate": (lambda: problem().evaluate, [[0.5, 0.5, 0.5]]),
    "PlanProblem.t_star": (lambda: problem().t_star, []),
    "PlanProblem.spline": (lambda: problem().spline, []),
    "PlanProblem.row_name": (lambda: problem().row_name, [0]),
    "plan": (lambda: _native.plan, [R, VIA, LIM, 25.0, 10.0, 1.0, "knots", 3, "exact", 4, True, None, 50, 1000.0]),
    "spline_refine": (lambda: _native.spline_refine, [spline(), 3]),
    "PowerCubeArm": (lambda: _native.PowerCubeArm, [R, Q.tolist(), 0, False, [1.0] * 6, [0.05] * 6, [10.0] * 6]),
    "PowerCubeArm.command_current": (lambda: _native.PowerCubeArm(R, Q.tolist()).command_current, [0, 2.0]),
    "PowerCubeArm.set_loaded": (lambda: _native.PowerCubeArm(R, Q.tolist()).set_loaded, [False]),
    "PowerCubeArm.reset": (lambda: _native.PowerCubeArm(R, Q.tolist()).reset, [Q.tolist()]),
    "PowerCubeArm.command_ramp": (lambda: _native.PowerCubeArm(R, Q.tolist()).command_ramp, [0, 0.3, 1.0, 1.0]),
    "PowerCubeArm.advance": (lambda: _native.PowerCubeArm(R, Q.tolist()).advance, [0.05]),
    "PowerCubeArm.set_points": (lambda: _native.PowerCubeArm(R, Q.tolist()).set_points, []),
}
#: Read-only properties: (make the object, names).
PROPERTIES = {
    "Robot": (lambda: R, ["dof", "ik_class", "has_motor_model"]),
    "Spline": (spline, ["knot_times", "h", "duration", "knot_positions", "knot_accelerations", "inserted",
                        "free", "via_knots"]),
    "PlanProblem": (problem, ["n_vars", "n_intervals"]),
    "Trajectory": (trajectory, ["joints", "knot_times", "intervals", "knot_positions", "knot_accelerations", "via_knots",
                                "duration", "is_paper_class"]),
    "PowerCubeArm": (lambda: _native.PowerCubeArm(R, Q.tolist()), ["time", "loaded"]),
}


def entry_points() -> set[str]:
    """Every public function, class and method of the native module."""
    out = set()
    for name, obj in vars(_native).items():
        if name.startswith("_"):
            continue
        if inspect.isclass(obj):
            out.add(name)
            for m, v in vars(obj).items():
                if not m.startswith("_") and not inspect.isdatadescriptor(v):
                    out.add(f"{name}.{m}")
        elif callable(obj):
            out.add(name)
    return out


def properties() -> set[str]:
    out = set()
    for name, obj in vars(_native).items():
        if inspect.isclass(obj) and not name.startswith("_"):
            out |= {f"{name}.{m}" for m, v in vars(obj).items() if not m.startswith("_") and inspect.isdatadescriptor(v)}
    return out


def test_every_entry_point_has_a_case() -> None:
    have = set(CASES) - {"Robot"}
    assert entry_points() - {"Robot"} == have, "add the new native entry points to CASES (and the stubs)"
    assert properties() == {f"{c}.{p}" for c, (_, ps) in PROPERTIES.items() for p in ps}


def bad_values(v: Any) -> list[tuple[str, Any]]:
    """(kind, value) replacements for an argument whose valid value is ``v``."""
    nan, inf = math.nan, math.inf
    common: list[tuple[str, Any]] = [("none", None), ("type", object()), ("type", "nonsense")]
    if isinstance(v, bool):
        return common + [("type", 1.5)]
    if isinstance(v, int):
        return common + [("huge", 10**30), ("huge", 2**63), ("huge", -1), ("type", 1.5), ("type", nan)]
    if isinstance(v, float):
        return common + [("nonfinite", nan), ("nonfinite", inf), ("nonfinite", -inf), ("huge", 1e300),
                         ("huge", -1e300), ("huge", 0.0), ("huge", -1.0)]
    if isinstance(v, str):
        return [("none", None), ("type", 1), ("huge", ""), ("huge", "nonsense"), ("huge", "x\x00y" * 1000)]
    if v is TIMES:  # any number of times is valid; a 2-d array is not
        return common + [("nonfinite", np.full(v.shape, nan)), ("nonfinite", np.full(v.shape, inf)),
                         ("huge", np.full(v.shape, 1e300)), ("type", v.tolist()), ("type", v.astype(np.int64)),
                         ("length", np.zeros(v.shape[0] + 1)), ("length", np.zeros(0)), ("shape", np.zeros((3, 1)))]
    if isinstance(v, list) and v and all(isinstance(x, int) and not isinstance(x, bool) for x in v):
        # indices (knot numbers): floats are a wrong type, not a non-finite value
        return common + [("type", [nan] * len(v)), ("huge", [10**30] * len(v)), ("huge", [-1] * len(v)),
                         ("length", [0] * (len(v) + 1)), ("length", []), ("type", ["x"] * len(v))]
    if isinstance(v, np.ndarray):
        shapes = [v.shape[:-1] + (v.shape[-1] + 1,), (0,), v.shape + (1,)]
        return common + [("nonfinite", np.full(v.shape, nan)), ("nonfinite", np.full(v.shape, inf)),
                         ("huge", np.full(v.shape, 1e300)), ("array-like", v.tolist()),
                         ("array-like", v.astype(np.int64)), ("array-like", v.astype(np.float32)), ("empty batch", np.zeros((0,) + v.shape[-2 if v.ndim > 1 and v.shape[-1] == 4 else -1:]))] + [
                         ("shape", np.zeros(s)) for s in shapes]
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        t = type(v)
        return common + [("nonfinite", t([nan] * len(v))), ("nonfinite", t([inf] * len(v))),
                         ("huge", t([1e300] * len(v))), ("length", t([1.0] * (len(v) + 1))), ("length", t()),
                         ("type", t(["x"] * len(v)))]
    if isinstance(v, (list, tuple)) and v:
        # nested: vary the first element, keep the rest (limits, env, inertia rows)
        out = common[:1] + [("type", 5)]
        for kind, x in bad_values(v[0]):
            out.append((kind, type(v)([x, *v[1:]])))
        return out
    return common  # native objects (robot, spline)


def classify(f: Callable[..., Any], args: list[Any]) -> tuple[str, BaseException | None]:
    try:
        f(*args)
    except CubearmError as e:
        return "cubearm", e
    except (TypeError, OverflowError, ValueError) as e:
        # PyO3's argument conversion names the argument in a note ("while processing 'q'"), and
        # its arity check in the message
        named = any(n.startswith("while processing '") for n in getattr(e, "__notes__", []))
        return ("extract" if named or "required positional argument" in str(e) else "foreign"), e
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # a PanicException is a BaseException
        return "foreign", e
    return "ok", None


def outcome(f: Callable[..., Any], args: list[Any]) -> Any:
    """The result of f(*args), or the class and message of the CubearmError it raises."""
    try:
        return f(*args)
    except CubearmError as e:
        return type(e), str(e)


def same(a: Any, b: Any) -> bool:
    """Equal values, arrays compared element by element (nested in lists and tuples)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and np.array_equal(a, b)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return bool(a == b)


ALLOWED = {
    "nonfinite": {"cubearm"},
    "shape": {"cubearm", "extract"},
    "empty batch": {"ok", "cubearm"},  # a batch of no items may be answered with no results
    "length": {"ok", "cubearm", "extract"},  # a list of times may have any length
    "type": {"cubearm", "extract"},
    "none": {"ok", "cubearm", "extract"},  # PyO3 takes None only for an optional argument
    "huge": {"ok", "cubearm", "extract"},
    "array-like": {"cubearm", "extract"},  # "ok" only for the arguments in ARRAY_LIKE
}
#: (case, argument) that take any array-like (a list, an int or float32 array): converted with
#: numpy.asarray(x, float64) in Rust, so the facade calls the native function directly
#: (kinematics, IK, dynamics, the collision check). The
#: result must then be the result for the float64 array.
ARRAY_LIKE = {(f, i) for f in ("fk", "link_poses", "jacobian", "gravity", "mass_matrix") for i in (1,)} | {
    (f, i) for f in ("rnea", "forward_dynamics") for i in (1, 2, 3)} | {
    (f, i) for f in ("coriolis", "nonlinear_effects") for i in (1, 2)} | {("CollisionModel.check", 0)} | {
    ("ik", 1), ("ik_status", 1), ("ik_nearest", 1), ("ik_nearest", 2), ("ik_batch", 2)}
#: (case, argument) whose array may have any number of columns: a spline of any joint count.
ANY_WIDTH = {("Spline", 0), ("Trajectory.paper", 0)}  # a trajectory of any joint count


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_gives_a_clean_error(name: str) -> None:
    make, args = CASES[name]
    got, err = classify(make(), list(args))
    assert got == "ok", f"{name} with valid arguments: {err!r}"
    bad = []
    for i, v in enumerate(args):
        for kind, x in bad_values(v):
            a = list(args)
            a[i] = x
            got, err = classify(make(), a)
            wider = kind == "shape" and (name, i) in ANY_WIDTH and x.shape[:-1] == v.shape[:-1]
            if kind == "array-like" and (name, i) in ARRAY_LIKE:
                a[i] = np.asarray(x, dtype=np.float64)
                want = outcome(make(), a)
                a[i] = x
                if not same(outcome(make(), a), want):
                    bad.append(f"argument {i} {kind} {x!r:.60}: {got} {err!r:.200}, not the float64 answer")
            elif got not in ALLOWED[kind] and not (wider and got == "ok"):
                bad.append(f"argument {i} {kind} {x!r:.60}: {got} {err!r:.200}")
    # too few arguments: PyO3's own TypeError
    if args:
        got, err = classify(make(), list(args)[:-1])
        if got not in ("extract", "ok"):  # ok: the last argument has a default
            bad.append(f"too few arguments: {got} {err!r:.200}")
    assert not bad, f"{name}:\n" + "\n".join(bad)


@pytest.mark.parametrize("cls", sorted(PROPERTIES))
def test_properties_read(cls: str) -> None:
    make, names = PROPERTIES[cls]
    obj = make()
    for n in names:
        getattr(obj, n)


# -- the stubs ---------------------------------------------------------------------------------
STUBS = Path(cubearm.__file__).with_name("_native.pyi")


def stub_names() -> tuple[dict[str, list[str]], set[str]]:
    """From _native.pyi: {function or Class.method: parameter names} and the property names."""
    tree = ast.parse(STUBS.read_text(encoding="utf-8"))
    funcs: dict[str, list[str]] = {}
    props: set[str] = set()

    def params(fn: ast.FunctionDef) -> list[str]:
        a = fn.args
        return [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")]

    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            funcs[node.name] = params(node)
        elif isinstance(node, ast.ClassDef):
            funcs[node.name] = []
            for m in node.body:
                if isinstance(m, ast.FunctionDef):
                    decos = {d.id for d in m.decorator_list if isinstance(d, ast.Name)}
                    if "property" in decos:
                        props.add(f"{node.name}.{m.name}")
                    elif m.name == "__init__":
                        funcs[node.name] = params(m)
                    elif not m.name.startswith("_"):
                        funcs[f"{node.name}.{m.name}"] = params(m)
    return funcs, props


def native_params(name: str) -> list[str] | None:
    obj: Any = _native
    for part in name.split("."):
        obj = getattr(obj, part)
    sig = getattr(obj, "__text_signature__", None)
    if sig is None:
        return None
    return [p for p in inspect.signature(obj).parameters if p not in ("self", "cls", "$self", "$cls")]


def test_stubs_list_exactly_the_native_module() -> None:
    funcs, props = stub_names()
    assert set(funcs) == entry_points(), (sorted(set(funcs) - entry_points()), sorted(entry_points() - set(funcs)))
    assert props == properties()
    mismatched = {}
    for name, ps in funcs.items():
        real = native_params(name)
        if real is not None and real != ps:
            mismatched[name] = (ps, real)
    assert not mismatched, mismatched
