//! The dataset's column layout: names, types, units, frames, roles and policy scaling.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::DatasetError;
use crate::goal::{block_width, write_blocks, Feature, FeatureScaling, GoalBlock, GoalInputs};
use crate::policy::ActionKind;
use crate::robot::StateLayout;

/// Storage type of a column in the parquet file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColumnDtype {
    /// Unsigned 32-bit integer.
    U32,
    /// 64-bit float.
    F64,
    /// Boolean.
    Bool,
    /// UTF-8 string.
    Str,
}

impl ColumnDtype {
    /// The polars/arrow type name this maps to.
    pub fn polars_name(&self) -> &'static str {
        match self {
            ColumnDtype::U32 => "u32",
            ColumnDtype::F64 => "f64",
            ColumnDtype::Bool => "bool",
            ColumnDtype::Str => "str",
        }
    }
}

/// What a column is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColumnRole {
    /// Identifies the sample (rollout, segment, time, gait, perturbed).
    Id,
    /// Measured robot state.
    State,
    /// The expert's command.
    Action,
    /// A goal feature computed from the expert's plan.
    Goal,
}

/// The frame a vector column is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColumnFrame {
    /// Not a geometric quantity (ids, flags, times, one-hots).
    None,
    /// World axes.
    World,
    /// The base body frame.
    Base,
    /// World axes turned by the base yaw (the heading frame; roll and pitch left out).
    Heading,
    /// Joint space (one value per actuated joint).
    Joint,
}

/// One column of the dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnSpec {
    /// Column name in the parquet file.
    pub name: String,
    /// Storage type.
    pub dtype: ColumnDtype,
    /// SI unit (`1` for dimensionless, `-` for labels and flags).
    pub unit: String,
    /// Frame of the quantity.
    pub frame: ColumnFrame,
    /// Role of the column.
    pub role: ColumnRole,
    /// Whether a policy z-scores it or takes it raw.
    pub scaling: FeatureScaling,
}

/// The fixed PD gain set used to express torques as position targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PdGains {
    /// Proportional gains per joint, N·m/rad (> 0).
    pub kp: Vec<f64>,
    /// Damping gains per joint, N·m·s/rad (>= 0).
    pub kd: Vec<f64>,
}

impl PdGains {
    /// PD target reproducing `tau` at (q, q̇): τ = kp (q_d − q) − kd q̇  ⇒  q_d = q + (τ + kd q̇)/kp.
    pub fn pd_target(&self, joint: usize, q: f64, dq: f64, tau: f64) -> f64 {
        q + (tau + self.kd[joint] * dq) / self.kp[joint]
    }
}

/// Everything the column list is derived from; stored in the sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SchemaSpec {
    /// Robot name (e.g. `go2`).
    pub robot: String,
    /// Actuated joint names in model order.
    pub joints: Vec<String>,
    /// Foot labels in the description's foot order (see [`foot_labels`]).
    pub feet: Vec<String>,
    /// Gait names; a row's gait is one of these.
    pub gaits: Vec<String>,
    /// Goal blocks stored (the contact block with the collected horizon K).
    pub goal_blocks: Vec<GoalBlock>,
    /// Gains of the `qpd_*` columns.
    pub gains: PdGains,
    /// The policy's state features; a non-generic layout adds the columns it needs
    /// (absent from the sidecar when generic, so generic datasets are unchanged).
    #[serde(default, skip_serializing_if = "StateLayout::is_generic")]
    pub state_layout: StateLayout,
}

/// The ordered column list of a dataset.
#[derive(Debug, Clone)]
pub struct DatasetSchema {
    spec: SchemaSpec,
    columns: Vec<ColumnSpec>,
    index: HashMap<String, usize>,
}

impl PartialEq for DatasetSchema {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec && self.columns == other.columns
    }
}

/// Foot labels for column names: the foot frame names with a trailing `_foot` (any case) removed,
/// so Go2's `FL_foot` becomes `FL` and Bolt's `FL_FOOT` becomes `FL`.
pub fn foot_labels(frames: &[String]) -> Vec<String> {
    frames
        .iter()
        .map(|f| {
            let lower = f.to_ascii_lowercase();
            match lower.strip_suffix("_foot") {
                Some(stem) if !stem.is_empty() => f[..stem.len()].to_string(),
                _ => f.clone(),
            }
        })
        .collect()
}

const XYZ: [&str; 3] = ["x", "y", "z"];

struct Builder {
    columns: Vec<ColumnSpec>,
}

impl Builder {
    fn add(
        &mut self,
        name: String,
        dtype: ColumnDtype,
        unit: &str,
        frame: ColumnFrame,
        role: ColumnRole,
        scaling: FeatureScaling,
    ) {
        self.columns.push(ColumnSpec {
            name,
            dtype,
            unit: unit.to_string(),
            frame,
            role,
            scaling,
        });
    }

    fn state(&mut self, name: String, unit: &str, frame: ColumnFrame) {
        self.add(
            name,
            ColumnDtype::F64,
            unit,
            frame,
            ColumnRole::State,
            FeatureScaling::Normalised,
        );
    }
}

fn goal_unit(name: &str) -> (&'static str, ColumnFrame) {
    if name.starts_with("goal_next_touchdown_w_") {
        ("m", ColumnFrame::World)
    } else if name == "goal_next_touchdown_h_time" {
        ("s", ColumnFrame::None)
    } else if name.starts_with("goal_next_touchdown_h_") {
        ("m", ColumnFrame::Heading)
    } else if name.contains("_target_") {
        ("m", ColumnFrame::Base)
    } else if name.ends_with("_time") {
        ("s", ColumnFrame::None)
    } else if name == "goal_cmd_vx" || name == "goal_cmd_vy" {
        ("m/s", ColumnFrame::Base)
    } else if name == "goal_cmd_yaw_rate" {
        ("rad/s", ColumnFrame::Base)
    } else {
        ("1", ColumnFrame::None)
    }
}

fn check_names(field: &'static str, names: &[String]) -> Result<(), DatasetError> {
    for n in names {
        if n.is_empty() || n.chars().any(|c| c.is_whitespace() || c.is_control()) {
            return Err(DatasetError::InvalidSpec {
                field,
                detail: format!("name {n:?} is empty or has whitespace"),
            });
        }
    }
    Ok(())
}

impl DatasetSchema {
    /// Builds the column list; fails on inconsistent lengths, bad gains or duplicate names.
    pub fn new(spec: SchemaSpec) -> Result<Self, DatasetError> {
        check_names("joints", &spec.joints)?;
        check_names("feet", &spec.feet)?;
        check_names("gaits", &spec.gaits)?;
        if spec.gaits.is_empty() {
            return Err(DatasetError::InvalidSpec {
                field: "gaits",
                detail: "at least one gait is needed".into(),
            });
        }
        if spec.gaits.len() > u32::MAX as usize {
            return Err(DatasetError::InvalidSpec {
                field: "gaits",
                detail: "too many gaits".into(),
            });
        }
        let nj = spec.joints.len();
        for (field, g) in [("gains.kp", &spec.gains.kp), ("gains.kd", &spec.gains.kd)] {
            if g.len() != nj {
                return Err(DatasetError::InvalidSpec {
                    field,
                    detail: format!("{} gains for {nj} joints", g.len()),
                });
            }
        }
        for (j, (&kp, &kd)) in spec.gains.kp.iter().zip(&spec.gains.kd).enumerate() {
            if !(kp.is_finite() && kp > 0.0 && kd.is_finite() && kd >= 0.0) {
                return Err(DatasetError::InvalidSpec {
                    field: "gains",
                    detail: format!(
                        "joint {}: need kp > 0 and kd >= 0, got kp {kp}, kd {kd}",
                        spec.joints[j]
                    ),
                });
            }
        }
        if spec
            .goal_blocks
            .iter()
            .any(|b| matches!(b, GoalBlock::Contact { horizon: 0 }))
        {
            return Err(DatasetError::InvalidSpec {
                field: "goal_blocks",
                detail: "contact block with horizon 0".into(),
            });
        }

        use ColumnDtype as D;
        use ColumnFrame as F;
        use ColumnRole as R;
        use FeatureScaling as S;
        let mut b = Builder {
            columns: Vec::new(),
        };
        b.add("rollout".into(), D::U32, "-", F::None, R::Id, S::Raw);
        b.add("segment".into(), D::U32, "-", F::None, R::Id, S::Raw);
        b.add("t".into(), D::F64, "s", F::None, R::Id, S::Raw);
        b.add("gait".into(), D::Str, "-", F::None, R::Id, S::Raw);
        b.add("perturbed".into(), D::Bool, "-", F::None, R::Id, S::Raw);

        b.state("base_z".into(), "m", F::World);
        for a in ["x", "y", "z", "w"] {
            b.state(format!("base_quat_{a}"), "1", F::World);
        }
        for a in XYZ {
            b.state(format!("gravity_b_{a}"), "1", F::Base);
        }
        for a in XYZ {
            b.state(format!("base_lin_vel_b_{a}"), "m/s", F::Base);
        }
        for a in XYZ {
            b.state(format!("base_ang_vel_b_{a}"), "rad/s", F::Base);
        }
        for j in &spec.joints {
            b.state(format!("q_{j}"), "rad", F::Joint);
        }
        for j in &spec.joints {
            b.state(format!("dq_{j}"), "rad/s", F::Joint);
        }
        for f in &spec.feet {
            for a in XYZ {
                b.state(format!("foot_{f}_b_{a}"), "m", F::Base);
            }
        }
        if spec.state_layout == StateLayout::BoltHeading {
            for a in ["x", "y", "z", "w"] {
                b.state(format!("base_tilt_{a}"), "1", F::Heading);
            }
            for f in &spec.feet {
                for a in XYZ {
                    b.state(format!("foot_{f}_h_{a}"), "m", F::Heading);
                }
            }
        }
        if spec.state_layout == StateLayout::BoltUpstream {
            for f in &spec.feet {
                for a in XYZ {
                    b.state(format!("foot_{f}_w_{a}"), "m", F::World);
                }
            }
        }
        if spec.state_layout.is_bolt() {
            for f in &spec.feet {
                let n = format!("plan_contact_{f}");
                b.add(n, D::F64, "1", F::None, R::State, S::Raw);
            }
        }
        for f in &spec.feet {
            b.add(
                format!("contact_{f}"),
                D::Bool,
                "-",
                F::None,
                R::State,
                S::Raw,
            );
        }
        for j in &spec.joints {
            let n = format!("tau_{j}");
            b.add(n, D::F64, "N.m", F::Joint, R::Action, S::Normalised);
        }
        for j in &spec.joints {
            let n = format!("qpd_{j}");
            b.add(n, D::F64, "rad", F::Joint, R::Action, S::Normalised);
        }
        for block in &spec.goal_blocks {
            for feat in block.features(&spec.feet, &spec.gaits) {
                let (unit, frame) = goal_unit(&feat.name);
                b.add(feat.name, D::F64, unit, frame, R::Goal, feat.scaling);
            }
        }

        let mut index = HashMap::with_capacity(b.columns.len());
        for (i, c) in b.columns.iter().enumerate() {
            if index.insert(c.name.clone(), i).is_some() {
                return Err(DatasetError::DuplicateColumn {
                    column: c.name.clone(),
                });
            }
        }
        Ok(Self {
            spec,
            columns: b.columns,
            index,
        })
    }

    /// The description the columns were derived from.
    pub fn spec(&self) -> &SchemaSpec {
        &self.spec
    }

    /// All columns, in file order.
    pub fn columns(&self) -> &[ColumnSpec] {
        &self.columns
    }

    /// Column names, in file order.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&ColumnSpec> {
        self.index.get(name).map(|&i| &self.columns[i])
    }

    /// Position of the column called `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// Columns with a role, in file order.
    pub fn columns_with_role(&self, role: ColumnRole) -> Vec<&ColumnSpec> {
        self.columns.iter().filter(|c| c.role == role).collect()
    }

    /// Number of actuated joints.
    pub fn n_joints(&self) -> usize {
        self.spec.joints.len()
    }

    /// Number of feet.
    pub fn n_feet(&self) -> usize {
        self.spec.feet.len()
    }

    /// Gait names.
    pub fn gaits(&self) -> &[String] {
        &self.spec.gaits
    }

    /// Index of a gait name.
    pub fn gait_index(&self, name: &str) -> Option<usize> {
        self.spec.gaits.iter().position(|g| g == name)
    }

    /// The PD gains of the `qpd_*` columns.
    pub fn gains(&self) -> &PdGains {
        &self.spec.gains
    }

    /// Total width of the stored goal blocks (the length of [`super::RowValues::goals`]).
    pub fn goal_width(&self) -> usize {
        self.spec
            .goal_blocks
            .iter()
            .map(|b| block_width(b, self.n_feet(), self.spec.gaits.len()))
            .sum()
    }

    /// Writes the goal features of every stored block into `out` (length [`Self::goal_width`]),
    /// ready for [`super::RowValues::goals`].
    pub fn write_goals(
        &self,
        inputs: &GoalInputs<'_>,
        out: &mut [f64],
    ) -> Result<(), DatasetError> {
        let checks = [
            (
                "goal inputs: switches (feet)",
                self.n_feet(),
                inputs.switches.len(),
            ),
            (
                "goal inputs: n_gaits",
                self.spec.gaits.len(),
                inputs.n_gaits,
            ),
            ("goals", self.goal_width(), out.len()),
        ];
        for (field, expected, got) in checks {
            if expected != got {
                return Err(DatasetError::RowWidth {
                    field,
                    expected,
                    got,
                });
            }
        }
        write_blocks(&self.spec.goal_blocks, inputs, out, 0)?;
        Ok(())
    }

    /// The layout of the policy's state features.
    pub fn state_layout(&self) -> StateLayout {
        self.spec.state_layout
    }

    /// The policy's state input, by [`StateLayout`]:
    /// - generic: gravity in base (3), joint positions, base linear and angular velocity in
    ///   base plus joint velocities (v), feet positions in base — 45 for Go2, 27 for Bolt;
    /// - bolt_upstream (reactive_planners_ccbc's `shared_state`, 31 for Bolt): q[2:] (base
    ///   height, base quaternion xyzw, joint positions), v (base twist in base, joint
    ///   velocities), feet − base in world axes, planned contact per foot;
    /// - bolt_heading (31): bolt_upstream made yaw-invariant: the base tilt (orientation
    ///   relative to the heading frame) for the quaternion, feet − base in the heading frame.
    ///
    /// Everything is z-scored except the planned contact flags (raw).
    pub fn policy_state_features(&self) -> Vec<Feature> {
        let norm = |name: String| Feature {
            name,
            scaling: FeatureScaling::Normalised,
        };
        let raw = |name: String| Feature {
            name,
            scaling: FeatureScaling::Raw,
        };
        let mut out: Vec<Feature> = Vec::new();
        let joints = &self.spec.joints;
        let twist = |out: &mut Vec<Feature>| {
            out.extend(XYZ.iter().map(|a| norm(format!("base_lin_vel_b_{a}"))));
            out.extend(XYZ.iter().map(|a| norm(format!("base_ang_vel_b_{a}"))));
        };
        match self.spec.state_layout {
            StateLayout::Generic => {
                out.extend(XYZ.iter().map(|a| norm(format!("gravity_b_{a}"))));
                out.extend(joints.iter().map(|j| norm(format!("q_{j}"))));
                twist(&mut out);
                out.extend(joints.iter().map(|j| norm(format!("dq_{j}"))));
                for f in &self.spec.feet {
                    out.extend(XYZ.iter().map(|a| norm(format!("foot_{f}_b_{a}"))));
                }
            }
            StateLayout::BoltUpstream | StateLayout::BoltHeading => {
                let heading = self.spec.state_layout == StateLayout::BoltHeading;
                let (quat, feet) = if heading {
                    ("tilt", "h")
                } else {
                    ("quat", "w")
                };
                out.push(norm("base_z".to_string()));
                out.extend(
                    ["x", "y", "z", "w"]
                        .iter()
                        .map(|a| norm(format!("base_{quat}_{a}"))),
                );
                out.extend(joints.iter().map(|j| norm(format!("q_{j}"))));
                twist(&mut out);
                out.extend(joints.iter().map(|j| norm(format!("dq_{j}"))));
                for f in &self.spec.feet {
                    out.extend(XYZ.iter().map(|a| norm(format!("foot_{f}_{feet}_{a}"))));
                }
                out.extend(
                    self.spec
                        .feet
                        .iter()
                        .map(|f| raw(format!("plan_contact_{f}"))),
                );
            }
        }
        out
    }

    /// The goal features of `blocks`, checked to be stored here (a contact block of horizon
    /// k ≤ K reads the first k switches of the stored K).
    pub fn goal_features(&self, blocks: &[GoalBlock]) -> Result<Vec<Feature>, DatasetError> {
        let mut out = Vec::new();
        for block in blocks {
            for f in block.features(&self.spec.feet, &self.spec.gaits) {
                match self.column(&f.name) {
                    Some(c) if c.role == ColumnRole::Goal => out.push(f),
                    _ => {
                        return Err(DatasetError::GoalNotStored {
                            block: block.name(),
                            column: f.name,
                        })
                    }
                }
            }
        }
        Ok(out)
    }

    /// The action column names of one kind, in joint order.
    pub fn action_columns(&self, kind: ActionKind) -> Vec<String> {
        let prefix = match kind {
            ActionKind::Torque => "tau_",
            ActionKind::Pd => "qpd_",
        };
        self.spec
            .joints
            .iter()
            .map(|j| format!("{prefix}{j}"))
            .collect()
    }
}
