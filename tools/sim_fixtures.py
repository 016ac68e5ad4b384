#!/usr/bin/env python3
"""Reference trajectories of a free-floating Magneto from Pinocchio, for `climb-sim`'s
`tests/free_floating.rs` (issue 6: "conserves energy and momentum as well as its integrator
allows").

For each seed, draws a state of `assets/magneto.urdf` with a free-flyer root (the distribution
of the Rust test's `random_state`, drawn here with numpy): base at the origin with a uniform
random orientation, joints uniform within their limits then halved, base at rest, joint
velocities uniform in [-1, 1] rad/s. With zero gravity, no damping and no torques it
integrates 10 s with Pinocchio:

* semi-implicit Euler, `v += dt aba(q, v, 0)`, `q = integrate(q, dt v)`, at dt = 1 ms and
  0.5 ms (what `climb_sim::Simulator` does with `midpoint_bias: false`);
* RK4 on the manifold (Runge-Kutta-Munthe-Kaas: stage increments `Theta` in the tangent space
  at the step's start, `q_i = q (+) Theta_i`, `dTheta/dt = dIntegrate(q, Theta)^-1 v_i`), at
  1 ms and 2 ms, as the near-exact reference (its energy drift is ~1e-12).

Per seed and run it records the worst relative kinetic-energy drift `|E - E0| / E0` and the
worst relative centroidal-momentum drift `|h - h0| / |h0|` (`h` = `pin.computeCentroidalMomentum`,
about the CoM in world axes, [linear; angular]: what `magneto_model::centroidal_momentum`
returns), sampled every 100 steps and at the end (as the Rust test samples), and the states at
t = 1 s and t = 10 s. States are in our conventions (docs/conventions.md: q = [p_WB,
quat_WB (x, y, z, w), joints], v = [v_B, w_B in B, joint rates]; Magneto has no continuous
joint, so this is also Pinocchio's layout). Run from the repository root:

    pip install -r tools/requirements.txt
    python3 tools/sim_fixtures.py        # ~1 min; writes the fixture below

Output: crates/climb-sim/tests/data/free_floating_reference.json
"""

import json
import os
import sys
import time

import numpy as np
import pinocchio as pin

from pinocchio_fixtures import from_pin_q, to_pin_q

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF = "assets/magneto.urdf"
OUT = os.path.join(ROOT, "crates", "climb-sim", "tests", "data", "free_floating_reference.json")
SEEDS = list(range(8))
SEED_BASE = 20261212
DURATION = 10.0
SAMPLE_EVERY = 100
SNAPSHOTS = (1.0, 10.0)


def random_state(model, seed):
    """Our layout: p = 0, uniform quaternion, joints uniform in limits then halved, base at
    rest, joint rates uniform in [-1, 1] rad/s."""
    rng = np.random.default_rng(SEED_BASE + seed)
    q = np.zeros(model.nq)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    for j in range(2, model.njoints):
        jm = model.joints[j]
        assert jm.nq == 1, "Magneto has no continuous joint"
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        q[jm.idx_q] = 0.5 * rng.uniform(lo, hi)
    v = np.zeros(model.nv)
    v[6:] = rng.uniform(-1.0, 1.0, model.nv - 6)
    return q, v


class Monitor:
    """Worst relative energy / momentum drift, sampled as the Rust test samples."""

    def __init__(self, model, data, qp, v):
        self.model, self.data = model, data
        self.e0 = self.energy(qp, v)
        self.h0 = self.momentum(qp, v)
        self.worst_e = 0.0
        self.worst_h = 0.0

    def energy(self, qp, v):
        return float(pin.computeKineticEnergy(self.model, self.data, qp, v))

    def momentum(self, qp, v):
        return np.array(pin.computeCentroidalMomentum(self.model, self.data, qp, v).vector)

    def sample(self, qp, v):
        e = self.energy(qp, v)
        h = self.momentum(qp, v)
        self.worst_e = max(self.worst_e, abs(e - self.e0) / self.e0)
        self.worst_h = max(self.worst_h, np.linalg.norm(h - self.h0) / np.linalg.norm(self.h0))
        return e, h


def euler_step(model, data, qp, v, dt, zero):
    v = v + dt * pin.aba(model, data, qp, v, zero)
    return pin.integrate(model, qp, dt * v), v


def rk4_step(model, data, qp, v, dt, zero):
    """RKMK4: Lie-group RK4 with the exact inverse of the exponential's differential."""

    def theta_rate(theta, vi):
        if not theta.any():
            return vi
        # d/dt (q (+) theta) = J theta_dot (in the tangent space at q (+) theta) must be v_i.
        jac = pin.dIntegrate(model, qp, theta, pin.ArgumentPosition.ARG1)
        return np.linalg.solve(jac, vi)

    a1 = pin.aba(model, data, qp, v, zero)
    k1 = theta_rate(np.zeros(model.nv), v)
    t2 = 0.5 * dt * k1
    v2 = v + 0.5 * dt * a1
    a2 = pin.aba(model, data, pin.integrate(model, qp, t2), v2, zero)
    k2 = theta_rate(t2, v2)
    t3 = 0.5 * dt * k2
    v3 = v + 0.5 * dt * a2
    a3 = pin.aba(model, data, pin.integrate(model, qp, t3), v3, zero)
    k3 = theta_rate(t3, v3)
    t4 = dt * k3
    v4 = v + dt * a3
    a4 = pin.aba(model, data, pin.integrate(model, qp, t4), v4, zero)
    k4 = theta_rate(t4, v4)
    theta = dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return pin.integrate(model, qp, theta), v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


def run(model, data, q0, v0, dt, step):
    qp, v = to_pin_q(model, q0), v0.copy()
    zero = np.zeros(model.nv)
    mon = Monitor(model, data, qp, v)
    n = int(round(DURATION / dt))
    snaps = {int(round(t / dt)): t for t in SNAPSHOTS}
    out = {"dt": dt, "steps": n, "states": []}
    for k in range(n):
        qp, v = step(model, data, qp, v, dt, zero)
        if k % SAMPLE_EVERY == SAMPLE_EVERY - 1 or k + 1 == n:
            e, h = mon.sample(qp, v)
            if k + 1 == n:
                out["final_energy_drift"] = (e - mon.e0) / mon.e0
                out["final_momentum_drift"] = float(
                    np.linalg.norm(h - mon.h0) / np.linalg.norm(mon.h0))
        if k + 1 in snaps:
            out["states"].append({"t": snaps[k + 1], "q": from_pin_q(model, qp).tolist(),
                                  "v": v.tolist()})
    out["energy_drift"] = mon.worst_e
    out["momentum_drift"] = mon.worst_h
    return out, mon


def main():
    model = pin.buildModelFromUrdf(os.path.join(ROOT, URDF), pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()
    assert not model.armature.any(), "the Rust model has no armature"
    data = model.createData()
    cases = []
    t_start = time.time()
    for seed in SEEDS:
        q0, v0 = random_state(model, seed)
        case = {"seed": seed, "q0": q0.tolist(), "v0": v0.tolist()}
        runs = {}
        for name, dt, step in [("euler_1ms", 1e-3, euler_step), ("euler_0.5ms", 5e-4, euler_step),
                               ("rk4_1ms", 1e-3, rk4_step), ("rk4_2ms", 2e-3, rk4_step)]:
            runs[name], mon = run(model, data, q0, v0, dt, step)
        case["energy0"] = mon.e0
        case["momentum0"] = mon.h0.tolist()
        case["runs"] = runs
        cases.append(case)
        print(f"seed {seed}: E0 {mon.e0:.4e} J; " + "; ".join(
            f"{k} E {r['energy_drift']:.3e} h {r['momentum_drift']:.3e}" for k, r in runs.items()),
            file=sys.stderr)
    fixture = {
        "generator": "tools/sim_fixtures.py",
        "pinocchio_version": pin.__version__,
        "urdf": URDF,
        "gravity": [0.0, 0.0, 0.0],
        "duration": DURATION,
        "sample_every": SAMPLE_EVERY,
        "joint_names": list(model.names[2:]),
        "cases": cases,
    }
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as fh:
        json.dump(fixture, fh, indent=1)
        fh.write("\n")
    print(f"wrote {OUT} ({len(cases)} seeds, {time.time() - t_start:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
