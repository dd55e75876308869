//! `robots/<name>/robot.toml` + its URDF -> a checked [`RobotDescription`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{DVector, Quaternion, UnitQuaternion};
use serde::Deserialize;

use super::error::RobotError;
use super::model::{BaseKind, CollisionGeometry, FrameId, RobotModel};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotToml {
    name: String,
    urdf: String,
    base: BaseToml,
    joints: Vec<String>,
    feet: FeetToml,
    nominal: NominalToml,
    gains: GainsToml,
    policy_gains: GainsToml,
    contact: ContactToml,
    termination: TerminationThresholds,
    timing: TimingToml,
    #[serde(default)]
    observation: StateLayout,
}

/// Which robot-state features a policy observes (robot.toml `observation`, default `generic`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StateLayout {
    /// Gravity in base, joint angles, base twist in base, joint rates, feet in base
    /// (Go2: 45, Bolt: 27).
    #[default]
    Generic,
    /// reactive_planners_ccbc's Bolt state (31): base height, base quaternion, joint angles,
    /// base twist in base, joint rates, feet − base in world axes, planned contact per foot.
    BoltUpstream,
    /// [`StateLayout::BoltUpstream`] made yaw-invariant (31): base height, the base's tilt
    /// (orientation relative to its heading frame), joint angles, base twist in base, joint
    /// rates, feet − base in the heading frame, planned contact per foot.
    BoltHeading,
}

impl StateLayout {
    /// The name as written in robot.toml and train.json.
    pub fn name(&self) -> &'static str {
        match self {
            StateLayout::Generic => "generic",
            StateLayout::BoltUpstream => "bolt_upstream",
            StateLayout::BoltHeading => "bolt_heading",
        }
    }

    /// Parses a name written by [`StateLayout::name`].
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "generic" => Some(StateLayout::Generic),
            "bolt_upstream" => Some(StateLayout::BoltUpstream),
            "bolt_heading" => Some(StateLayout::BoltHeading),
            _ => None,
        }
    }

    /// Every layout's name, for error messages.
    pub const NAMES: [&'static str; 3] = ["generic", "bolt_upstream", "bolt_heading"];

    /// Whether the layout carries the planned contact flags and feet in world-like axes
    /// (the reactive_planners_ccbc family).
    pub fn is_bolt(&self) -> bool {
        matches!(self, StateLayout::BoltUpstream | StateLayout::BoltHeading)
    }

    /// Whether this is the default layout (kept out of serialized sidecars, so generic
    /// datasets are written exactly as before the layouts existed).
    pub fn is_generic(&self) -> bool {
        *self == StateLayout::Generic
    }
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum BaseToml {
    Floating,
    Fixed,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FeetToml {
    frames: Vec<String>,
    radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NominalToml {
    base_height: f64,
    joints: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GainsToml {
    kp: Vec<f64>,
    kd: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactToml {
    friction: f64,
    restitution: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TimingToml {
    sim_dt: f64,
    control_dt: f64,
}

/// Episode termination thresholds (paper: base height outside (0.1, 1.0) m, |pitch| >= 30 deg,
/// |roll| >= 45 deg).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationThresholds {
    /// Fail when the base height drops to or below this (m).
    pub base_height_min: f64,
    /// Fail when the base height reaches or exceeds this (m).
    pub base_height_max: f64,
    /// Fail when |pitch| reaches this (deg).
    pub max_pitch_deg: f64,
    /// Fail when |roll| reaches this (deg).
    pub max_roll_deg: f64,
}

impl TerminationThresholds {
    /// Why a floating-base configuration `q` ends an episode, or `None` if it does not.
    /// Roll and pitch are the Z-Y-X Euler angles of the base orientation.
    pub fn violation(&self, q: &DVector<f64>) -> Option<String> {
        if q.len() < 7 {
            return None;
        }
        let z = q[2];
        if !q.iter().all(|x| x.is_finite()) {
            return Some("non-finite state".to_string());
        }
        if z <= self.base_height_min {
            return Some(format!(
                "base height {z:.3} m <= {} m",
                self.base_height_min
            ));
        }
        if z >= self.base_height_max {
            return Some(format!(
                "base height {z:.3} m >= {} m",
                self.base_height_max
            ));
        }
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
        let (roll, pitch, _yaw) = rot.euler_angles();
        let (roll, pitch) = (roll.to_degrees(), pitch.to_degrees());
        if pitch.abs() >= self.max_pitch_deg {
            return Some(format!(
                "|pitch| {:.1} deg >= {} deg",
                pitch.abs(),
                self.max_pitch_deg
            ));
        }
        if roll.abs() >= self.max_roll_deg {
            return Some(format!(
                "|roll| {:.1} deg >= {} deg",
                roll.abs(),
                self.max_roll_deg
            ));
        }
        None
    }
}

/// A robot as the rest of gaitlab sees it: model, feet, nominal pose, gains, limits, contact,
/// termination and rates, read from `robots/<name>/robot.toml`.
#[derive(Debug, Clone)]
pub struct RobotDescription {
    /// Robot name (robot.toml `name`).
    pub name: String,
    /// Directory the description was loaded from.
    pub dir: PathBuf,
    /// The URDF file.
    pub urdf_path: PathBuf,
    /// The kinematic/dynamic model (shared, immutable).
    pub model: Arc<RobotModel>,
    /// Foot frame names in robot.toml order.
    pub feet: Vec<String>,
    /// Foot frames in robot.toml order.
    pub foot_frames: Vec<FrameId>,
    /// Radius of the foot spheres centred on the foot frames (m).
    pub foot_radius: f64,
    /// Nominal configuration q0 (Pinocchio layout; floating: base at (0, 0, base_height)).
    pub q0: DVector<f64>,
    /// Nominal base height (m).
    pub base_height: f64,
    /// Nominal joint angles in model order.
    pub nominal_joints: Vec<f64>,
    /// Default joint PD stiffness per joint.
    pub kp: Vec<f64>,
    /// Default joint PD damping per joint.
    pub kd: Vec<f64>,
    /// Upstream policy PD set-point stiffness per joint.
    pub policy_kp: Vec<f64>,
    /// Upstream policy PD set-point damping per joint.
    pub policy_kd: Vec<f64>,
    /// Torque limits per joint (URDF effort).
    pub torque_limits: Vec<f64>,
    /// Foot-ground friction coefficient.
    pub friction: f64,
    /// Foot-ground restitution.
    pub restitution: f64,
    /// Termination thresholds.
    pub termination: TerminationThresholds,
    /// Simulation step (s).
    pub sim_dt: f64,
    /// Control period (s), a whole multiple of `sim_dt`.
    pub control_dt: f64,
    /// The policy's state features (robot.toml `observation`).
    pub observation: StateLayout,
}

impl RobotDescription {
    /// Loads `dir/robot.toml` and the URDF it names, with the base kind it declares.
    pub fn load(dir: &Path) -> Result<Self, RobotError> {
        Self::load_impl(dir, None)
    }

    /// Every file [`RobotDescription::load`] reads (robot.toml and the URDF it names): what a
    /// stage that loads the robot keys on, so the list cannot drift from the loader.
    pub fn input_files(&self) -> Vec<PathBuf> {
        vec![self.dir.join("robot.toml"), self.urdf_path.clone()]
    }

    /// Loads like [`RobotDescription::load`] but with the given base kind (e.g. a fixed-base Bolt
    /// for joint tracking tests); q0 then holds only the joints.
    pub fn load_with_base(dir: &Path, base: BaseKind) -> Result<Self, RobotError> {
        Self::load_impl(dir, Some(base))
    }

    fn load_impl(dir: &Path, base_override: Option<BaseKind>) -> Result<Self, RobotError> {
        let path = dir.join("robot.toml");
        let text = std::fs::read_to_string(&path).map_err(|source| RobotError::Io {
            path: path.clone(),
            source,
        })?;
        let raw: RobotToml = toml::from_str(&text).map_err(|e| RobotError::Toml {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let bad = |key: &str, message: String| RobotError::Description {
            path: path.clone(),
            key: key.to_string(),
            message,
        };
        let base = base_override.unwrap_or(match raw.base {
            BaseToml::Floating => BaseKind::Floating,
            BaseToml::Fixed => BaseKind::Fixed,
        });
        let urdf_path = dir.join(&raw.urdf);
        let model = RobotModel::from_urdf_file(&urdf_path, base)?;
        if raw.joints != model.joint_names() {
            return Err(bad(
                "joints",
                format!(
                    "expected the URDF's joint order {:?}, got {:?}",
                    model.joint_names(),
                    raw.joints
                ),
            ));
        }
        let n = model.n_joints();
        let mut foot_frames = Vec::new();
        for (k, name) in raw.feet.frames.iter().enumerate() {
            let id = model.frame_id(name).ok_or_else(|| {
                bad(
                    &format!("feet.frames[{k}]"),
                    format!("no URDF link named '{name}'"),
                )
            })?;
            foot_frames.push(id);
        }
        if raw.feet.frames.is_empty() {
            return Err(bad(
                "feet.frames",
                "expected at least one foot frame, got none".into(),
            ));
        }
        positive(&bad, "feet.radius", raw.feet.radius)?;
        // The sphere the simulator collides with must be the one the rest of gaitlab assumes.
        for (name, &id) in raw.feet.frames.iter().zip(&foot_frames) {
            let frame = model.frame(id);
            for shape in model.links()[frame.body]
                .collisions
                .iter()
                .filter(|c| &c.link == name)
            {
                if let CollisionGeometry::Sphere { radius } = shape.geometry {
                    if (radius - raw.feet.radius).abs() > 1e-12 {
                        return Err(bad(
                            "feet.radius",
                            format!("the URDF foot sphere of '{name}' has radius {radius}, robot.toml says {}", raw.feet.radius),
                        ));
                    }
                }
            }
        }
        for (key, values) in [
            ("nominal.joints", &raw.nominal.joints),
            ("gains.kp", &raw.gains.kp),
            ("gains.kd", &raw.gains.kd),
            ("policy_gains.kp", &raw.policy_gains.kp),
            ("policy_gains.kd", &raw.policy_gains.kd),
        ] {
            if values.len() != n {
                return Err(bad(
                    key,
                    format!("expected {n} values (one per joint), got {}", values.len()),
                ));
            }
            if let Some(x) = values.iter().find(|x| !x.is_finite()) {
                return Err(bad(key, format!("expected finite values, got {x}")));
            }
        }
        for (key, values) in [
            ("gains.kp", &raw.gains.kp),
            ("gains.kd", &raw.gains.kd),
            ("policy_gains.kp", &raw.policy_gains.kp),
            ("policy_gains.kd", &raw.policy_gains.kd),
        ] {
            if let Some(x) = values.iter().find(|x| **x < 0.0) {
                return Err(bad(key, format!("expected gains >= 0, got {x}")));
            }
        }
        positive(&bad, "nominal.base_height", raw.nominal.base_height)?;
        if !(raw.contact.friction.is_finite() && raw.contact.friction >= 0.0) {
            return Err(bad(
                "contact.friction",
                format!("expected a finite value >= 0, got {}", raw.contact.friction),
            ));
        }
        if !(0.0..=1.0).contains(&raw.contact.restitution) {
            return Err(bad(
                "contact.restitution",
                format!(
                    "expected a value in [0, 1], got {}",
                    raw.contact.restitution
                ),
            ));
        }
        let t = raw.termination;
        if t.base_height_min.partial_cmp(&t.base_height_max) != Some(std::cmp::Ordering::Less) {
            return Err(bad(
                "termination.base_height_min",
                format!(
                    "expected base_height_min < base_height_max, got {} and {}",
                    t.base_height_min, t.base_height_max
                ),
            ));
        }
        positive(&bad, "termination.max_pitch_deg", t.max_pitch_deg)?;
        positive(&bad, "termination.max_roll_deg", t.max_roll_deg)?;
        positive(&bad, "timing.sim_dt", raw.timing.sim_dt)?;
        positive(&bad, "timing.control_dt", raw.timing.control_dt)?;
        let ratio = raw.timing.control_dt / raw.timing.sim_dt;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-9 {
            return Err(bad(
                "timing.control_dt",
                format!(
                    "expected a whole multiple of sim_dt = {}, got {}",
                    raw.timing.sim_dt, raw.timing.control_dt
                ),
            ));
        }
        let mut q0 = model.neutral();
        let qo = model.joint_q_offset();
        if base == BaseKind::Floating {
            q0[2] = raw.nominal.base_height;
        }
        for (j, &x) in raw.nominal.joints.iter().enumerate() {
            q0[qo + j] = x;
        }
        let torque_limits = model.joint_limits().iter().map(|l| l.effort).collect();
        Ok(Self {
            name: raw.name,
            dir: dir.to_path_buf(),
            urdf_path,
            model: Arc::new(model),
            feet: raw.feet.frames,
            foot_frames,
            foot_radius: raw.feet.radius,
            q0,
            base_height: raw.nominal.base_height,
            nominal_joints: raw.nominal.joints,
            kp: raw.gains.kp,
            kd: raw.gains.kd,
            policy_kp: raw.policy_gains.kp,
            policy_kd: raw.policy_gains.kd,
            torque_limits,
            friction: raw.contact.friction,
            restitution: raw.contact.restitution,
            termination: t,
            sim_dt: raw.timing.sim_dt,
            control_dt: raw.timing.control_dt,
            observation: raw.observation,
        })
    }

    /// Name of the base (first) link, where pushes are applied; empty for a model without links.
    pub fn base_link(&self) -> String {
        self.model
            .links()
            .first()
            .map(|l| l.name.clone())
            .unwrap_or_default()
    }

    /// The nominal configuration q0 (a copy).
    pub fn nominal_q(&self) -> DVector<f64> {
        self.q0.clone()
    }

    /// Number of simulation steps per control step.
    pub fn sim_steps_per_control(&self) -> usize {
        (self.control_dt / self.sim_dt).round() as usize
    }
}

fn positive(
    bad: &dyn Fn(&str, String) -> RobotError,
    key: &str,
    value: f64,
) -> Result<(), RobotError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("expected a finite value > 0, got {value}"),
        ))
    }
}
