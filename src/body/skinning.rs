//! What the GPU skinning reads, packed on the CPU: per agent, one slot of `vec4`s in a flat
//! array — a header (the agent's scale, its joint count, the colours of its [`Region`]s), then
//! per joint a rotation and a translation that take a bind-pose vertex straight to the agent's
//! root space (the inverse bind pose folded in). The shader skins a vertex bound to joints `j`
//! with weights `w` as `Σ w · (t_j + s · r_j · v)`; [`skin_point`] is that formula on the CPU,
//! the reference the tests hold the shader's data to, and [`unpack`] recovers the posed joints.
//!
//! The root is the agent's [`Transform`](https://docs.rs/bevy/latest/bevy/prelude/struct.Transform.html):
//! its ground point and heading. Packing relative to it keeps the numbers small wherever the
//! agent walks, and lets the mesh entity's own transform (the root) do the rest.

use glam::{Quat, Vec3, Vec4};

use super::{Region, Weights};
use crate::motion::ModelPose;

/// `vec4`s before the joints in a slot: scale and joint count, then one colour per region,
/// then padding.
pub const HEADER: usize = 8;

/// `vec4`s per joint: rotation (x, y, z, w), translation (x, y, z, 0).
pub const PER_JOINT: usize = 2;

/// The length of one agent's slot (in `vec4`s) for skeletons of up to `joints` joints.
pub fn slot_len(joints: usize) -> usize {
    HEADER + PER_JOINT * joints
}

/// The bind pose a mesh was built in, with its inverse rotations ready.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BindPose {
    positions: Vec<Vec3>,
    rotations: Vec<Quat>,
    inverse_rotations: Vec<Quat>,
}

impl BindPose {
    /// From the model pose the mesh was built in.
    pub fn new(pose: &ModelPose) -> BindPose {
        BindPose {
            positions: pose.positions.clone(),
            rotations: pose.rotations.clone(),
            inverse_rotations: pose.rotations.iter().map(|q| q.inverse()).collect(),
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True without joints.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// An agent's root: the ground point and heading its mesh entity stands at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// Where.
    pub translation: Vec3,
    /// Which way (a turn about +Y).
    pub rotation: Quat,
}

/// Writes the header of a slot: the agent's scale, its joint count and its region colours
/// (linear RGBA, in [`Region`] order).
pub fn pack_header(scale: f32, joints: usize, colours: &[Vec4; 5], out: &mut [Vec4]) {
    out[0] = Vec4::new(scale, joints as f32, 0.0, 0.0);
    out[1..6].copy_from_slice(colours);
    out[6] = Vec4::ZERO;
    out[7] = Vec4::ZERO;
}

/// Writes the joints of one agent: for each joint of `world` (its posed joints in the agent's
/// space, [`crate::ecs::WalkerPose::world`]), the rotation and translation taking a bind-pose
/// vertex to root space for a body `scale` times the bind pose's size. `out` holds
/// [`PER_JOINT`] `vec4`s per joint.
pub fn pack_joints(bind: &BindPose, world: &ModelPose, root: Root, scale: f32, out: &mut [Vec4]) {
    let inv_root = root.rotation.inverse();
    let n = bind.len().min(world.positions.len());
    for j in 0..n {
        let r = (inv_root * world.rotations[j] * bind.inverse_rotations[j]).normalize();
        let p = inv_root * (world.positions[j] - root.translation);
        let t = p - scale * (r * bind.positions[j]);
        out[PER_JOINT * j] = Vec4::from(r);
        out[PER_JOINT * j + 1] = t.extend(0.0);
    }
}

/// The joint `j` transform of a packed slot's joints: rotation and translation.
fn joint(packed: &[Vec4], j: usize) -> (Quat, Vec3) {
    let r = packed[PER_JOINT * j];
    (
        Quat::from_xyzw(r.x, r.y, r.z, r.w),
        packed[PER_JOINT * j + 1].truncate(),
    )
}

/// The posed joints (in the agent's space) that packed joints describe: the inverse of
/// [`pack_joints`].
pub fn unpack(bind: &BindPose, packed: &[Vec4], root: Root, scale: f32) -> ModelPose {
    let n = bind.len();
    let mut out = ModelPose {
        positions: vec![Vec3::ZERO; n],
        rotations: vec![Quat::IDENTITY; n],
    };
    for j in 0..n {
        let (r, t) = joint(packed, j);
        out.rotations[j] = root.rotation * r * bind.rotations[j];
        out.positions[j] = root.translation + root.rotation * (t + scale * (r * bind.positions[j]));
    }
    out
}

/// The shader's skinning on the CPU: a bind-pose point bound with `weights`, in root space.
pub fn skin_point(packed: &[Vec4], scale: f32, weights: &Weights, v: Vec3) -> Vec3 {
    weights
        .pairs()
        .map(|(j, w)| {
            let (r, t) = joint(packed, j);
            w * (t + scale * (r * v))
        })
        .sum()
}

/// The shader's normal skinning on the CPU (root space, unit).
pub fn skin_normal(packed: &[Vec4], weights: &Weights, n: Vec3) -> Vec3 {
    weights
        .pairs()
        .map(|(j, w)| w * (joint(packed, j).0 * n))
        .sum::<Vec3>()
        .normalize_or(n)
}

/// The colour slot of a region in a slot's header.
pub fn colour_index(region: Region) -> usize {
    1 + region as usize
}
