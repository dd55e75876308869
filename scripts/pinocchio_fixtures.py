#!/usr/bin/env python3
"""Oracle fixtures for gaitlab's robot model, computed with Pinocchio from OUR URDFs.

Usage (from the repository root; versions in scripts/requirements-oracles.txt):
    pip install -r scripts/requirements-oracles.txt
    python3 scripts/pinocchio_fixtures.py

Writes tests/fixtures/pinocchio/{go2,bolt}.json. For each robot: seeded random (q, v, a) with a
free-flyer root (and a few with a fixed base), and per sample the world placement of every link
frame, LOCAL_WORLD_ALIGNED foot Jacobians, classical foot J̇v (forwardKinematics(q, v, 0)), the
symmetrised CRBA mass matrix, RNEA, nonlinear effects, generalised gravity, the centre of mass
and its Jacobian.
tests/robot_pinocchio.rs compares gaitlab against these to 1e-8. CI does not run this script.
"""
import json
import pathlib

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = {
    "go2": {"feet": ["FL_foot", "FR_foot", "RL_foot", "RR_foot"], "seed": 20240719},
    "bolt": {"feet": ["FL_FOOT", "FR_FOOT"], "seed": 20240720},
}
FLOATING_SAMPLES = 12
FIXED_SAMPLES = 4


def rows(matrix):
    return [list(map(float, r)) for r in np.asarray(matrix)]


def vec(x):
    return list(map(float, np.asarray(x).reshape(-1)))


def random_state(model, rng, floating):
    nj = model.nv - (6 if floating else 0)
    joints = rng.uniform(-2.0, 2.0, nj)
    if floating:
        pos = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)  # [qx, qy, qz, qw]
        q = np.concatenate([pos, quat, joints])
    else:
        q = joints
    v = rng.uniform(-2.0, 2.0, model.nv)
    a = rng.uniform(-2.0, 2.0, model.nv)
    return q, v, a


def sample(model, data, q, v, a, feet, link_names):
    out = {"q": vec(q), "v": vec(v), "a": vec(a)}
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    frames = {}
    for name in link_names:
        fid = model.getFrameId(name, pin.BODY)
        placement = data.oMf[fid]
        frames[name] = {"translation": vec(placement.translation), "rotation": rows(placement.rotation)}
    out["frames"] = frames
    jac = {}
    for name in feet:
        fid = model.getFrameId(name, pin.BODY)
        jac[name] = rows(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED))
    out["foot_jacobians"] = jac
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    jdv = {}
    for name in feet:
        fid = model.getFrameId(name, pin.BODY)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        jdv[name] = vec(np.concatenate([acc.linear, acc.angular]))
    out["foot_jdot_v"] = jdv
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    out["mass_matrix"] = rows(m)
    out["rnea"] = vec(pin.rnea(model, data, q, v, a))
    out["nle"] = vec(pin.nonLinearEffects(model, data, q, v))
    out["gravity"] = vec(pin.computeGeneralizedGravity(model, data, q))
    out["com"] = vec(pin.centerOfMass(model, data, q))
    out["com_jacobian"] = rows(pin.jacobianCenterOfMass(model, data, q))
    return out


def robot_fixture(name, spec):
    urdf = ROOT / "robots" / name / f"{name}.urdf"
    result = {
        "generator": "scripts/pinocchio_fixtures.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "urdf": f"robots/{name}/{name}.urdf",
        "seed": spec["seed"],
    }
    rng = np.random.default_rng(spec["seed"])
    for key, root, count in [("floating", pin.JointModelFreeFlyer(), FLOATING_SAMPLES), ("fixed", None, FIXED_SAMPLES)]:
        model = pin.buildModelFromUrdf(str(urdf), root) if root is not None else pin.buildModelFromUrdf(str(urdf))
        data = model.createData()
        link_names = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        block = {
            "nq": model.nq,
            "nv": model.nv,
            "total_mass": float(pin.computeTotalMass(model)),
            "joint_names": [n for n in list(model.names)[1:] if n != "root_joint"],
            "feet": spec["feet"],
            "samples": [],
        }
        for _ in range(count):
            q, v, a = random_state(model, rng, root is not None)
            block["samples"].append(sample(model, data, q, v, a, spec["feet"], link_names))
        result[key] = block
    return result


def main():
    out_dir = ROOT / "tests" / "fixtures" / "pinocchio"
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, spec in ROBOTS.items():
        path = out_dir / f"{name}.json"
        path.write_text(json.dumps(robot_fixture(name, spec), indent=None, separators=(",", ":")) + "\n")
        print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
