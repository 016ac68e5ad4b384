#!/usr/bin/env python3
"""Golden fixtures for `magneto-model` from Pinocchio (PyPI `pin`, see tools/requirements.txt).

Loads our URDFs in Pinocchio with a free-flyer root and writes, for a few seeded random
states, every quantity the Rust crate computes, as JSON under
crates/magneto-model/tests/fixtures/. The Rust test `tests/pinocchio_fixtures.rs` reads them
and compares to 1e-9 relative. Run from the repository root:

    pip install -r tools/requirements.txt
    python3 tools/pinocchio_fixtures.py
    python3 tools/pinocchio_fixtures.py --time   # time Pinocchio's algorithms on Magneto instead
    python3 tools/pinocchio_fixtures.py --vendor-anymal   # re-copy ANYmal C (see below), then exit

ANYmal C (issue 15, point 9) is a real-world description with a slightly non-physical inertia
(the link `depth_camera_front_camera` violates the triangle inequality). Its URDF comes from the
PyPI package `example-robot-data` (`robots/anymal_c_simple_description/urdf/anymal.urdf`,
BSD-3-Clause, Copyright 2020 ANYbotics AG); `--vendor-anymal` copies it with its LICENSE into
crates/magneto-model/tests/data/anymal_c/ so that tests need no network. Its fixture records
`"inertia": "warn"`: the Rust test loads it with `InertiaPolicy::Warn` (as written, as
Pinocchio does) and compares to 1e-9.

Conventions at the boundary (docs/conventions.md): q = [p_WB, quat_WB (x, y, z, w), joints],
v = [v_B, w_B in B, joint rates], spatial vectors [linear; angular]: all as in Pinocchio,
except that Pinocchio stores a `continuous` joint as (cos, sin) (JointModelRUBY, nq = 2);
the fixtures use our one-angle layout and convert. External forces are per joint body in the
joint frame (Pinocchio's `fext` without the universe entry).
"""

import json
import os
import sys

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "crates", "magneto-model", "tests", "fixtures")
ANYMAL_DIR = "crates/magneto-model/tests/data/anymal_c"
ANYMAL_URDF = ANYMAL_DIR + "/anymal.urdf"

ROBOTS = [
    # (fixture name, urdf path relative to the root, frames for Jacobians, samples)
    ("magneto", "assets/magneto.urdf", ["AL_foot_link", "AR_foot_link", "BL_foot_link", "BR_foot_link", "base_link"], 6),
    ("magneto_hexa", "assets/magneto-hexa.urdf", ["AL_foot_link", "CR_foot_link"], 3),
    ("pendulum", "assets/test/pendulum.urdf", ["rod", "tip"], 4),
    ("branched_prismatic", "assets/test/branched_prismatic.urdf", ["a_sole", "b_disc", "c_head", "c_mast_link"], 6),
    ("public_style_arm", "assets/test/public_style_arm.urdf", ["tool0", "finger_right", "base_link"], 3),
    ("anymal_c", ANYMAL_URDF, ["LF_FOOT", "RH_FOOT", "base"], 4),
]

# The loader option each fixture needs (default: the loader's defaults).
INERTIA = {"anymal_c": "warn"}

RF = {"local": pin.LOCAL, "world": pin.WORLD, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def to_pin_q(model, q):
    """Our q (one angle per continuous joint) -> Pinocchio q."""
    out = np.zeros(model.nq)
    out[:7] = q[:7]
    k = 7
    for j in range(2, model.njoints):
        jm = model.joints[j]
        if jm.nq == 2:
            out[jm.idx_q] = np.cos(q[k])
            out[jm.idx_q + 1] = np.sin(q[k])
        else:
            out[jm.idx_q] = q[k]
        k += 1
    return out


def from_pin_q(model, qp):
    out = [*qp[:7]]
    for j in range(2, model.njoints):
        jm = model.joints[j]
        if jm.nq == 2:
            out.append(float(np.arctan2(qp[jm.idx_q + 1], qp[jm.idx_q])))
        else:
            out.append(float(qp[jm.idx_q]))
    return np.array(out)


def random_q(model, rng):
    """Our layout: base in [-1, 1]^3, uniform quaternion, joints uniform in limits."""
    nv = model.nv
    q = np.zeros(nv + 1)
    q[:3] = rng.uniform(-1, 1, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    k = 7
    for j in range(2, model.njoints):
        jm = model.joints[j]
        if jm.nq == 2:
            q[k] = rng.uniform(-np.pi, np.pi)
        else:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 1e6:
                lo, hi = -np.pi, np.pi
            q[k] = rng.uniform(lo, hi)
        k += 1
    return q


def se3_json(m):
    return {"rotation": m.rotation.tolist(), "translation": m.translation.tolist()}


def full(M):
    return np.triu(M) + np.triu(M, 1).T


def sample(model, data, frames, rng):
    nv = model.nv
    q = random_q(model, rng)
    qp = to_pin_q(model, q)
    v = rng.normal(size=nv)
    a = rng.normal(size=nv)
    tau = rng.normal(size=nv) * 2.0
    fext_list = [rng.normal(size=6) for _ in range(model.njoints - 1)]
    fext = pin.StdVec_Force()
    fext.append(pin.Force.Zero())
    for f in fext_list:
        fext.append(pin.Force(f[:3], f[3:]))

    s = {"q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "tau": tau.tolist(),
         "fext": [f.tolist() for f in fext_list]}
    s["M"] = full(pin.crba(model, data, qp)).tolist()
    s["nle"] = pin.nonLinearEffects(model, data, qp, v).tolist()
    s["g"] = pin.computeGeneralizedGravity(model, data, qp).tolist()
    s["rnea"] = pin.rnea(model, data, qp, v, a).tolist()
    s["rnea_fext"] = pin.rnea(model, data, qp, v, a, fext).tolist()
    s["aba"] = pin.aba(model, data, qp, v, tau).tolist()
    s["aba_fext"] = pin.aba(model, data, qp, v, tau, fext).tolist()
    s["com"] = pin.centerOfMass(model, data, qp).tolist()
    s["Jcom"] = pin.jacobianCenterOfMass(model, data, qp).tolist()
    pin.ccrba(model, data, qp, v)
    s["Ag"] = np.array(data.Ag).tolist()
    s["hg"] = np.array(data.hg.vector).tolist()
    pin.computeCentroidalMapTimeVariation(model, data, qp, v)
    s["dhg_bias"] = (np.array(data.dAg) @ v).tolist()

    pin.forwardKinematics(model, data, qp, v, np.zeros(nv))
    pin.updateFramePlacements(model, data)
    s["placements"] = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY:
            s["placements"][f.name] = se3_json(data.oMf[model.getFrameId(f.name, pin.FrameType.BODY)])
    s["jacobians"] = {}
    s["jdot_v"] = {}
    s["frame_velocity"] = {}
    pin.computeJointJacobians(model, data, qp)
    pin.computeJointJacobiansTimeVariation(model, data, qp, v)
    pin.forwardKinematics(model, data, qp, v, np.zeros(nv))
    pin.updateFramePlacements(model, data)
    for name in frames:
        fid = model.getFrameId(name, pin.FrameType.BODY)
        s["jacobians"][name] = {}
        s["jdot_v"][name] = {}
        s["frame_velocity"][name] = {}
        for key, rf in RF.items():
            J = pin.getFrameJacobian(model, data, fid, rf)
            s["jacobians"][name][key] = J.tolist()
            if key == "world":
                acc = pin.getFrameAcceleration(model, data, fid, rf).vector
            else:
                acc = pin.getFrameClassicalAcceleration(model, data, fid, rf).vector \
                    if key == "local_world_aligned" else pin.getFrameAcceleration(model, data, fid, rf).vector
            # Cross-check with Pinocchio's own dJ/dt v.
            dJ = pin.getFrameJacobianTimeVariation(model, data, fid, rf)
            if key != "local_world_aligned":
                assert np.allclose(dJ @ v, acc, atol=1e-9), (name, key)
            s["jdot_v"][name][key] = np.array(acc).tolist()
            s["frame_velocity"][name][key] = (J @ v).tolist()
    dt = 0.3
    q_int = pin.integrate(model, qp, v * dt)
    s["integrate_dt"] = dt
    s["integrate"] = from_pin_q(model, q_int).tolist()
    q2 = random_q(model, rng)
    s["q2"] = q2.tolist()
    s["difference"] = pin.difference(model, qp, to_pin_q(model, q2)).tolist()
    return s


def time_pinocchio():
    """Median time per call of Pinocchio's algorithms on Magneto through the Python bindings
    (includes the binding overhead, printed first), for comparison with
    `cargo bench -p magneto-model`."""
    import timeit

    model = pin.buildModelFromUrdf(os.path.join(ROOT, "assets/magneto.urdf"), pin.JointModelFreeFlyer())
    data = model.createData()
    rng = np.random.default_rng(7)
    q = to_pin_q(model, random_q(model, rng))
    v, a, tau = (rng.uniform(-1, 1, model.nv) for _ in range(3))
    feet = [model.getFrameId(f"{leg}_foot_link") for leg in ("AL", "AR", "BL", "BR")]

    def jacobians_feet():
        pin.computeJointJacobians(model, data, q)
        for f in feet:
            pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)

    cases = {
        "binding overhead (neutral)": lambda: pin.neutral(model),
        "fk": lambda: pin.forwardKinematics(model, data, q),
        "rnea": lambda: pin.rnea(model, data, q, v, a),
        "nle": lambda: pin.nonLinearEffects(model, data, q, v),
        "crba": lambda: pin.crba(model, data, q),
        "aba": lambda: pin.aba(model, data, q, v, tau),
        "jacobians_feet": jacobians_feet,
        "com": lambda: pin.centerOfMass(model, data, q),
        "centroidal_map": lambda: pin.computeCentroidalMap(model, data, q),
    }
    for name, f in cases.items():
        n = 20000
        ts = [timeit.timeit(f, number=n) / n * 1e6 for _ in range(7)]
        print(f"{name:28s} median {np.median(ts):7.3f} us")


def vendor_anymal():
    """Copy ANYmal C's URDF and licence from the installed example-robot-data."""
    import shutil

    import importlib.metadata as md

    share = None
    for f in md.files("example-robot-data") or []:
        if str(f).endswith("anymal_c_simple_description/urdf/anymal.urdf"):
            share = os.path.dirname(os.path.dirname(str(f.locate())))
    if share is None:
        sys.exit("example-robot-data is not installed: pip install -r tools/requirements.txt")
    dst = os.path.join(ROOT, ANYMAL_DIR)
    os.makedirs(dst, exist_ok=True)
    shutil.copy(os.path.join(share, "urdf", "anymal.urdf"), os.path.join(dst, "anymal.urdf"))
    shutil.copy(os.path.join(share, "LICENSE"), os.path.join(dst, "LICENSE"))
    version = md.version("example-robot-data")
    print(f"copied ANYmal C from example-robot-data {version} to {dst}", file=sys.stderr)


def main():
    if "--time" in sys.argv:
        time_pinocchio()
        return
    if "--vendor-anymal" in sys.argv:
        vendor_anymal()
        return
    os.makedirs(OUT, exist_ok=True)
    for name, path, frames, n in ROBOTS:
        model = pin.buildModelFromUrdf(os.path.join(ROOT, path), pin.JointModelFreeFlyer())
        data = model.createData()
        rng = np.random.default_rng(20260101 + len(name))
        fixture = {
            "generator": "tools/pinocchio_fixtures.py",
            "pinocchio_version": pin.__version__,
            "urdf": path,
            "nq": model.nq - sum(1 for j in model.joints[2:] if j.nq == 2),
            "nv": model.nv,
            "joint_names": list(model.names[2:]),
            "total_mass": float(sum(i.mass for i in model.inertias)),
            "inertia": INERTIA.get(name, "reject"),
            "gravity": model.gravity.linear.tolist(),
            "samples": [sample(model, data, frames, rng) for _ in range(n)],
        }
        out = os.path.join(OUT, f"{name}.json")
        with open(out, "w") as fh:
            json.dump(fixture, fh)
        print(f"wrote {out}: nv = {model.nv}, {n} samples", file=sys.stderr)


if __name__ == "__main__":
    main()
