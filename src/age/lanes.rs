//! The runtime deformation of four agents at once: [`Deformer::deform_model_lanes`] computes
//! the same joint of [`LANES`] agents in one set of SIMD registers (structure of arrays across
//! agents: each `Vec4` holds one coordinate of four agents).
//!
//! It is the arithmetic of [`Deformer::deform_model`] written lane-wise: sample by normalised
//! lerp, scale the leg and arm swing by the corrected lerp ([`super::fast_slerp`]), shrink the
//! travel joints' sway, compose the posture bend, forward kinematics. The agents of one call
//! share the skeleton (one [`Deformer`] and base cycle) and nothing else: each lane has its own
//! phase and its own [`PreparedDeform`] (posture, curvature, stride, arms, width, warp, this
//! frame's motion scale).
//!
//! Every operation is element-wise, and where the scalar path branches on a lane's value (a
//! swing factor of exactly 1, a lerp too long for the Newton normalisation) the lanes compute
//! both and select per lane: a lane's result depends on its own inputs alone, bit for bit,
//! whatever its neighbours are and in whichever lane it sits. That is what makes a crowd's
//! joints independent of its size, its order and the number of threads
//! (`tests/lanes.rs`). `glam`'s `Vec4` is an SSE2 register on `x86_64` (a NEON one on `AArch64`,
//! plain `f32`s elsewhere), so no `unsafe` and no extra dependency.

use glam::{BVec4A, Quat, Vec3, Vec4};

use super::deform::{
    Deformer, JointSet, JointStep, NO_PARENT, PreparedDeform, SLERP_GUESS, SLERP_KA, SLERP_KB,
    SLERP_NEWTON_RANGE, Scaling,
};
use crate::motion::cycle::GaitCycle;
use crate::motion::pose::ModelPose;
use crate::motion::x4::{QuatX4, Vec3X4};

/// Agents per call of [`Deformer::deform_model_lanes`].
pub const LANES: usize = crate::motion::x4::LANES;

/// `v` normalised by `1/√n2`, `n2` its squared length: by `newton` (an approximation of
/// `1/√n2` good where `in_range`), else exactly, chosen per lane; the exact root is computed
/// only when some lane needs it.
#[inline(always)]
fn normalised(v: &QuatX4, n2: Vec4, in_range: BVec4A, newton: Vec4) -> QuatX4 {
    if in_range.all() {
        return v.scale(newton);
    }
    let exact = v.scale(n2.sqrt().recip());
    QuatX4::select(in_range, &v.scale(newton), &exact)
}

/// [`super::deform`]'s `nlerp`, lane-wise: neighbouring frames, sign aligned, one Newton step.
#[inline(always)]
fn nlerp(a: &QuatX4, b: &QuatX4, t: Vec4) -> QuatX4 {
    let sign = Vec4::select(a.dot(b).cmplt(Vec4::ZERO), Vec4::NEG_ONE, Vec4::ONE);
    let v = a.lerp(&b.scale(sign), t);
    let n2 = v.dot(&v);
    let in_range = (n2 - Vec4::ONE).abs().cmplt(Vec4::splat(1e-3));
    normalised(&v, n2, in_range, Vec4::splat(1.5) - Vec4::splat(0.5) * n2)
}

/// [`super::fast_slerp`], lane-wise: `a` is the same in every lane (a joint's reference).
#[inline(always)]
fn fast_slerp(a: &QuatX4, b: &QuatX4, t: Vec4) -> QuatX4 {
    let ca = a.dot(b);
    let d = ca.abs();
    let s = Vec4::splat;
    let [a0, a1, a2, a3] = SLERP_KA.map(s);
    let [b0, b1, b2] = SLERP_KB.map(s);
    let ka = a0 + d * (a1 + d * (a2 - d * a3));
    let kb = b0 + d * (b1 + d * b2);
    let h = t - s(0.5);
    let k = ka * h * h + kb;
    let ot = t + t * h * (t - s(1.0)) * k;
    let sign = Vec4::select(ca.cmplt(Vec4::ZERO), Vec4::NEG_ONE, Vec4::ONE);
    let v = a.lerp(&b.scale(sign), ot);
    let u = s(1.0) - ot;
    let n2 = u * u + ot * ot + s(2.0) * ot * u * d;
    let in_range =
        n2.cmpge(s(*SLERP_NEWTON_RANGE.start())) & n2.cmple(s(*SLERP_NEWTON_RANGE.end()));
    let mut y = s(SLERP_GUESS.0) - s(SLERP_GUESS.1) * n2;
    for _ in 0..3 {
        y *= s(1.5) - s(0.5) * n2 * y * y;
    }
    normalised(&v, n2, in_range, y)
}

/// Reusable buffers of [`Deformer::deform_model_lanes`]: one per thread, not per agent.
#[derive(Clone, Debug, Default)]
pub struct LaneScratch {
    rotations: Vec<QuatX4>,
    positions: Vec<Vec3X4>,
    /// Per bend edge, every lane's turn (identity for a lane with no bend).
    delta: Vec<QuatX4>,
    /// Per joint step, its constants in every lane (the scaling reference, the constant
    /// offset), for the deformer and joint set named.
    constants: Vec<(QuatX4, Vec3X4)>,
    constants_for: Option<(u64, JointSet)>,
}

impl Deformer {
    /// [`Deformer::deform_model`] for [`LANES`] agents of this deformer's skeleton at once:
    /// lane `k` samples `base` at `phases[k]`, deforms by `prepared[k]` and writes its model
    /// pose into `out[k]`. Each lane's pose is within a few micrometres of what
    /// [`Deformer::deform_model`] gives for it, and depends on that lane's inputs alone (the
    /// same in any lane, beside any other agents). To deform fewer agents, repeat one agent's
    /// inputs in the spare lanes and give them spare output buffers.
    /// Allocation-free once `out` and `scratch` have their sizes.
    pub fn deform_model_lanes(
        &self,
        base: &GaitCycle,
        phases: [f32; LANES],
        prepared: [&PreparedDeform; LANES],
        joint_set: JointSet,
        scratch: &mut LaneScratch,
        out: [&mut ModelPose; LANES],
    ) {
        let (steps, copied): (&[JointStep], &[(usize, usize)]) = match joint_set {
            JointSet::All => (&self.steps_all, &[]),
            JointSet::NoFingers => (&self.steps_drawn, &self.copied),
        };
        let nj = self.parents.len();
        if scratch.constants_for != Some((self.id, joint_set)) {
            scratch.constants = steps
                .iter()
                .map(|s| {
                    (
                        QuatX4::gather([s.reference; LANES]),
                        Vec3X4::splat(s.offset.into()),
                    )
                })
                .collect();
            scratch.constants_for = Some((self.id, joint_set));
        }
        scratch.rotations.resize(nj, QuatX4::IDENTITY);
        scratch.positions.resize(nj, Vec3X4::splat(Vec3::ZERO));
        // Every lane's bend per edge.
        scratch.delta.clear();
        for e in 0..self.edges.len() {
            let lane = |k: usize| {
                let p = prepared[k];
                match p.delta.get(e) {
                    Some(&d) if p.bent => d,
                    _ => Quat::IDENTITY,
                }
            };
            scratch
                .delta
                .push(QuatX4::gather([lane(0), lane(1), lane(2), lane(3)]));
        }
        let pairs = phases.map(|p| base.frame_pair(p));
        let w = Vec4::from_array(pairs.map(|(_, _, w)| w));
        let r0 = pairs.map(|(f0, _, _)| base.rotations(f0));
        let r1 = pairs.map(|(_, f1, _)| base.rotations(f1));
        let t0 = pairs.map(|(f0, _, _)| base.translations(f0));
        let t1 = pairs.map(|(_, f1, _)| base.translations(f1));
        let keep_leg = Vec4::from_array(prepared.map(|p| p.keep_leg * p.motion_scale.0));
        let keep_arm = Vec4::from_array(prepared.map(|p| p.keep_arm * p.motion_scale.1));
        let leg_unscaled = keep_leg.cmpeq(Vec4::ONE);
        let keep_age = Vec4::from_array(prepared.map(|p| p.keep_leg));
        let keep_motion = Vec4::from_array(prepared.map(|p| p.motion_scale.0));
        let (age_unscaled, motion_unscaled) =
            (keep_age.cmpeq(Vec4::ONE), keep_motion.cmpeq(Vec4::ONE));
        let arm_unscaled = keep_arm.cmpeq(Vec4::ONE);
        for (s, (reference, offset)) in steps.iter().zip(&scratch.constants) {
            let j = s.joint as usize;
            let a = QuatX4::gather([r0[0][j], r0[1][j], r0[2][j], r0[3][j]]);
            let b = QuatX4::gather([r1[0][j], r1[1][j], r1[2][j], r1[3][j]]);
            let mut q = nlerp(&a, &b, w);
            let scaled = match s.scaling {
                Scaling::Leg => Some((keep_leg, leg_unscaled)),
                Scaling::Arm => Some((keep_arm, arm_unscaled)),
                Scaling::Ankle => {
                    // Towards the mean by the age, then towards the flat rest by the motion.
                    if !age_unscaled.all() {
                        q = QuatX4::select(age_unscaled, &q, &fast_slerp(reference, &q, keep_age));
                    }
                    if !motion_unscaled.all() {
                        let rest = QuatX4::gather([s.rest; LANES]);
                        q = QuatX4::select(
                            motion_unscaled,
                            &q,
                            &fast_slerp(&rest, &q, keep_motion),
                        );
                    }
                    None
                }
                Scaling::Keep => None,
            };
            if let Some((keep, unscaled)) = scaled
                && !unscaled.all()
            {
                q = QuatX4::select(unscaled, &q, &fast_slerp(reference, &q, keep));
            }
            let mut t = if s.animated {
                let a = Vec3X4::gather([t0[0][j], t0[1][j], t0[2][j], t0[3][j]]);
                let b = Vec3X4::gather([t1[0][j], t1[1][j], t1[2][j], t1[3][j]]);
                a.add(&b.sub(&a).scale(w))
            } else {
                *offset
            };
            if s.travel != 0 && !leg_unscaled.all() {
                // The sway about the mean, scaled in the model's horizontal plane.
                let tj = &self.travel[usize::from(s.travel - 1)];
                let parent = QuatX4::gather([tj.parent; LANES]);
                let inverse = QuatX4::gather([tj.parent.inverse(); LANES]);
                let mean = Vec3X4::splat(tj.mean);
                let mut sway = parent.rotate(&t.sub(&mean));
                sway.x *= keep_leg;
                sway.z *= keep_leg;
                let shrunk = mean.add(&inverse.rotate(&sway));
                t = Vec3X4::select(leg_unscaled, &t, &shrunk);
            }
            let (mut rot, pos) = if s.parent == NO_PARENT {
                (q, t)
            } else {
                let p = s.parent as usize;
                let pr = scratch.rotations[p];
                (pr.mul(&q), scratch.positions[p].add(&pr.rotate(&t)))
            };
            if s.edge != 0 {
                rot = scratch.delta[usize::from(s.edge - 1)].mul(&rot);
            }
            scratch.rotations[j] = rot;
            scratch.positions[j] = pos;
        }
        let [o0, o1, o2, o3] = out;
        let mut out = [o0, o1, o2, o3];
        for o in out.iter_mut() {
            o.positions.resize(nj, Vec3::ZERO);
            o.rotations.resize(nj, Quat::IDENTITY);
        }
        for s in steps {
            let j = s.joint as usize;
            let rots = scratch.rotations[j].scatter();
            let poss = scratch.positions[j].scatter();
            for (k, o) in out.iter_mut().enumerate() {
                o.rotations[j] = rots[k];
                o.positions[j] = poss[k];
            }
        }
        for o in out.iter_mut() {
            for &(j, h) in copied {
                o.positions[j] = o.positions[h];
                o.rotations[j] = o.rotations[h];
            }
        }
    }
}
