#!/usr/bin/env python3
"""Derive the planner scenario files `assets/steps/*.json` from the reference URDF.

Forward kinematics of Magneto (`shared/reference/magneto-reference.urdf`, whose floating base is
modelled by the virtual joints basePosX/Y/Z, baseRotZ, baseRotY, _base_joint) at the initial
poses of PAPER-NOTES section 5, then one step problem per swing foot in the paper's order
(left-bottom = AR, right-top = BL, left-top = BR, right-bottom = AL).

Only numpy is needed (a small URDF tree walker written here: the kinematics is a chain of
fixed origins `xyz rpy` and single-axis joints). Run from the repository root:

    python3 tools/planner_scenarios.py [path/to/magneto-reference.urdf]

Goal-CoM study (docs/planner.md section 4.1; needs scipy and a built `slip-bench`, does not
rewrite the files):

    python3 tools/planner_scenarios.py --goal-search [path/to/slip-bench]

For each hexagonal step it scans p_b over the plane parallel to the structure through
p_a + dp/2 (offsets along the mean face normal `dn` and the horizontal tangent `y`; shifts along
gravity change neither the static nor the planned forces) and reports the largest uniform slack
`max t s.t. D_x x + d_x >= t` of the planner's own QP-15 rows (an LP on `D_x`, `d_x` printed by
`slip-bench plan`), i.e. the best any p_b can do under the weighted-inverse force split; then
the same slack at the file's p_b for other splits of the 0.8 s horizon (T2 = 0.30 s, T3 varied).

Modelling choices (documented in docs/planner.md):
* Foot position = origin of `XX_foot_link` (pad centre); contact orientation = the foot link
  rotation re-aligned to the surface normal (minimal rotation; the passive gimbal does this).
  Positions are projected onto the surface plane through the mean foot position (slope) or onto
  the column's face planes (apothem 0.25 m, axis at x = -0.33 m; the initial pose leaves the
  feet up to 2 cm off them).
* Swing displacement = the tangential part (w.r.t. the swing foot's surface) of R_WB dpos_B,
  dpos_B = (-step, 0, 0) (the robot climbs along -x_B).
* p_a = whole-body CoM from the URDF inertials; p_b = p_a + dp / n_feet (the body follows the
  centroid of the feet; an approximation of the authors' goal planner, which is an iterative
  whole-body optimisation we do not reproduce).
"""
import json
import math
import sys
import xml.etree.ElementTree as ET

import numpy as np

URDF = sys.argv[1] if len(sys.argv) > 1 else "/work/shared/reference/magneto-reference.urdf"
OUT = "assets/steps"
G = 9.81


def rot_axis(axis, angle):
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def rpy(r, p, y):
    return rot_axis([0, 0, 1], y) @ rot_axis([0, 1, 0], p) @ rot_axis([1, 0, 0], r)


def parse(path):
    root = ET.parse(path).getroot()
    links = {}
    for l in root.findall("link"):
        inert = l.find("inertial")
        if inert is None:
            links[l.get("name")] = (0.0, np.zeros(3))
            continue
        o = inert.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()]) if o is not None else np.zeros(3)
        links[l.get("name")] = (float(inert.find("mass").get("value")), xyz)
    joints = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
        r = [float(v) for v in o.get("rpy", "0 0 0").split()]
        ax = j.find("axis")
        axis = [float(v) for v in ax.get("xyz").split()] if ax is not None else [1, 0, 0]
        joints[j.find("child").get("link")] = dict(
            name=j.get("name"), type=j.get("type"), parent=j.find("parent").get("link"),
            xyz=xyz, R=rpy(*r), axis=np.array(axis))
    return links, joints


def fk(links, joints, q):
    """World pose (R, p) of every link; q maps joint name -> value (default 0)."""
    poses = {}

    def pose(link):
        if link in poses:
            return poses[link]
        if link not in joints:
            poses[link] = (np.eye(3), np.zeros(3))
            return poses[link]
        j = joints[link]
        Rp, pp = pose(j["parent"])
        R = Rp @ j["R"]
        p = pp + Rp @ j["xyz"]
        v = q.get(j["name"], 0.0)
        if j["type"] in ("revolute", "continuous"):
            R = R @ rot_axis(j["axis"], v)
        elif j["type"] == "prismatic":
            p = p + R @ (j["axis"] * v)
        poses[link] = (R, p)
        return poses[link]

    for l in links:
        pose(l)
    return poses


def com(links, poses):
    m = sum(links[l][0] for l in links)
    c = sum(links[l][0] * (poses[l][1] + poses[l][0] @ links[l][1]) for l in links)
    return m, c / m


def align_z(R, n):
    """Minimal rotation of R such that its z axis becomes n."""
    z = R[:, 2]
    v = np.cross(z, n)
    s, c = np.linalg.norm(v), float(z @ n)
    if s < 1e-15:
        return R
    return rot_axis(v / s, math.atan2(s, c)) @ R


def quat_xyzw(R):
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    q = np.array([x, y, z, w])
    return (q / np.linalg.norm(q)).tolist()


LEGS = ["AL", "AR", "BL", "BR"]
ORDER = ["AR", "BL", "BR", "AL"]  # left-bottom, right-top, left-top, right-bottom (PAPER-NOTES 6)
LABEL = {"AR": "left-bottom", "BL": "right-top", "BR": "left-top", "AL": "right-bottom"}


def config(pose, leg):
    q = dict(basePosX=pose[0], basePosY=pose[1], basePosZ=pose[2], baseRotZ=pose[3],
             baseRotY=pose[4], _base_joint=pose[5])
    for name in LEGS:
        c = list(leg)
        if name in ("AL", "BR"):  # mirrored legs negate coxa, g1, g2
            c[0], c[3], c[4] = -c[0], -c[3], -c[4]
        for jn, v in zip(["coxa_joint", "femur_joint", "tibia_joint", "foot_joint_1",
                          "foot_joint_2", "foot_joint_3"], c):
            q[f"{name}_{jn}"] = v
    return q


def scenario(name, pose, leg, normals, params, step, durations, report, offsets=None):
    links, joints = parse(URDF)
    q = config(pose, leg)
    poses = fk(links, joints, q)
    mass, p_a = com(links, poses)
    R_WB = poses["base_link"][0]
    feet = {}
    for l in LEGS:
        R, p = poses[f"{l}_foot_link"]
        feet[l] = (R, p)
    if offsets is not None:
        # seat the robot: the smallest rigid motion (small-angle, minimum-norm least squares)
        # that puts the pads on their face planes; the CoM moves with the body
        for _ in range(5):
            rows, rhs = [], []
            for l in LEGS:
                n = np.array(normals[l])
                p = feet[l][1]
                rows.append(np.concatenate([n, np.cross(p - p_a, n)]))
                rhs.append(offsets[tuple(normals[l])] - n @ p)
            dx = np.linalg.pinv(np.array(rows)) @ np.array(rhs)
            Rm = rot_axis(dx[3:], np.linalg.norm(dx[3:])) if np.linalg.norm(dx[3:]) > 0 else np.eye(3)
            move = lambda p: p_a + dx[:3] + Rm @ (p - p_a)
            feet = {l: (Rm @ feet[l][0], move(feet[l][1])) for l in LEGS}
            R_WB = Rm @ R_WB
            p_a = p_a + dx[:3]
        report.append(f"{name}: seated by the minimum-norm rigid motion of the robot")
    # surface planes: fit offset per group of feet sharing a normal
    groups = {}
    for l in LEGS:
        groups.setdefault(tuple(normals[l]), []).append(l)
    proj = {}
    for n_t, ls in groups.items():
        n = np.array(n_t)
        off = np.mean([feet[l][1] @ n for l in ls]) if offsets is None else offsets[n_t]
        for l in ls:
            R, p = feet[l]
            dist = p @ n - off
            report.append(f"{name}: {l} foot z . n = {R[:, 2] @ n:.4f}, off-plane {dist * 1e3:.3f} mm")
            proj[l] = (align_z(R, n), p - dist * n)
    dpos = R_WB @ np.array([-step, 0.0, 0.0])
    report.append(f"{name}: mass {mass:.4f} kg, p_a {np.round(p_a, 4).tolist()}")
    for swing in ORDER:
        n = np.array(normals[swing])
        dp = dpos - (dpos @ n) * n
        p_b = p_a + dp / len(LEGS)
        doc = {
            "mass": round(mass, 6),
            "gravity": [0.0, 0.0, -G],
            "feet": [
                {"name": l, "position": [round(float(v), 9) for v in proj[l][1]],
                 "orientation_xyzw": [round(v, 12) for v in quat_xyzw(proj[l][0])],
                 "mu": params[l][0], "f_m": params[l][1]} for l in LEGS],
            "swing_foot": swing,
            "swing_displacement": [round(float(v), 9) for v in dp],
            "com_initial": [round(float(v), 9) for v in p_a],
            "com_goal": [round(float(v), 9) for v in p_b],
            "durations": durations,
            "angular_momentum_rate": [0.0, 0.0, 0.0],
        }
        path = f"{OUT}/{name}_{swing}.json"
        with open(path, "w") as f:
            json.dump(doc, f, indent=2)
            f.write("\n")
        report.append(f"wrote {path} ({LABEL[swing]})")


def goal_search(bench):
    """Best uniform slack of QP 15 over p_b (see the module docstring)."""
    import subprocess
    import tempfile

    from scipy.optimize import linprog

    def slack(doc):
        with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
            json.dump(doc, f)
            f.flush()
            out = json.loads(subprocess.run([bench, "plan", "--input", f.name],
                                            capture_output=True, text=True, check=True).stdout)
        D, d = np.array(out["D_x"]), np.array(out["d_x"])
        A = np.hstack([-D, np.ones((len(d), 1))])
        r = linprog([0, 0, 0, -1], A_ub=A, b_ub=d, bounds=[(None, None)] * 3 + [(None, 100)])
        return r.x[3]

    for swing in ORDER:
        doc = json.load(open(f"{OUT}/hexagonal_{swing}.json"))
        p_a, dp = np.array(doc["com_initial"]), np.array(doc["swing_displacement"])
        base = dict(doc)
        print(f"hexagonal_{swing}: slack at the file's p_b = {slack(base):+.3f} N")
        for dn in (0.0, -0.01, -0.02):
            best = max((slack(dict(doc, com_goal=(p_a + dp / 2 + [dn, y, 0.0]).tolist())), y)
                       for y in np.arange(-0.06, 0.0605, 0.001))
            print(f"  dn = {dn:+.3f} m, z = 0: best slack {best[0]:+.3f} N at y = {best[1]:+.3f} m")
        half = np.linalg.norm(dp) / 2
        best = max((slack(dict(doc, com_goal=(p_a + dp / 2 + [0.0, iy * 1e-3, half * iz / 7]).tolist())),
                    iy, half * iz / 7) for iy in range(-30, 31) for iz in range(-7, 8))
        print(f"  dn = 0, |y| <= 30 mm, |z| <= |dp|/2: best slack {best[0]:+.3f} N "
              f"at y = {best[1]} mm, z = {best[2]:+.3f} m")
    # the split of the 0.8 s horizon: T2 = 0.30 s (Tt1 + Ts of both scripts), T3 varied, T1 the rest
    for t3 in np.arange(0.10, 0.451, 0.05):
        row = []
        for swing in ORDER:
            doc = json.load(open(f"{OUT}/hexagonal_{swing}.json"))
            row.append(f"{swing} {slack(dict(doc, durations=[0.5 - t3, 0.30, t3])):+.2f}")
        print(f"durations [{0.5 - t3:.2f}, 0.30, {t3:.2f}], file's p_b: slack " + ", ".join(row))


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--goal-search":
        goal_search(sys.argv[2] if len(sys.argv) > 2 else "target/debug/slip-bench")
        return
    report = []
    s1 = math.sin(1.0)
    c1 = math.cos(1.0)
    n_slope = [s1, 0.0, c1]
    # Script durations [Tf, Tt1, Ts, Tt2] -> T1 = Tf, T2 = Tt1 + Ts, T3 = Tt2 (PAPER-NOTES 2.2).
    scenario("flat_slope", [-0.3, 0.0, 0.55, 0.0, 1.0, 0.0],
             [0.0, -math.pi / 20, -math.pi / 2, 0.0, 0.0, 0.0],
             {l: n_slope for l in LEGS},
             {"AL": (0.5, 70.0), "AR": (0.3, 30.0), "BL": (0.5, 70.0), "BR": (0.5, 70.0)},
             0.1, [0.25, 0.05 + 0.25, 0.10], report)
    nl = [math.cos(math.pi / 6), 0.5, 0.0]
    nr = [math.cos(math.pi / 6), -0.5, 0.0]
    scenario("hexagonal", [0.015, 0.0, 0.5, 0.0, 1.5, 0.0],
             [0.0, -0.5, -math.pi / 2, 0.1, 0.4, 0.0],
             {"AL": nl, "BL": nl, "AR": nr, "BR": nr},
             {l: (0.5, 70.0) for l in LEGS},
             0.07, [0.30, 0.05 + 0.30, 0.15], report,
             # the column (PAPER-NOTES 5): apothem 0.25 m, axis at x = -0.33: n . p = 0.25 + n . c
             {tuple(nl): 0.25 - 0.33 * nl[0], tuple(nr): 0.25 - 0.33 * nr[0]})
    print("\n".join(report))


if __name__ == "__main__":
    main()
