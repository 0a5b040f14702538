//! Analytic two-bone inverse kinematics (hip–knee–ankle), used to hold a planted foot that the
//! root cannot hold (the second foot in double support).

use glam::{DQuat, DVec3, Vec3};

use super::pose::{ModelPose, Pose};
use super::skeleton::Skeleton;

/// Moves the `end` joint of the chain `root → mid → end` to `target` (model space) by turning
/// `root` and `mid`, keeping the chain's bending plane and the end joint's rotation in model space
/// (so a foot keeps its angle). `model` must be the forward kinematics of `pose`; only the local
/// rotations of `pose` change. A target out of reach is approached as far as the bones allow.
pub fn two_bone_ik(
    skeleton: &Skeleton,
    pose: &mut Pose,
    model: &ModelPose,
    [root, mid, end]: [usize; 3],
    target: Vec3,
    fallback_normal: Vec3,
) {
    // In f64: near a straight knee the law of cosines loses a few tenths of a millimetre in f32.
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
    // Bend towards where the knee is now, off the hip–target line.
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

    let r1 = DQuat::from_rotation_arc((k - h) / la, (k_new - h) / la);
    let shank = (r1 * ((a - k) / lb)).normalize();
    let r2 = DQuat::from_rotation_arc(shank, ((t_new - k_new) / lb).normalize());
    let q = |j: usize| model.rotations[j].as_dquat();
    let parent_rot = skeleton.parent(root).map_or(DQuat::IDENTITY, q);
    let root_rot = (r1 * q(root)).normalize();
    // Joints between root and mid (none for a leg) and between mid and end keep their locals.
    let mid_parent_old = skeleton.parent(mid).map_or(DQuat::IDENTITY, q);
    let mid_parent_new = (r1 * mid_parent_old).normalize();
    let mid_rot = (r2 * r1 * q(mid)).normalize();
    pose.rotations[root] = (parent_rot.inverse() * root_rot).normalize().as_quat();
    pose.rotations[mid] = (mid_parent_new.inverse() * mid_rot).normalize().as_quat();
    let end_parent_old = skeleton.parent(end).map_or(DQuat::IDENTITY, q);
    let end_parent_new = if skeleton.parent(end) == Some(mid) {
        mid_rot
    } else {
        (r2 * r1 * end_parent_old).normalize()
    };
    pose.rotations[end] = (end_parent_new.inverse() * q(end)).normalize().as_quat();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::pose::forward_kinematics;
    use crate::motion::skeleton::{Channels, Joint};
    use glam::Quat;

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
        two_bone_ik(&s, &mut pose, &m.clone(), [1, 2, 3], target, Vec3::X);
        forward_kinematics(&s, &pose, &mut m);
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
    fn out_of_reach_stretches_without_nan() {
        let s = leg();
        let mut pose = Pose::rest(&s);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &pose, &mut m);
        two_bone_ik(
            &s,
            &mut pose,
            &m.clone(),
            [1, 2, 3],
            Vec3::new(0.1, -5.0, 0.0),
            Vec3::X,
        );
        forward_kinematics(&s, &pose, &mut m);
        assert!(m.is_finite());
        assert!(m.positions[3].y < 0.2);
    }
}
