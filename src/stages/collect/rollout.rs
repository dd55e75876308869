//! One rollout of Algorithm 1: the nominal expert rollout over its segments, then expert
//! rollouts restarted from contact-consistent perturbations of states along it. A rollout that
//! fails is discarded (counted with its reason).

use std::collections::BTreeMap;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::schema::{ExpertSection, RolloutSection, SimSection};
use crate::dataset::{DatasetSchema, DatasetWriter};
use crate::expert::{build_expert, ExpertSnapshot};
use crate::robot::{ContactPerturbation, GroupValues, PerturbationOptions, RobotDescription};
use crate::sim::{run_episode, EpisodeOptions, Push, Simulator};
use crate::stages::sim_options::sim_options;

use super::action_noise::TorqueNoise;
use super::recorder::Recorder;
use super::segments::{sample_segments, segment_at, total_duration, Segment};

/// Everything a rollout needs that is shared by all rollouts of the stage.
pub struct RolloutContext {
    /// The robot.
    pub desc: Arc<RobotDescription>,
    /// `[expert]`.
    pub expert: ExpertSection,
    /// `[rollout]`.
    pub rollout: RolloutSection,
    /// `[sim]`.
    pub sim: SimSection,
    /// Dataset layout.
    pub schema: Arc<DatasetSchema>,
    /// Contact switches stored per foot.
    pub contact_horizon: usize,
}

/// What one rollout (nominal + its perturbed restarts) produced.
pub struct RolloutResult {
    /// Rows of every kept rollout, nominal first.
    pub writer: DatasetWriter,
    /// Kept rollouts (nominal and perturbed).
    pub kept: usize,
    /// Discarded rollouts by termination reason.
    pub discarded: BTreeMap<String, usize>,
    /// The sampled segments.
    pub segments: Vec<Segment>,
}

/// Perturbed restarts per nominal rollout are numbered after it: id = index * STRIDE + j.
pub const ROLLOUT_ID_STRIDE: u32 = 1000;

/// Runs nominal rollout `index` with seed `seed`, then its perturbed restarts.
pub fn run_rollout(ctx: &RolloutContext, index: u32, seed: u64) -> Result<RolloutResult, String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let segments = sample_segments(&ctx.rollout, &mut rng);
    let duration = total_duration(&segments);
    let mut result = RolloutResult {
        writer: DatasetWriter::new(ctx.schema.clone()),
        kept: 0,
        discarded: BTreeMap::new(),
        segments: segments.clone(),
    };
    let base_id = index * ROLLOUT_ID_STRIDE;

    // Nominal rollout from the nominal pose.
    let q0 = ctx.desc.nominal_q();
    let v0 = nalgebra::DVector::zeros(ctx.desc.model.nv());
    let start = Start {
        t0: 0.0,
        q: &q0,
        v: &v0,
        expert: None,
    };
    let nominal = run_one(
        ctx,
        &segments,
        base_id,
        false,
        start,
        duration,
        Some(ctx.rollout.perturb_every_s),
        None,
        &mut rng,
    )?;
    let snapshots = match nominal {
        Outcome::Kept(writer, snapshots) => {
            result.writer.merge(*writer).map_err(|e| e.to_string())?;
            result.kept += 1;
            snapshots
        }
        Outcome::Failed(reason) => {
            *result.discarded.entry(reason).or_default() += 1;
            return Ok(result);
        }
    };

    // Perturbed restarts; a restart too close to the end would add almost nothing.
    let sigma = &ctx.rollout.sigma;
    let options = PerturbationOptions {
        sigma: GroupValues {
            base_position: sigma.base_pos,
            base_orientation: sigma.base_ori,
            joint_position: sigma.joint_pos,
            base_linear_velocity: sigma.base_lin_vel,
            base_angular_velocity: sigma.base_ang_vel,
            joint_velocity: sigma.joint_vel,
        },
        ..PerturbationOptions::default()
    };
    let mut sampler = ContactPerturbation::new(&ctx.desc, options);
    let mut j = 1u32;
    for snap in snapshots.iter().filter(|s| duration - s.t > 0.2) {
        for _ in 0..ctx.rollout.perturbations_per_state {
            let p = match sampler.sample(&snap.q, &snap.v, &snap.contact, &mut rng) {
                Ok(p) => p,
                Err(e) => {
                    *result
                        .discarded
                        .entry(format!("perturbation: {e}"))
                        .or_default() += 1;
                    continue;
                }
            };
            let id = base_id + j;
            j += 1;
            let start = Start {
                t0: snap.t,
                q: &p.q,
                v: &p.v,
                expert: Some(&snap.expert),
            };
            // The restart continues the nominal expert's command ramp: restarting it from rest
            // would brake a robot already moving at the command while the recorded velocity
            // goal says "keep going".
            match run_one(
                ctx,
                &segments,
                id,
                true,
                start,
                duration,
                None,
                snap.followed,
                &mut rng,
            )? {
                Outcome::Kept(writer, _) => {
                    result.writer.merge(*writer).map_err(|e| e.to_string())?;
                    result.kept += 1;
                }
                Outcome::Failed(reason) => *result.discarded.entry(reason).or_default() += 1,
            }
        }
    }
    Ok(result)
}

/// Where a rollout starts: time, state and the expert's handed-over internal state (none for
/// the nominal rollout).
#[derive(Clone, Copy)]
struct Start<'a> {
    t0: f64,
    q: &'a nalgebra::DVector<f64>,
    v: &'a nalgebra::DVector<f64>,
    expert: Option<&'a ExpertSnapshot>,
}

enum Outcome {
    Kept(Box<DatasetWriter>, Vec<super::recorder::Snapshot>),
    Failed(String),
}

#[allow(clippy::too_many_arguments)]
fn run_one(
    ctx: &RolloutContext,
    segments: &[Segment],
    id: u32,
    perturbed: bool,
    start: Start<'_>,
    t_end: f64,
    snapshot_every: Option<f64>,
    resume: Option<[f64; 3]>,
    rng: &mut ChaCha8Rng,
) -> Result<Outcome, String> {
    let desc = &ctx.desc;
    let t0 = start.t0;
    let seg = &segments[segment_at(segments, t0)];
    let mut expert = build_expert(
        desc,
        &ctx.expert,
        &seg.gait,
        [seg.vx, seg.vy, 0.0],
        ctx.contact_horizon,
    )
    .map_err(|e| e.to_string())?;
    if let Some(s) = start.expert {
        expert.restore(s)?;
    }
    let mut sim = Simulator::new(desc.clone(), sim_options(&ctx.sim)).map_err(|e| e.to_string())?;
    sim.set_state(start.q, start.v).map_err(|e| e.to_string())?;
    sim.set_time(t0);
    sim.set_pushes(sample_pushes(&ctx.rollout, desc, t0, t_end, rng))
        .map_err(|e| e.to_string())?;
    let mut recorder = Recorder::new(
        expert,
        segments,
        ctx.schema.clone(),
        desc.torque_limits.clone(),
        id,
        perturbed,
        ctx.rollout.sample_every_ticks as usize,
        ctx.contact_horizon,
        snapshot_every,
    )
    .resuming(resume)
    .with_noise(if ctx.rollout.action_noise.torque_fraction > 0.0 {
        TorqueNoise::new(
            &ctx.rollout.action_noise,
            &desc.torque_limits,
            desc.control_dt,
            rng.gen(),
        )
    } else {
        None
    });
    let opts = EpisodeOptions::for_robot(desc, t_end - t0);
    let out = run_episode(&mut sim, &mut recorder, &opts).map_err(|e| e.to_string())?;
    if let Some(e) = recorder.error.take() {
        return Err(e);
    }
    Ok(match out.termination {
        None => Outcome::Kept(Box::new(recorder.writer), recorder.snapshots),
        Some(r) => Outcome::Failed(match out.message {
            Some(m) => format!("{r}: {m}"),
            None => r.to_string(),
        }),
    })
}

/// The rollout's random pushes on the base.
fn sample_pushes(
    rollout: &RolloutSection,
    desc: &RobotDescription,
    t0: f64,
    t_end: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Push> {
    crate::eval::grid::push_schedule(&rollout.pushes, &desc.base_link(), t0, t_end, rng)
}
