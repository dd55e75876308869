//! Robot descriptions and rigid-body kinematics and dynamics (our own model, in f64).
//!
//! Conventions are Pinocchio's exactly (see CONTRACTS.md): floating-base q = [x y z qx qy qz qw,
//! joints], v = [v_lin_local, omega_local, qdot]; frame Jacobians and J̇v are LOCAL_WORLD_ALIGNED,
//! rows [linear; angular]; gravity 9.81 m/s^2 along -z. Fixed joints are merged into their parent
//! body; every URDF link stays addressable as a frame.
//!
//! Public API:
//! - [`RobotModel`] (immutable, Send + Sync): `from_urdf_file(path, BaseKind)`, `from_urdf_str`,
//!   `nq`, `nv`, `n_joints`, `joint_q_offset`, `joint_v_offset`, `joint_names`, `joint_limits`,
//!   `frame_id(name) -> Option<FrameId>`, `frames`, `frame_names`, `frame`, `links() -> &[Link]`,
//!   `body_index`, `total_mass`, `gravity`, `neutral`, `new_data`, `name`, `base_kind`.
//! - [`RobotData`] workspace: `frame_placement(FrameId) -> Isometry3`, `frame_position`,
//!   `body_placement(i)`, `body_placements()`, `body_velocity(i)`, `mass_matrix()`, `tau()`.
//! - kinematics: [`forward_kinematics`], [`forward_kinematics_velocity`],
//!   [`forward_kinematics_acceleration`], [`frame_velocity`], [`frame_classical_acceleration`],
//!   [`frame_jacobian`] (FK + Jacobian, kept in data), [`frame_jacobian_into`] (after FK, no
//!   allocation), [`frame_jdot_v`].
//! - dynamics: [`crba`], [`rnea`], [`nonlinear_effects`], [`gravity_torques`], [`forward_dynamics`].
//! - configuration: [`integrate`], [`integrate_into`], [`difference`], [`normalize_configuration`].
//! - com: [`center_of_mass`], [`com_from_placements`], [`center_of_mass_velocity`],
//!   [`center_of_mass_jacobian`], [`center_of_mass_jacobian_into`].
//! - description: [`RobotDescription::load`] (robots/<name>/robot.toml), `load_with_base`,
//!   `nominal_q`, `sim_steps_per_control`, [`TerminationThresholds::violation`].
//! - perturbation: [`ContactPerturbation`] (`new(desc, PerturbationOptions)`, `sample(q, v,
//!   contact, rng)`, `draw`, `project`, `constraint_matrix`, `constraint_row_space`,
//!   `project_with`, `lowest_foot_clearance`), [`GroupValues`], [`VelocityRows`].
//! - inspect: [`inspect`] (JSON at q), [`configuration_from_values`] (full q or joints only).

mod com;
mod configuration;
mod data;
mod description;
mod dynamics;
mod error;
mod inspect;
mod kinematics;
mod model;
mod perturbation;
pub mod urdf;

pub use com::{
    center_of_mass, center_of_mass_jacobian, center_of_mass_jacobian_into, center_of_mass_velocity,
    com_from_placements,
};
pub use configuration::{difference, integrate, integrate_into, normalize_configuration};
pub use data::RobotData;
pub use description::{RobotDescription, StateLayout, TerminationThresholds};
pub use dynamics::{crba, forward_dynamics, gravity_torques, nonlinear_effects, rnea};
pub(crate) use dynamics::{crba_at_current_kinematics, nonlinear_effects_at_current_kinematics};
pub use error::RobotError;
pub use inspect::{configuration_from_values, inspect};
pub use kinematics::{
    forward_kinematics, forward_kinematics_acceleration, forward_kinematics_velocity,
    frame_classical_acceleration, frame_jacobian, frame_jacobian_into, frame_jdot_v,
    frame_velocity,
};
pub use model::{
    BaseKind, BodyJoint, CollisionGeometry, CollisionShape, Frame, FrameId, JointLimits, JointType,
    Link, RobotModel, GRAVITY,
};
pub use perturbation::{
    ContactPerturbation, GroupValues, PerturbationError, PerturbationOptions, Perturbed,
    VelocityRows,
};
