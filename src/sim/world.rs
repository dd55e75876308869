//! Building the rapier world from our robot model: one multibody (reduced coordinates), the
//! ground, colliders, and the index maps between model and rapier.

use nalgebra::{Isometry3, Translation3, Vector3};
use rapier3d::prelude::*;

use super::convert::*;
use super::options::SimOptions;
use super::SimError;
use crate::robot::{BaseKind, CollisionGeometry, RobotDescription};

/// A foot: which body carries it, where its frame sits, and its collider.
pub(crate) struct FootSite {
    pub body: usize,
    pub offset_in_rapier_frame: Vector3<f64>,
    pub collider: ColliderHandle,
}

/// The rapier world plus the maps from model indices to rapier handles.
pub(crate) struct BuiltWorld {
    pub physics: PhysicsWorld,
    pub floating: bool,
    /// Rapier body per model body (model body order; 0 is the root).
    pub handles: Vec<RigidBodyHandle>,
    pub multibody: MultibodyIndex,
    /// Per joint (model order): multibody link id, assembly (velocity) index, child and
    /// parent body, axis in the child frame.
    pub joint_links: Vec<usize>,
    pub joint_assembly: Vec<usize>,
    pub joint_child: Vec<usize>,
    pub joint_parent: Vec<usize>,
    pub joint_axis: Vec<Vector3<f64>>,
    /// Pose of the root's rapier frame in the URDF base frame. rapier ignores the offset
    /// between a multibody root's COM and its frame in the dynamics (ENGINEERING_NOTES), so the
    /// root frame is placed at the base COM; identity for a fixed base.
    pub root_offset: Isometry3<f64>,
    pub feet: Vec<FootSite>,
    pub ground: ColliderHandle,
}

/// Builds the world for `desc` with `options`.
pub(crate) fn build_world(
    desc: &RobotDescription,
    options: &SimOptions,
) -> Result<BuiltWorld, SimError> {
    let model = &desc.model;
    let links = model.links();
    let floating = matches!(model.base_kind(), BaseKind::Floating);
    let friction = options.friction.unwrap_or(desc.friction) as f32;

    let mut physics = PhysicsWorld::new();
    let [gx, gy, gz] = options.gravity;
    physics.gravity = Vector::new(gx as f32, gy as f32, gz as f32);
    let ip = &mut physics.integration_parameters;
    ip.dt = options.dt as f32;
    ip.num_solver_iterations = options.solver_iterations;
    ip.static_contact_softness = SpringCoefficients::new(
        options.contact_frequency as f32,
        options.contact_damping_ratio as f32,
    );
    ip.normalized_allowed_linear_error = 0.001;

    // Frame of each rapier body relative to its URDF link frame.
    let offsets: Vec<Isometry3<f64>> = links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 && floating {
                Isometry3::from_parts(Translation3::from(l.com), Default::default())
            } else {
                Isometry3::identity()
            }
        })
        .collect();

    let mut handles = Vec::with_capacity(links.len());
    let mut body_names = Vec::with_capacity(links.len());
    let mut colliders_of_body: Vec<Vec<ColliderHandle>> = Vec::with_capacity(links.len());
    for (i, link) in links.iter().enumerate() {
        let off = offsets[i];
        let com_local = off.inverse() * nalgebra::Point3::from(link.com);
        let mass = link.mass.max(1e-6) as f32;
        let mprops = MassProperties::with_inertia_matrix(
            vec_to_rapier(&com_local.coords),
            mass,
            mat_to_rapier(&link.inertia),
        );
        let builder = if i == 0 && !floating {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let rb = builder
            .pose(pose_to_rapier(&off))
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .linear_damping(0.0)
            .angular_damping(0.0)
            .build();
        let h = physics.insert_body(rb);
        let mut cols = Vec::new();
        for c in &link.collisions {
            let pose = off.inverse() * c.pose;
            let shape = match c.geometry {
                CollisionGeometry::Sphere { radius } => ColliderBuilder::ball(radius as f32),
                CollisionGeometry::Box { half_extents } => ColliderBuilder::cuboid(
                    half_extents.x as f32,
                    half_extents.y as f32,
                    half_extents.z as f32,
                ),
                // URDF cylinders/capsules are along local z; rapier's capsule_z matches.
                CollisionGeometry::Capsule {
                    radius,
                    half_length,
                } => ColliderBuilder::capsule_z(half_length as f32, radius as f32),
                // rapier cylinders are along local y: turn them onto z.
                CollisionGeometry::Cylinder {
                    radius,
                    half_length,
                } => ColliderBuilder::cylinder(half_length as f32, radius as f32)
                    .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
            };
            let col = shape
                .density(0.0)
                .friction(friction)
                .restitution(0.0)
                .position(pose_to_rapier(&pose))
                .build();
            cols.push(physics.insert_collider(col, Some(h)));
        }
        colliders_of_body.push(cols);
        handles.push(h);
        body_names.push(link.name.clone());
    }

    // Joints, inserted in model joint order so the multibody's DoFs follow the model's.
    let n_joints = model.n_joints();
    let mut joint_child = vec![usize::MAX; n_joints];
    let mut joint_parent = vec![usize::MAX; n_joints];
    let mut joint_axis = vec![Vector3::zeros(); n_joints];
    let mut multibody_handles = vec![None; n_joints];
    let mut order: Vec<(usize, usize)> = links
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.joint.as_ref().map(|j| (j.index, i)))
        .collect();
    order.sort();
    for &(j, child) in &order {
        let link = &links[child];
        let joint = link
            .joint
            .as_ref()
            .ok_or(SimError::Internal("joint lost"))?;
        let parent = link
            .parent
            .ok_or(SimError::Internal("jointed link without parent"))?;
        let ra = rotation_x_to(&joint.axis);
        let frame1 = offsets[parent].inverse()
            * joint.origin
            * Isometry3::from_parts(Default::default(), ra);
        let frame2 = offsets[child].inverse() * Isometry3::from_parts(Default::default(), ra);
        let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(pose_to_rapier(&frame1))
            .local_frame2(pose_to_rapier(&frame2));
        // The free axis is the joint axis turned onto x, so rapier's x angle is the URDF q.
        let range = joint.limits;
        if options.joint_limits && range.lower < range.upper {
            builder = builder.limits(JointAxis::AngX, [range.lower as f32, range.upper as f32]);
        }
        let data = builder.build();
        let mh = physics
            .multibody_joints
            .insert(handles[parent], handles[child], data, true)
            .ok_or_else(|| SimError::Build(format!("rapier refused joint `{}`", joint.name)))?;
        multibody_handles[j] = Some(mh);
        joint_child[j] = child;
        joint_parent[j] = parent;
        joint_axis[j] = joint.axis.normalize();
    }
    let root_link = physics
        .multibody_joints
        .rigid_body_link(handles[0])
        .copied()
        .ok_or_else(|| SimError::Build("robot has no joints".into()))?;
    let multibody = root_link.multibody;
    let mut joint_links = vec![0; n_joints];
    let mut joint_assembly = vec![0; n_joints];
    {
        let bodies = &physics.bodies;
        let mb = physics
            .multibody_joints
            .get_multibody_mut(multibody)
            .ok_or(SimError::Internal("multibody missing"))?;
        mb.set_self_contacts_enabled(options.self_collision);
        // Make the root fixed/free according to the root body type before reading DoF ids.
        mb.forward_kinematics(bodies, true);
        // rapier gives free angular DoFs a default damping; our model has none.
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
    }
    for j in 0..n_joints {
        let link = physics
            .multibody_joints
            .rigid_body_link(handles[joint_child[j]])
            .copied()
            .ok_or(SimError::Internal("joint child not in multibody"))?;
        if link.multibody != multibody {
            return Err(SimError::Build("robot is not one connected tree".into()));
        }
        joint_links[j] = link.id;
        let mb = physics
            .multibody_joints
            .get_multibody(multibody)
            .ok_or(SimError::Internal("multibody missing"))?;
        joint_assembly[j] = mb
            .link(link.id)
            .ok_or(SimError::Internal("link id"))?
            .assembly_id();
    }

    // Ground: a fixed half-space through z = 0.
    let ground_body = physics.insert_body(RigidBodyBuilder::fixed().build());
    let mut ground_collider = ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z))
        .friction(friction)
        .restitution(0.0);
    if !options.ground {
        ground_collider = ground_collider
            .sensor(true)
            .collision_groups(InteractionGroups::none());
    }
    let ground = physics.insert_collider(ground_collider.build(), Some(ground_body));

    let mut feet = Vec::new();
    for name in &desc.feet {
        let id = model.frame_id(name).ok_or_else(|| SimError::UnknownLink {
            link: name.clone(),
            known: body_names.join(", "),
        })?;
        let frame = model.frame(id);
        let body = frame.body;
        let offset =
            offsets[body].inverse() * nalgebra::Point3::from(frame.placement.translation.vector);
        let collider = nearest_sphere(&physics, &colliders_of_body[body], &offset.coords)
            .ok_or_else(|| SimError::Build(format!("foot `{name}` has no sphere collider")))?;
        feet.push(FootSite {
            body,
            offset_in_rapier_frame: offset.coords,
            collider,
        });
    }

    let _ = multibody_handles;
    Ok(BuiltWorld {
        physics,
        floating,
        handles,
        multibody,
        joint_links,
        joint_assembly,
        joint_child,
        joint_parent,
        joint_axis,
        root_offset: offsets[0],
        feet,
        ground,
    })
}

/// The ball collider of a body closest to a point of its frame (the foot sphere).
fn nearest_sphere(
    physics: &PhysicsWorld,
    colliders: &[ColliderHandle],
    p: &Vector3<f64>,
) -> Option<ColliderHandle> {
    colliders
        .iter()
        .filter(|h| physics.colliders[**h].shape().as_ball().is_some())
        .min_by(|a, b| {
            let da = (vec_from_rapier(
                physics.colliders[**a]
                    .position_wrt_parent()
                    .map(|p| p.translation)
                    .unwrap_or_default(),
            ) - p)
                .norm();
            let db = (vec_from_rapier(
                physics.colliders[**b]
                    .position_wrt_parent()
                    .map(|p| p.translation)
                    .unwrap_or_default(),
            ) - p)
                .norm();
            da.total_cmp(&db)
        })
        .copied()
}
