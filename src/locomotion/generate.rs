//! Whole aged walks: the base cycle sampled, deformed, travelling forward and pivot-foot
//! corrected (the paper's §2.4, offline), as a [`Clip`] of the base skeleton.

use glam::Vec3;

use super::PivotSelector;
use crate::age::{AgeParams, DeformScratch, Deformer};
use crate::motion::clip::Clip;
use crate::motion::cycle::BaseClip;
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

/// `cycles` gait cycles of the walk `params` describes, at the base clip's frame rate, starting
/// at the base cycle's left plant, travelling along +Z, with the stance foot pinned.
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
    let mut model = ModelPose::for_skeleton(skel);
    let mut selector = PivotSelector::new();
    let mut anchor = Vec3::ZERO; // the pinned point, in the uncorrected clip
    let mut anchor_offset = Vec3::ZERO; // the correction when it was anchored
    let mut offset = Vec3::ZERO;
    let mut rotations = Vec::with_capacity(frames * nj);
    let mut translations = Vec::with_capacity(frames * nj);
    for f in 0..frames {
        let cycles_done = f as f32 * dt / cycle_time;
        let phase = cycles_done.fract();
        base.sample(phase, &mut sample);
        deformer.deform(base, &sample, &p, &mut pose, &mut scratch);
        pose.translations[0] += travel_per_cycle * cycles_done;
        forward_kinematics(skel, &pose, &mut model);
        let support = [
            base.support_at(Side::Left, phase),
            base.support_at(Side::Right, phase),
        ];
        let (pivot, changed) = selector.update(support);
        if let Some(pv) = pivot {
            let point = base.support_point(&model, pv.side, pv.support);
            if changed {
                anchor = point;
                anchor_offset = offset;
            }
            let d = anchor - point;
            offset = anchor_offset + Vec3::new(d.x, 0.0, d.z);
        }
        pose.translations[0] += offset;
        rotations.extend_from_slice(&pose.rotations);
        translations.extend_from_slice(&pose.translations);
    }
    Clip::new(skel.clone(), dt, rotations, translations)
        .expect("the deformation keeps every value finite")
}
