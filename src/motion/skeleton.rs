//! The joint hierarchy of a clip: names, parents, rest offsets, BVH channel layouts and end sites.

use glam::{EulerRot, Quat, Vec3};

/// One animation channel of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Translation along the parent's X axis.
    Xposition,
    /// Translation along the parent's Y axis.
    Yposition,
    /// Translation along the parent's Z axis.
    Zposition,
    /// Rotation about the local X axis, degrees in the file.
    Xrotation,
    /// Rotation about the local Y axis, degrees in the file.
    Yrotation,
    /// Rotation about the local Z axis, degrees in the file.
    Zrotation,
}

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// X.
    X,
    /// Y.
    Y,
    /// Z.
    Z,
}

impl Axis {
    /// Index 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The unit vector along this axis.
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::Z => Vec3::Z,
        }
    }
}

impl Channel {
    /// Parses a channel name exactly as BVH writes it (`Xposition` … `Zrotation`).
    pub fn from_name(name: &str) -> Option<Channel> {
        Some(match name {
            "Xposition" => Channel::Xposition,
            "Yposition" => Channel::Yposition,
            "Zposition" => Channel::Zposition,
            "Xrotation" => Channel::Xrotation,
            "Yrotation" => Channel::Yrotation,
            "Zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    /// The name as BVH writes it.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The axis this channel moves along or about.
    pub fn axis(self) -> Axis {
        match self {
            Channel::Xposition | Channel::Xrotation => Axis::X,
            Channel::Yposition | Channel::Yrotation => Axis::Y,
            Channel::Zposition | Channel::Zrotation => Axis::Z,
        }
    }

    /// True for a rotation channel.
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }
}

/// The ordered channels of one joint, as its `CHANNELS` line lists them.
///
/// BVH rotation channels compose in the order listed: `Zrotation Xrotation Yrotation` means
/// `R = Rz · Rx · Ry` (intrinsic Z, then X, then Y). Position channels give the joint's local
/// translation directly (they replace the `OFFSET` on that axis).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    list: Vec<Channel>,
}

impl Channels {
    /// Most channels one joint can have: three positions and three rotations.
    pub const MAX: usize = 6;

    /// Builds a layout; `None` if it is longer than six or names a channel twice.
    pub fn new(list: Vec<Channel>) -> Option<Channels> {
        if list.len() > Self::MAX {
            return None;
        }
        for (i, c) in list.iter().enumerate() {
            if list[..i].contains(c) {
                return None;
            }
        }
        Some(Channels { list })
    }

    /// The common root layout `Xposition Yposition Zposition Zrotation Yrotation Xrotation`.
    pub fn root_zyx() -> Channels {
        use Channel::*;
        Channels {
            list: vec![
                Xposition, Yposition, Zposition, Zrotation, Yrotation, Xrotation,
            ],
        }
    }

    /// The common joint layout `Zrotation Yrotation Xrotation`.
    pub fn zyx() -> Channels {
        use Channel::*;
        Channels {
            list: vec![Zrotation, Yrotation, Xrotation],
        }
    }

    /// The channels in file order.
    pub fn as_slice(&self) -> &[Channel] {
        &self.list
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// True when the joint has no channels.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// True when any position channel is present.
    pub fn has_position(&self) -> bool {
        self.list.iter().any(|c| !c.is_rotation())
    }

    /// The rotation axes in the order they compose.
    pub fn rotation_axes(&self) -> impl Iterator<Item = Axis> + '_ {
        self.list
            .iter()
            .filter(|c| c.is_rotation())
            .map(|c| c.axis())
    }

    /// The full three-axis Euler order for this joint: the listed rotation axes first, then any
    /// missing axes in X, Y, Z order (they are zero in the file).
    pub fn euler_order(&self) -> [Axis; 3] {
        let mut order = [Axis::X; 3];
        let mut n = 0;
        for a in self.rotation_axes() {
            order[n] = a;
            n += 1;
        }
        for a in [Axis::X, Axis::Y, Axis::Z] {
            if n < 3 && !order[..n].contains(&a) {
                order[n] = a;
                n += 1;
            }
        }
        order
    }

    /// The glam intrinsic Euler order matching [`Channels::euler_order`].
    pub fn euler_rot(&self) -> EulerRot {
        use Axis::*;
        match self.euler_order() {
            [X, Y, Z] => EulerRot::XYZ,
            [X, Z, Y] => EulerRot::XZY,
            [Y, X, Z] => EulerRot::YXZ,
            [Y, Z, X] => EulerRot::YZX,
            [Z, X, Y] => EulerRot::ZXY,
            _ => EulerRot::ZYX,
        }
    }
}

/// One joint of a [`Skeleton`].
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name as in the file.
    pub name: String,
    /// Index of the parent joint; `None` only for the root.
    pub parent: Option<usize>,
    /// Rest offset from the parent, in the skeleton's units (metres once converted).
    pub offset: Vec3,
    /// Channel layout of this joint.
    pub channels: Channels,
    /// Offset of the joint's `End Site`, if it has one (the tip of a leaf bone).
    pub end_site: Option<Vec3>,
}

/// A joint hierarchy. Invariant: joint 0 is the root and every parent index is smaller than its
/// child's, so one forward pass visits parents before children.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    joints: Vec<Joint>,
    children: Vec<Vec<usize>>,
}

impl Skeleton {
    /// Builds a skeleton, checking the invariants. `None` if the list is empty, the first joint
    /// has a parent, a later one has none, or a parent index is not smaller than its child's.
    pub fn new(joints: Vec<Joint>) -> Option<Skeleton> {
        if joints.is_empty() || joints[0].parent.is_some() {
            return None;
        }
        let mut children = vec![Vec::new(); joints.len()];
        for (i, j) in joints.iter().enumerate().skip(1) {
            let p = j.parent?;
            if p >= i {
                return None;
            }
            children[p].push(i);
        }
        Some(Skeleton { joints, children })
    }

    /// All joints, parents before children.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Joint `i`.
    pub fn joint(&self, i: usize) -> &Joint {
        &self.joints[i]
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a skeleton has at least its root.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Parent of joint `i`.
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.joints[i].parent
    }

    /// Children of joint `i`.
    pub fn children(&self, i: usize) -> &[usize] {
        &self.children[i]
    }

    /// Index of the joint with this exact name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Total number of channels per frame.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// True if `ancestor` is `joint` or lies on the path from `joint` to the root.
    pub fn is_ancestor(&self, ancestor: usize, joint: usize) -> bool {
        let mut j = Some(joint);
        while let Some(i) = j {
            if i == ancestor {
                return true;
            }
            j = self.joints[i].parent;
        }
        false
    }

    /// Joints strictly between `ancestor` and `joint`, from the ancestor's side; `None` if
    /// `ancestor` is not an ancestor of `joint`.
    pub fn path_between(&self, ancestor: usize, joint: usize) -> Option<Vec<usize>> {
        let mut path = Vec::new();
        let mut j = self.joints[joint].parent;
        loop {
            match j {
                Some(i) if i == ancestor => break,
                Some(i) => {
                    path.push(i);
                    j = self.joints[i].parent;
                }
                None => return None,
            }
        }
        path.reverse();
        Some(path)
    }

    /// Depth of joint `i` (the root has depth 0).
    pub fn depth(&self, i: usize) -> usize {
        let mut d = 0;
        let mut j = self.joints[i].parent;
        while let Some(p) = j {
            d += 1;
            j = self.joints[p].parent;
        }
        d
    }

    /// Multiplies every offset and end site by `factor` (unit conversion).
    pub fn scale(&mut self, factor: f32) {
        for j in &mut self.joints {
            j.offset *= factor;
            if let Some(e) = &mut j.end_site {
                *e *= factor;
            }
        }
    }

    /// Model-space positions of all joints in the rest pose (zero rotations, offsets only),
    /// followed by the positions of all end sites.
    pub fn rest_points(&self) -> Vec<Vec3> {
        let mut pos = vec![Vec3::ZERO; self.joints.len()];
        let mut points = Vec::with_capacity(self.joints.len() * 2);
        for (i, j) in self.joints.iter().enumerate() {
            pos[i] = j.parent.map_or(Vec3::ZERO, |p| pos[p]) + j.offset;
            points.push(pos[i]);
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(e) = j.end_site {
                points.push(pos[i] + e);
            }
        }
        points
    }

    /// Vertical extent (Y) of the rest pose: a standing height for an upright rest pose.
    pub fn rest_height(&self) -> f32 {
        let pts = self.rest_points();
        let (lo, hi) = pts
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        hi - lo
    }

    /// The rotation of joint `i` described by Euler angles in its channel order, in radians.
    pub fn euler_to_quat(&self, i: usize, angles: [f32; 3]) -> Quat {
        Quat::from_euler(
            self.joints[i].channels.euler_rot(),
            angles[0],
            angles[1],
            angles[2],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(name: &str, parent: Option<usize>, offset: Vec3) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset,
            channels: Channels::zyx(),
            end_site: None,
        }
    }

    #[test]
    fn rejects_bad_parent_order() {
        let j = vec![joint("a", None, Vec3::ZERO), joint("b", Some(1), Vec3::Y)];
        assert!(Skeleton::new(j).is_none());
        assert!(Skeleton::new(vec![]).is_none());
        assert!(Skeleton::new(vec![joint("a", Some(0), Vec3::ZERO)]).is_none());
    }

    #[test]
    fn paths_and_depths() {
        let s = Skeleton::new(vec![
            joint("r", None, Vec3::ZERO),
            joint("a", Some(0), Vec3::Y),
            joint("b", Some(1), Vec3::Y),
            joint("c", Some(2), Vec3::Y),
            joint("d", Some(0), Vec3::X),
        ])
        .unwrap();
        assert_eq!(s.path_between(0, 3), Some(vec![1, 2]));
        assert_eq!(s.path_between(4, 3), None);
        assert_eq!(s.depth(3), 3);
        assert!(s.is_ancestor(1, 3));
        assert!(!s.is_ancestor(4, 3));
        assert_eq!(s.children(0), &[1, 4]);
        assert!((s.rest_height() - 3.0).abs() < 1e-6);
    }

    #[test]
    fn channel_layout_rules() {
        use Channel::*;
        assert!(Channels::new(vec![Xrotation, Xrotation]).is_none());
        assert!(Channels::new(vec![Xposition; 7]).is_none());
        let c = Channels::new(vec![Yrotation, Xposition, Zrotation]).unwrap();
        assert_eq!(c.euler_order(), [Axis::Y, Axis::Z, Axis::X]);
        assert_eq!(c.euler_rot(), EulerRot::YZX);
        assert!(c.has_position());
    }

    #[test]
    fn glam_intrinsic_order_matches_bvh_composition() {
        // BVH: `Zrotation Xrotation Yrotation` composes as Rz * Rx * Ry.
        let (z, x, y) = (0.3f32, -0.7f32, 1.1f32);
        let bvh = Quat::from_rotation_z(z) * Quat::from_rotation_x(x) * Quat::from_rotation_y(y);
        let glam = Quat::from_euler(EulerRot::ZXY, z, x, y);
        assert!(bvh.dot(glam).abs() > 1.0 - 1e-6);
    }
}
