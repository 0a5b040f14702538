//! Whole aged walks: the base cycle sampled, deformed, travelling forward and foot-locked (the
//! paper's §2.4 done offline, plus a second-foot hold by IK), as a [`Clip`] of the base skeleton.

use glam::Vec3;

use super::PivotSelector;
use crate::age::{AgeParams, DeformScratch, Deformer};
use crate::motion::clip::Clip;
use crate::motion::contact::Support;
use crate::motion::cycle::BaseClip;
use crate::motion::ik::two_bone_ik;
use crate::motion::pose::{ModelPose, Pose, forward_kinematics};
use crate::motion::roles::Side;

/// A base clip with its deformer: everything needed to generate aged walks.
#[derive(Clone, Debug)]
pub struct WalkGenerator {
    /// The base cycle.
    pub base: BaseClip,
    /// Its deformer.
    pub deformer: Deformer,
}

impl WalkGenerator {
    /// Prepares generation from a base cycle.
    pub fn new(base: BaseClip) -> WalkGenerator {
        let deformer = Deformer::new(&base);
        WalkGenerator { base, deformer }
    }

    /// See [`generate_walk`].
    pub fn generate(&self, params: &AgeParams, cycles: usize) -> Clip {
        generate_walk(&self.base, &self.deformer, params, cycles)
    }
}

/// How long the hold of a lifted foot fades out (s).
const RELEASE_S: f32 = 0.1;

fn horizontal(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Foot locking over a sequence of frames: the root follows the pivot foot (horizontally) and
/// keeps its support point at the height it has in the undeformed base pose; the other planted
/// foot is held on its anchor by two-bone IK, released smoothly when it lifts; a swinging foot is
/// lifted by IK wherever it would pass lower than in the base pose.
#[derive(Clone, Debug, Default)]
pub struct FootLock {
    selector: PivotSelector,
    anchor: Vec3,
    anchor_offset: Vec3,
    offset: Vec3,
    held: [Option<(Support, Vec3)>; 2],
    release: [(Vec3, f32); 2],
}

impl FootLock {
    /// A lock with nothing planted yet.
    pub fn new() -> FootLock {
        FootLock::default()
    }

    /// The current horizontal correction of the root.
    pub fn offset(&self) -> Vec3 {
        self.offset
    }

    /// Locks one frame. `base_model` is the undeformed base pose (for ground heights), `pose` the
    /// deformed pose already carried along its travel; `model` is recomputed for the result.
    #[allow(
        clippy::too_many_arguments,
        reason = "one frame's full state, all needed"
    )]
    pub fn apply(
        &mut self,
        base: &BaseClip,
        flexion_axis: Vec3,
        base_model: &ModelPose,
        support: [Option<Support>; 2],
        dt: f32,
        pose: &mut Pose,
        model: &mut ModelPose,
    ) {
        let skel = base.skeleton();
        forward_kinematics(skel, pose, model);
        let (pivot, changed) = self.selector.update(support);
        // Height: the pivot's support point where it is in the base pose; else the lowest point.
        let dy = match pivot {
            Some(pv) => {
                base.support_point(base_model, pv.side, pv.support).y
                    - base.support_point(model, pv.side, pv.support).y
            }
            None => base.lowest_foot_point(base_model) - base.lowest_foot_point(model),
        };
        // Horizontal: the pivot's support point stays on its anchor.
        let mut shift = Vec3::new(0.0, if dy.is_finite() { dy } else { 0.0 }, 0.0);
        if let Some(pv) = pivot {
            let point = base.support_point(model, pv.side, pv.support);
            if changed {
                self.anchor = point;
                self.anchor_offset = self.offset;
            }
            self.offset = self.anchor_offset + horizontal(self.anchor - point);
        }
        shift += self.offset;
        pose.translations[0] += shift;
        for p in &mut model.positions {
            *p += shift;
        }
        // The other feet: hold planted ones on their anchors, release lifted ones smoothly.
        let mut touched = false;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let sj = base.joints().side(side);
            let chain = [sj.hip, sj.knee, sj.ankle];
            match support[i] {
                Some(s) => {
                    let point = base.support_point(model, side, s);
                    let ground = base.support_point(base_model, side, s).y;
                    // Horizontal position held from the plant; height as in the base pose now.
                    // A switch from heel to toe keeps the hold's displacement, so nothing pops.
                    let mut anchor = match self.held[i] {
                        Some((held_s, a)) if held_s == s => a,
                        Some(_) => point + self.release[i].0,
                        None => point,
                    };
                    anchor.y = ground;
                    self.held[i] = Some((s, anchor));
                    let is_pivot = pivot.is_some_and(|p| p.side == side);
                    let d = anchor - point;
                    if !is_pivot && d.length_squared() > 1e-12 {
                        let target = model.positions[sj.ankle] + d;
                        two_bone_ik(skel, pose, model, chain, target, flexion_axis);
                        touched = true;
                    }
                    self.release[i] = (if is_pivot { Vec3::ZERO } else { d }, 0.0);
                }
                None => {
                    self.held[i] = None;
                    let (d, t) = self.release[i];
                    let left = (1.0 - (t + dt) / RELEASE_S).max(0.0);
                    let mut shift = d * left;
                    // A swinging foot never goes lower than it is in the base pose (bent knees
                    // would otherwise dip it into the ground before touch-down).
                    let lift = [Support::Heel, Support::Toe]
                        .map(|s| {
                            base.support_point(base_model, side, s).y
                                - base.support_point(model, side, s).y
                        })
                        .into_iter()
                        .fold(0.0f32, f32::max);
                    shift.y = shift.y.max(lift);
                    if shift.length_squared() > 1e-12 {
                        let target = model.positions[sj.ankle] + shift;
                        two_bone_ik(skel, pose, model, chain, target, flexion_axis);
                        touched = true;
                    }
                    self.release[i] = (d, t + dt);
                }
            }
            if touched {
                forward_kinematics(skel, pose, model);
                touched = false;
            }
        }
    }
}

/// `cycles` gait cycles of the walk `params` describes, at the base clip's frame rate, starting
/// at the base cycle's left plant, travelling along +Z, with the planted feet locked.
pub fn generate_walk(
    base: &BaseClip,
    deformer: &Deformer,
    params: &AgeParams,
    cycles: usize,
) -> Clip {
    let (p, _) = params.clamped();
    let skel = base.skeleton();
    let nj = skel.len();
    let dt = base.frame_time();
    let cycle_time = base.duration() / p.tempo;
    let frames = (cycles.max(1) as f32 * cycle_time / dt).round() as usize + 1;
    let travel_per_cycle = base.stride() * (1.0 - p.stride_reduction);

    let mut sample = Pose::default();
    let mut pose = Pose::default();
    let mut scratch = DeformScratch::default();
    let mut base_model = ModelPose::for_skeleton(skel);
    let mut model = ModelPose::for_skeleton(skel);
    let mut lock = FootLock::new();
    let mut rotations = Vec::with_capacity(frames * nj);
    let mut translations = Vec::with_capacity(frames * nj);
    for f in 0..frames {
        let cycles_done = f as f32 * dt / cycle_time;
        let phase = cycles_done.fract();
        base.sample(phase, &mut sample);
        forward_kinematics(skel, &sample, &mut base_model);
        deformer.deform(base, &sample, &p, &mut pose, &mut scratch);
        pose.translations[0] += travel_per_cycle * cycles_done;
        let support = [
            base.support_at(Side::Left, phase),
            base.support_at(Side::Right, phase),
        ];
        lock.apply(
            base,
            deformer.flexion_axis(),
            &base_model,
            support,
            dt,
            &mut pose,
            &mut model,
        );
        rotations.extend_from_slice(&pose.rotations);
        translations.extend_from_slice(&pose.translations);
    }
    Clip::new(skel.clone(), dt, rotations, translations)
        .expect("the deformation keeps every value finite")
}
