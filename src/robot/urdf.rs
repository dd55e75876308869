//! URDF text -> plain Rust structures (links, joints, inertials, collision geometry), no tree logic.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::error::RobotError;

/// Joint type as written in the URDF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UrdfJointType {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis, unbounded.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// Rigid attachment.
    Fixed,
}

/// Collision or visual geometry.
#[derive(Debug, Clone, PartialEq)]
pub enum UrdfGeometry {
    /// Sphere centred on the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Axis-aligned box centred on the origin.
    Box {
        /// Full edge lengths (m).
        size: Vector3<f64>,
    },
    /// Cylinder along z centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Capsule along z centred on the origin (length excludes the caps).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Cylinder part length (m).
        length: f64,
    },
    /// Mesh file (kept for completeness; never used for collision by gaitlab).
    Mesh {
        /// The mesh filename attribute.
        filename: String,
    },
}

/// `<inertial>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfInertial {
    /// Pose of the inertial frame in the link frame.
    pub origin: Isometry3<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Rotational inertia about the COM, in the inertial frame.
    pub inertia: Matrix3<f64>,
}

/// `<collision>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfCollision {
    /// Pose of the geometry in the link frame.
    pub origin: Isometry3<f64>,
    /// The geometry.
    pub geometry: UrdfGeometry,
}

/// `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfLink {
    /// Link name.
    pub name: String,
    /// Inertial, if given.
    pub inertial: Option<UrdfInertial>,
    /// Collision geometries in file order.
    pub collisions: Vec<UrdfCollision>,
}

/// `<limit>` of a joint (missing attributes are 0, as in URDF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UrdfLimit {
    /// Lower position limit.
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Effort (torque / force) limit.
    pub effort: f64,
    /// Velocity limit.
    pub velocity: f64,
}

/// `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub kind: UrdfJointType,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Parent link frame -> joint (= child link) frame at zero joint position.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (default x, as URDF).
    pub axis: Vector3<f64>,
    /// Limits, if given.
    pub limit: Option<UrdfLimit>,
}

/// A whole `<robot>`: links and joints in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfRobot {
    /// Robot name.
    pub name: String,
    /// Links in file order.
    pub links: Vec<UrdfLink>,
    /// Joints in file order.
    pub joints: Vec<UrdfJoint>,
}

struct Ctx<'a> {
    origin: &'a str,
}

impl Ctx<'_> {
    fn err(&self, element: &str, name: &str, message: impl Into<String>) -> RobotError {
        RobotError::Urdf {
            origin: self.origin.to_string(),
            element: element.to_string(),
            name: name.to_string(),
            message: message.into(),
        }
    }

    fn numbers<const N: usize>(
        &self,
        text: &str,
        element: &str,
        name: &str,
        attr: &str,
    ) -> Result<[f64; N], RobotError> {
        let mut out = [0.0; N];
        let mut count = 0;
        for token in text.split_whitespace() {
            if count == N {
                return Err(self.err(
                    element,
                    name,
                    format!("`{attr}` expects {N} numbers, got more: '{text}'"),
                ));
            }
            out[count] = token.parse::<f64>().map_err(|_| {
                self.err(
                    element,
                    name,
                    format!("`{attr}` expects numbers, got '{token}'"),
                )
            })?;
            if !out[count].is_finite() {
                return Err(self.err(
                    element,
                    name,
                    format!("`{attr}` has a non-finite value '{token}'"),
                ));
            }
            count += 1;
        }
        if count != N {
            return Err(self.err(
                element,
                name,
                format!("`{attr}` expects {N} numbers, got {count}: '{text}'"),
            ));
        }
        Ok(out)
    }

    fn number(
        &self,
        node: roxmltree::Node,
        attr: &str,
        element: &str,
        name: &str,
    ) -> Result<f64, RobotError> {
        let text = node.attribute(attr).ok_or_else(|| {
            self.err(
                element,
                name,
                format!("<{}> lacks attribute `{attr}`", node.tag_name().name()),
            )
        })?;
        Ok(self.numbers::<1>(text, element, name, attr)?[0])
    }

    fn optional_number(
        &self,
        node: roxmltree::Node,
        attr: &str,
        element: &str,
        name: &str,
    ) -> Result<f64, RobotError> {
        match node.attribute(attr) {
            Some(text) => Ok(self.numbers::<1>(text, element, name, attr)?[0]),
            None => Ok(0.0),
        }
    }

    fn origin(
        &self,
        parent: roxmltree::Node,
        element: &str,
        name: &str,
    ) -> Result<Isometry3<f64>, RobotError> {
        let Some(node) = child(parent, "origin") else {
            return Ok(Isometry3::identity());
        };
        let xyz = match node.attribute("xyz") {
            Some(t) => self.numbers::<3>(t, element, name, "origin xyz")?,
            None => [0.0; 3],
        };
        let rpy = match node.attribute("rpy") {
            Some(t) => self.numbers::<3>(t, element, name, "origin rpy")?,
            None => [0.0; 3],
        };
        Ok(pose_from_xyz_rpy(xyz, rpy))
    }
}

/// URDF pose: translation xyz, rotation Rz(yaw) Ry(pitch) Rx(roll) (fixed-axis roll-pitch-yaw).
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// Parses URDF text; `origin` names the source in error messages.
pub fn parse_urdf(text: &str, origin: &str) -> Result<UrdfRobot, RobotError> {
    let ctx = Ctx { origin };
    let doc = roxmltree::Document::parse(text).map_err(|e| RobotError::Xml {
        origin: origin.to_string(),
        message: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(ctx.err(
            "robot",
            "",
            format!(
                "root element must be <robot>, got <{}>",
                root.tag_name().name()
            ),
        ));
    }
    let name = root.attribute("name").unwrap_or("").to_string();
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => links.push(parse_link(&ctx, node)?),
            "joint" => joints.push(parse_joint(&ctx, node)?),
            _ => {}
        }
    }
    Ok(UrdfRobot {
        name,
        links,
        joints,
    })
}

fn parse_link(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfLink, RobotError> {
    let name = node
        .attribute("name")
        .ok_or_else(|| ctx.err("link", "", "<link> lacks attribute `name`"))?
        .to_string();
    let inertial = match child(node, "inertial") {
        None => None,
        Some(inode) => {
            let origin = ctx.origin(inode, "link", &name)?;
            let mass = match child(inode, "mass") {
                Some(m) => ctx.number(m, "value", "link", &name)?,
                None => return Err(ctx.err("link", &name, "<inertial> lacks <mass>")),
            };
            if mass < 0.0 {
                return Err(ctx.err("link", &name, format!("mass must be >= 0, got {mass}")));
            }
            let inertia = match child(inode, "inertia") {
                Some(i) => {
                    let ixx = ctx.optional_number(i, "ixx", "link", &name)?;
                    let ixy = ctx.optional_number(i, "ixy", "link", &name)?;
                    let ixz = ctx.optional_number(i, "ixz", "link", &name)?;
                    let iyy = ctx.optional_number(i, "iyy", "link", &name)?;
                    let iyz = ctx.optional_number(i, "iyz", "link", &name)?;
                    let izz = ctx.optional_number(i, "izz", "link", &name)?;
                    Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
                }
                None => Matrix3::zeros(),
            };
            Some(UrdfInertial {
                origin,
                mass,
                inertia,
            })
        }
    };
    let mut collisions = Vec::new();
    for cnode in node
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "collision")
    {
        let origin = ctx.origin(cnode, "link", &name)?;
        let gnode = child(cnode, "geometry")
            .ok_or_else(|| ctx.err("link", &name, "<collision> lacks <geometry>"))?;
        let shape = gnode
            .children()
            .find(|c| c.is_element())
            .ok_or_else(|| ctx.err("link", &name, "<geometry> is empty"))?;
        let positive = |value: f64, what: &str| -> Result<f64, RobotError> {
            if value > 0.0 {
                Ok(value)
            } else {
                Err(ctx.err("link", &name, format!("{what} must be > 0, got {value}")))
            }
        };
        let geometry = match shape.tag_name().name() {
            "sphere" => UrdfGeometry::Sphere {
                radius: positive(ctx.number(shape, "radius", "link", &name)?, "sphere radius")?,
            },
            "box" => {
                let text = shape
                    .attribute("size")
                    .ok_or_else(|| ctx.err("link", &name, "<box> lacks attribute `size`"))?;
                let s = ctx.numbers::<3>(text, "link", &name, "box size")?;
                for v in s {
                    positive(v, "box size")?;
                }
                UrdfGeometry::Box {
                    size: Vector3::new(s[0], s[1], s[2]),
                }
            }
            "cylinder" => UrdfGeometry::Cylinder {
                radius: positive(
                    ctx.number(shape, "radius", "link", &name)?,
                    "cylinder radius",
                )?,
                length: positive(
                    ctx.number(shape, "length", "link", &name)?,
                    "cylinder length",
                )?,
            },
            "capsule" => UrdfGeometry::Capsule {
                radius: positive(
                    ctx.number(shape, "radius", "link", &name)?,
                    "capsule radius",
                )?,
                length: ctx.number(shape, "length", "link", &name)?.max(0.0),
            },
            "mesh" => UrdfGeometry::Mesh {
                filename: shape.attribute("filename").unwrap_or("").to_string(),
            },
            other => return Err(ctx.err("link", &name, format!("unknown geometry <{other}>"))),
        };
        collisions.push(UrdfCollision { origin, geometry });
    }
    Ok(UrdfLink {
        name,
        inertial,
        collisions,
    })
}

fn parse_joint(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfJoint, RobotError> {
    let name = node
        .attribute("name")
        .ok_or_else(|| ctx.err("joint", "", "<joint> lacks attribute `name`"))?
        .to_string();
    let kind = match node.attribute("type") {
        Some("revolute") => UrdfJointType::Revolute,
        Some("continuous") => UrdfJointType::Continuous,
        Some("prismatic") => UrdfJointType::Prismatic,
        Some("fixed") => UrdfJointType::Fixed,
        Some(other) => {
            return Err(ctx.err(
                "joint",
                &name,
                format!(
                "unsupported type '{other}' (expected revolute, continuous, prismatic or fixed)"
            ),
            ))
        }
        None => return Err(ctx.err("joint", &name, "<joint> lacks attribute `type`")),
    };
    let link_of = |tag: &str| -> Result<String, RobotError> {
        child(node, tag)
            .and_then(|n| n.attribute("link"))
            .map(str::to_string)
            .ok_or_else(|| ctx.err("joint", &name, format!("lacks <{tag} link=...>")))
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let origin = ctx.origin(node, "joint", &name)?;
    let axis = match child(node, "axis").and_then(|a| a.attribute("xyz")) {
        Some(text) => {
            let a = ctx.numbers::<3>(text, "joint", &name, "axis xyz")?;
            Vector3::new(a[0], a[1], a[2])
        }
        None => Vector3::x(),
    };
    let axis = if kind == UrdfJointType::Fixed {
        axis
    } else {
        let norm = axis.norm();
        if norm < 1e-12 {
            return Err(ctx.err("joint", &name, "axis must be non-zero for a moving joint"));
        }
        axis / norm
    };
    let limit = match child(node, "limit") {
        Some(l) => Some(UrdfLimit {
            lower: ctx.optional_number(l, "lower", "joint", &name)?,
            upper: ctx.optional_number(l, "upper", "joint", &name)?,
            effort: ctx.optional_number(l, "effort", "joint", &name)?,
            velocity: ctx.optional_number(l, "velocity", "joint", &name)?,
        }),
        None => None,
    };
    if matches!(kind, UrdfJointType::Revolute | UrdfJointType::Prismatic) && limit.is_none() {
        return Err(ctx.err("joint", &name, "revolute and prismatic joints need <limit>"));
    }
    Ok(UrdfJoint {
        name,
        kind,
        parent,
        child: child_link,
        origin,
        axis,
        limit,
    })
}
