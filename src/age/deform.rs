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
//!
//! Two implementations share these definitions. [`Deformer::deform`] is the reference: it writes
//! the deformed local pose, converting every world pitch into a local rotation. The runtime path,
//! [`Deformer::prepare`] once per parameter change and [`Deformer::deform_model`] per frame, uses
//! that a world pitch composes onto the model rotation (`model'ⱼ = R(pitchⱼ) · modelⱼ`), so each
//! joint's bend is one precomputed quaternion and the bend costs one multiply per joint inside
//! the forward kinematics; it samples, scales and bends in one pass straight into model space.
//! A test holds the two within 2 mm and 0.3° (`tests/age_walk.rs`); the gap is the runtime's
//! trigonometry-free slerp.

use glam::{Quat, Vec3, Vec3A};

use super::params::AgeParams;
use super::posture::{PostureProfile, spread};
use crate::motion::cycle::GaitCycle;
use crate::motion::pose::{ModelPose, Pose, forward_kinematics, mean_rotation};
use crate::motion::roles::Side;

/// Per-base-clip data of the deformation, computed once and shared by every agent.
#[derive(Clone, Debug)]
pub struct Deformer {
    /// Unique per [`Deformer::new`] (clones share it): what a [`PreparedDeform`] was made by.
    pub(super) id: u64,
    /// Neutral pose: the per-joint mean local rotation over the base cycle.
    pub(super) reference: Vec<Quat>,
    /// The joints that carried the walk's travel (usually the root): their in-place sway shrinks
    /// with the stride, about their mean, in the world's horizontal plane.
    pub(super) travel: Vec<TravelJoint>,
    /// Flexion axis in model space (`up × forward`).
    pub(super) flexion_axis: Vec3,
    /// Walking direction in model space: the axis of the hips' roll for a wider step.
    pub(super) forward_axis: Vec3,
    /// Hip-to-ankle length of each leg in the neutral pose (m).
    pub(super) leg_length: [f32; 2],
    /// The double-support and single-support periods of the cycle, for re-timing it.
    pub(super) periods: Option<crate::age::timing::SupportPeriods>,
    /// Joints scaled by the stride reduction: pelvis/root rotation, hips, knees, ankles, toes.
    pub(super) leg_joints: Vec<usize>,
    /// Joints scaled by the arm reduction: clavicles, upper arms, forearms.
    pub(super) arm_joints: Vec<usize>,
    /// Lumbar and thoracic weight of each spine joint.
    pub(super) spine_weights: Vec<(f32, f32)>,
    /// Parent per joint.
    pub(super) parents: Vec<Option<usize>>,
    /// The bend groups: 0 none, 1 pelvis tilt (−τ), 2–3 the left and right hip (−τ, and the
    /// step width's roll), 4–5 the knees (+τ, the same roll), 6 arm, then one per spine
    /// joint and one per neck joint.
    pub(super) groups: usize,
    /// The joints whose pitch group differs from their parent's, as (group, parent's group):
    /// the only places the bend changes down the hierarchy.
    pub(super) edges: Vec<(u16, u16)>,
    /// The runtime path's per-joint table for every joint, in order.
    pub(super) steps_all: Vec<JointStep>,
    /// The same without the joints below the hands.
    pub(super) steps_drawn: Vec<JointStep>,
    /// Joints left out of `steps_drawn` with the hand they copy.
    pub(super) copied: Vec<(usize, usize)>,
}

/// A joint that carried the walk's travel ([`GaitCycle::travel_joints`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct TravelJoint {
    pub(super) joint: usize,
    /// Its mean local translation over the cycle.
    pub(super) mean: Vec3,
    /// Its parent's mean model rotation (identity for the root): the map of its translation
    /// into the model's axes.
    pub(super) parent: Quat,
}

impl TravelJoint {
    /// The translation `t` with its horizontal sway about the mean scaled by `keep`.
    #[inline]
    fn shrink(&self, t: Vec3, keep: f32) -> Vec3 {
        let mut w = self.parent * (t - self.mean);
        w.x *= keep;
        w.z *= keep;
        self.mean + self.parent.inverse() * w
    }
}

/// One joint's constant data for [`Deformer::deform_model`], together so that one cache line
/// serves the whole step.
#[derive(Clone, Copy, Debug)]
pub(super) struct JointStep {
    /// The scaling reference (mean local rotation).
    pub(super) reference: Quat,
    /// Where the walker's motion scale ([`PreparedDeform::set_motion_scale`]) brings the
    /// joint at rest: the reference, but for the ankles (see [`Scaling::Ankle`]).
    pub(super) rest: Quat,
    /// The constant local translation (the first frame's).
    pub(super) offset: Vec3A,
    pub(super) joint: u32,
    /// `u32::MAX` for the root.
    pub(super) parent: u32,
    /// Index into [`PreparedDeform::delta`] + 1, 0 where the bend does not change here.
    pub(super) edge: u16,
    /// Index into [`Deformer::travel`] + 1, 0 for a joint that carried no travel.
    pub(super) travel: u8,
    pub(super) scaling: Scaling,
    /// The local translation changes over the cycle (the root, position channels).
    pub(super) animated: bool,
}

pub(super) const NO_PARENT: u32 = u32::MAX;

/// How the runtime path treats a joint's sampled rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scaling {
    Keep,
    Leg,
    Arm,
    /// An ankle: its swing scaled towards the mean by the age's stride reduction, like the
    /// other leg joints, then by the walker's motion scale towards a rest with the foot flat
    /// ([`JointStep::rest`]): the cycle's mean ankle points the foot down about 15°, so legs
    /// brought to rest (a stop, a turn on the spot, slow steps) stood on tiptoe and landed
    /// ball first, the ball under its floor.
    Ankle,
}

/// The first pitch group of the spine joints.
const SPINE_GROUP: usize = 7;

/// One parameter set made ready for [`Deformer::deform_model`]: the clamped parameters, the
/// stride and arm factors and one model-space bend rotation per pitch group. Made by
/// [`Deformer::prepare`] once per parameter change, not per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedDeform {
    pub(super) params: AgeParams,
    pub(super) keep_leg: f32,
    pub(super) keep_arm: f32,
    /// Per bend edge: the model-space turn a joint adds to its parent's bend.
    pub(super) delta: Vec<Quat>,
    /// Per bend group: its pitch and roll (rad); kept so a new preparation allocates nothing.
    pub(super) pitch: Vec<(f32, f32)>,
    pub(super) bent: bool,
    /// The clock-to-cycle re-timing for the double support.
    pub(super) warp: crate::age::timing::PhaseWarp,
    /// The [`Deformer::id`] it was prepared by (0: none).
    pub(super) deformer: u64,
    /// Per-frame factors on the leg and arm swing, set by the walker (a shorter step when
    /// slowed, the legs and arms coming to rest when standing): 1 by default.
    pub(super) motion_scale: (f32, f32),
}

impl Default for PreparedDeform {
    fn default() -> PreparedDeform {
        PreparedDeform {
            params: AgeParams::default(),
            keep_leg: 1.0,
            keep_arm: 1.0,
            delta: Vec::new(),
            pitch: Vec::new(),
            bent: false,
            deformer: 0,
            warp: crate::age::timing::PhaseWarp::identity(),
            motion_scale: (1.0, 1.0),
        }
    }
}

impl PreparedDeform {
    /// The (clamped) parameters this was prepared for.
    pub fn params(&self) -> &AgeParams {
        &self.params
    }

    /// Sets this frame's factors on the leg swing and the arm swing (1 and 1: as prepared). The
    /// swing of every leg joint about the neutral pose, the travel joints' sway included, is
    /// multiplied by `leg`, the arms' by `arm`; a factor is clamped to 0–1.5. (A walker changes
    /// the leg factor only while one foot is planted and the other swings: in double support a
    /// change would pull the planted feet apart or together.)
    pub fn set_motion_scale(&mut self, leg: f32, arm: f32) {
        let c = |x: f32| {
            if x.is_finite() {
                x.clamp(0.0, 1.5)
            } else {
                1.0
            }
        };
        self.motion_scale = (c(leg), c(arm));
    }

    /// This frame's factors on the leg and arm swing.
    pub fn motion_scale(&self) -> (f32, f32) {
        self.motion_scale
    }

    /// Whether this was prepared by `deformer` (its tables fit that skeleton): a deformation
    /// prepared by another deformer must be prepared again before use.
    pub fn is_for(&self, deformer: &Deformer) -> bool {
        self.deformer == deformer.id
    }
}

/// Which joints [`Deformer::deform_model`] computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum JointSet {
    /// Every joint (exports, measurements).
    #[default]
    All,
    /// All but the joints below the hands (fingers, thumbs): they take their hand's position
    /// and rotation. For renderers that draw no fingers; about a fifth fewer joints on CMU data.
    NoFingers,
}

/// Reusable buffers of [`Deformer::deform_model`]: one per thread, not per agent.
#[derive(Clone, Debug, Default)]
pub struct ModelScratch {
    /// Joint positions in SIMD layout while the pass runs.
    positions: Vec<Vec3A>,
}

/// [`fast_slerp`]'s correction polynomials in the angle's cosine `d`: `ka = k₀ + d(k₁ + d(k₂ −
/// d k₃))`, `kb = k₀ + d(k₁ + d k₂)` (shared with the lane-wise copy in [`super::lanes`]).
pub(super) const SLERP_KA: [f32; 4] = [1.0904, -3.2452, 3.55645, 1.43519];
pub(super) const SLERP_KB: [f32; 3] = [0.848013, -1.06021, 0.215638];
/// The squared lengths [`fast_slerp`] normalises by Newton's method, and its linear first guess
/// of `1/√x` there (`g₀ − g₁ x`).
pub(super) const SLERP_NEWTON_RANGE: std::ops::RangeInclusive<f32> = 0.45..=1.15;
pub(super) const SLERP_GUESS: (f32, f32) = (1.62, 0.62);

/// Rotation from `a` towards `b` by the fraction `t` of the angle between them: a normalised
/// lerp with Kapoulkine's correction of the parameter ("faster quaternion interpolation", 2015),
/// within about 1e-3 rad of a slerp for `t` in 0..1 (6e-3 at 120° and `t` = 1.25) at a fraction
/// of its cost (no trigonometry).
#[inline]
pub fn fast_slerp(a: Quat, b: Quat, t: f32) -> Quat {
    let ca = a.dot(b);
    let d = ca.abs();
    let [a0, a1, a2, a3] = SLERP_KA;
    let [b0, b1, b2] = SLERP_KB;
    let ka = a0 + d * (a1 + d * (a2 - d * a3));
    let kb = b0 + d * (b1 + d * b2);
    let k = ka * (t - 0.5) * (t - 0.5) + kb;
    let ot = t + t * (t - 0.5) * (t - 1.0) * k;
    let b = if ca < 0.0 { -b } else { b };
    let v = glam::Vec4::from(a).lerp(glam::Vec4::from(b), ot);
    // The lerp's squared length, known from the dot product: (1−u)² + u² + 2u(1−u)·d. Its
    // inverse square root by Newton's method from a linear guess (no square root or division
    // to stall on): three steps reach 1e-7 on 0.45..1.15, which covers the factors and angles
    // met here; anything else is normalised the slow way.
    let n2 = (1.0 - ot) * (1.0 - ot) + ot * ot + 2.0 * ot * (1.0 - ot) * d;
    if !SLERP_NEWTON_RANGE.contains(&n2) {
        return Quat::from_vec4(v).normalize();
    }
    let mut y = SLERP_GUESS.0 - SLERP_GUESS.1 * n2;
    y *= 1.5 - 0.5 * n2 * y * y;
    y *= 1.5 - 0.5 * n2 * y * y;
    y *= 1.5 - 0.5 * n2 * y * y;
    Quat::from_vec4(v * y)
}

/// Normalised lerp with the sign aligned, for neighbouring frames of a clip (a few degrees
/// apart, where it equals a slerp to within 1e-5 rad). The lerp's length is then within 1e-3
/// of 1, so one Newton step of `1/√x` about 1 normalises it to within 1e-6, without a square
/// root or a division; farther apart (a jump in the capture) it falls back to the full
/// normalisation.
#[inline]
fn nlerp(a: Quat, b: Quat, t: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let v = glam::Vec4::from(a).lerp(glam::Vec4::from(b), t);
    let n2 = v.length_squared();
    if (n2 - 1.0).abs() < 1e-3 {
        Quat::from_vec4(v * (1.5 - 0.5 * n2))
    } else {
        Quat::from_vec4(v).normalize()
    }
}

/// Reusable buffers of [`Deformer::deform`]; one per thread or agent.
#[derive(Clone, Debug, Default)]
pub struct DeformScratch {
    model: ModelPose,
    bend: Vec<Option<(f32, f32)>>,
}

impl Deformer {
    /// Prepares the deformation of a base cycle.
    pub fn new(base: &GaitCycle) -> Deformer {
        let skel = base.skeleton();
        let joints = base.joints();
        let n = base.frame_count();
        let nj = skel.len();
        let reference: Vec<Quat> = (0..nj)
            .map(|j| mean_rotation((0..n).map(|f| base.rotations(f)[j])))
            .collect();
        // The travel joints' mean translations and their parents' mean rotations.
        let travel: Vec<TravelJoint> = {
            let mut pose = Pose::rest(skel);
            let mut model = ModelPose::for_skeleton(skel);
            let mut parent_rots = vec![Vec::new(); base.travel_joints().len()];
            for f in 0..n {
                pose.rotations.copy_from_slice(base.rotations(f));
                pose.translations.copy_from_slice(base.translations(f));
                forward_kinematics(skel, &pose, &mut model);
                for (k, &j) in base.travel_joints().iter().enumerate() {
                    parent_rots[k].push(
                        skel.parent(j)
                            .map_or(Quat::IDENTITY, |p| model.rotations[p]),
                    );
                }
            }
            base.travel_joints()
                .iter()
                .zip(parent_rots)
                .map(|(&j, rots)| TravelJoint {
                    joint: j,
                    mean: (0..n).map(|f| base.translations(f)[j]).sum::<Vec3>() / n as f32,
                    parent: mean_rotation(rots.into_iter()),
                })
                .collect()
        };
        let forward = base.stride().normalize_or(Vec3::Z);
        let flexion_axis = Vec3::Y.cross(forward).normalize_or(Vec3::X);
        let forward_axis = Vec3::new(forward.x, 0.0, forward.z).normalize_or(Vec3::Z);
        let periods = {
            let one = |side: Side| match base.stance(side) {
                [i] => Some((i.start, i.end)),
                _ => None,
            };
            one(Side::Left)
                .zip(one(Side::Right))
                .and_then(|(l, r)| crate::age::timing::SupportPeriods::from_stance(l, r))
        };

        let mut leg_joints = vec![joints.pelvis];
        let mut arm_joints = Vec::new();
        for side in Side::BOTH {
            let s = joints.side(side);
            leg_joints.extend([s.hip, s.knee, s.ankle]);
            leg_joints.extend(s.toe);
            arm_joints.extend(s.clavicle);
            arm_joints.extend(s.upper_arm);
            arm_joints.extend(s.forearm);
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
        let leg_length = Side::BOTH.map(|side| {
            let s = joints.side(side);
            (m.positions[s.hip] - m.positions[s.ankle])
                .length()
                .max(0.1)
        });

        let parents: Vec<Option<usize>> = skel.joints().iter().map(|j| j.parent).collect();
        let mut scaling = vec![Scaling::Keep; nj];
        for &j in &leg_joints {
            scaling[j] = Scaling::Leg;
        }
        let mut rest = reference.clone();
        for side in Side::BOTH {
            let ankle = joints.side(side).ankle;
            if let Some(q) = flat_ankle(base, &m, &reference, side, flexion_axis) {
                rest[ankle] = q;
                scaling[ankle] = Scaling::Ankle;
            }
        }
        for &j in &arm_joints {
            scaling[j] = Scaling::Arm;
        }
        let pitch_group = pitch_groups(&parents, joints);
        let groups = SPINE_GROUP + joints.spine.len() + joints.neck.len();
        let mut edges = Vec::new();
        let steps_all: Vec<JointStep> = (0..nj)
            .map(|j| {
                let g = pitch_group[j];
                let gp = parents[j].map_or(0, |p| pitch_group[p]);
                let edge = if g == gp {
                    0
                } else {
                    edges.push((g, gp));
                    edges.len() as u16
                };
                JointStep {
                    travel: travel
                        .iter()
                        .position(|t| t.joint == j)
                        .map_or(0, |k| k as u8 + 1),
                    reference: reference[j],
                    rest: rest[j],
                    offset: base.translations(0)[j].into(),
                    joint: j as u32,
                    parent: parents[j].map_or(NO_PARENT, |p| p as u32),
                    edge,
                    scaling: scaling[j],
                    animated: (0..n).any(|f| base.translations(f)[j] != base.translations(0)[j]),
                }
            })
            .collect();
        // Joints below the hands (fingers, thumbs) are not computed: nothing draws them.
        let hands = [joints.left.hand, joints.right.hand];
        let mut copy_of = vec![None; nj];
        for j in 0..nj {
            if let Some(p) = parents[j] {
                if hands.contains(&Some(p)) {
                    copy_of[j] = Some(p);
                } else if let Some(h) = copy_of[p] {
                    copy_of[j] = Some(h);
                }
            }
        }
        let steps_drawn = steps_all
            .iter()
            .filter(|s| copy_of[s.joint as usize].is_none())
            .copied()
            .collect();
        let copied = (0..nj).filter_map(|j| copy_of[j].map(|h| (j, h))).collect();

        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Deformer {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            reference,
            travel,
            forward_axis,
            leg_length,
            periods,
            flexion_axis,
            leg_joints,
            arm_joints,
            spine_weights,
            parents,
            groups,
            edges,
            steps_all,
            steps_drawn,
            copied,
        }
    }

    /// Makes `params` ready for [`Deformer::deform_model`] (clamped into range; the bend
    /// rotations computed). Cheap, but meant to run only when the parameters change.
    pub fn prepare(&self, params: &AgeParams, out: &mut PreparedDeform) {
        let (p, _) = params.clamped();
        let c = p.effective_curvature();
        let profile = p.posture.map(PostureProfile::of).filter(|_| c > 0.0);
        out.params = p;
        out.deformer = self.id;
        out.keep_leg = 1.0 - p.stride_reduction;
        let damping = profile.map_or(0.0, |pr| pr.arm_swing_damping * c);
        out.keep_arm = (1.0 - p.arm()) * (1.0 - damping);
        out.delta.clear();
        out.delta.resize(self.edges.len(), Quat::IDENTITY);
        out.bent = false;
        out.warp = match &self.periods {
            Some(periods) => crate::age::timing::PhaseWarp::new(periods, p.double_support),
            None => crate::age::timing::PhaseWarp::identity(),
        };
        let roll = self.hip_roll(&p);
        if profile.is_none() && roll == [0.0; 2] {
            return;
        }
        let pitch = &mut out.pitch;
        pitch.clear();
        pitch.resize(self.groups, (0.0, 0.0));
        let (tau, arm, lumbar, thoracic) = match profile {
            Some(pr) => (
                (pr.pelvis_tilt_deg() * c).to_radians(),
                (pr.arm_forward_deg * c).to_radians(),
                pr.lumbar_deg,
                pr.thoracic_deg,
            ),
            None => (0.0, 0.0, 0.0, 0.0),
        };
        pitch[1] = (-tau, 0.0);
        pitch[2] = (-tau, roll[0]);
        pitch[3] = (-tau, roll[1]);
        pitch[4] = (tau, roll[0]);
        pitch[5] = (tau, roll[1]);
        pitch[6] = (arm, 0.0);
        let mut acc = -tau;
        for (k, &(wl, wt)) in self.spine_weights.iter().enumerate() {
            acc += c * (wl * lumbar + wt * thoracic).to_radians();
            pitch[SPINE_GROUP + k] = (acc, 0.0);
        }
        let necks = self.groups - SPINE_GROUP - self.spine_weights.len();
        for k in 0..necks {
            pitch[SPINE_GROUP + self.spine_weights.len() + k] =
                (acc * (1.0 - (k as f32 + 1.0) / (necks as f32 + 1.0)), 0.0);
        }
        for (q, &(g, gp)) in out.delta.iter_mut().zip(&self.edges) {
            let (a, b) = (pitch[usize::from(g)], pitch[usize::from(gp)]);
            *q = if a.1 == 0.0 && b.1 == 0.0 {
                Quat::from_axis_angle(self.flexion_axis, a.0 - b.0)
            } else {
                (self.bend(a) * self.bend(b).inverse()).normalize()
            };
        }
        out.bent = true;
    }

    /// The world-space bend of a (pitch, roll): the roll about the walking direction after the
    /// pitch about the flexion axis.
    fn bend(&self, (pitch, roll): (f32, f32)) -> Quat {
        Quat::from_axis_angle(self.forward_axis, roll)
            * Quat::from_axis_angle(self.flexion_axis, pitch)
    }

    /// The roll of each hip (left, right) that moves its foot out by half the added step width:
    /// the foot swings on the leg's length.
    fn hip_roll(&self, p: &AgeParams) -> [f32; 2] {
        if p.step_width == 0.0 {
            return [0.0; 2];
        }
        // Facing along `forward`, the body's left is `up × forward` (the flexion axis): a roll
        // about `forward` by a positive angle swings a foot below the hip to the left.
        let left = self
            .forward_axis
            .cross(Vec3::NEG_Y)
            .dot(self.flexion_axis)
            .signum();
        let half = 0.5 * p.step_width;
        [
            left * (half / self.leg_length[0]).clamp(-0.5, 0.5).asin(),
            -left * (half / self.leg_length[1]).clamp(-0.5, 0.5).asin(),
        ]
    }

    /// The base cycle's phase at the walk's clock phase `phase`, re-timed for the prepared
    /// double support ([`crate::age::timing`]): what to sample and to look the support up at.
    #[inline]
    pub fn base_phase(&self, prepared: &PreparedDeform, phase: f32) -> f32 {
        prepared.warp.base_phase(phase)
    }

    /// The runtime deformation: samples `base` at `phase`, scales the stride and arm swing,
    /// bends the posture and writes the forward kinematics (in place, model space) into `out`,
    /// in one pass. The same pose as [`Deformer::deform`] followed by
    /// [`forward_kinematics`], to within 2 mm and 0.3°, but at a fraction of the cost: rotations are
    /// interpolated without trigonometry and the bend is one multiply per joint. With
    /// [`JointSet::NoFingers`] the joints below the hands are not computed: they take their
    /// hand's position and rotation. Allocation-free once `out` and `scratch` have their sizes.
    pub fn deform_model(
        &self,
        base: &GaitCycle,
        phase: f32,
        prepared: &PreparedDeform,
        joint_set: JointSet,
        scratch: &mut ModelScratch,
        out: &mut ModelPose,
    ) {
        let (steps, copied): (&[JointStep], &[(usize, usize)]) = match joint_set {
            JointSet::All => (&self.steps_all, &[]),
            JointSet::NoFingers => (&self.steps_drawn, &self.copied),
        };
        let nj = self.parents.len();
        scratch.positions.resize(nj, Vec3A::ZERO);
        let positions = &mut scratch.positions;
        let (f0, f1, w) = base.frame_pair(phase);
        let (r0, r1) = (base.rotations(f0), base.rotations(f1));
        let (t0, t1) = (base.translations(f0), base.translations(f1));
        out.positions.resize(nj, Vec3::ZERO);
        out.rotations.resize(nj, Quat::IDENTITY);
        let (keep_leg, keep_arm) = (
            prepared.keep_leg * prepared.motion_scale.0,
            prepared.keep_arm * prepared.motion_scale.1,
        );
        for s in steps {
            let j = s.joint as usize;
            // Sample, then scale the swing about the neutral pose.
            let mut q = nlerp(r0[j], r1[j], w);
            match s.scaling {
                Scaling::Leg if keep_leg != 1.0 => q = fast_slerp(s.reference, q, keep_leg),
                Scaling::Arm if keep_arm != 1.0 => q = fast_slerp(s.reference, q, keep_arm),
                Scaling::Ankle => {
                    if prepared.keep_leg != 1.0 {
                        q = fast_slerp(s.reference, q, prepared.keep_leg);
                    }
                    if prepared.motion_scale.0 != 1.0 {
                        q = fast_slerp(s.rest, q, prepared.motion_scale.0);
                    }
                }
                _ => {}
            }
            let mut t = if s.animated {
                Vec3A::from(t0[j].lerp(t1[j], w))
            } else {
                s.offset
            };
            // A joint that carried the travel: its in-place sway shrinks with the stride.
            if s.travel != 0 && keep_leg != 1.0 {
                t = self.travel[usize::from(s.travel - 1)]
                    .shrink(t.into(), keep_leg)
                    .into();
            }
            // Forward kinematics, the bend composed where it changes: a joint's bent model
            // rotation is its parent's bent rotation times its local one, turned by the
            // difference of their pitches.
            let (mut rot, pos) = if s.parent == NO_PARENT {
                (q, t)
            } else {
                let p = s.parent as usize;
                let pr = out.rotations[p];
                (pr * q, positions[p] + pr * t)
            };
            if s.edge != 0
                && prepared.bent
                && let Some(d) = prepared.delta.get(usize::from(s.edge - 1))
            {
                rot = *d * rot;
            }
            out.rotations[j] = rot;
            positions[j] = pos;
            out.positions[j] = pos.into();
        }
        for &(j, h) in copied {
            out.positions[j] = out.positions[h];
            out.rotations[j] = out.rotations[h];
        }
    }

    /// This deformer's identity (unique per [`Deformer::new`]; clones share it).
    pub fn id(&self) -> u64 {
        self.id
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
        base: &GaitCycle,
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
        for tj in &self.travel {
            out.translations[tj.joint] = tj.shrink(out.translations[tj.joint], keep_leg);
        }

        // 2. Posture and step width: a world bend (pitch, roll) per joint, converted into local
        // rotations.
        let roll = self.hip_roll(&p);
        let profile = profile.filter(|_| c > 0.0);
        if profile.is_some() || roll != [0.0; 2] {
            forward_kinematics(skel, out, &mut scratch.model);
            let (tau, arm, lumbar, thoracic) = match profile {
                Some(pr) => (
                    (pr.pelvis_tilt_deg() * c).to_radians(),
                    (pr.arm_forward_deg * c).to_radians(),
                    pr.lumbar_deg,
                    pr.thoracic_deg,
                ),
                None => (0.0, 0.0, 0.0, 0.0),
            };
            let bend = &mut scratch.bend;
            bend.clear();
            bend.resize(nj, None); // None: inherit the parent's bend
            bend[joints.pelvis] = Some((-tau, 0.0));
            let mut acc = -tau;
            for (k, &j) in joints.spine.iter().enumerate() {
                let (wl, wt) = self.spine_weights[k];
                acc += c * (wl * lumbar + wt * thoracic).to_radians();
                bend[j] = Some((acc, 0.0));
            }
            let nn = joints.neck.len() as f32;
            for (k, &j) in joints.neck.iter().enumerate() {
                bend[j] = Some((acc * (1.0 - (k as f32 + 1.0) / (nn + 1.0)), 0.0));
            }
            bend[joints.head] = Some((0.0, 0.0));
            for (k, side) in Side::BOTH.into_iter().enumerate() {
                let s = joints.side(side);
                // A bone pointing down moves forward under a negative pitch; the hip's roll
                // swings the leg out, the knee keeps it, the ankle turns the foot back flat.
                bend[s.hip] = Some((-tau, roll[k]));
                bend[s.knee] = Some((tau, roll[k]));
                bend[s.ankle] = Some((0.0, 0.0));
                if let Some(u) = s.upper_arm {
                    bend[u] = Some((arm, 0.0));
                }
            }
            for j in 0..nj {
                let parent_bend =
                    self.parents[j].map_or((0.0, 0.0), |q| bend[q].unwrap_or((0.0, 0.0)));
                let Some(own) = bend[j] else {
                    bend[j] = Some(parent_bend);
                    continue;
                };
                if (own.0 - parent_bend.0).abs() < 1e-7 && (own.1 - parent_bend.1).abs() < 1e-7 {
                    continue;
                }
                // The turn from the parent's bend to this joint's (`B_parent⁻¹ · B_joint`: the
                // bent parent then carries it to `B_joint`), seen from the (undeformed) parent
                // frame.
                let world = self.bend(parent_bend).inverse() * self.bend(own);
                let local = match self.parents[j] {
                    Some(q) => {
                        let m = scratch.model.rotations[q];
                        m.inverse() * world * m
                    }
                    None => world,
                };
                out.rotations[j] = (local * out.rotations[j]).normalize();
            }
        }
    }
}

/// The local rotation of `side`'s ankle with the legs at rest and the foot flat: the mean
/// pose's ankle (`mean`, its model pose; `reference`, its local rotations) turned about the
/// flexion axis until the foot's heel and ball stand as they do when it is flat on the ground
/// (their [`GaitCycle::flat_height`]s). `None` where no turn of under 45° does it.
fn flat_ankle(
    base: &GaitCycle,
    mean: &ModelPose,
    reference: &[Quat],
    side: Side,
    axis: Vec3,
) -> Option<Quat> {
    use crate::motion::contact::Support;
    let ankle = base.joints().side(side).ankle;
    let heel = base.support_point(mean, side, Support::Heel);
    let ball = base.support_point(mean, side, Support::Toe);
    let want = base.flat_height(side, Support::Toe) - base.flat_height(side, Support::Heel);
    let theta = crate::motion::ik::turn_to_height(ball - heel, axis, want)?;
    if !theta.is_finite() || theta.abs() > std::f32::consts::FRAC_PI_4 {
        return None;
    }
    let parent = base
        .skeleton()
        .parent(ankle)
        .map_or(Quat::IDENTITY, |p| mean.rotations[p]);
    let turn = Quat::from_axis_angle(axis.normalize_or(Vec3::X), theta);
    Some((parent.inverse() * turn * parent * reference[ankle]).normalize())
}

/// The pitch group of each joint, assigned like [`Deformer::deform`] assigns pitches: the named
/// joints get theirs, in the same order (a later role wins), and every other joint inherits its
/// parent's.
fn pitch_groups(parents: &[Option<usize>], joints: &crate::motion::JointMap) -> Vec<u16> {
    const UNSET: u16 = u16::MAX;
    let mut g = vec![UNSET; parents.len()];
    g[joints.pelvis] = 1;
    for (k, &j) in joints.spine.iter().enumerate() {
        g[j] = (SPINE_GROUP + k) as u16;
    }
    for (k, &j) in joints.neck.iter().enumerate() {
        g[j] = (SPINE_GROUP + joints.spine.len() + k) as u16;
    }
    g[joints.head] = 0;
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        let s = joints.side(side);
        g[s.hip] = 2 + k as u16;
        g[s.knee] = 4 + k as u16;
        g[s.ankle] = 0;
        if let Some(u) = s.upper_arm {
            g[u] = 6;
        }
    }
    for j in 0..parents.len() {
        if g[j] == UNSET {
            g[j] = parents[j].map_or(0, |p| g[p]);
        }
    }
    g
}
