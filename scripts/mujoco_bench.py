#!/usr/bin/env python3
"""Run the project's robots in MuJoCo: simulation speed (one core) and contact quality.

The reference side of the rapier benchmark (issue 3, docs/mujoco.md). The MJCF is written from the
robot's own URDF by scripts/urdf_to_mjcf.py; nominal pose, PD gains, friction and termination
thresholds come from the robot's robot.toml, so both simulators see the same robot and controller.

Scenarios (--scenario):
  stand  floating base, feet just touching z = 0 in the nominal pose (height found by forward
         kinematics), joint PD hold of the nominal pose (optionally plus a static feedforward that
         carries the weight, --feedforward static). Go2's "stand" test.
  drop   floating base at robot.toml's base height + --drop-height, same PD hold; reports when the
         termination thresholds first trip (Bolt cannot stand: it falls and the run says why).
  fixed  base welded --lift metres above the nominal height (no contact), PD tracking of
         q0 + A sin(2 pi f t) on every joint. Bolt's fixed-base test.

Every step: PD torques computed here (numpy), clamped to the URDF torque limits, written to the
motor actuators, then one mj_step (1 kHz). One logged run gives the metrics; then --repeats lean
replays of the same trajectory (PD law only between steps) give the speed: `physics_steps_per_s`
counts time inside mj_step alone (what compares with a rapier step), `loop_steps_per_s` includes
the Python PD law. Best and median over the repeats. One JSON line goes to stdout and to --out.

Usage:
  python scripts/mujoco_bench.py --robot robots/go2 --scenario stand --seconds 10 --out go2.json
"""

from __future__ import annotations

import os

# One core: keep numpy's BLAS from spawning threads (MuJoCo's mj_step is single-threaded).
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from urdf_to_mjcf import UrdfError, to_mjcf  # noqa: E402


class BenchError(RuntimeError):
    """Bad input (robot directory, robot.toml, options); the message says what and where."""


@dataclass
class Robot:
    """What the benchmark needs from robots/<name>/robot.toml and its URDF."""

    name: str
    urdf_text: str
    joints: list[str]
    feet: list[str]
    foot_radius: float
    q0: np.ndarray
    base_height: float
    kp: np.ndarray
    kd: np.ndarray
    friction: float
    z_min: float
    z_max: float
    max_pitch: float
    max_roll: float
    dt: float


def load_robot(robot_dir: Path) -> Robot:
    """Read robot.toml and the URDF it names."""
    toml_path = robot_dir / "robot.toml"
    try:
        cfg = tomllib.loads(toml_path.read_text())
        urdf_text = (robot_dir / cfg["urdf"]).read_text()
        joints = list(cfg["joints"])
        r = Robot(
            name=cfg["name"],
            urdf_text=urdf_text,
            joints=joints,
            feet=list(cfg["feet"]["frames"]),
            foot_radius=float(cfg["feet"]["radius"]),
            q0=np.array(cfg["nominal"]["joints"], dtype=float),
            base_height=float(cfg["nominal"]["base_height"]),
            kp=np.array(cfg["gains"]["kp"], dtype=float),
            kd=np.array(cfg["gains"]["kd"], dtype=float),
            friction=float(cfg["contact"]["friction"]),
            z_min=float(cfg["termination"]["base_height_min"]),
            z_max=float(cfg["termination"]["base_height_max"]),
            max_pitch=math.radians(float(cfg["termination"]["max_pitch_deg"])),
            max_roll=math.radians(float(cfg["termination"]["max_roll_deg"])),
            dt=float(cfg["timing"]["sim_dt"]),
        )
    except OSError as exc:
        raise BenchError(f"{robot_dir}: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise BenchError(f"{toml_path}: {exc}") from exc
    except KeyError as exc:
        raise BenchError(f"{toml_path}: missing key {exc}") from exc
    except (TypeError, ValueError) as exc:
        raise BenchError(f"{toml_path}: bad value: {exc}") from exc
    for what, arr in (("nominal.joints", r.q0), ("gains.kp", r.kp), ("gains.kd", r.kd)):
        if arr.shape != (len(joints),):
            raise BenchError(f"{toml_path}: {what}: expected {len(joints)} values, got {arr.shape[0]}")
    return r


@dataclass
class Sim:
    """A compiled model plus the index maps the controller and metrics use."""

    model: mujoco.MjModel
    qadr: np.ndarray  # qpos address of each joint, robot.toml order
    dadr: np.ndarray  # qvel address
    act: np.ndarray  # actuator id
    foot_sites: np.ndarray
    tau_max: np.ndarray
    floating: bool
    mjcf: str


def build(
    robot: Robot, scenario: str, friction: float, floor_contacts: str, integrator: str, lift: float, cone: str = "pyramidal"
) -> Sim:
    """Compile the MJCF for this scenario and resolve names to indices."""
    fixed_z = robot.base_height + lift if scenario == "fixed" else None
    try:
        xml = to_mjcf(robot.urdf_text, friction, fixed_z, floor_contacts, robot.feet, robot.dt, integrator, cone)
    except UrdfError as exc:
        raise BenchError(f"{robot.name} URDF: {exc}") from exc
    model = mujoco.MjModel.from_xml_string(xml)
    try:
        jids = [model.joint(n).id for n in robot.joints]
        acts = [model.actuator(n).id for n in robot.joints]
        sites = [model.site(n).id for n in robot.feet]
    except KeyError as exc:
        raise BenchError(f"{robot.name}: robot.toml names something the URDF lacks: {exc}") from exc
    tau_max = np.array([model.actuator_ctrlrange[a, 1] if model.actuator_ctrllimited[a] else np.inf for a in acts])
    return Sim(
        model, model.jnt_qposadr[jids].copy(), model.jnt_dofadr[jids].copy(), np.array(acts),
        np.array(sites), tau_max, scenario != "fixed", xml,
    )


def touch_height(sim: Sim, robot: Robot) -> float:
    """Base height at which the lowest foot sphere just touches z = 0 in the nominal pose."""
    d = mujoco.MjData(sim.model)
    d.qpos[:] = sim.model.qpos0
    d.qpos[sim.qadr] = robot.q0
    mujoco.mj_kinematics(sim.model, d)
    return robot.foot_radius - float(d.site_xpos[sim.foot_sites, 2].min())


def static_feedforward(sim: Sim, robot: Robot, base_z: float) -> np.ndarray:
    """Joint torques that hold the nominal pose in static equilibrium with all feet loaded.

    Min-norm foot forces f balance the base rows of the gravity vector (J_b^T f = g_b); the joints
    then need tau = g_j - J_j^T f. Constant, computed once at the nominal pose.
    """
    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0
    d.qpos[2] = base_z
    d.qpos[sim.qadr] = robot.q0
    mujoco.mj_forward(m, d)
    jac = np.zeros((3 * len(sim.foot_sites), m.nv))
    for k, s in enumerate(sim.foot_sites):
        mujoco.mj_jacSite(m, d, jac[3 * k : 3 * k + 3], None, s)
    g = d.qfrc_bias.copy()
    f = np.linalg.lstsq(jac[:, :6].T, g[:6], rcond=None)[0]
    return g[sim.dadr] - jac[:, sim.dadr].T @ f


def check_model(robot: Robot, configs: int = 20, seed: int = 0) -> dict:
    """Our fixed-link merge against MuJoCo's own: the merged MJCF and one that keeps fixed-joint
    links as welded child bodies must give the same mass matrix, bias forces and foot positions
    at random configurations (joints uniform in their ranges, random base pose and velocity)."""
    models = []
    for merge in (True, False):
        xml = to_mjcf(robot.urdf_text, robot.friction, None, "all", robot.feet, robot.dt, merge_fixed=merge)
        models.append(mujoco.MjModel.from_xml_string(xml))
    rng = np.random.default_rng(seed)
    worst = {"mass_matrix": 0.0, "bias": 0.0, "foot_pos": 0.0, "total_mass": 0.0}
    worst["total_mass"] = abs(float(models[0].body_subtreemass[1] - models[1].body_subtreemass[1]))
    for _ in range(configs):
        quat = rng.normal(size=4)
        qpos = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat), np.zeros(len(robot.joints))])
        qvel = rng.normal(size=6 + len(robot.joints))
        res = []
        for m in models:
            d = mujoco.MjData(m)
            jids = [m.joint(n).id for n in robot.joints]
            lo, hi = m.jnt_range[jids, 0], m.jnt_range[jids, 1]
            qpos[7:] = lo + (hi - lo) * rng.random(len(jids)) if not res else qpos[7:]
            d.qpos[:7] = qpos[:7]
            d.qpos[m.jnt_qposadr[jids]] = qpos[7:]
            d.qvel[:6] = qvel[:6]
            d.qvel[m.jnt_dofadr[jids]] = qvel[6:]
            mujoco.mj_forward(m, d)
            mm = np.zeros((m.nv, m.nv))
            mujoco.mj_fullM(m, d, mm)
            res.append((mm, d.qfrc_bias.copy(), d.site_xpos[[m.site(f).id for f in robot.feet]].copy()))
        worst["mass_matrix"] = max(worst["mass_matrix"], float(np.abs(res[0][0] - res[1][0]).max()))
        worst["bias"] = max(worst["bias"], float(np.abs(res[0][1] - res[1][1]).max()))
        worst["foot_pos"] = max(worst["foot_pos"], float(np.abs(res[0][2] - res[1][2]).max()))
    return {"robot": robot.name, "check": "merged vs welded fixed links", "configs": configs,
            "total_mass_kg": float(models[0].body_subtreemass[1]), "max_abs_diff": worst}


def roll_pitch(quat_wxyz: np.ndarray) -> tuple[float, float]:
    """Roll and pitch (ZYX Euler) of a base->world quaternion."""
    w, x, y, z = quat_wxyz
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch


def initial_data(sim: Sim, robot: Robot, base_z: float) -> mujoco.MjData:
    """Fresh data at the scenario's start state (nominal joints, base at base_z, at rest)."""
    d = mujoco.MjData(sim.model)
    d.qpos[:] = sim.model.qpos0
    if sim.floating:
        d.qpos[2] = base_z
    d.qpos[sim.qadr] = robot.q0
    mujoco.mj_forward(sim.model, d)
    return d


def time_lean(sim: Sim, robot: Robot, args, base_z: float, ff: np.ndarray, steps: int) -> tuple[float, float, np.ndarray]:
    """The same controlled run with nothing but the PD law between steps: (physics, loop) steps/s, final qpos.

    Logging between steps (run_logged) evicts MuJoCo's data from the caches and slows mj_step
    itself by ~20 %, so the speed figures come from this lean replay of the identical
    (deterministic) trajectory.
    """
    m = sim.model
    d = initial_data(sim, robot, base_z)
    kp, kd, tau_max, qadr, dadr, act, q0 = robot.kp, robot.kd, sim.tau_max, sim.qadr, sim.dadr, sim.act, robot.q0
    amp, omega, dt, fixed = args.amplitude, 2 * math.pi * args.frequency, m.opt.timestep, args.scenario == "fixed"
    mj_step, clip, clock = mujoco.mj_step, np.clip, time.perf_counter_ns
    step_ns = 0
    loop_start = clock()
    for i in range(steps):
        if fixed:
            wt = omega * i * dt
            tau = ff + kp * (q0 + amp * math.sin(wt) - d.qpos[qadr]) + kd * (amp * omega * math.cos(wt) - d.qvel[dadr])
        else:
            tau = ff + kp * (q0 - d.qpos[qadr]) - kd * d.qvel[dadr]
        d.ctrl[act] = clip(tau, -tau_max, tau_max)
        t0 = clock()
        mj_step(m, d)
        step_ns += clock() - t0
    loop_ns = clock() - loop_start
    return steps / (step_ns * 1e-9), steps / (loop_ns * 1e-9), d.qpos.copy()


def run_logged(sim: Sim, robot: Robot, args, base_z: float, ff: np.ndarray) -> dict:
    """One scenario run with per-step logging: the contact-quality and termination metrics."""
    m = sim.model
    d = initial_data(sim, robot, base_z)
    n = int(round(args.seconds / m.opt.timestep))
    nf = len(sim.foot_sites)
    z_log = np.empty(n + 1)
    feet_log = np.empty((n + 1, nf, 3))
    pen_max = 0.0
    track_sq = 0.0
    track_max = 0.0
    termination = None
    kp, kd, tau_max, qadr, dadr, act = robot.kp, robot.kd, sim.tau_max, sim.qadr, sim.dadr, sim.act
    amp, omega = args.amplitude, 2 * math.pi * args.frequency
    z_log[0] = d.qpos[2] if sim.floating else d.xpos[1, 2]
    feet_log[0] = d.site_xpos[sim.foot_sites]
    step_ns = 0
    mj_step = mujoco.mj_step
    clock = time.perf_counter_ns
    loop_start = clock()
    for i in range(n):
        t = i * m.opt.timestep
        if args.scenario == "fixed":
            err = robot.q0 + amp * math.sin(omega * t) - d.qpos[qadr]
            derr = amp * omega * math.cos(omega * t) - d.qvel[dadr]
            track_sq += float(err @ err)
            track_max = max(track_max, float(np.abs(err).max()))
        else:
            err = robot.q0 - d.qpos[qadr]
            derr = -d.qvel[dadr]
        tau = ff + kp * err + kd * derr
        d.ctrl[act] = np.clip(tau, -tau_max, tau_max)
        t0 = clock()
        mj_step(m, d)
        step_ns += clock() - t0
        z_log[i + 1] = d.qpos[2] if sim.floating else d.xpos[1, 2]
        feet_log[i + 1] = d.site_xpos[sim.foot_sites]
        if d.ncon:
            pen_max = max(pen_max, -float(d.contact.dist[: d.ncon].min()))
        if termination is None:
            if not np.isfinite(d.qpos).all() or not np.isfinite(d.qvel).all():
                termination = {"reason": "non-finite state", "t": t + m.opt.timestep}
                break
            if sim.floating:
                z = d.qpos[2]
                roll, pitch = roll_pitch(d.qpos[3:7])
                reason = None
                if z < robot.z_min or z > robot.z_max:
                    reason = f"base height {z:.3f} m outside ({robot.z_min}, {robot.z_max})"
                elif abs(pitch) >= robot.max_pitch:
                    reason = f"|pitch| {math.degrees(abs(pitch)):.1f} deg >= {math.degrees(robot.max_pitch):.0f}"
                elif abs(roll) >= robot.max_roll:
                    reason = f"|roll| {math.degrees(abs(roll)):.1f} deg >= {math.degrees(robot.max_roll):.0f}"
                if reason:
                    termination = {"reason": reason, "t": round(t + m.opt.timestep, 6)}
                    if args.stop_on_termination:
                        break
    steps = i + 1
    loop_ns = clock() - loop_start
    qpos_end = d.qpos.copy()
    mujoco.mj_forward(m, d)
    z_log, feet_log = z_log[: steps + 1], feet_log[: steps + 1]
    k1 = min(int(round(1.0 / m.opt.timestep)), steps)  # settle window: drift measured again from t = 1 s
    slip = np.linalg.norm(feet_log[:, :, :2] - feet_log[0, :, :2], axis=2)
    slip1 = np.linalg.norm(feet_log[k1:, :, :2] - feet_log[k1, :, :2], axis=2)
    pen_end = -float(d.contact.dist[: d.ncon].min()) if d.ncon else 0.0
    out = {
        "steps": steps,
        "qpos_end": qpos_end,
        "logged_physics_steps_per_s": steps / (step_ns * 1e-9),
        "logged_loop_steps_per_s": steps / (loop_ns * 1e-9),
        "termination": termination,
        "finite": bool(np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()),
        "base_z_start_m": float(z_log[0]),
        "base_z_end_m": float(z_log[-1]),
        "base_z_min_m": float(z_log.min()),
        "base_z_max_m": float(z_log.max()),
        "base_height_drift_m": float(np.abs(z_log - z_log[0]).max()),
        "base_height_drift_after_1s_m": float(np.abs(z_log[k1:] - z_log[k1]).max()),
        # Feet move on purpose in the fixed-base scenario: slip is meaningless there.
        "foot_slip_m": float(slip.max()) if sim.floating else None,
        "foot_slip_after_1s_m": float(slip1.max()) if sim.floating else None,
        "penetration_max_m": pen_max,
        "penetration_end_m": pen_end,
        "contacts_end": int(d.ncon),
        "joint_err_end_rad": float(np.abs(robot.q0 - d.qpos[qadr]).max()) if args.scenario != "fixed" else None,
    }
    if args.scenario == "fixed":
        out["tracking_rms_rad"] = math.sqrt(track_sq / (steps * len(qadr)))
        out["tracking_max_rad"] = track_max
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", type=Path, required=True, help="robot directory with robot.toml (robots/go2)")
    ap.add_argument("--scenario", choices=["stand", "drop", "fixed"], default="stand")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3, help="timing runs (best and median reported)")
    ap.add_argument("--kp", type=float, default=None, help="override robot.toml gains.kp (all joints)")
    ap.add_argument("--kd", type=float, default=None, help="override robot.toml gains.kd (all joints)")
    ap.add_argument("--feedforward", choices=["none", "static"], default="none")
    ap.add_argument("--friction", type=float, default=None, help="override robot.toml contact.friction")
    ap.add_argument("--floor-contacts", choices=["all", "feet-base"], default="all")
    ap.add_argument("--integrator", choices=["Euler", "implicitfast"], default="Euler")
    ap.add_argument("--cone", choices=["pyramidal", "elliptic"], default="pyramidal")
    ap.add_argument("--drop-height", type=float, default=0.1, help="drop: metres above robot.toml base_height")
    ap.add_argument("--lift", type=float, default=0.3, help="fixed: metres above robot.toml base_height")
    ap.add_argument("--amplitude", type=float, default=0.3, help="fixed: rad")
    ap.add_argument("--frequency", type=float, default=1.0, help="fixed: Hz")
    ap.add_argument("--stop-on-termination", action="store_true", help="drop: end the run at termination")
    ap.add_argument("--cpu", type=int, default=None, help="pin the process to this CPU")
    ap.add_argument("--check-model", action="store_true", help="only cross-check the fixed-link merge and exit")
    ap.add_argument("--out", type=Path, default=None, help="write the JSON line here too")
    ap.add_argument("--save-mjcf", type=Path, default=None, help="write the generated MJCF here")
    args = ap.parse_args(argv)
    try:
        if args.seconds <= 0 or args.repeats < 1:
            raise BenchError("--seconds must be > 0 and --repeats >= 1")
        if args.cpu is not None:
            os.sched_setaffinity(0, {args.cpu})
        robot = load_robot(args.robot)
        if args.check_model:
            report = check_model(robot)
            print(json.dumps(report))
            return 0 if max(report["max_abs_diff"].values()) <= 1e-9 else 2
        if args.kp is not None:
            robot.kp[:] = args.kp
        if args.kd is not None:
            robot.kd[:] = args.kd
        friction = robot.friction if args.friction is None else args.friction
        sim = build(robot, args.scenario, friction, args.floor_contacts, args.integrator, args.lift, args.cone)
        if args.save_mjcf:
            args.save_mjcf.write_text(sim.mjcf)
        z_touch = touch_height(sim, robot) if sim.floating else None
        base_z = {"stand": z_touch, "drop": robot.base_height + args.drop_height}.get(args.scenario, 0.0)
        ff = np.zeros(len(robot.joints))
        if args.feedforward == "static":
            if not sim.floating:
                raise BenchError("--feedforward static needs a floating-base scenario (stand or drop)")
            ff = static_feedforward(sim, robot, z_touch)
        metrics = run_logged(sim, robot, args, base_z, ff)
        runs = [time_lean(sim, robot, args, base_z, ff, metrics["steps"]) for _ in range(args.repeats)]
        qpos_end = metrics.pop("qpos_end")
        # The timed replays must be the logged trajectory, else the speed is of a different run.
        replay_dev = max(float(np.abs(r[2] - qpos_end).max()) for r in runs)
    except (BenchError, OSError, ValueError) as exc:
        print(f"mujoco_bench: {exc}", file=sys.stderr)
        return 1
    phys = sorted(r[0] for r in runs)
    loop = sorted(r[1] for r in runs)
    dt = sim.model.opt.timestep
    result = {
        "robot": robot.name,
        "scenario": args.scenario,
        "simulator": f"mujoco {mujoco.__version__}",
        "integrator": args.integrator,
        "solver": "Newton" if sim.model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON else int(sim.model.opt.solver),
        "cone": "pyramidal" if sim.model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL else "elliptic",
        "dt": dt,
        "seconds": args.seconds,
        "kp": robot.kp.tolist(),
        "kd": robot.kd.tolist(),
        "feedforward": args.feedforward,
        "friction": friction,
        "floor_contacts": args.floor_contacts,
        "base_z_touch_m": z_touch,
        "base_z_toml_m": robot.base_height,
        "repeats": args.repeats,
        "physics_steps_per_s": phys[-1],
        "physics_steps_per_s_median": phys[len(phys) // 2],
        "loop_steps_per_s": loop[-1],
        "real_time_factor": phys[-1] * dt,
        "loop_real_time_factor": loop[-1] * dt,
        "replay_max_qpos_dev": replay_dev,
        **metrics,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpu": platform.processor() or platform.machine(),
        "loadavg_1m": os.getloadavg()[0],
    }
    line = json.dumps(result)
    print(line)
    if args.out:
        try:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(line + "\n")
        except OSError as exc:
            print(f"mujoco_bench: {args.out}: {exc}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
