//! Poses and forward kinematics: the one function that turns local joint transforms into
//! model-space positions and rotations. The runtime, the exporter and the metrics all call it.

use glam::{Quat, Vec3, Vec4};

use super::skeleton::Skeleton;

/// Local joint transforms of one skeleton: for joint `j`, the rotation relative to its parent
/// and the translation from its parent (the root's translation is the body's position).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pose {
    /// Local rotation per joint.
    pub rotations: Vec<Quat>,
    /// Local translation per joint (metres).
    pub translations: Vec<Vec3>,
}

impl Pose {
    /// The rest pose: zero rotations, translations equal to the offsets.
    pub fn rest(skeleton: &Skeleton) -> Pose {
        Pose {
            rotations: vec![Quat::IDENTITY; skeleton.len()],
            translations: skeleton.joints().iter().map(|j| j.offset).collect(),
        }
    }

    /// Number of joints the pose holds.
    pub fn len(&self) -> usize {
        self.rotations.len()
    }

    /// True for an empty pose buffer.
    pub fn is_empty(&self) -> bool {
        self.rotations.is_empty()
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.rotations.iter().all(|q| q.is_finite())
            && self.translations.iter().all(|t| t.is_finite())
    }
}

/// Model-space joint transforms: where each joint is and how it is turned, in the space of the
/// skeleton's root parent (the agent's or the clip's space).
#[derive(Debug, Default, PartialEq)]
pub struct ModelPose {
    /// Position per joint (metres).
    pub positions: Vec<Vec3>,
    /// Rotation per joint.
    pub rotations: Vec<Quat>,
}

impl Clone for ModelPose {
    fn clone(&self) -> ModelPose {
        ModelPose {
            positions: self.positions.clone(),
            rotations: self.rotations.clone(),
        }
    }

    /// Into the buffers already there (the derived `clone_from` allocates anew).
    fn clone_from(&mut self, source: &ModelPose) {
        self.positions.clone_from(&source.positions);
        self.rotations.clone_from(&source.rotations);
    }
}

impl ModelPose {
    /// A buffer sized for `skeleton`.
    pub fn for_skeleton(skeleton: &Skeleton) -> ModelPose {
        ModelPose {
            positions: vec![Vec3::ZERO; skeleton.len()],
            rotations: vec![Quat::IDENTITY; skeleton.len()],
        }
    }

    /// The model-space position of joint `j`'s end site (the tip of a leaf bone), or the joint
    /// itself when it has none.
    pub fn end_site(&self, skeleton: &Skeleton, j: usize) -> Vec3 {
        match skeleton.joint(j).end_site {
            Some(e) => self.positions[j] + self.rotations[j] * e,
            None => self.positions[j],
        }
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.positions.iter().all(|p| p.is_finite()) && self.rotations.iter().all(|q| q.is_finite())
    }

    /// Moves every joint the part `s` (0..=1, clamped) of the way to `target`: positions
    /// along the straight line, rotations by a normalised lerp on the shorter arc. A joint
    /// already where `target` has it (a planted foot) stays exactly there; `s = 1` gives
    /// `target` bit for bit, and steps of 1/n, 1/(n−1), …, 1/2, 1 walk a straight line from
    /// where the pose was to `target` in n even steps. A target of other joint counts is
    /// copied.
    pub fn move_towards(&mut self, target: &ModelPose, s: f32) {
        let s = if s.is_nan() { 1.0 } else { s.clamp(0.0, 1.0) };
        let same = self.positions.len() == target.positions.len()
            && self.rotations.len() == target.rotations.len();
        if s >= 1.0 || !same {
            self.clone_from(target);
            return;
        }
        for (p, &q) in self.positions.iter_mut().zip(&target.positions) {
            // `p + (q − p) · s` is p exactly where q == p.
            *p += (q - *p) * s;
        }
        for (p, &q) in self.rotations.iter_mut().zip(&target.rotations) {
            if *p == q {
                continue;
            }
            let (a, b) = (Vec4::from(*p), Vec4::from(q));
            let b = if a.dot(b) < 0.0 { -b } else { b };
            let r = a + (b - a) * s;
            let n2 = r.length_squared();
            *p = Quat::from_vec4(if n2 > 1e-12 { r / n2.sqrt() } else { b });
        }
    }
}

/// The angle (radians, 0..=π) of the rotation from `a` to `b`, accurate for tiny angles too
/// (`2·asin|xyz|` of the relative rotation, where `acos` of a dot product loses them in `f32`).
pub fn rotation_angle(a: Quat, b: Quat) -> f32 {
    // |xyz| = sin(θ/2) for either sign of the quaternion, so this is the shortest angle.
    2.0 * (a.inverse() * b).xyz().length().min(1.0).asin()
}

/// Mean of unit quaternions that lie close together (the sum with signs aligned to the first,
/// normalised); identity for none.
pub fn mean_rotation(qs: impl Iterator<Item = Quat>) -> Quat {
    let mut first: Option<Quat> = None;
    let mut sum = glam::Vec4::ZERO;
    for q in qs {
        let f = *first.get_or_insert(q);
        let v = glam::Vec4::from(q);
        sum += if f.dot(q) < 0.0 { -v } else { v };
    }
    let q = Quat::from_vec4(sum);
    if q.length_squared() > 1e-12 {
        q.normalize()
    } else {
        Quat::IDENTITY
    }
}

/// Forward kinematics: composes the local transforms of `pose` down the hierarchy into `out`.
///
/// One pass in joint order (parents come first, a [`Skeleton`] invariant). `out` is resized if
/// needed, so a reused buffer makes this allocation-free.
///
/// # Panics
/// If `pose` does not have one entry per joint of `skeleton`.
pub fn forward_kinematics(skeleton: &Skeleton, pose: &Pose, out: &mut ModelPose) {
    let n = skeleton.len();
    assert!(
        pose.rotations.len() == n && pose.translations.len() == n,
        "pose has {} rotations and {} translations for a skeleton of {n} joints",
        pose.rotations.len(),
        pose.translations.len()
    );
    out.positions.resize(n, Vec3::ZERO);
    out.rotations.resize(n, Quat::IDENTITY);
    for (i, joint) in skeleton.joints().iter().enumerate() {
        let (rot, pos) = match joint.parent {
            None => (pose.rotations[i], pose.translations[i]),
            Some(p) => {
                let pr = out.rotations[p];
                (
                    pr * pose.rotations[i],
                    out.positions[p] + pr * pose.translations[i],
                )
            }
        };
        out.rotations[i] = rot;
        out.positions[i] = pos;
    }
}

/// The inverse of [`forward_kinematics`]: the local rotations and translations that give the
/// model pose `model` (whose bones must have the skeleton's lengths for the result to be a pose
/// of it). `out` is resized if needed.
pub fn local_pose_from_model(skeleton: &Skeleton, model: &ModelPose, out: &mut Pose) {
    let n = skeleton.len();
    out.rotations.resize(n, Quat::IDENTITY);
    out.translations.resize(n, Vec3::ZERO);
    for (i, joint) in skeleton.joints().iter().enumerate() {
        match joint.parent {
            None => {
                out.rotations[i] = model.rotations[i];
                out.translations[i] = model.positions[i];
            }
            Some(p) => {
                let inv = model.rotations[p].inverse();
                out.rotations[i] = (inv * model.rotations[i]).normalize();
                out.translations[i] = inv * (model.positions[i] - model.positions[p]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{Channels, Joint};

    fn chain() -> Skeleton {
        let j = |name: &str, parent, offset| Joint {
            name: String::from(name),
            parent,
            offset,
            channels: Channels::zyx(),
            end_site: None,
        };
        let mut tip = j("c", Some(1), Vec3::new(0.0, 1.0, 0.0));
        tip.end_site = Some(Vec3::new(0.0, 0.5, 0.0));
        Skeleton::new(vec![
            j("a", None, Vec3::ZERO),
            j("b", Some(0), Vec3::Y),
            tip,
        ])
        .unwrap()
    }

    #[test]
    fn rotation_angle_is_accurate_for_tiny_and_large_angles() {
        let a = Quat::from_rotation_y(0.3);
        for angle in [1e-6f32, 1e-3, 0.5, 3.0] {
            let b = a * Quat::from_rotation_x(angle);
            assert!(
                (rotation_angle(a, b) - angle).abs() < 1e-6 + 1e-5 * angle,
                "{angle}"
            );
            assert!(
                (rotation_angle(a, -b) - angle).abs() < 1e-6 + 1e-5 * angle,
                "{angle}"
            );
        }
    }

    #[test]
    fn rest_pose_sums_offsets() {
        let s = chain();
        let mut m = ModelPose::default();
        forward_kinematics(&s, &Pose::rest(&s), &mut m);
        assert_eq!(m.positions[2], Vec3::new(0.0, 2.0, 0.0));
        assert_eq!(m.end_site(&s, 2), Vec3::new(0.0, 2.5, 0.0));
    }

    #[test]
    fn parent_rotation_carries_children() {
        let s = chain();
        let mut p = Pose::rest(&s);
        p.rotations[1] = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        p.translations[0] = Vec3::new(1.0, 0.0, 0.0);
        let mut m = ModelPose::default();
        forward_kinematics(&s, &p, &mut m);
        // b stays at (1,1,0); c is rotated 90° about Z from b: +Y becomes -X.
        assert!((m.positions[1] - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6);
        assert!((m.positions[2] - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6);
        assert!((m.end_site(&s, 2) - Vec3::new(-0.5, 1.0, 0.0)).length() < 1e-6);
        // bone lengths are kept
        assert!(((m.positions[2] - m.positions[1]).length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn moving_towards_a_pose_keeps_a_joint_still_in_both_and_ends_exactly() {
        let a = ModelPose {
            positions: vec![Vec3::new(0.1, 0.0, 2.0), Vec3::new(0.3, 0.9, -1.7)],
            rotations: vec![
                Quat::from_rotation_y(0.4),
                Quat::from_rotation_x(0.2) * Quat::from_rotation_z(-0.3),
            ],
        };
        let mut b = a.clone();
        b.positions[1] += Vec3::new(0.05, -0.01, 0.2);
        // The same rotation with the other sign, then turned: the shorter arc is taken.
        b.rotations[1] = -(Quat::from_rotation_y(0.3) * a.rotations[1]);
        for n in [1usize, 2, 4, 8] {
            let mut out = a.clone();
            for k in 1..=n {
                out.move_towards(&b, 1.0 / (n - k + 1) as f32);
                let t = k as f32 / n as f32;
                // Joint 0 is the same in both: exactly there all the way.
                assert_eq!(out.positions[0], a.positions[0]);
                assert_eq!(out.rotations[0], a.rotations[0]);
                // Even steps along the line.
                let want = a.positions[1].lerp(b.positions[1], t);
                assert!((out.positions[1] - want).length() < 1e-6, "{n} {k}");
                // The rotation moves along the 0.3 rad arc, never the long way round.
                let from_a = rotation_angle(a.rotations[1], out.rotations[1]);
                let to_b = rotation_angle(out.rotations[1], b.rotations[1]);
                assert!(
                    (from_a + to_b - 0.3).abs() < 1e-4,
                    "{n} {k}: {from_a} + {to_b}"
                );
                assert!((from_a - 0.3 * t).abs() < 0.01, "{n} {k}: {from_a}");
                assert!((out.rotations[1].length() - 1.0).abs() < 1e-6);
            }
            assert_eq!(out, b, "{n} steps end exactly at the target");
        }
        let mut out = a.clone();
        out.move_towards(&b, 0.0);
        assert_eq!(out, a);
        out.move_towards(&b, f32::NAN);
        assert_eq!(out, b);
        // Another skeleton's pose: copied.
        let c = ModelPose {
            positions: vec![Vec3::ONE],
            rotations: vec![Quat::IDENTITY],
        };
        out.move_towards(&c, 0.5);
        assert_eq!(out, c);
    }
}
