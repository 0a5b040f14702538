//! The deformation of one pose: stride and arm-swing scaling about a neutral pose, then the
//! posture bend. Keeping the feet on the ground (the root lowered as the knees bend) and planted
//! is the job of [`crate::locomotion`], which knows which foot is down.
//!
//! All bends are defined about the body's own axes in model space (the flexion axis is
//! `up × forward`, forward being the base cycle's walking direction) and converted into each
//! joint's local frame through the joint's parent rotation, so a skeleton whose bones point along
//! local X, or whose root is an extra joint above the pelvis, bends the same way as CMU's.
//!
//! The bend is specified as a pitch per joint in the world (relative to the undeformed pose):
//! the pelvis tilts back by τ, each spine joint adds its share of the type's flexion, the neck
//! joints turn back step by step so the head ends at its original pitch, the thighs turn forward
//! by τ and the shanks back by τ (so each knee flexes by 2τ and the feet keep their angle and
//! stay under the body), and the upper arms keep their direction in the world (hanging) or, for
//! the hand-on-knee type, swing forward. Joints not named inherit their parent's pitch, which
//! leaves their local rotation unchanged.

use glam::{Quat, Vec3};

use super::params::AgeParams;
use super::posture::{PostureProfile, spread};
use crate::motion::cycle::BaseClip;
use crate::motion::pose::{ModelPose, Pose, forward_kinematics, mean_rotation};
use crate::motion::roles::Side;

/// Per-base-clip data of the deformation, computed once and shared by every agent.
#[derive(Clone, Debug)]
pub struct Deformer {
    /// Neutral pose: the per-joint mean local rotation over the base cycle.
    reference: Vec<Quat>,
    /// Mean in-place root translation over the cycle.
    root_mean: Vec3,
    /// Flexion axis in model space (`up × forward`).
    flexion_axis: Vec3,
    /// Joints scaled by the stride reduction: pelvis/root rotation, hips, knees, ankles, toes.
    leg_joints: Vec<usize>,
    /// Joints scaled by the arm reduction: clavicles, upper arms, forearms.
    arm_joints: Vec<usize>,
    /// Lumbar and thoracic weight of each spine joint.
    spine_weights: Vec<(f32, f32)>,
    /// Parent per joint.
    parents: Vec<Option<usize>>,
}

/// Reusable buffers of [`Deformer::deform`]; one per thread or agent.
#[derive(Clone, Debug, Default)]
pub struct DeformScratch {
    model: ModelPose,
    pitch: Vec<f32>,
}

impl Deformer {
    /// Prepares the deformation of a base cycle.
    pub fn new(base: &BaseClip) -> Deformer {
        let skel = base.skeleton();
        let joints = base.joints();
        let n = base.frame_count();
        let nj = skel.len();
        let reference: Vec<Quat> = (0..nj)
            .map(|j| mean_rotation((0..n).map(|f| base.rotations(f)[j])))
            .collect();
        let root_mean = (0..n).map(|f| base.translations(f)[0]).sum::<Vec3>() / n as f32;
        let forward = base.stride().normalize_or(Vec3::Z);
        let flexion_axis = Vec3::Y.cross(forward).normalize_or(Vec3::X);

        let mut leg_joints = vec![joints.pelvis];
        let mut arm_joints = Vec::new();
        for side in Side::BOTH {
            let s = joints.side(side);
            leg_joints.extend([s.hip, s.knee, s.ankle]);
            leg_joints.extend(s.toe);
            arm_joints.extend(s.clavicle);
            arm_joints.extend([s.upper_arm, s.forearm]);
        }

        // Spine spread from the rest-pose geometry of the mean pose.
        let mut mean_pose = Pose::rest(skel);
        mean_pose.rotations.clone_from(&reference);
        let mut m = ModelPose::for_skeleton(skel);
        forward_kinematics(skel, &mean_pose, &mut m);
        let chain: Vec<usize> = joints
            .spine
            .iter()
            .copied()
            .chain([joints.neck[0]])
            .collect();
        let base_pt = m.positions[joints.pelvis];
        let mut cum = vec![0.0f32];
        let mut prev = base_pt;
        for &j in &chain {
            let p = m.positions[j];
            let last = *cum.last().unwrap();
            cum.push(last + (p - prev).length());
            prev = p;
        }
        // cum[k+1] is the chain length up to chain[k]; the bone joint spine[i] turns runs from
        // chain[i] to chain[i+1].
        let total = cum.last().copied().unwrap_or(0.0).max(1e-6);
        let segments: Vec<f32> = (0..joints.spine.len())
            .map(|i| cum[i + 2] - cum[i + 1])
            .collect();
        let heights: Vec<f32> = (0..joints.spine.len())
            .map(|i| 0.5 * (cum[i + 1] + cum[i + 2]) / total)
            .collect();
        let spine_weights = spread(&segments, &heights);

        Deformer {
            reference,
            root_mean,
            flexion_axis,
            leg_joints,
            arm_joints,
            spine_weights,
            parents: skel.joints().iter().map(|j| j.parent).collect(),
        }
    }

    /// The neutral pose's local rotations (the scaling reference).
    pub fn reference(&self) -> &[Quat] {
        &self.reference
    }

    /// The flexion axis in model space.
    pub fn flexion_axis(&self) -> Vec3 {
        self.flexion_axis
    }

    /// Deforms one in-place base pose into `out` (same skeleton). `params` must be valid (see
    /// [`AgeParams::validate`]); values out of range are clamped here so nothing non-finite can
    /// come out. Allocation-free once `out` and `scratch` have their sizes.
    pub fn deform(
        &self,
        base: &BaseClip,
        pose: &Pose,
        params: &AgeParams,
        out: &mut Pose,
        scratch: &mut DeformScratch,
    ) {
        let (p, _) = params.clamped();
        let skel = base.skeleton();
        let joints = base.joints();
        let nj = skel.len();
        out.rotations.clear();
        out.rotations.extend_from_slice(&pose.rotations);
        out.translations.clear();
        out.translations.extend_from_slice(&pose.translations);

        let c = p.effective_curvature();
        let profile = p.posture.map(PostureProfile::of);

        // 1. Stride and arm swing: deviations from the neutral pose scaled down.
        let keep_leg = 1.0 - p.stride_reduction;
        for &j in &self.leg_joints {
            out.rotations[j] = self.reference[j]
                .slerp(pose.rotations[j], keep_leg)
                .normalize();
        }
        let damping = profile.map_or(0.0, |pr| pr.arm_swing_damping * c);
        let keep_arm = (1.0 - p.arm()) * (1.0 - damping);
        for &j in &self.arm_joints {
            out.rotations[j] = self.reference[j]
                .slerp(pose.rotations[j], keep_arm)
                .normalize();
        }
        let r = &mut out.translations[0];
        r.x = self.root_mean.x + (r.x - self.root_mean.x) * keep_leg;
        r.z = self.root_mean.z + (r.z - self.root_mean.z) * keep_leg;

        // 2. Posture: a world pitch per joint, converted into local rotations.
        if let Some(profile) = profile.filter(|_| c > 0.0) {
            forward_kinematics(skel, out, &mut scratch.model);
            let pitch = &mut scratch.pitch;
            pitch.clear();
            pitch.resize(nj, f32::NAN); // NaN: inherit the parent's pitch
            let tau = (profile.pelvis_tilt_deg() * c).to_radians();
            pitch[joints.pelvis] = -tau;
            let mut acc = -tau;
            for (k, &j) in joints.spine.iter().enumerate() {
                let (wl, wt) = self.spine_weights[k];
                acc += c * (wl * profile.lumbar_deg + wt * profile.thoracic_deg).to_radians();
                pitch[j] = acc;
            }
            let nn = joints.neck.len() as f32;
            for (k, &j) in joints.neck.iter().enumerate() {
                pitch[j] = acc * (1.0 - (k as f32 + 1.0) / (nn + 1.0));
            }
            pitch[joints.head] = 0.0;
            for side in Side::BOTH {
                let s = joints.side(side);
                // A bone pointing down moves forward under a negative pitch.
                pitch[s.hip] = -tau;
                pitch[s.knee] = tau;
                pitch[s.ankle] = 0.0;
                pitch[s.upper_arm] = (profile.arm_forward_deg * c).to_radians();
            }
            for j in 0..nj {
                let parent_pitch = self.parents[j].map_or(0.0, |q| pitch[q]);
                if pitch[j].is_nan() {
                    pitch[j] = parent_pitch;
                    continue;
                }
                let delta = pitch[j] - parent_pitch;
                if delta.abs() < 1e-7 {
                    continue;
                }
                // Rotate about the flexion axis as seen from the (undeformed) parent frame.
                let axis = match self.parents[j] {
                    Some(q) => scratch.model.rotations[q].inverse() * self.flexion_axis,
                    None => self.flexion_axis,
                };
                out.rotations[j] =
                    (Quat::from_axis_angle(axis.normalize(), delta) * out.rotations[j]).normalize();
            }
        }
    }
}
