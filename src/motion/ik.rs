//! Analytic two-bone inverse kinematics (hip–knee–ankle), used to hold a planted foot that the
//! root cannot hold (the second foot in double support).

use glam::{BVec4A, DVec3, Quat, Vec3, Vec4};

use super::pose::ModelPose;
use super::skeleton::Skeleton;
use super::x4::{LANES, QuatX4, Vec3X4};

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
    let from = model.positions[chain.joints[2]];
    solve_leg(model, chain, from, target, fallback_normal);
}

/// Moves the chain's end joint (the foot) to `to` (model space) with every joint under it,
/// unturned, and leaves the thigh and shank where they are: the leg is solved for the foot's
/// new place later, once, by [`solve_leg_to_end`], however often the foot moved. Where the
/// foot can be reached, the two together put every joint where [`two_bone_ik`] to the same
/// place would (to rounding, and with the knee bending in the plane it had before the first
/// move).
pub fn carry_end(model: &mut ModelPose, chain: &LegChain, to: Vec3) {
    let end = chain.joints[2];
    let shift = to - model.positions[end];
    model.positions[end] = to;
    for &j in &chain.below {
        model.positions[j] += shift;
    }
}

/// Turns the thigh and shank so the leg reaches its end joint where [`carry_end`] left it;
/// `from` is where the end joint was when the leg last held it (before the first carry). A
/// place out of reach is approached as far as the bones allow, the foot's joints carried back
/// to where the leg ends.
pub fn solve_leg_to_end(
    model: &mut ModelPose,
    chain: &LegChain,
    from: Vec3,
    fallback_normal: Vec3,
) {
    let target = model.positions[chain.joints[2]];
    solve_leg(model, chain, from, target, fallback_normal);
}

/// The solve of [`two_bone_ik`] for a leg whose end joint was at `from` (its shank from the
/// knee to there), the end joint and the joints under it placed where the leg then ends.
fn solve_leg(
    model: &mut ModelPose,
    chain: &LegChain,
    from: Vec3,
    target: Vec3,
    fallback_normal: Vec3,
) {
    let [root, mid, _] = chain.joints;
    let (h, k) = (model.positions[root], model.positions[mid]);
    let (thigh, shank) = (k - h, from - k);
    let (la, lb) = (thigh.length(), shank.length());
    let to_target = target - h;
    // (Bones under 1e-5 m would cross the clamp's bounds below, a panic.)
    if la < 1e-5 || lb < 1e-5 || !to_target.is_finite() {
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
    turn_leg(model, chain, from, k_new, t_new, [la.recip(), lb.recip()]);
}

/// [`solve_leg_to_end`] for the same leg (`chain`) of `LANES` (4) poses of one skeleton at once,
/// a pose per SIMD lane: `from[k]` is where pose `k`'s end joint was before its foot was
/// carried, `None` for a pose whose leg is not to be solved (left as it is). The arithmetic
/// is [`solve_leg_to_end`]'s, lane-wise: where it branches on a lane's value (a target on the
/// hip, a knee on the hip–target line, a bone turned nearly half round) the lanes compute both
/// ways and select per lane, so each pose's joints depend on its own inputs alone, bit for bit,
/// whatever the other lanes hold. They equal the scalar solve's to rounding (the sums in another order).
pub fn solve_legs_to_end_x4(
    models: &mut [ModelPose; LANES],
    chain: &LegChain,
    from: [Option<Vec3>; LANES],
    fallback_normal: Vec3,
) {
    if from == [None; LANES] {
        return;
    }
    let [root, mid, end] = chain.joints;
    let at = |j: usize| Vec3X4::gather(std::array::from_fn(|l| models[l].positions[j]));
    let (h, k, target) = (at(root), at(mid), at(end));
    let a = Vec3X4::gather(std::array::from_fn(|l| {
        from[l].unwrap_or(models[l].positions[end])
    }));
    let s = Vec4::splat;
    let (thigh, shank) = (k.sub(&h), a.sub(&k));
    let (la, lb) = (thigh.dot(&thigh).sqrt(), shank.dot(&shank).sqrt());
    let to_target = target.sub(&h);
    let finite =
        to_target.x.is_finite_mask() & to_target.y.is_finite_mask() & to_target.z.is_finite_mask();
    let pending = BVec4A::from_array(from.map(|f| f.is_some()));
    let solve = pending & !la.cmplt(s(1e-5)) & !lb.cmplt(s(1e-5)) & finite;
    let len = to_target.dot(&to_target).sqrt();
    let dir = Vec3X4::select(
        len.cmpgt(s(1e-12)),
        &to_target.scale(len.recip()),
        &Vec3X4::splat(Vec3::NEG_Y),
    );
    let d = len.max((la - lb).abs() + s(1e-5)).min(la + lb - s(1e-5));
    let off = thigh.sub(&dir.scale(thigh.dot(&dir)));
    let off = off.sub(&dir.scale(off.dot(&dir)));
    let off2 = off.dot(&off);
    // The bending plane from the fallback normal where the knee is on the line (rare).
    let on_line = !off2.cmpgt(s(1e-12));
    let perp = if on_line.any() {
        let c = Vec3X4::splat(fallback_normal).cross(&dir);
        let c2 = c.dot(&c);
        let unit = Vec3X4::select(
            c2.cmpgt(s(0.0)) & c2.is_finite_mask(),
            &c.scale(c2.sqrt().recip()),
            &Vec3X4::splat(Vec3::Z),
        );
        Vec3X4::select(on_line, &unit, &off.scale(off2.sqrt().recip()))
    } else {
        off.scale(off2.sqrt().recip())
    };
    let half_inv_d = s(0.5) / d;
    let x = (la * la - lb * lb + d * d) * half_inv_d;
    let y2 = (la + x) * (lb - la + d) * (la + lb - d) * half_inv_d;
    let k_new = h.add(&dir.scale(x)).add(&perp.scale(y2.max(s(0.0)).sqrt()));
    let t_new = h.add(&dir.scale(d));
    // `turn_leg`, lane-wise.
    let (inv_la, inv_lb) = (la.recip(), lb.recip());
    let (r1, arc1) = rotation_arc_x4(&thigh.scale(inv_la), &k_new.sub(&h).scale(inv_la));
    let shank_turned = r1.rotate(&shank.scale(inv_lb));
    let (r2, arc2) = rotation_arc_x4(&shank_turned, &t_new.sub(&k_new).scale(inv_lb));
    let r21 = r2.mul(&r1);
    let a_new = k_new.add(&r21.rotate(&shank));
    let turn = |j: usize, r: &QuatX4| {
        r.mul(&QuatX4::gather(std::array::from_fn(|l| {
            models[l].rotations[j]
        })))
        .scatter()
    };
    let (root_rot, mid_rot) = (turn(root, &r1), turn(mid, &r21));
    let (r1s, r21s) = (r1.scatter(), r21.scatter());
    let (hs, ks, k_news, a_news) = (h.scatter(), k.scatter(), k_new.scatter(), a_new.scatter());
    // Nearly half turns: glam's arc for that lane (`rotation_arc`'s own fallback).
    let exact = arc1 & arc2;
    for l in 0..LANES {
        if !solve.test(l) {
            continue;
        }
        let model = &mut models[l];
        if !exact.test(l) {
            solve_leg(
                model,
                chain,
                a.scatter()[l],
                target.scatter()[l],
                fallback_normal,
            );
            continue;
        }
        let (h, k, k_new, r1, r21) = (hs[l], ks[l], k_news[l], r1s[l], r21s[l]);
        model.rotations[root] = root_rot[l];
        for &j in &chain.upper {
            model.positions[j] = h + r1 * (model.positions[j] - h);
            model.rotations[j] = r1 * model.rotations[j];
        }
        model.positions[mid] = k_new;
        model.rotations[mid] = mid_rot[l];
        for &j in &chain.lower {
            model.positions[j] = k_new + r21 * (model.positions[j] - k);
            model.rotations[j] = r21 * model.rotations[j];
        }
        let shift = a_news[l] - model.positions[end];
        model.positions[end] = a_news[l];
        for &j in &chain.below {
            model.positions[j] += shift;
        }
    }
}

/// [`rotation_arc`] lane-wise, and per lane whether it holds there (`false`: the vectors
/// nearly opposite, where the scalar one falls back on glam's).
#[inline(always)]
fn rotation_arc_x4(from: &Vec3X4, to: &Vec3X4) -> (QuatX4, BVec4A) {
    let w = Vec4::ONE + from.dot(to);
    let c = from.cross(to);
    let q = QuatX4 {
        x: c.x,
        y: c.y,
        z: c.z,
        w,
    };
    let n = q.dot(&q).sqrt().recip();
    (q.scale(n), !w.cmplt(Vec4::splat(1e-6)))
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
    if la < 1e-5 || lb < 1e-5 || !to_target.is_finite() {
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
    let from = model.positions[end];
    turn_leg(model, chain, from, k_new.as_vec3(), t_new.as_vec3(), inv);
}

/// Turns the thigh so the knee goes to `k_new` and the shank so the ankle goes towards `t_new`,
/// carrying every joint of the chain: the thigh's and shank's joints rigidly, the foot's moved
/// with the ankle, unturned. `from` is where the ankle was when the shank last reached it (the
/// shank runs from the knee to there; the foot's joints may have been carried on since, and
/// go by where the ankle ends minus where it is). `inv_lengths` are the reciprocal lengths of
/// thigh and shank (the new bones have them by construction). The turns are accurate in `f32`
/// (1e-7 rad: a fraction of a micrometre at the foot); model rotations are rebuilt every frame,
/// so the products need no renormalising.
fn turn_leg(
    model: &mut ModelPose,
    chain: &LegChain,
    from: Vec3,
    k_new: Vec3,
    t_new: Vec3,
    inv_lengths: [f32; 2],
) {
    let [root, mid, end] = chain.joints;
    let [inv_la, inv_lb] = inv_lengths;
    let (h, k) = (model.positions[root], model.positions[mid]);
    let r1 = rotation_arc((k - h) * inv_la, (k_new - h) * inv_la);
    let shank = r1 * ((from - k) * inv_lb);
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
    let a_new = k_new + r21 * (from - k);
    let shift = a_new - model.positions[end];
    model.positions[end] = a_new;
    for &j in &chain.below {
        model.positions[j] += shift;
    }
}

/// How far the chain's root can be from its end joint with the middle joint a little short of
/// straight (0.999 of the two bones' lengths, as they are in `model`).
pub fn leg_reach(model: &ModelPose, chain: &LegChain) -> f32 {
    leg_reach_from(model, chain, model.positions[chain.joints[2]])
}

/// [`leg_reach`] of a leg whose end joint was at `from` when the leg last held it (its foot
/// carried on since by [`carry_end`]).
pub fn leg_reach_from(model: &ModelPose, chain: &LegChain, from: Vec3) -> f32 {
    let [root, mid, _] = chain.joints;
    let (h, k) = (model.positions[root], model.positions[mid]);
    ((k - h).length() + (from - k).length()) * 0.999
}

/// The part of `shift` (model space) the chain's end joint can be moved by and still be reached:
/// `shift` itself when the hip can reach the moved end joint, else the fraction of it that
/// brings the end joint to the edge of the leg's reach (a little short of straight).
pub fn reachable_shift(model: &ModelPose, chain: &LegChain, shift: Vec3) -> Vec3 {
    reachable_shift_within(model, chain, leg_reach(model, chain), shift)
}

/// [`reachable_shift`] for a leg that reaches `reach` from its root (see [`leg_reach_from`]).
pub fn reachable_shift_within(
    model: &ModelPose,
    chain: &LegChain,
    reach: f32,
    shift: Vec3,
) -> Vec3 {
    let [root, _, end] = chain.joints;
    let (h, a) = (model.positions[root], model.positions[end]);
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

    /// A joint of a hand-made test skeleton.
    fn j(name: &str, parent: Option<usize>, offset: Vec3) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset,
            channels: Channels::zyx(),
            end_site: None,
        }
    }

    fn leg() -> Skeleton {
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
    fn bones_of_a_few_micrometres_are_left_alone_without_a_panic() {
        // The solve clamps the hip-target distance inside the triangle inequality with a
        // 1e-5 m margin: for bones shorter than that the bounds cross and `clamp` panics.
        let s = Skeleton::new(vec![
            j("hip", None, Vec3::ZERO),
            j("knee", Some(0), Vec3::new(0.0, -5e-6, 0.0)),
            j("ankle", Some(1), Vec3::new(0.0, -0.45, 0.0)),
        ])
        .unwrap();
        let chain = LegChain::new(&s, [0, 1, 2]);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &Pose::rest(&s), &mut m);
        let before = m.clone();
        two_bone_ik(
            &mut m,
            &chain,
            before.positions[2] + Vec3::X * 0.01,
            Vec3::X,
        );
        assert_eq!(m, before);
        let mut four = [0; LANES].map(|_| before.clone());
        carry_end(&mut four[1], &chain, before.positions[2] + Vec3::X * 0.01);
        let carried = four[1].clone();
        solve_legs_to_end_x4(
            &mut four,
            &chain,
            [None, Some(before.positions[2]), None, None],
            Vec3::X,
        );
        assert_eq!(four[1], carried);
    }

    /// Numbers in 0..=1 from a xorshift generator seeded with `seed`.
    fn uniform(mut seed: u32) -> impl FnMut() -> f32 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        }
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
    fn feet_carried_then_solved_once_equal_one_solve_to_where_they_ended() {
        // The lock moves a foot several times a frame (turns about a point, holds, lifts) and
        // solves the leg once: the joints must be where one solve to the foot's last place puts
        // them, reachable or not, and the foot's own turns kept.
        let s = leg();
        let chain = LegChain::new(&s, [1, 2, 3]);
        for (bend, moves) in [
            (
                0.3,
                [
                    Vec3::new(0.01, 0.02, -0.01),
                    Vec3::new(-0.004, 0.001, 0.003),
                ],
            ),
            (
                0.05,
                [Vec3::new(0.0, 1e-5, 1e-5), Vec3::new(2e-6, 0.0, 0.0)],
            ),
            // The second move takes the foot out of reach (the leg 0.9 m long).
            (
                0.8,
                [Vec3::new(0.0, -0.02, 0.05), Vec3::new(0.0, -0.3, 0.3)],
            ),
        ] {
            let mut pose = Pose::rest(&s);
            pose.rotations[1] = Quat::from_rotation_x(0.2 * bend);
            pose.rotations[2] = Quat::from_rotation_x(-bend);
            let mut m = ModelPose::default();
            forward_kinematics(&s, &pose, &mut m);
            let turn = Quat::from_rotation_x(0.1);
            let from = m.positions[3];
            let mut deferred = m.clone();
            carry_end(&mut deferred, &chain, from + moves[0]);
            turn_end(&mut deferred, &chain, turn);
            carry_end(&mut deferred, &chain, from + moves[0] + moves[1]);
            solve_leg_to_end(&mut deferred, &chain, from, Vec3::X);
            let mut direct = m.clone();
            two_bone_ik(&mut direct, &chain, from + moves[0] + moves[1], Vec3::X);
            turn_end(&mut direct, &chain, turn);
            for j in 0..s.len() {
                let miss = (deferred.positions[j] - direct.positions[j]).length();
                assert!(miss < 1e-6, "bend {bend}, joint {j}: {miss} m apart");
                let dot = deferred.rotations[j].dot(direct.rotations[j]).abs();
                assert!(dot > 1.0 - 1e-6, "bend {bend}, joint {j}: rotations {dot}");
            }
            // The bones keep their lengths (an unsolved carry would stretch the shank).
            let shank = (deferred.positions[3] - deferred.positions[2]).length();
            assert!((shank - 0.45).abs() < 1e-5, "bend {bend}: shank {shank}");
            let reach = leg_reach_from(&m, &chain, from);
            assert!((reach - 0.9 * 0.999).abs() < 1e-5, "reach {reach}");
        }
    }

    #[test]
    fn four_legs_in_lanes_equal_the_scalar_solve_and_each_its_own_inputs_alone() {
        // Legs bent from straight to deep, feet carried from a micrometre to out of reach, a
        // knee on the hip-target line (the fallback plane) and legs left unsolved, in every
        // lane: each pose's joints within rounding of the scalar solve, and bit for bit the
        // same in whichever lane and beside whichever others.
        let s = leg();
        let chain = LegChain::new(&s, [1, 2, 3]);
        let mut next = uniform(0x9e37_79b9);
        let mut cases = Vec::new();
        for case in 0..64 {
            let mut pose = Pose::rest(&s);
            pose.rotations[1] = Quat::from_rotation_x(next() - 0.5);
            let bend = [0.0, 0.05, 0.5, 1.5][case % 4] * next();
            pose.rotations[2] = Quat::from_rotation_x(-bend);
            let mut m = ModelPose::default();
            forward_kinematics(&s, &pose, &mut m);
            let from = m.positions[3];
            let size = [1e-6, 1e-3, 0.05, 0.5][case / 4 % 4];
            let mut to = from + Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * size;
            if case % 16 == 0 {
                // Straight leg pulled along itself: the knee on the line.
                to = m.positions[1] + (from - m.positions[1]) * 0.99;
            }
            carry_end(&mut m, &chain, to);
            let pending = case % 7 != 3;
            cases.push((m, pending.then_some(from)));
        }
        let lanes = |picks: [usize; LANES]| {
            let mut models = picks.map(|i| cases[i].0.clone());
            let from = picks.map(|i| cases[i].1);
            solve_legs_to_end_x4(&mut models, &chain, from, Vec3::X);
            models
        };
        let mut worst = 0.0f32;
        for g in 0..cases.len() / LANES {
            let picks: [usize; LANES] = std::array::from_fn(|l| g * LANES + l);
            let out = lanes(picks);
            // The same poses in other lanes, beside others.
            let shuffled = lanes([picks[2], (picks[0] + 5) % 64, picks[3], picks[1]]);
            for (l, &i) in picks.iter().enumerate() {
                let (m, from) = &cases[i];
                let mut scalar = m.clone();
                if let Some(from) = *from {
                    solve_leg_to_end(&mut scalar, &chain, from, Vec3::X);
                }
                for j in 0..s.len() {
                    worst = worst.max((out[l].positions[j] - scalar.positions[j]).length());
                    let dot = out[l].rotations[j].dot(scalar.rotations[j]).abs();
                    assert!(dot > 1.0 - 1e-6, "case {i}, joint {j}: {dot}");
                }
                if from.is_none() {
                    assert_eq!(out[l], *m, "case {i}: unsolved leg moved");
                }
            }
            for (l, k) in [(2, 0), (3, 2), (1, 3)] {
                assert_eq!(out[l], shuffled[k], "case {}: lane changed it", picks[l]);
            }
        }
        assert!(worst < 2e-6, "lanes off the scalar solve by {worst} m");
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
        let mut next = uniform(0x2545_f491);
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
