//! The body of an agent: a smooth humanoid mesh made from any skeleton the crate loads, bound to
//! its joints for linear-blend skinning, in three levels of detail. Pure (glam only): built and
//! tested without a renderer; the demo's renderer uploads it and skins it on the GPU.
//!
//! The mesh is lofted from the skeleton's own joints in its neutral pose ([`neutral_pose`], the
//! pose the age deformation scales about): one tube from the crotch up the spine chain, through
//! the neck to the top of the head; one per leg (hip–knee–ankle), per arm (shoulder–elbow–wrist
//! –fingertips, the hand flattened) and a shoe per foot whose sole runs through the foot's heel
//! and toe support points (so a planted foot's sole is where the foot lock holds it). Widths come
//! from the skeleton's bone lengths (hip and shoulder spans, thigh and upper-arm lengths) and its
//! standing height. A body in a skirt ([`Outfit::Skirt`]) has one more tube, from the waist to
//! just above the knees, each of its vertices bound to the pelvis near the waist and to the
//! thigh on its side towards the hem (both thighs at the front and back), over bare legs. Each
//! ring of a tube is bound to the joint that drives its bone, blended with the next bone's
//! joint near a joint (at most two, always ≤ 4 bones a vertex, weights summing
//! to 1). Every vertex has a [`Region`] (skin, hair, top, trousers, shoes) that the renderer
//! colours per agent.
//!
//! Missing optional roles are handled: without hands the forearm's tip carries a hand bound to
//! the forearm; without toes the shoe is bound to the ankle alone and ends at the ankle's end
//! site; without arms there are none.
//!
//! [`skinning`] packs posed joints for the GPU and holds a CPU reference of the shader's
//! skinning; [`look`] draws each agent's colours.
//!

mod loft;
pub mod look;
mod shape;
pub mod skinning;

use glam::{Quat, Vec3};

use crate::motion::{JointMap, ModelPose, Pose, Skeleton, forward_kinematics};

pub use shape::{build, build_dressed};

/// What part of the clothing or body a vertex belongs to (coloured per agent).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Region {
    /// Face, neck, hands.
    Skin = 0,
    /// The back and top of the head.
    Hair = 1,
    /// Shirt, jacket: the chest, the back and the upper arms.
    Top = 2,
    /// Trousers: hips and legs.
    Bottom = 3,
    /// Shoes.
    Shoes = 4,
}

impl Region {
    /// All regions, in index order.
    pub const ALL: [Region; 5] = [
        Region::Skin,
        Region::Hair,
        Region::Top,
        Region::Bottom,
        Region::Shoes,
    ];
}

/// What an agent wears below the waist: the mesh differs (a skirt is its own tube; the legs
/// below its hem are bare).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Outfit {
    /// Trousers to the shoes.
    #[default]
    Trousers,
    /// A skirt to just above the knees, over bare legs.
    Skirt,
}

impl Outfit {
    /// Both, in index order.
    pub const ALL: [Outfit; 2] = [Outfit::Trousers, Outfit::Skirt];
}

/// Level of detail.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Lod {
    /// About 3000 triangles: close-ups.
    High,
    /// About 600 triangles: the middle distance.
    Medium,
    /// About 180 triangles: far away.
    Low,
}

impl Lod {
    /// The levels, finest first.
    pub const ALL: [Lod; 3] = [Lod::High, Lod::Medium, Lod::Low];
}

/// Up to four (joint, weight) pairs, weights positive, largest first, summing to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Weights {
    /// Joint indices (unused slots 0).
    pub joints: [u16; 4],
    /// Weights (unused slots 0).
    pub weights: [f32; 4],
}

impl Weights {
    /// Bound to one joint.
    pub fn one(joint: usize) -> Weights {
        Weights {
            joints: [joint as u16, 0, 0, 0],
            weights: [1.0, 0.0, 0.0, 0.0],
        }
    }

    /// From pairs: equal joints merged, the four largest kept, renormalised. Falls back to
    /// `fallback` alone when nothing has weight.
    pub fn from_pairs(pairs: &[(usize, f32)], fallback: usize) -> Weights {
        let mut merged: Vec<(usize, f32)> = Vec::with_capacity(pairs.len());
        for &(j, w) in pairs {
            if w.is_nan() || w <= 1e-4 {
                continue;
            }
            match merged.iter_mut().find(|(k, _)| *k == j) {
                Some(e) => e.1 += w,
                None => merged.push((j, w)),
            }
        }
        merged.sort_by(|a, b| b.1.total_cmp(&a.1));
        merged.truncate(4);
        let sum: f32 = merged.iter().map(|p| p.1).sum();
        if merged.is_empty() || sum <= 0.0 {
            return Weights::one(fallback);
        }
        let mut out = Weights::default();
        for (i, (j, w)) in merged.into_iter().enumerate() {
            out.joints[i] = j as u16;
            out.weights[i] = w / sum;
        }
        out
    }

    /// The (joint, weight) pairs with weight.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        self.joints
            .iter()
            .zip(&self.weights)
            .filter(|(_, w)| **w > 0.0)
            .map(|(j, w)| (*j as usize, *w))
    }
}

/// A skinned body mesh, in the space of the bind pose it was built in.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BodyMesh {
    /// Vertex positions in the bind pose (m).
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, pointing out of the body.
    pub normals: Vec<Vec3>,
    /// Skin weights per vertex.
    pub weights: Vec<Weights>,
    /// Region per vertex.
    pub regions: Vec<Region>,
    /// Triangles, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
    /// Vertex pairs at one place (where the region changes) that share a normal.
    seams: Vec<(u32, u32)>,
}

impl BodyMesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    fn push(&mut self, p: Vec3, w: &Weights, region: Region) {
        self.positions.push(p);
        self.normals.push(Vec3::ZERO);
        self.weights.push(*w);
        self.regions.push(region);
    }

    /// Smooth normals: area-weighted face normals summed at each vertex.
    fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let n = (self.positions[b] - self.positions[a])
                .cross(self.positions[c] - self.positions[a]);
            for i in [a, b, c] {
                acc[i] += n;
            }
        }
        for &(a, b) in &self.seams {
            let sum = acc[a as usize] + acc[b as usize];
            acc[a as usize] = sum;
            acc[b as usize] = sum;
        }
        for (n, a) in self.normals.iter_mut().zip(acc) {
            *n = a.normalize_or(Vec3::Y);
        }
    }

    /// The signed volume enclosed (m³): positive when the triangles face outwards.
    pub fn signed_volume(&self) -> f32 {
        self.indices
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| self.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// The lowest and highest vertex heights (m).
    pub fn vertical_extent(&self) -> (f32, f32) {
        self.positions
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            })
    }
}

/// What the mesh is built from: a skeleton, its roles, the pose it is bound in, and the foot's
/// heel points (each in its ankle's frame, as [`crate::motion::cycle::GaitCycle::heel_local`]).
#[derive(Clone, Copy, Debug)]
pub struct BindInput<'a> {
    /// The skeleton.
    pub skeleton: &'a Skeleton,
    /// Its roles.
    pub joints: &'a JointMap,
    /// The pose the mesh is bound in (model space, Y up, standing).
    pub pose: &'a ModelPose,
    /// Heel points, left then right, in the ankle's frame (`None`: under the ankle at the sole).
    pub heel_local: [Option<Vec3>; 2],
}

/// The neutral standing pose of a base cycle (its local rotations `reference`, the
/// [`crate::age::Deformer::reference`]) in model space: what the mesh is bound in and what
/// [`crate::ecs::BaseClip::standing_height_m`] is measured in.
pub fn neutral_pose(skeleton: &Skeleton, reference: &[Quat]) -> ModelPose {
    let mut pose = Pose::rest(skeleton);
    if reference.len() == pose.rotations.len() {
        pose.rotations.copy_from_slice(reference);
    }
    let mut model = ModelPose::for_skeleton(skeleton);
    forward_kinematics(skeleton, &pose, &mut model);
    model
}

/// The bind input of a base cycle: its skeleton and roles in its neutral pose, with its heel
/// points.
pub fn bind_input<'a>(
    cycle: &'a crate::motion::cycle::GaitCycle,
    pose: &'a ModelPose,
) -> BindInput<'a> {
    use crate::motion::Side;
    BindInput {
        skeleton: cycle.skeleton(),
        joints: cycle.joints(),
        pose,
        heel_local: [
            Some(cycle.heel_local(Side::Left)),
            Some(cycle.heel_local(Side::Right)),
        ],
    }
}

/// The three levels of detail of one body in trousers.
pub fn build_lods(input: &BindInput) -> [BodyMesh; 3] {
    build_dressed_lods(input, Outfit::Trousers)
}

/// The three levels of detail of one body wearing `outfit`.
pub fn build_dressed_lods(input: &BindInput, outfit: Outfit) -> [BodyMesh; 3] {
    Lod::ALL.map(|lod| build_dressed(input, lod, outfit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{Channels, Joint};

    fn joint(name: &str, parent: Option<usize>, offset: [f32; 3], end: Option<[f32; 3]>) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset: Vec3::from(offset),
            channels: if parent.is_none() {
                Channels::root_zyx()
            } else {
                Channels::zyx()
            },
            end_site: end.map(Vec3::from),
        }
    }

    /// A hand-made skeleton standing in its rest pose: no hands, no toes, no clavicles.
    fn handmade() -> Skeleton {
        let mut j = vec![joint("Hips", None, [0.0, 0.95, 0.0], None)];
        for (s, x) in [("Left", 1.0f32), ("Right", -1.0)] {
            let hip = j.len();
            j.push(joint(
                &format!("{s}UpLeg"),
                Some(0),
                [0.09 * x, -0.05, 0.0],
                None,
            ));
            j.push(joint(
                &format!("{s}Leg"),
                Some(hip),
                [0.0, -0.42, 0.0],
                None,
            ));
            j.push(joint(
                &format!("{s}Foot"),
                Some(hip + 1),
                [0.0, -0.42, 0.0],
                Some([0.0, -0.06, 0.15]),
            ));
        }
        let spine = j.len();
        j.push(joint("Spine", Some(0), [0.0, 0.1, 0.0], None));
        j.push(joint("Spine1", Some(spine), [0.0, 0.2, 0.0], None));
        j.push(joint("Neck", Some(spine + 1), [0.0, 0.2, 0.0], None));
        j.push(joint(
            "Head",
            Some(spine + 2),
            [0.0, 0.1, 0.0],
            Some([0.0, 0.16, 0.0]),
        ));
        for (s, x) in [("Left", 1.0f32), ("Right", -1.0)] {
            let arm = j.len();
            j.push(joint(
                &format!("{s}Arm"),
                Some(spine + 1),
                [0.18 * x, 0.17, 0.0],
                None,
            ));
            j.push(joint(
                &format!("{s}ForeArm"),
                Some(arm),
                [0.0, -0.29, 0.0],
                Some([0.0, -0.25, 0.0]),
            ));
        }
        Skeleton::new(j).unwrap()
    }

    #[test]
    fn a_handmade_skeleton_without_hands_or_toes_gets_a_whole_body() {
        let skel = handmade();
        let map = JointMap::find(&skel).unwrap();
        assert!(map.left.hand.is_none() && map.left.toe.is_none());
        let pose = neutral_pose(&skel, &[]);
        let input = BindInput {
            skeleton: &skel,
            joints: &map,
            pose: &pose,
            heel_local: [None, None],
        };
        for lod in Lod::ALL {
            let mesh = build(&input, lod);
            let (lo, hi) = mesh.vertical_extent();
            assert!(lo.abs() < 0.005, "{lod:?}: sole at {lo}");
            assert!((hi - 1.71).abs() < 0.02, "{lod:?}: top at {hi}");
            assert!(mesh.signed_volume() > 0.02, "{lod:?}");
            let mut owned = vec![0.0f32; skel.len()];
            for w in &mesh.weights {
                assert!((w.weights.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                for (j, x) in w.pairs() {
                    owned[j] = owned[j].max(x);
                }
            }
            for (j, o) in owned.iter().enumerate() {
                assert!(*o > 0.25, "{lod:?}: {} has no vertices", skel.joint(j).name);
            }
            // The hands hang below the forearms' ends, bound to the forearms.
            let wrist = pose.end_site(&skel, map.left.forearm.unwrap());
            let lowest_hand = mesh
                .positions
                .iter()
                .zip(&mesh.regions)
                .filter(|(p, r)| **r == Region::Skin && p.x > 0.1)
                .map(|(p, _)| p.y)
                .fold(f32::INFINITY, f32::min);
            assert!(
                lowest_hand < wrist.y - 0.05,
                "{lod:?}: hand bottom {lowest_hand}"
            );
        }
    }

    #[test]
    fn weights_merge_truncate_and_normalise() {
        let w = Weights::from_pairs(
            &[(3, 0.2), (1, 0.5), (3, 0.1), (7, 0.1), (2, 0.05), (9, 0.05)],
            0,
        );
        assert_eq!(w.joints[0], 1);
        assert_eq!(w.joints[1], 3);
        assert!((w.weights.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(Weights::from_pairs(&[(4, 0.0)], 2), Weights::one(2));
    }
}
