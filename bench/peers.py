"""cubearm against its peers, timed in one process: ``python bench/peers.py``.

Not a test. Prints per-call times (median over repeats, time.perf_counter) and ratios for
  (a) IK, all solutions: roboticstoolbox ``Puma560.ikine_a`` against cubearm on the same arm
      (rtb's standard-DH PUMA converted to an equivalent Craig MDH robot file, as in
      tests/test_robot_ik.py), single calls and one batch call; and cubearm's powercube6 batch;
  (b) FK: rtb ``fkine`` against cubearm single and batch;
  (c) RNEA and CRBA: a Python loop over Pinocchio's ``rnea`` / ``crba`` on cubearm's exported
      URDF against cubearm's batch call and single calls;
  (d) single calls, one configuration per call from Python, cubearm against the peer's Python
      call of the same algorithm on the same arm (powercube6; Pinocchio on the exported URDF,
      ``pin.buildModelFromXML(r.to_urdf())``): fk (forwardKinematics + the tool pose read back),
      jacobian (computeFrameJacobian of the tool frame, LOCAL_WORLD_ALIGNED), rnea, mass_matrix
      (crba), gravity (computeGeneralizedGravity), collides (pin.computeCollisions over coal
      boxes and the same box pairs), and ik / ik_nearest against roboticstoolbox's ikine_a on its
      PUMA (all 8 configurations / one). Times are the calling thread's CPU time
      (time.thread_time_ns, median of repeats), which load on a shared machine inflates less
      than wall time; every peer answer is checked against cubearm's first.

``--quick`` (CI) runs few repeats and reports the targets without failing on them (ratios of a
busy CI machine say little).

The OPENBLAS_* / OMP_* / MKL_* environment variables are not changed by this script (their values
at start are printed); every timed call here is single-threaded Python or Rust.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ENV_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
print("note: the OPENBLAS/OMP/MKL thread environment variables are not changed by this script:")
print("      " + ", ".join(f"{k}={os.environ.get(k, '(unset)')}" for k in ENV_VARS))

import pinocchio as pin  # noqa: E402
import roboticstoolbox as rtb  # noqa: E402

import coal  # noqa: E402  (hpp-fcl's successor, Pinocchio's collision library)

import cubearm  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from _robot_text import rtb_puma_as_mdh  # noqa: E402

CONFIGS = ["lun", "luf", "ldn", "ldf", "run", "ruf", "rdn", "rdf"]
N_BATCH = 10_000
N_PEER = 200
REPEATS = 5

# targets of the project
TARGET_IK_BATCH = 200.0
TARGET_RNEA_BATCH = 10.0


def per_item(fn, items: int, repeats: int = REPEATS) -> float:
    """Median over ``repeats`` runs of fn() divided by ``items``, seconds per item."""
    fn()  # warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) / items


def per_call(fn, calls: int, repeats: int = REPEATS) -> float:
    """Median over ``repeats`` loops of ``calls`` calls of fn(), seconds of this thread's CPU
    time per call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.thread_time_ns()
        for _ in range(calls):
            fn()
        times.append(time.thread_time_ns() - t0)
    return statistics.median(times) / calls * 1e-9


def fmt(t: float) -> str:
    if t >= 1e-3:
        return f"{t * 1e3:8.3f} ms"
    if t >= 1e-6:
        return f"{t * 1e6:8.2f} us"
    return f"{t * 1e9:8.1f} ns"


rows: list[tuple[str, str, float, float | None, float | None]] = []


def row(what: str, peer_name: str, peer: float, single: float | None, batch: float | None) -> None:
    rows.append((what, peer_name, peer, single, batch))


def pin_geometry(r: cubearm.Robot, m: "pin.Model") -> tuple["pin.GeometryModel", "pin.GeometryData"]:
    """The robot's collision boxes as coal boxes on Pinocchio's joints, with exactly the pairs
    cubearm's default collision model tests."""
    gm = pin.GeometryModel()
    d = r.to_dict()
    ids = {}
    bodies = [("base", 0, d["base_boxes"])] + [(f"link{k + 1}", k + 1, j["boxes"]) for k, j in enumerate(d["joints"])]
    for body, joint, boxes in bodies:
        for i, b in enumerate(boxes):
            place = pin.SE3(np.array(b["rotation"]), np.array(b["center"]))
            g = pin.GeometryObject(f"{body}_{i}", joint, place, coal.Box(*b["size"]))
            ids[(body, i)] = gm.addGeometryObject(g)
    for a_body, a_i, b_body, b_i in r.collision_model()._m.pairs():
        gm.addCollisionPair(pin.CollisionPair(ids[(a_body, a_i)], ids[(b_body, b_i)]))
    return gm, pin.GeometryData(gm)


def single_calls(rng: np.random.Generator, calls: int) -> list[tuple[str, str, float, float]]:
    """(d): (operation, peer, peer s/call, cubearm s/call) on powercube6."""
    r = cubearm.Robot.powercube6()
    m = pin.buildModelFromXML(r.to_urdf())
    m.gravity.linear = r.gravity_vector
    d = m.createData()
    nj, tool = m.njoints - 1, m.getFrameId("tool")
    gm, gd = pin_geometry(r, m)
    q = rng.uniform(r.q_min, r.q_max, 6)
    qd = rng.uniform(-1, 1, 6) * r.actuator("max_velocity")
    qdd = rng.uniform(-1, 1, 6) * r.actuator("max_acceleration")

    def pin_fk():
        pin.forwardKinematics(m, d, q)
        return d.oMi[nj].homogeneous  # the tool frame is the flange on powercube6 (checked below)

    def pin_jac():
        return pin.computeFrameJacobian(m, d, q, tool, pin.LOCAL_WORLD_ALIGNED)

    # the same answers first (the dense CRBA: Pinocchio fills the upper triangle)
    assert np.abs(pin_fk() - r.fk(q)).max() < 1e-12
    assert np.abs(pin_jac() - r.jacobian(q)).max() < 1e-12
    assert np.abs(pin.rnea(m, d, q, qd, qdd) - r.rnea(q, qd, qdd)).max() < 1e-9
    assert np.abs(np.triu(pin.crba(m, d, q)) - np.triu(r.mass_matrix(q))).max() < 1e-12
    assert np.abs(pin.computeGeneralizedGravity(m, d, q) - r.gravity(q)).max() < 1e-9
    qs = rng.uniform(r.q_min, r.q_max, (300, 6))
    agree = sum(bool(pin.computeCollisions(m, d, gm, gd, x, False)) == r.collides(x) for x in qs)
    assert agree >= 297, f"collision answers differ on {300 - agree} of 300 configurations"
    q_col = next(x for x in qs if r.collides(x))  # a colliding one: no early exit in either
    cases = [
        ("fk", "pin FK + oMi read", pin_fk, lambda: r.fk(q)),
        ("jacobian", "pin frame Jacobian", pin_jac, lambda: r.jacobian(q)),
        ("rnea", "pin.rnea", lambda: pin.rnea(m, d, q, qd, qdd), lambda: r.rnea(q, qd, qdd)),
        ("mass_matrix", "pin.crba", lambda: pin.crba(m, d, q), lambda: r.mass_matrix(q)),
        ("gravity", "pin gen. gravity", lambda: pin.computeGeneralizedGravity(m, d, q), lambda: r.gravity(q)),
        ("collides (free)", "pin+coal collide", lambda: pin.computeCollisions(m, d, gm, gd, q, False),
         lambda: r.collides(q)),
        ("collides (hit)", "pin+coal collide", lambda: pin.computeCollisions(m, d, gm, gd, q_col, False),
         lambda: r.collides(q_col)),
    ]
    out = [(what, peer, per_call(fp, calls), per_call(fc, calls)) for what, peer, fp, fc in cases]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few items and repeats, targets not enforced (CI)")
    args = ap.parse_args()
    global N_BATCH, N_PEER, REPEATS
    if args.quick:
        N_BATCH, N_PEER, REPEATS = 1_000, 20, 3
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, cubearm {cubearm.__version__}, "
        f"pinocchio {pin.__version__}, roboticstoolbox {rtb.__version__}; "
        f"{os.cpu_count()} CPUs, {platform.machine()}"
    )
    print(f"median of {REPEATS} repeats; peers over {N_PEER} items, cubearm batch over {N_BATCH} items\n")
    rng = np.random.default_rng(2024)

    # -- (a) IK ----------------------------------------------------------------------------------
    p = rtb.models.DH.Puma560()
    text, _ = rtb_puma_as_mdh(p)
    puma = cubearm.Robot.from_toml(text, "rtb-puma560.toml")
    qs = rng.uniform(p.qlim[0], p.qlim[1], (N_BATCH, 6))
    T = puma.fk(qs)
    assert max(np.abs(T[i] - p.fkine(qs[i]).A).max() for i in range(N_PEER)) < 1e-9, "FK differs"
    Tp = T[:N_PEER]

    def rtb_all():
        for k in range(N_PEER):
            for c in CONFIGS:
                p.ikine_a(Tp[k], c)

    def rtb_one():
        for k in range(N_PEER):
            p.ikine_a(Tp[k], "lun")

    t_rtb_all = per_item(rtb_all, N_PEER, repeats=3)
    t_rtb_one = per_item(rtb_one, N_PEER, repeats=3)

    def ca_single():
        for k in range(N_PEER * 10):
            puma.ik(T[k])

    t_ik_single = per_item(ca_single, N_PEER * 10)
    t_ik_batch = per_item(lambda: puma.ik_batch(T), N_BATCH)  # the flat batch form
    # (d) for IK: one pose per call, CPU time of this thread, on rtb's PUMA; rtb per pose
    q_ik = qs[0]
    assert any(np.abs(s - q_ik).max() < 1e-9 for s in puma.ik(T[0])), "IK misses the configuration"
    calls = 20 * N_PEER
    singles = [
        ("ik all solutions, PUMA", "rtb ikine_a x8", per_call(lambda: [p.ikine_a(T[0], c) for c in CONFIGS], N_PEER),
         per_call(lambda: puma.ik(T[0]), calls)),
        ("ik_nearest, PUMA", "rtb ikine_a x1", per_call(lambda: p.ikine_a(T[0], "lun"), N_PEER),
         per_call(lambda: puma.ik_nearest(T[0], q_ik), calls)),
    ]
    n_sols = len(puma.ik_batch(T)[0])
    row("IK all solutions, PUMA (rtb: 8 configs)", "rtb ikine_a x8", t_rtb_all, t_ik_single, t_ik_batch)
    row("IK, PUMA (rtb: one config)", "rtb ikine_a x1", t_rtb_one, t_ik_single, t_ik_batch)

    pc6 = cubearm.Robot.powercube6()
    qpc = rng.uniform(pc6.q_min, pc6.q_max, (N_BATCH, 6))
    Tpc = pc6.fk(qpc)
    t_pc6_batch = per_item(lambda: pc6.ik_batch(Tpc), N_BATCH)

    def pc6_single():
        for k in range(N_PEER * 10):
            pc6.ik(Tpc[k])

    t_pc6_single = per_item(pc6_single, N_PEER * 10)

    # -- (b) FK ----------------------------------------------------------------------------------
    def rtb_fk():
        for k in range(N_PEER):
            p.fkine(qs[k])

    def ca_fk_single():
        for k in range(N_PEER * 10):
            puma.fk(qs[k])

    t_fk_rtb = per_item(rtb_fk, N_PEER)
    t_fk_single = per_item(ca_fk_single, N_PEER * 10)
    t_fk_batch = per_item(lambda: puma.fk(qs), N_BATCH)
    row("FK, PUMA", "rtb fkine", t_fk_rtb, t_fk_single, t_fk_batch)

    # -- (c) RNEA, CRBA --------------------------------------------------------------------------
    dyn = {}
    for r in (pc6, cubearm.Robot.puma560()):
        m = pin.buildModelFromXML(r.to_urdf())
        m.gravity.linear = r.gravity_vector
        d = m.createData()
        q = rng.uniform(r.q_min, r.q_max, (N_BATCH, 6))
        qd = rng.uniform(-1, 1, (N_BATCH, 6)) * r.actuator("max_velocity")
        qdd = rng.uniform(-1, 1, (N_BATCH, 6)) * r.actuator("max_acceleration")
        # sanity: the same numbers
        tau = r.rnea(q[:50], qd[:50], qdd[:50])
        assert max(np.abs(tau[i] - pin.rnea(m, d, q[i], qd[i], qdd[i])).max() for i in range(50)) < 1e-9

        def pin_rnea(m=m, d=d, q=q, qd=qd, qdd=qdd):
            for k in range(N_BATCH):
                pin.rnea(m, d, q[k], qd[k], qdd[k])

        def pin_crba(m=m, d=d, q=q):
            for k in range(N_BATCH):
                pin.crba(m, d, q[k])

        def ca_rnea_single(r=r, q=q, qd=qd, qdd=qdd):
            for k in range(N_BATCH // 5):
                r.rnea(q[k], qd[k], qdd[k])

        def ca_crba_single(r=r, q=q):
            for k in range(N_BATCH // 5):
                r.mass_matrix(q[k])

        t_pr = per_item(pin_rnea, N_BATCH)
        t_pc = per_item(pin_crba, N_BATCH)
        t_rs = per_item(ca_rnea_single, N_BATCH // 5)
        t_cs = per_item(ca_crba_single, N_BATCH // 5)
        t_rb = per_item(lambda r=r, q=q, qd=qd, qdd=qdd: r.rnea(q, qd, qdd), N_BATCH)
        t_cb = per_item(lambda r=r, q=q: r.mass_matrix(q), N_BATCH)
        row(f"RNEA, {r.name}", "pin.rnea loop", t_pr, t_rs, t_rb)
        row(f"CRBA, {r.name}", "pin.crba loop", t_pc, t_cs, t_cb)
        dyn[r.name] = (t_pr, t_rb)

    # -- table -----------------------------------------------------------------------------------
    head = f"{'operation':42} {'peer':16} {'peer/call':>11} {'cubearm single':>15} {'cubearm batch':>14} {'single x':>9} {'batch x':>9}"
    print(head)
    print("-" * len(head))
    for what, peer_name, peer, single, batch in rows:
        s = fmt(single) if single else ""
        b = fmt(batch) if batch else ""
        rs = f"{peer / single:8.1f}x" if single else ""
        rb = f"{peer / batch:8.1f}x" if batch else ""
        print(f"{what:42} {peer_name:16} {fmt(peer):>11} {s:>15} {b:>14} {rs:>9} {rb:>9}")
    print(f"{'IK all solutions, powercube6':42} {'(no peer)':16} {'':>11} {fmt(t_pc6_single):>15} {fmt(t_pc6_batch):>14}")
    print(
        f"\n(batch = per pose/state of one call over {N_BATCH}; the PUMA batch returned {n_sols} solutions, "
        f"{n_sols / N_BATCH:.2f} per pose; 'x' = peer time / cubearm time)"
    )

    # -- (d) single calls ------------------------------------------------------------------------
    singles = single_calls(rng, 20 * N_PEER) + singles
    head = f"{'single call (one configuration)':34} {'peer':20} {'peer/call':>11} {'cubearm/call':>13} {'x':>7}"
    print(f"\n(d) single calls from Python, powercube6 (IK: rtb's PUMA); this thread's CPU time\n{head}")
    print("-" * len(head))
    for what, peer_name, tp, tc in singles:
        print(f"{what:34} {peer_name:20} {fmt(tp):>11} {fmt(tc):>13} {tp / tc:6.2f}x")

    # -- targets ---------------------------------------------------------------------------------
    print("\nproject targets:")
    ok = True
    checks = [
        (
            "batch IK per pose vs one ikine_a call (one config)",
            t_rtb_one / t_ik_batch,
            TARGET_IK_BATCH,
        ),
        (
            "batch IK per pose vs ikine_a over all 8 configs (all solutions)",
            t_rtb_all / t_ik_batch,
            TARGET_IK_BATCH,
        ),
    ] + [
        (f"batch RNEA per state vs python loop over pin.rnea, {name}", t_pr / t_rb, TARGET_RNEA_BATCH)
        for name, (t_pr, t_rb) in dyn.items()
    ]
    for what, ratio, target in checks:
        met = ratio >= target
        ok &= met
        print(f"  {what:72} {ratio:9.1f}x  (target >= {target:.0f}x)  {'MET' if met else 'NOT MET'}")
    for what, peer_name, tp, tc in singles:
        met = tc <= tp
        ok &= met
        print(f"  {'single ' + what + ' <= ' + peer_name:72} {tp / tc:9.2f}x  (target >= 1x)   {'MET' if met else 'NOT MET'}")
    if args.quick:
        print("(--quick: targets reported, not enforced)")
        return 0
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
