//! Analytic two-bone inverse kinematics (hip–knee–ankle), used to hold a planted foot that the
//! root cannot hold (the second foot in double support).

use glam::{DVec3, Quat, Vec3};

use super::pose::ModelPose;
use super::skeleton::Skeleton;

/// A hip–knee–ankle chain with the joints each part of the solve moves, found once per skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct LegChain {
    /// The chain's root (hip), middle (knee) and end (ankle) joints.
    pub joints: [usize; 3],
    /// Joints under the root but not under the middle joint (turn with the thigh).
    upper: Vec<usize>,
    /// Joints under the middle joint but not under the end (turn with the shank).
    lower: Vec<usize>,
    /// Joints under the end (the foot's: they move with it, unturned).
    below: Vec<usize>,
}

impl LegChain {
    /// The chain `root → mid → end` of `skeleton` (each an ancestor of the next).
    pub fn new(skeleton: &Skeleton, [root, mid, end]: [usize; 3]) -> LegChain {
        let under = |a: usize, j: usize| a != j && skeleton.is_ancestor(a, j);
        let n = skeleton.len();
        LegChain {
            joints: [root, mid, end],
            upper: (0..n)
                .filter(|&j| under(root, j) && j != mid && !under(mid, j))
                .collect(),
            lower: (0..n)
                .filter(|&j| under(mid, j) && j != end && !under(end, j))
                .collect(),
            below: (0..n).filter(|&j| under(end, j)).collect(),
        }
    }
}

/// The shortest rotation from unit vector `from` to `to`. Unlike glam's `from_rotation_arc`,
/// which returns the identity below about 7e-4 rad in `f32` (0.3 mm at the end of a 45 cm
/// bone), it keeps tiny turns: the cross product is exact enough there.
fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    let w = 1.0 + from.dot(to);
    if w < 1e-6 {
        return Quat::from_rotation_arc(from, to);
    }
    let c = from.cross(to);
    Quat::from_xyzw(c.x, c.y, c.z, w).normalize()
}

/// Moves the chain's end joint to `target` (model space) by turning the root and middle joints,
/// keeping the chain's bending plane and the end joint's rotation in model space (so a foot keeps
/// its angle). Works on the model pose directly: the thigh's and shank's joints are turned
/// rigidly and the foot's joints carried, so no forward kinematics has to follow. A target out of
/// reach is approached as far as the bones allow.
///
/// The solve is in `f32`, with the knee's height off the hip–target line from a factored form
/// of the law of cosines (`la² − x² = (la + x)(lb − la + d)(la + lb − d) / 2d`), which keeps its
/// precision near a straight knee where `sqrt(1 − cos²)` loses it; [`two_bone_ik_reference`]
/// is the same solve in `f64` by the cosine form, which the tests hold it to (0.01 mm).
pub fn two_bone_ik(model: &mut ModelPose, chain: &LegChain, target: Vec3, fallback_normal: Vec3) {
    let [root, mid, end] = chain.joints;
    let (h, k) = (model.positions[root], model.positions[mid]);
    let (thigh, shank) = (k - h, model.positions[end] - k);
    let (la, lb) = (thigh.length(), shank.length());
    let to_target = target - h;
    if la < 1e-6 || lb < 1e-6 || !to_target.is_finite() {
        return;
    }
    // Divisions and square roots are the solve's latency: each is taken once, as a reciprocal.
    let len = to_target.length();
    let dir = if len > 1e-12 {
        to_target * len.recip()
    } else {
        Vec3::NEG_Y
    };
    let d = len.clamp((la - lb).abs() + 1e-5, la + lb - 1e-5);
    // Bend towards where the knee is now, off the hip–target line. The second projection takes
    // out what rounding leaves along the line (a share of it when the knee is nearly straight).
    let off = thigh - dir * thigh.dot(dir);
    let off = off - dir * off.dot(dir);
    let off2 = off.length_squared();
    let perp = if off2 > 1e-12 {
        off * off2.sqrt().recip()
    } else {
        fallback_normal.cross(dir).normalize_or(Vec3::Z)
    };
    // The knee at `x` along the line and `y` off it: every factor of y² is positive (d is
    // clamped inside the triangle inequality), each a sum of lengths without cancellation.
    let half_inv_d = 0.5 / d;
    let x = (la * la - lb * lb + d * d) * half_inv_d;
    let y2 = (la + x) * (lb - la + d) * (la + lb - d) * half_inv_d;
    let k_new = h + dir * x + perp * y2.max(0.0).sqrt();
    let t_new = h + dir * d;
    turn_leg(model, chain, k_new, t_new, [la.recip(), lb.recip()]);
}

/// [`two_bone_ik`] solved in `f64` by the law of cosines: the readable reference the `f32`
/// solve is tested and benchmarked against (same interface, same result within 0.01 mm).
pub fn two_bone_ik_reference(
    model: &mut ModelPose,
    chain: &LegChain,
    target: Vec3,
    fallback_normal: Vec3,
) {
    let [root, mid, end] = chain.joints;
    let (h, k, a) = (
        model.positions[root].as_dvec3(),
        model.positions[mid].as_dvec3(),
        model.positions[end].as_dvec3(),
    );
    let (la, lb) = ((k - h).length(), (a - k).length());
    let to_target = target.as_dvec3() - h;
    if la < 1e-6 || lb < 1e-6 || !to_target.is_finite() {
        return;
    }
    let dir = to_target.normalize_or(DVec3::NEG_Y);
    let d = to_target
        .length()
        .clamp((la - lb).abs() + 1e-5, la + lb - 1e-5);
    let off = (k - h) - dir * (k - h).dot(dir);
    let perp = if off.length_squared() > 1e-14 {
        off.normalize()
    } else {
        fallback_normal.as_dvec3().cross(dir).normalize_or(DVec3::Z)
    };
    let cos_hip = ((la * la + d * d - lb * lb) / (2.0 * la * d)).clamp(-1.0, 1.0);
    let sin_hip = (1.0 - cos_hip * cos_hip).max(0.0).sqrt();
    let k_new = h + la * (dir * cos_hip + perp * sin_hip);
    let t_new = h + dir * d;
    let inv = [la.recip() as f32, lb.recip() as f32];
    turn_leg(model, chain, k_new.as_vec3(), t_new.as_vec3(), inv);
}

/// Turns the thigh so the knee goes to `k_new` and the shank so the ankle goes towards `t_new`,
/// carrying every joint of the chain: the thigh's and shank's joints rigidly, the foot's moved
/// with the ankle, unturned. `inv_lengths` are the reciprocal lengths of thigh and shank (the
/// new bones have them by construction). The turns are accurate in `f32` (1e-7 rad: a fraction
/// of a micrometre at the foot); model rotations are rebuilt every frame, so the products need
/// no renormalising.
fn turn_leg(
    model: &mut ModelPose,
    chain: &LegChain,
    k_new: Vec3,
    t_new: Vec3,
    inv_lengths: [f32; 2],
) {
    let [root, mid, end] = chain.joints;
    let [inv_la, inv_lb] = inv_lengths;
    let (h, k) = (model.positions[root], model.positions[mid]);
    let r1 = rotation_arc((k - h) * inv_la, (k_new - h) * inv_la);
    let shank = r1 * ((model.positions[end] - k) * inv_lb);
    let r2 = rotation_arc(shank, (t_new - k_new) * inv_lb);
    let r21 = r2 * r1;
    model.rotations[root] = r1 * model.rotations[root];
    for &j in &chain.upper {
        model.positions[j] = h + r1 * (model.positions[j] - h);
        model.rotations[j] = r1 * model.rotations[j];
    }
    model.positions[mid] = k_new;
    model.rotations[mid] = r21 * model.rotations[mid];
    for &j in &chain.lower {
        model.positions[j] = k_new + r21 * (model.positions[j] - k);
        model.rotations[j] = r21 * model.rotations[j];
    }
    let a_old = model.positions[end];
    let a_new = k_new + r21 * (a_old - k);
    model.positions[end] = a_new;
    let shift = a_new - a_old;
    for &j in &chain.below {
        model.positions[j] += shift;
    }
}

/// How far the chain's root can be from its end joint with the middle joint a little short of
/// straight (0.999 of the two bones' lengths, as they are in `model`).
pub fn leg_reach(model: &ModelPose, chain: &LegChain) -> f32 {
    let [root, mid, end] = chain.joints;
    let (h, k, a) = (
        model.positions[root],
        model.positions[mid],
        model.positions[end],
    );
    ((k - h).length() + (a - k).length()) * 0.999
}

/// The part of `shift` (model space) the chain's end joint can be moved by and still be reached:
/// `shift` itself when the hip can reach the moved end joint, else the fraction of it that
/// brings the end joint to the edge of the leg's reach (a little short of straight).
pub fn reachable_shift(model: &ModelPose, chain: &LegChain, shift: Vec3) -> Vec3 {
    let [root, _, end] = chain.joints;
    let (h, a) = (model.positions[root], model.positions[end]);
    let reach = leg_reach(model, chain);
    let to = a + shift - h;
    if to.length_squared() <= reach * reach || !to.is_finite() {
        return shift;
    }
    // |a - h + t·shift| = reach: the larger root of a quadratic in t, clamped to 0..1.
    let o = a - h;
    let (qa, qb, qc) = (
        shift.dot(shift),
        2.0 * o.dot(shift),
        o.dot(o) - reach * reach,
    );
    if qa < 1e-12 {
        return shift;
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return Vec3::ZERO;
    }
    let t = ((-qb + disc.sqrt()) / (2.0 * qa)).clamp(0.0, 1.0);
    shift * t
}

/// Turns the chain's end joint (the foot) by `turn` (model space) about its own position, with
/// every joint under it: the rest of the chain stays where it is.
pub fn turn_end(model: &mut ModelPose, chain: &LegChain, turn: Quat) {
    let end = chain.joints[2];
    let a = model.positions[end];
    model.rotations[end] = turn * model.rotations[end];
    for &j in &chain.below {
        model.positions[j] = a + turn * (model.positions[j] - a);
        model.rotations[j] = turn * model.rotations[j];
    }
}

/// The turn about `axis` (unit, horizontal or not) of smallest size that brings the point `v`
/// (relative to a point on the axis) to height `want` above that point; `None` if no turn
/// reaches it.
pub(crate) fn turn_to_height(v: Vec3, axis: Vec3, want: f32) -> Option<f32> {
    turn_to_nearest_height(v, axis, want)
        .filter(|&(_, reached)| reached)
        .map(|(turn, _)| turn)
}

/// The turn about `axis` of smallest size that brings the point `v` (relative to a point on the
/// axis) to the height nearest `want` that a turn reaches, and whether that is `want`; `None`
/// if `v` lies on the axis (no turn moves it).
pub(crate) fn turn_to_nearest_height(v: Vec3, axis: Vec3, want: f32) -> Option<(f32, bool)> {
    let a = axis.normalize_or(Vec3::X);
    let along = a * a.dot(v);
    let d = v - along;
    // Height of the turned point: y(θ) = along.y + A cos θ + B sin θ = along.y + R sin(θ + φ).
    let (ay, by) = (d.y, a.cross(d).y);
    let r = (ay * ay + by * by).sqrt();
    if r < 1e-6 {
        return None;
    }
    let x = (want - along.y) / r;
    let reached = (-1.0..=1.0).contains(&x);
    let w = x.clamp(-1.0, 1.0).asin();
    let phi = ay.atan2(by);
    let (t1, t2) = (
        super::cycle::wrap_angle(w - phi),
        super::cycle::wrap_angle(std::f32::consts::PI - w - phi),
    );
    Some((if t1.abs() <= t2.abs() { t1 } else { t2 }, reached))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::pose::{Pose, forward_kinematics, local_pose_from_model};
    use crate::motion::skeleton::{Channels, Joint};

    fn leg() -> Skeleton {
        let j = |name: &str, parent: Option<usize>, offset: Vec3| Joint {
            name: name.into(),
            parent,
            offset,
            channels: Channels::zyx(),
            end_site: None,
        };
        Skeleton::new(vec![
            j("pelvis", None, Vec3::new(0.0, 1.0, 0.0)),
            j("hip", Some(0), Vec3::new(0.1, 0.0, 0.0)),
            j("knee", Some(1), Vec3::new(0.0, -0.45, 0.0)),
            j("ankle", Some(2), Vec3::new(0.0, -0.45, 0.0)),
            j("toe", Some(3), Vec3::new(0.0, -0.05, 0.12)),
        ])
        .unwrap()
    }

    #[test]
    fn reaches_a_target_keeps_bones_and_foot_rotation() {
        let s = leg();
        let mut pose = Pose::rest(&s);
        pose.rotations[0] = Quat::from_rotation_y(0.4);
        pose.rotations[2] = Quat::from_rotation_x(-0.3); // a slightly bent knee
        pose.rotations[3] = Quat::from_rotation_x(0.2);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &pose, &mut m);
        let foot_rot = m.rotations[3];
        let target = m.positions[3] + Vec3::new(0.05, 0.08, 0.1);
        let chain = LegChain::new(&s, [1, 2, 3]);
        two_bone_ik(&mut m, &chain, target, Vec3::X);
        // The model pose stays a consistent pose of the skeleton: back to locals and forward
        // again gives the same joints (the toe carried along with the foot).
        let mut again = ModelPose::default();
        let mut local = pose.clone();
        local_pose_from_model(&s, &m, &mut local);
        forward_kinematics(&s, &local, &mut again);
        for j in 0..s.len() {
            assert!(
                (again.positions[j] - m.positions[j]).length() < 1e-5,
                "joint {j}"
            );
            assert!(
                again.rotations[j].dot(m.rotations[j]).abs() > 1.0 - 1e-6,
                "joint {j}"
            );
        }
        assert!(
            (m.positions[3] - target).length() < 1e-4,
            "{:?} vs {target:?}",
            m.positions[3]
        );
        assert!(((m.positions[2] - m.positions[1]).length() - 0.45).abs() < 1e-5);
        assert!(((m.positions[3] - m.positions[2]).length() - 0.45).abs() < 1e-5);
        assert!(m.rotations[3].dot(foot_rot).abs() > 1.0 - 1e-6);
    }

    #[test]
    fn reaches_a_target_a_tenth_of_a_millimetre_away() {
        // Tiny corrections are the common case (a planted foot held each frame); a rotation arc
        // that snaps small turns to zero would leave them undone.
        let s = leg();
        let mut pose = Pose::rest(&s);
        pose.rotations[2] = Quat::from_rotation_x(-0.4);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &pose, &mut m);
        let chain = LegChain::new(&s, [1, 2, 3]);
        for d in [Vec3::new(1e-4, 0.0, 0.0), Vec3::new(0.0, 5e-5, 5e-5)] {
            let mut moved = m.clone();
            let target = m.positions[3] + d;
            two_bone_ik(&mut moved, &chain, target, Vec3::X);
            let miss = (moved.positions[3] - target).length();
            assert!(miss < 2e-6, "{d:?}: missed by {miss}");
        }
    }

    #[test]
    fn the_f32_solve_equals_the_f64_reference_also_near_a_straight_knee() {
        // Knees from straight (0) to deeply bent, targets from a hundredth of a millimetre away
        // to out of reach, in every direction: the fast solve puts every joint where the f64
        // reference does, to 0.01 mm (the cosine form in f32 misses that near a straight knee:
        // 0.015 mm at the first case).
        let s = leg();
        let chain = LegChain::new(&s, [1, 2, 3]);
        let mut seed = 0x2545_f491_u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let (mut worst, mut worst_turn, mut near_straight, mut straight) = (0.0_f32, 0.0_f32, 0, 0);
        for case in 0..4000 {
            let mut pose = Pose::rest(&s);
            pose.rotations[1] = Quat::from_euler(
                glam::EulerRot::XYZ,
                next() - 0.5,
                next() - 0.5,
                0.5 * (next() - 0.5),
            );
            let bend = match case % 4 {
                0 => 0.0,
                1 => 0.02 + 0.05 * next(),
                2 => 0.1 * next(),
                _ => 2.0 * next(),
            };
            pose.rotations[2] = Quat::from_rotation_x(-bend);
            let mut m = ModelPose::default();
            forward_kinematics(&s, &pose, &mut m);
            let dir = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            let size = [1e-5, 1e-3, 0.03, 0.3][case / 4 % 4];
            let target = m.positions[3] + dir * size;
            if (target - m.positions[1]).length() > 0.899 {
                near_straight += 1;
            }
            let (mut fast, mut slow) = (m.clone(), m.clone());
            two_bone_ik(&mut fast, &chain, target, Vec3::X);
            two_bone_ik_reference(&mut slow, &chain, target, Vec3::X);
            // How far the knee is off the hip–target line: below 5 mm (a knee within about
            // 1.3° of straight) the bending plane is rounding noise in either solve, and only
            // the reach is compared (no walk locks a leg that straight).
            let (h, line) = (m.positions[1], (target - m.positions[1]).normalize());
            let thigh = m.positions[2] - h;
            if (thigh - line * thigh.dot(line)).length() < 5e-3 {
                let reached = |p: &ModelPose| (p.positions[3] - h).length();
                let e = (reached(&fast) - reached(&slow)).abs();
                assert!(e < 1e-5, "case {case}: reach {e} m apart");
                for p in [&fast, &slow] {
                    assert!(((p.positions[2] - p.positions[1]).length() - 0.45).abs() < 1e-5);
                    assert!(((p.positions[3] - p.positions[2]).length() - 0.45).abs() < 1e-5);
                }
                straight += 1;
                continue;
            }
            for j in 0..s.len() {
                let e = (fast.positions[j] - slow.positions[j]).length();
                assert!(e < 1e-5, "case {case}, joint {j}: {e} m apart");
                worst = worst.max(e);
                let (q, r) = (fast.rotations[j], slow.rotations[j]);
                let turn = 2.0 * (q - r * q.dot(r).signum()).length(); // rad, for small turns
                assert!(
                    turn < 5e-5,
                    "case {case}, joint {j}: turned {turn} rad apart"
                );
                worst_turn = worst_turn.max(turn);
            }
        }
        assert!(
            near_straight > 200,
            "only {near_straight} targets near full reach"
        );
        assert!(
            straight < 1500,
            "{straight} of 4000 cases with a straight knee"
        );
        eprintln!("worst joint difference {worst:e} m, {worst_turn:e} rad; {straight} straight");
    }

    #[test]
    fn out_of_reach_stretches_without_nan() {
        let s = leg();
        let pose = Pose::rest(&s);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &pose, &mut m);
        let chain = LegChain::new(&s, [1, 2, 3]);
        two_bone_ik(&mut m, &chain, Vec3::new(0.1, -5.0, 0.0), Vec3::X);
        assert!(m.is_finite());
        assert!(m.positions[3].y < 0.2);
    }
}
