//! The native physics backend: standing, landing, friction, inclines, free-flight momentum (with
//! and without gravity), agreement with rapier in the air, determinism, and both experts walking
//! on it.

use std::path::Path;
use std::sync::Arc;

use gaitlab::expert::biped::{BipedDcmExpert, BipedExpertOptions, BipedGait, GaitCommand};
use gaitlab::expert::quadruped::foothold::VelocityCommand;
use gaitlab::expert::quadruped::grid::{run_expert_episode, ExpertEpisode};
use gaitlab::expert::quadruped::ExpertConfig;
use gaitlab::gait::Gait;
use gaitlab::robot::{
    difference, forward_dynamics, forward_kinematics_velocity, integrate, RobotDescription,
};
use gaitlab::sim::{
    run_episode, Backend, Controller, EpisodeOptions, PdHoldController, Push, SimOptions,
    Simulator, TerminationLimits,
};
use nalgebra::{DVector, Vector3};

fn robot(name: &str) -> Arc<RobotDescription> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name);
    Arc::new(RobotDescription::load(&dir).expect("robot loads"))
}

fn native() -> SimOptions {
    SimOptions {
        backend: Backend::Native,
        ..SimOptions::default()
    }
}

#[test]
fn go2_stands_ten_seconds_carrying_its_weight_without_drift_or_slip() {
    let desc = robot("go2");
    let mut sim = Simulator::new(desc.clone(), native()).unwrap();
    let mut ctrl = PdHoldController::stand(&desc);
    let opts = EpisodeOptions {
        seconds: 10.0,
        limits: TerminationLimits::from_description(&desc),
        grace_s: 1.0,
        ..Default::default()
    };
    let out = run_episode(&mut sim, &mut ctrl, &opts).unwrap();
    assert!(out.survived(), "fell: {:?}", out.termination);
    assert!(
        out.base_height_drift <= 0.001,
        "drift {}",
        out.base_height_drift
    );
    assert!(out.max_foot_slip <= 0.001, "slip {}", out.max_foot_slip);
    let s = sim.state();
    assert!(s.contact.iter().all(|c| *c), "{:?}", s.contact);
    let total: f64 = s.contact_force.iter().sum();
    let weight = desc.model.total_mass() * 9.81;
    assert!(
        (total - weight).abs() < 0.01 * weight,
        "contact forces {total} N vs weight {weight} N"
    );
    let deepest = s
        .foot_pos
        .iter()
        .map(|p| desc.foot_radius - p.z)
        .fold(f64::MIN, f64::max);
    assert!(deepest < 5e-4, "feet {deepest} m into the ground");
}

/// Drops Go2 from 10 cm above its stance under the PD stand; base height, total contact
/// force and |v| every 100 ms.
fn drop_trace(desc: &Arc<RobotDescription>, backend: Backend) -> Vec<(f64, f64, f64)> {
    let opts = SimOptions {
        backend,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let mut q = desc.nominal_q();
    q[2] += 0.10;
    sim.set_state(&q, &DVector::zeros(desc.model.nv())).unwrap();
    let mut ctrl = PdHoldController::stand(desc);
    let mut cmd = vec![0.0; desc.model.n_joints()];
    let mut trace = Vec::new();
    for k in 1..=6000 {
        let s = sim.state().clone();
        ctrl.act(&s, &mut cmd).unwrap();
        sim.step(&cmd).unwrap();
        if k % 100 == 0 {
            let s = sim.state();
            trace.push((s.q[2], s.contact_force.iter().sum(), s.v.norm()));
        }
    }
    trace
}

#[test]
fn a_dropped_go2_lands_and_settles_as_it_does_under_rapier() {
    let desc = robot("go2");
    let native = drop_trace(&desc, Backend::Native);
    let rapier = drop_trace(&desc, Backend::Rapier);
    let weight = desc.model.total_mass() * 9.81;
    let start = desc.nominal_q()[2] + 0.10;
    for (k, (n, r)) in native.iter().zip(&rapier).enumerate() {
        let t = 0.1 * (k + 1) as f64;
        // An inelastic landing: the base never rises back towards the drop height.
        assert!(
            n.0 < start - 0.05 || t < 0.2,
            "bounced to {} m at {t} s",
            n.0
        );
        assert!(
            (n.0 - r.0).abs() < 1e-3,
            "height {} vs rapier {} at {t} s",
            n.0,
            r.0
        );
        if t >= 1.0 {
            assert!(
                (n.1 - r.1).abs() < 0.02 * weight,
                "force {} vs {} at {t} s",
                n.1,
                r.1
            );
        }
    }
    let (z, force, speed) = native[native.len() - 1];
    assert!(
        (force - weight).abs() < 0.01 * weight,
        "settled on {force} N, weight {weight} N"
    );
    // The PD stand rings down slowly (rapier: the same decay).
    assert!(speed < 1e-3, "still moving at {speed} after 6 s");
    assert!((z - desc.nominal_q()[2]).abs() < 0.02, "settled at {z} m");
}

/// Total momentum (world) and angular momentum about the centre of mass.
fn momentum(
    desc: &RobotDescription,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let model = &desc.model;
    let mut data = model.new_data();
    forward_kinematics_velocity(model, &mut data, q, v);
    let (mut p, mut mc, mut m) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    let mut parts = Vec::new();
    for (b, link) in model.links().iter().enumerate() {
        let pose = data.body_placement(b);
        let (w, vo) = data.body_velocity(b);
        let rot = pose.rotation.to_rotation_matrix();
        let r = rot * link.com;
        let c = pose.translation.vector + r;
        let vc = vo + w.cross(&r);
        let iw = rot.matrix() * link.inertia * rot.matrix().transpose() * w;
        p += link.mass * vc;
        mc += link.mass * c;
        m += link.mass;
        parts.push((link.mass, c, vc, iw));
    }
    let com = mc / m;
    let l = parts
        .iter()
        .map(|(mi, c, vc, iw)| iw + (c - com).cross(&(*mi * vc)))
        .sum();
    (p, l)
}

/// Joint torques of the free-flight tests: the robot's PD gains tracking a 2 Hz swing of
/// every joint around its stance angle, as a controller would move the legs in the air.
fn flight_torques(
    desc: &RobotDescription,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    out: &mut [f64],
) {
    let (qo, vo) = (desc.model.joint_q_offset(), desc.model.joint_v_offset());
    for (j, x) in out.iter_mut().enumerate() {
        let target =
            desc.nominal_joints[j] + 0.3 * (std::f64::consts::TAU * 2.0 * t + j as f64).sin();
        *x = desc.kp[j] * (target - q[qo + j]) - desc.kd[j] * v[vo + j];
    }
}

fn flight_start(desc: &RobotDescription) -> (DVector<f64>, DVector<f64>) {
    let mut q = desc.nominal_q();
    q[2] = 2.0;
    let mut v = DVector::zeros(desc.model.nv());
    v[0] = 0.4;
    v[4] = 0.5;
    v[5] = -0.3;
    (q, v)
}

/// Go2 swinging its legs in the air (no ground, no stops) for `seconds` at step `dt`.
fn fly(desc: &Arc<RobotDescription>, backend: Backend, seconds: f64, dt: f64) -> Simulator {
    fly_under(desc, backend, seconds, dt, SimOptions::default().gravity)
}

/// [`fly`] under a chosen gravity.
fn fly_under(
    desc: &Arc<RobotDescription>,
    backend: Backend,
    seconds: f64,
    dt: f64,
    gravity: [f64; 3],
) -> Simulator {
    let opts = SimOptions {
        backend,
        dt,
        ground: false,
        joint_limits: false,
        gravity,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let (q, v) = flight_start(desc);
    sim.set_state(&q, &v).unwrap();
    let mut tau = vec![0.0; desc.model.n_joints()];
    for k in 0..(seconds / dt).round() as usize {
        let st = sim.state();
        flight_torques(desc, k as f64 * dt, &st.q, &st.v, &mut tau);
        sim.step(&tau).unwrap();
    }
    sim
}

/// Momentum error after a flight at step `dt`: linear (against p0 + m g t) and angular.
fn momentum_error(desc: &Arc<RobotDescription>, dt: f64) -> (f64, f64) {
    let (q0, v0) = flight_start(desc);
    let (p0, l0) = momentum(desc, &q0, &v0);
    let sim = fly(desc, Backend::Native, 0.5, dt);
    let s = sim.state();
    let (p, l) = momentum(desc, &s.q, &s.v);
    let m = desc.model.total_mass();
    let expected = p0 + Vector3::new(0.0, 0.0, -9.81 * m * 0.5);
    ((p - expected).norm(), (l - l0).norm())
}

#[test]
fn in_free_flight_momentum_follows_gravity_alone() {
    let desc = robot("go2");
    let m = desc.model.total_mass();
    for dt in [1e-3, 5e-4] {
        let (p, l) = momentum_error(&desc, dt);
        eprintln!("momentum error after 0.5 s at dt {dt}: {p:.2e} kg m/s, {l:.2e} kg m²/s");
        // The momentum projection makes the step's momentum the applied impulses' exactly;
        // what is left is rounding (without it: 1e-2 kg m/s at 1 ms, first order in dt).
        assert!(
            p < 1e-10 * m && l < 1e-10,
            "at {dt} s: {p} kg m/s, {l} kg m²/s"
        );
    }
}

/// Go2 in the air without gravity under random joint torques (uniform in ±`amplitude` N m,
/// redrawn every 10 ms, seeded), with its joint stops on: (linear, angular) momentum drift per
/// second at step `dt`.
fn random_torque_drift(desc: &Arc<RobotDescription>, seconds: f64, dt: f64) -> (f64, f64) {
    use rand::{Rng, SeedableRng};
    let opts = SimOptions {
        backend: Backend::Native,
        dt,
        ground: false,
        joint_limits: true,
        gravity: [0.0; 3],
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let (q0, v0) = flight_start(desc);
    sim.set_state(&q0, &v0).unwrap();
    let (p0, l0) = momentum(desc, &q0, &v0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut tau = vec![0.0; desc.model.n_joints()];
    let hold = (0.01 / dt).round() as usize;
    let amplitude = 5.0;
    for k in 0..(seconds / dt).round() as usize {
        if k % hold == 0 {
            tau.iter_mut()
                .for_each(|t| *t = rng.gen_range(-amplitude..amplitude));
        }
        sim.step(&tau).unwrap();
    }
    let s = sim.state();
    let (p, l) = momentum(desc, &s.q, &s.v);
    ((p - p0).norm() / seconds, (l - l0).norm() / seconds)
}

#[test]
fn without_gravity_random_internal_torques_leave_momentum_unchanged() {
    let desc = robot("go2");
    let m = desc.model.total_mass();
    let (p, l) = random_torque_drift(&desc, 2.0, 1e-3);
    eprintln!(
        "zero-g momentum drift under random torques: {p:.2e} kg m/s, {l:.2e} kg m²/s per second"
    );
    // Issue 15: linear momentum exactly (rounding only), angular to 1e-6 per second. The
    // torques hit the joint stops too: their impulses are internal and must not leak.
    assert!(
        p < 1e-10 * m,
        "linear momentum drifts {p} kg m/s per second"
    );
    assert!(l < 1e-6, "angular momentum drifts {l} kg m²/s per second");
}

#[test]
fn without_gravity_internal_torques_leave_momentum_unchanged() {
    let desc = robot("go2");
    let (q0, v0) = flight_start(&desc);
    let (p0, l0) = momentum(&desc, &q0, &v0);
    let seconds = 2.0;
    let sim = fly_under(&desc, Backend::Native, seconds, 1e-3, [0.0; 3]);
    let s = sim.state();
    let (p, l) = momentum(&desc, &s.q, &s.v);
    let (p, l) = ((p - p0).norm() / seconds, (l - l0).norm() / seconds);
    eprintln!("zero-g momentum drift per second under the PD swing: {p:.2e} / {l:.2e}");
    let m = desc.model.total_mass();
    assert!(
        p < 1e-10 * m,
        "linear momentum drifts {p} kg m/s per second"
    );
    assert!(l < 1e-6, "angular momentum drifts {l} kg m²/s per second");
}

#[test]
fn a_push_in_flight_changes_momentum_by_its_impulse() {
    // 20 N along x on the trunk for 50 ms: 1 N s of linear momentum, and the moment of the
    // force about the centre of mass; nothing else acts (no gravity, no ground).
    let desc = robot("go2");
    let dt = 1e-3;
    let opts = SimOptions {
        backend: Backend::Native,
        dt,
        ground: false,
        joint_limits: false,
        gravity: [0.0; 3],
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let (q0, _) = flight_start(&desc);
    let v0 = DVector::zeros(desc.model.nv());
    sim.set_state(&q0, &v0).unwrap();
    let trunk = desc.model.links()[0].name.clone();
    sim.set_pushes(vec![Push {
        link: trunk,
        start: 0.0,
        duration: 0.05,
        force: [20.0, 0.0, 0.0],
    }])
    .unwrap();
    let hold = desc.nominal_joints.clone();
    let mut tau = vec![0.0; desc.model.n_joints()];
    for _ in 0..200 {
        let st = sim.state();
        let (qo, vo) = (desc.model.joint_q_offset(), desc.model.joint_v_offset());
        for (j, t) in tau.iter_mut().enumerate() {
            *t = desc.kp[j] * (hold[j] - st.q[qo + j]) - desc.kd[j] * st.v[vo + j];
        }
        sim.step(&tau).unwrap();
    }
    let s = sim.state();
    let (p, _) = momentum(&desc, &s.q, &s.v);
    let err = (p - Vector3::new(1.0, 0.0, 0.0)).norm();
    assert!(err < 1e-9, "linear momentum {p} after a 1 N s push");
}

#[test]
fn rapier_flies_under_the_chosen_gravity_too() {
    // The same flight on rapier: without gravity its momentum stays put, with it it falls at g.
    let desc = robot("go2");
    let (q0, v0) = flight_start(&desc);
    let (p0, _) = momentum(&desc, &q0, &v0);
    let m = desc.model.total_mass();
    for (gravity, dpz) in [([0.0; 3], 0.0), ([0.0, 0.0, -9.81], -9.81 * m * 0.5)] {
        let sim = fly_under(&desc, Backend::Rapier, 0.5, 1e-3, gravity);
        let s = sim.state();
        let (p, _) = momentum(&desc, &s.q, &s.v);
        let err = (p - p0 - Vector3::new(0.0, 0.0, dpz)).norm();
        // rapier is f32 and its own integrator: a loose bound, far below the 73 kg·m/s of g.
        assert!(
            err < 0.05 * m,
            "gravity {gravity:?}: momentum off by {err} kg m/s"
        );
    }
}

/// What Go2, held standing while gravity leans `tan_theta` off the vertical along +x (the ground
/// tilted by θ), does over t ∈ [1, 2] s, once the stand has settled onto the slope.
struct InclineRun {
    /// Mean acceleration of the centre of mass along the slope, in g: the change of total
    /// momentum over the window, which is what the external forces did, however the body sways.
    acceleration: f64,
    /// How far foot 0 moved along the slope, m.
    foot_travel: f64,
    /// Mean total normal force of the feet over m g cos θ.
    normal_over_weight: f64,
}

fn on_incline(desc: &Arc<RobotDescription>, friction: f64, tan_theta: f64) -> InclineRun {
    let theta = tan_theta.atan();
    let g = 9.81;
    let opts = SimOptions {
        friction: Some(friction),
        gravity: [g * theta.sin(), 0.0, -g * theta.cos()],
        ..native()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let mut ctrl = PdHoldController::stand(desc);
    let mut cmd = vec![0.0; desc.model.n_joints()];
    let m = desc.model.total_mass();
    let (mut p, mut foot, mut normal) = (Vec::new(), Vec::new(), 0.0);
    for k in 0..=2000 {
        let s = sim.state().clone();
        if k == 1000 || k == 2000 {
            p.push(momentum(desc, &s.q, &s.v).0.x);
            foot.push(s.foot_pos[0].x);
        }
        if k >= 1000 {
            normal += s.contact_force.iter().sum::<f64>() / 1001.0;
        }
        ctrl.act(&s, &mut cmd).unwrap();
        sim.step(&cmd).unwrap();
    }
    InclineRun {
        acceleration: (p[1] - p[0]) / m / g,
        foot_travel: foot[1] - foot[0],
        normal_over_weight: normal / (m * g * theta.cos()),
    }
}

#[test]
fn on_an_incline_it_sticks_below_the_friction_angle_and_slides_at_the_coulomb_rate_above() {
    let desc = robot("go2");
    // A low μ keeps the stand upright while it slides (in the sliding frame the load leans by
    // atan μ), so only the feet touch and Coulomb's law is the whole answer.
    let mu = 0.15;
    let stick = on_incline(&desc, mu, 0.5 * mu);
    eprintln!(
        "tan θ = μ/2: {:.2e} g, foot moved {:.2e} m",
        stick.acceleration, stick.foot_travel
    );
    assert!(
        stick.foot_travel.abs() < 1e-3 && stick.acceleration.abs() < 1e-3,
        "below tan θ = μ: feet moved {} m, accelerating at {} g",
        stick.foot_travel,
        stick.acceleration
    );
    for tan_theta in [1.5 * mu, 3.0 * mu] {
        let theta: f64 = tan_theta.atan();
        let expected = theta.sin() - mu * theta.cos();
        let run = on_incline(&desc, mu, tan_theta);
        eprintln!(
            "tan θ = {tan_theta:.3}: {:.4} g against {expected:.4} g, slid {:.3} m, N / mg cos θ = {:.4}",
            run.acceleration, run.foot_travel, run.normal_over_weight
        );
        assert!(
            (run.normal_over_weight - 1.0).abs() < 0.01,
            "tan θ = {tan_theta}: feet carry {} of m g cos θ",
            run.normal_over_weight
        );
        assert!(
            (run.acceleration - expected).abs() < 0.02 * expected,
            "tan θ = {tan_theta}: slides at {} g, Coulomb says {expected} g",
            run.acceleration
        );
    }
}

/// RK4 on the model's forward dynamics, ten substeps per step `dt`, torques held per step.
fn reference_flight(desc: &RobotDescription, seconds: f64, dt: f64) -> DVector<f64> {
    let model = &desc.model;
    let mut data = model.new_data();
    let (mut q, mut v) = flight_start(desc);
    let n = model.n_joints();
    let (nv, off) = (model.nv(), model.joint_v_offset());
    let mut tau = vec![0.0; n];
    let h = dt / 10.0;
    for k in 0..(seconds / dt).round() as usize {
        flight_torques(desc, k as f64 * dt, &q, &v, &mut tau);
        let mut full = DVector::zeros(nv);
        for j in 0..n {
            full[off + j] = tau[j];
        }
        let mut f =
            |q: &DVector<f64>, v: &DVector<f64>| forward_dynamics(model, &mut data, q, v, &full);
        for _ in 0..10 {
            let a1 = f(&q, &v);
            let v2 = &v + &a1 * (h / 2.0);
            let q2 = integrate(model, &q, &(&v * (h / 2.0)));
            let a2 = f(&q2, &v2);
            let v3 = &v + &a2 * (h / 2.0);
            let q3 = integrate(model, &q, &(&v2 * (h / 2.0)));
            let a3 = f(&q3, &v3);
            let v4 = &v + &a3 * h;
            let q4 = integrate(model, &q, &(&v3 * h));
            let a4 = f(&q4, &v4);
            let dq = (&v + &v2 * 2.0 + &v3 * 2.0 + &v4) * (h / 6.0);
            q = integrate(model, &q, &dq);
            v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        }
    }
    q
}

#[test]
fn in_the_air_it_converges_to_the_exact_dynamics_at_least_as_closely_as_rapier() {
    let desc = robot("go2");
    let seconds = 0.3;
    let error = |backend, dt| {
        let exact = reference_flight(&desc, seconds, dt);
        let sim = fly(&desc, backend, seconds, dt);
        difference(&desc.model, &exact, &sim.state().q).amax()
    };
    let (native, rapier) = (error(Backend::Native, 1e-3), error(Backend::Rapier, 1e-3));
    let finer = error(Backend::Native, 5e-4);
    eprintln!(
        "configuration error: native {native:.2e} (0.5 ms: {finer:.2e}), rapier {rapier:.2e}"
    );
    assert!(native <= rapier, "native {native} vs rapier {rapier}");
    assert!(
        finer < 0.6 * native,
        "no first-order convergence: {native} -> {finer}"
    );
}

/// Go2 held standing with a steady horizontal push on the base; returns how far it slid.
fn slide_under(desc: &Arc<RobotDescription>, friction: f64, force_over_weight: f64) -> f64 {
    let opts = SimOptions {
        friction: Some(friction),
        ..native()
    };
    let mut sim = Simulator::new(desc.clone(), opts).unwrap();
    let weight = desc.model.total_mass() * 9.81;
    sim.set_pushes(vec![Push {
        link: desc.model.links()[0].name.clone(),
        start: 0.5,
        duration: 1.0,
        force: [force_over_weight * weight, 0.0, 0.0],
    }])
    .unwrap();
    let mut ctrl = PdHoldController::stand(desc);
    let mut cmd = vec![0.0; desc.model.n_joints()];
    let mut x0 = 0.0;
    for k in 0..1500 {
        if k == 500 {
            x0 = sim.state().foot_pos[0].x;
        }
        let s = sim.state().clone();
        ctrl.act(&s, &mut cmd).unwrap();
        sim.step(&cmd).unwrap();
    }
    sim.state().foot_pos[0].x - x0
}

#[test]
fn feet_stick_inside_the_friction_cone_and_slide_outside_it() {
    let desc = robot("go2");
    let stick = slide_under(&desc, 0.2, 0.1);
    // The foot frame is the sphere centre: it rolls a little as the legs lean into the push.
    assert!(
        stick.abs() < 5e-3,
        "slid {stick} m at half the friction limit"
    );
    let slide = slide_under(&desc, 0.2, 0.35);
    // Net acceleration (0.35 - 0.2) g for one second: about 0.7 m.
    assert!(slide > 0.3, "slid only {slide} m past the friction limit");
}

#[test]
fn reruns_are_bit_identical() {
    let desc = robot("go2");
    let run = || {
        let mut sim = Simulator::new(desc.clone(), native()).unwrap();
        let mut q = desc.nominal_q();
        q[2] += 0.05;
        sim.set_state(&q, &DVector::zeros(desc.model.nv())).unwrap();
        let mut ctrl = PdHoldController::stand(&desc);
        let mut cmd = vec![0.0; desc.model.n_joints()];
        for _ in 0..500 {
            let s = sim.state().clone();
            ctrl.act(&s, &mut cmd).unwrap();
            sim.step(&cmd).unwrap();
        }
        sim.state().clone()
    };
    assert_eq!(run(), run());
}

#[test]
fn the_go2_expert_trots_and_jumps_on_it() {
    let desc = robot("go2");
    let cfg = ExpertConfig::for_robot(&desc).unwrap();
    for (gait, vx) in [(Gait::trot(), 0.3), (Gait::jump(), 0.2)] {
        let ep = ExpertEpisode {
            gait: gait.clone(),
            cmd: VelocityCommand {
                vx,
                vy: 0.0,
                yaw_rate: 0.0,
            },
            seconds: 3.0,
            switches: Vec::new(),
            pushes: Vec::new(),
        };
        let r = run_expert_episode(&desc, &cfg, &native(), &ep).unwrap();
        assert!(r.survived, "{r:?}");
        assert!((r.mean_velocity[0] - vx).abs() < 0.1, "{r:?}");
    }
}

#[test]
fn the_bolt_expert_walks_and_runs_on_it() {
    let desc = robot("bolt");
    for (gait, vx) in [(BipedGait::Walk, 0.3), (BipedGait::Run, 0.3)] {
        let mut sim = Simulator::new(desc.clone(), native()).unwrap();
        sim.set_state(&desc.nominal_q(), &DVector::zeros(desc.model.nv()))
            .unwrap();
        let sched = vec![GaitCommand {
            t: 0.0,
            gait,
            vx,
            vy: 0.0,
        }];
        let mut ex = BipedDcmExpert::new(&desc, BipedExpertOptions::default(), sched).unwrap();
        let opts = EpisodeOptions {
            seconds: 5.0,
            control_dt: desc.control_dt,
            limits: TerminationLimits::from_description(&desc),
            ..EpisodeOptions::default()
        };
        let out = run_episode(&mut sim, &mut ex, &opts).unwrap();
        assert!(
            out.survived(),
            "{gait:?} fell at {} s: {:?}",
            out.survived_s,
            out.termination
        );
        assert!(
            (out.mean_velocity[0] - vx).abs() < 0.15,
            "{gait:?} mean vx {}",
            out.mean_velocity[0]
        );
    }
}
