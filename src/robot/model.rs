//! The kinematic tree built from a URDF: bodies (fixed joints merged), frames, joints, inertias.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{DVector, Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::data::RobotData;
use super::error::RobotError;
use super::urdf::{parse_urdf, UrdfGeometry, UrdfJointType, UrdfLimit, UrdfRobot};

/// Standard gravity (m/s^2), acting along -z of the world.
pub const GRAVITY: f64 = 9.81;

/// How the root link attaches to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// Free-flyer root: q = [x y z qx qy qz qw, joints], v = [v_local, omega_local, qdot].
    Floating,
    /// Root welded to the world at the origin: q = joints, v = qdot.
    Fixed,
}

/// One-degree-of-freedom joint types of the tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about `axis`.
    Revolute,
    /// Translation along `axis`.
    Prismatic,
}

/// Joint limits from the URDF `<limit>` element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
}

/// The actuated joint that connects a body to its parent body.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyJoint {
    /// URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointType,
    /// Unit axis in the joint (= body) frame.
    pub axis: Vector3<f64>,
    /// Parent body frame -> joint frame at zero joint position (fixed joints above it folded in).
    pub origin: Isometry3<f64>,
    /// Position, effort and velocity limits.
    pub limits: JointLimits,
    /// Index of this joint among the actuated joints (model order).
    pub index: usize,
    /// Index of its coordinate in q.
    pub q_index: usize,
    /// Index of its velocity in v.
    pub v_index: usize,
}

/// A primitive collision geometry (cylinders and capsules are along the local z axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CollisionGeometry {
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Box.
    Box {
        /// Half edge lengths (m).
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length (m).
        half_length: f64,
    },
    /// Capsule along z; `half_length` is half the distance between the cap centres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half segment length (m).
        half_length: f64,
    },
}

/// A collision shape attached to a body.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// The URDF link the shape was declared on (differs from the body for merged links).
    pub link: String,
    /// Geometry.
    pub geometry: CollisionGeometry,
    /// Pose of the geometry in the body frame.
    pub pose: Isometry3<f64>,
}

/// A rigid body of the tree: a moving URDF link plus every link welded to it by fixed joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name of the URDF link that defines the body frame.
    pub name: String,
    /// Index of the parent body, `None` for the root.
    pub parent: Option<usize>,
    /// The joint to the parent, `None` for the root.
    pub joint: Option<BodyJoint>,
    /// Total mass of the body including merged links (kg).
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the COM, body axes.
    pub inertia: Matrix3<f64>,
    /// Collision shapes in the body frame (URDF meshes are not carried over).
    pub collisions: Vec<CollisionShape>,
    /// URDF links welded into this body by fixed joints (not including `name`).
    pub merged_links: Vec<String>,
}

/// Index of a frame in the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(pub usize);

/// A named frame (one per URDF link) fixed on a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// URDF link name.
    pub name: String,
    /// Body the frame is attached to.
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub placement: Isometry3<f64>,
}

/// Immutable robot model: share it across threads; per-episode state lives in [`RobotData`].
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub(crate) name: String,
    pub(crate) base: BaseKind,
    pub(crate) links: Vec<Link>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) frame_index: HashMap<String, usize>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) joint_limits: Vec<JointLimits>,
    /// Body owning each actuated joint, in model order.
    pub(crate) joint_body: Vec<usize>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) total_mass: f64,
    pub(crate) gravity: Vector3<f64>,
}

/// Accumulates inertias expressed about the body origin, so merging is a plain sum.
#[derive(Clone, Copy)]
struct InertiaSum {
    mass: f64,
    first_moment: Vector3<f64>,
    about_origin: Matrix3<f64>,
}

impl InertiaSum {
    fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            about_origin: Matrix3::zeros(),
        }
    }

    fn add(&mut self, mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) {
        self.mass += mass;
        self.first_moment += mass * com;
        self.about_origin +=
            inertia_com + mass * (com.norm_squared() * Matrix3::identity() - com * com.transpose());
    }

    fn finish(self) -> (f64, Vector3<f64>, Matrix3<f64>) {
        if self.mass <= f64::EPSILON {
            return (self.mass, Vector3::zeros(), self.about_origin);
        }
        let com = self.first_moment / self.mass;
        let inertia = self.about_origin
            - self.mass * (com.norm_squared() * Matrix3::identity() - com * com.transpose());
        (self.mass, com, 0.5 * (inertia + inertia.transpose()))
    }
}

/// Depth-first walk over the URDF tree, children in file order (Pinocchio's order for our URDFs).
struct TreeBuilder<'a> {
    urdf: &'a UrdfRobot,
    children: &'a [Vec<usize>],
    link_index: &'a HashMap<&'a str, usize>,
    model: RobotModel,
    sums: Vec<InertiaSum>,
    visited: usize,
}

impl TreeBuilder<'_> {
    /// Adds URDF link `li` to `body`, whose frame it has pose `in_body` in, then its subtree.
    fn visit(&mut self, li: usize, body: usize, in_body: Isometry3<f64>) {
        self.visited += 1;
        let link = &self.urdf.links[li];
        self.model
            .frame_index
            .insert(link.name.clone(), self.model.frames.len());
        self.model.frames.push(Frame {
            name: link.name.clone(),
            body,
            placement: in_body,
        });
        if let Some(inertial) = &link.inertial {
            let pose = in_body * inertial.origin;
            let r = pose.rotation.to_rotation_matrix();
            let inertia = r.matrix() * inertial.inertia * r.matrix().transpose();
            self.sums[body].add(inertial.mass, pose.translation.vector, inertia);
        }
        for c in &link.collisions {
            let geometry = match c.geometry {
                UrdfGeometry::Sphere { radius } => CollisionGeometry::Sphere { radius },
                UrdfGeometry::Box { size } => CollisionGeometry::Box {
                    half_extents: size / 2.0,
                },
                UrdfGeometry::Cylinder { radius, length } => CollisionGeometry::Cylinder {
                    radius,
                    half_length: length / 2.0,
                },
                UrdfGeometry::Capsule { radius, length } => CollisionGeometry::Capsule {
                    radius,
                    half_length: length / 2.0,
                },
                // Meshes are visual detail for gaitlab; collision uses primitives only.
                UrdfGeometry::Mesh { .. } => continue,
            };
            self.model.links[body].collisions.push(CollisionShape {
                link: link.name.clone(),
                geometry,
                pose: in_body * c.origin,
            });
        }
        for &j in &self.children[li] {
            let joint = &self.urdf.joints[j];
            let child = self.link_index[joint.child.as_str()];
            let origin = in_body * joint.origin;
            if joint.kind == UrdfJointType::Fixed {
                self.model.links[body]
                    .merged_links
                    .push(joint.child.clone());
                self.visit(child, body, origin);
                continue;
            }
            let limit = joint.limit.unwrap_or(UrdfLimit {
                lower: 0.0,
                upper: 0.0,
                effort: 0.0,
                velocity: 0.0,
            });
            let limits = JointLimits {
                lower: limit.lower,
                upper: limit.upper,
                effort: limit.effort,
                velocity: limit.velocity,
            };
            let kind = if joint.kind == UrdfJointType::Prismatic {
                JointType::Prismatic
            } else {
                JointType::Revolute
            };
            let new_body = self.model.links.len();
            let index = self.model.joint_names.len();
            self.model.links.push(Link {
                name: joint.child.clone(),
                parent: Some(body),
                joint: Some(BodyJoint {
                    name: joint.name.clone(),
                    kind,
                    axis: joint.axis,
                    origin,
                    limits,
                    index,
                    q_index: self.model.nq,
                    v_index: self.model.nv,
                }),
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                collisions: Vec::new(),
                merged_links: Vec::new(),
            });
            self.sums.push(InertiaSum::zero());
            self.model.joint_names.push(joint.name.clone());
            self.model.joint_limits.push(limits);
            self.model.joint_body.push(new_body);
            self.model.nq += 1;
            self.model.nv += 1;
            self.visit(child, new_body, Isometry3::identity());
        }
    }
}

impl RobotModel {
    /// Reads and builds a model from a URDF file.
    pub fn from_urdf_file(path: &Path, base: BaseKind) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let urdf = parse_urdf(&text, &path.display().to_string())?;
        Self::from_parsed(&urdf, base, &path.display().to_string())
    }

    /// Builds a model from URDF text.
    pub fn from_urdf_str(text: &str, base: BaseKind) -> Result<Self, RobotError> {
        let urdf = parse_urdf(text, "<string>")?;
        Self::from_parsed(&urdf, base, "<string>")
    }

    fn from_parsed(urdf: &UrdfRobot, base: BaseKind, origin: &str) -> Result<Self, RobotError> {
        let err = |element: &str, name: &str, message: String| RobotError::Urdf {
            origin: origin.to_string(),
            element: element.to_string(),
            name: name.to_string(),
            message,
        };
        let mut link_index = HashMap::new();
        for (i, link) in urdf.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(err("link", &link.name, "duplicate link name".into()));
            }
        }
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
        let mut has_parent = vec![false; urdf.links.len()];
        let mut joint_seen = HashMap::new();
        for (j, joint) in urdf.joints.iter().enumerate() {
            if joint_seen.insert(joint.name.as_str(), j).is_some() {
                return Err(err("joint", &joint.name, "duplicate joint name".into()));
            }
            if joint.kind == UrdfJointType::Continuous {
                return Err(err(
                    "joint",
                    &joint.name,
                    "continuous joints are not supported (Pinocchio gives them nq = 2); use revolute with limits".into(),
                ));
            }
            let parent = *link_index.get(joint.parent.as_str()).ok_or_else(|| {
                err(
                    "joint",
                    &joint.name,
                    format!("parent link '{}' does not exist", joint.parent),
                )
            })?;
            let child = *link_index.get(joint.child.as_str()).ok_or_else(|| {
                err(
                    "joint",
                    &joint.name,
                    format!("child link '{}' does not exist", joint.child),
                )
            })?;
            if has_parent[child] {
                return Err(err(
                    "joint",
                    &joint.name,
                    format!("link '{}' has two parent joints", joint.child),
                ));
            }
            has_parent[child] = true;
            children[parent].push(j);
        }
        let roots: Vec<usize> = (0..urdf.links.len()).filter(|&i| !has_parent[i]).collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&i| urdf.links[i].name.as_str()).collect();
            return Err(err(
                "robot",
                &urdf.name,
                format!("expected exactly one root link, found {names:?}"),
            ));
        }

        let mut model = RobotModel {
            name: urdf.name.clone(),
            base,
            links: Vec::new(),
            frames: Vec::new(),
            frame_index: HashMap::new(),
            joint_names: Vec::new(),
            joint_limits: Vec::new(),
            joint_body: Vec::new(),
            nq: if base == BaseKind::Floating { 7 } else { 0 },
            nv: if base == BaseKind::Floating { 6 } else { 0 },
            total_mass: 0.0,
            gravity: Vector3::new(0.0, 0.0, -GRAVITY),
        };
        let root = roots[0];
        model.links.push(Link {
            name: urdf.links[root].name.clone(),
            parent: None,
            joint: None,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            collisions: Vec::new(),
            merged_links: Vec::new(),
        });
        let mut builder = TreeBuilder {
            urdf,
            children: &children,
            link_index: &link_index,
            model,
            sums: vec![InertiaSum::zero()],
            visited: 0,
        };
        builder.visit(root, 0, Isometry3::identity());
        let TreeBuilder {
            mut model,
            sums,
            visited,
            ..
        } = builder;
        if visited != urdf.links.len() {
            return Err(err(
                "robot",
                &urdf.name,
                format!(
                    "{} links are not connected to the root (cycle or second tree)",
                    urdf.links.len() - visited
                ),
            ));
        }
        for (link, sum) in model.links.iter_mut().zip(sums) {
            let (mass, com, inertia) = sum.finish();
            link.mass = mass;
            link.com = com;
            link.inertia = inertia;
        }
        model.total_mass = model.links.iter().map(|l| l.mass).sum();
        Ok(model)
    }

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Floating or fixed base.
    pub fn base_kind(&self) -> BaseKind {
        self.base
    }

    /// Configuration dimension.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Velocity dimension.
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of actuated joints.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// Offset of the first joint in q (7 floating, 0 fixed).
    pub fn joint_q_offset(&self) -> usize {
        self.nq - self.n_joints()
    }

    /// Offset of the first joint in v (6 floating, 0 fixed).
    pub fn joint_v_offset(&self) -> usize {
        self.nv - self.n_joints()
    }

    /// Actuated joint names in model order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Index (into `links()`) of the body moved by actuated joint `joint`.
    pub fn joint_body(&self, joint: usize) -> usize {
        self.joint_body[joint]
    }

    /// Actuated joint limits in model order.
    pub fn joint_limits(&self) -> &[JointLimits] {
        &self.joint_limits
    }

    /// Frame of a URDF link (including links merged by fixed joints, such as feet).
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frame_index.get(name).copied().map(FrameId)
    }

    /// All frames (one per URDF link) in depth-first order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Frame names in depth-first order.
    pub fn frame_names(&self) -> impl Iterator<Item = &str> {
        self.frames.iter().map(|f| f.name.as_str())
    }

    /// One frame.
    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// Bodies after merging fixed joints, parents before children; body 0 is the root.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Index of the body whose frame is the named URDF link (merged links are not bodies).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Sum of all body masses (kg), root included.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Gravity vector in the world (0, 0, -9.81).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Neutral configuration: base at the origin, identity orientation, joints at 0.
    pub fn neutral(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq);
        if self.base == BaseKind::Floating {
            q[6] = 1.0;
        }
        q
    }

    /// Fresh workspace sized for this model.
    pub fn new_data(&self) -> RobotData {
        RobotData::new(self)
    }

    /// Motion of a body's joint at joint position `qj` (rotation or translation along the axis).
    pub(crate) fn joint_motion(joint: &BodyJoint, qj: f64) -> Isometry3<f64> {
        match joint.kind {
            JointType::Revolute => {
                // The axis is unit length (normalised when parsed), so this is a unit quaternion.
                let (sin, cos) = (0.5 * qj).sin_cos();
                Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::new_unchecked(Quaternion::from_parts(cos, joint.axis * sin)),
                )
            }
            JointType::Prismatic => Isometry3::from_parts(
                Translation3::from(joint.axis * qj),
                UnitQuaternion::identity(),
            ),
        }
    }
}
