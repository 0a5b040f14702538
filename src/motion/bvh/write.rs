//! The BVH writer: a [`Clip`] back to text that [`parse`](super::parse) reads to the same clip.

use std::fmt::Write as _;

use glam::{Quat, Vec3};

use crate::motion::clip::Clip;
use crate::motion::skeleton::{Axis, Skeleton};

/// Writes `clip` as BVH text, in the clip's units, keeping each joint's channel layout.
///
/// Rotations are written as Euler angles in each joint's channel order (computed in f64), position
/// channels as the joint's local translation. Numbers use the shortest text that reads back to
/// the same `f32`, so `parse(write(clip))` gives the clip again to within float rounding of the
/// Euler conversion. A joint without position channels writes its `OFFSET`; any other translation
/// it has in the clip is not representable in BVH and is dropped.
pub fn write(clip: &Clip) -> String {
    let skeleton = clip.skeleton();
    let mut out = String::with_capacity(4096 + clip.frame_count() * skeleton.channel_count() * 10);
    out.push_str("HIERARCHY\n");
    write_joint(skeleton, 0, 0, &mut out);
    out.push_str("MOTION\n");
    let _ = writeln!(out, "Frames: {}", clip.frame_count());
    let _ = writeln!(out, "Frame Time: {}", number(clip.frame_time()));
    let mut line = String::new();
    for f in 0..clip.frame_count() {
        line.clear();
        write_frame(skeleton, clip.rotations(f), clip.translations(f), &mut line);
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn push_number(out: &mut String, v: f32) {
    if v.abs() < 1e-9 {
        out.push('0');
    } else {
        let _ = write!(out, "{v}");
    }
}

fn number(v: f32) -> String {
    let mut s = String::new();
    push_number(&mut s, v);
    s
}

fn vec3(v: Vec3) -> String {
    format!("{} {} {}", number(v.x), number(v.y), number(v.z))
}

fn write_joint(skeleton: &Skeleton, j: usize, depth: usize, out: &mut String) {
    let ind = "\t".repeat(depth);
    let joint = skeleton.joint(j);
    let kw = if joint.parent.is_none() {
        "ROOT"
    } else {
        "JOINT"
    };
    let _ = writeln!(out, "{ind}{kw} {}", joint.name);
    let _ = writeln!(out, "{ind}{{");
    let _ = writeln!(out, "{ind}\tOFFSET {}", vec3(joint.offset));
    let names: Vec<&str> = joint.channels.as_slice().iter().map(|c| c.name()).collect();
    let _ = writeln!(
        out,
        "{ind}\tCHANNELS {} {}",
        names.len(),
        names.join(" ").trim_end()
    );
    for &c in skeleton.children(j) {
        write_joint(skeleton, c, depth + 1, out);
    }
    if let Some(e) = joint.end_site {
        let _ = writeln!(
            out,
            "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET {}\n{ind}\t}}",
            vec3(e)
        );
    }
    let _ = writeln!(out, "{ind}}}");
}

/// Euler angles (degrees) of `q` in the three-axis order `order`, intrinsic, so that
/// `q = R(order[0], a0) · R(order[1], a1) · R(order[2], a2)`.
pub fn euler_degrees(q: Quat, order: [Axis; 3]) -> [f64; 3] {
    use glam::EulerRot;
    let rot = match order {
        [Axis::X, Axis::Y, Axis::Z] => EulerRot::XYZ,
        [Axis::X, Axis::Z, Axis::Y] => EulerRot::XZY,
        [Axis::Y, Axis::X, Axis::Z] => EulerRot::YXZ,
        [Axis::Y, Axis::Z, Axis::X] => EulerRot::YZX,
        [Axis::Z, Axis::X, Axis::Y] => EulerRot::ZXY,
        _ => EulerRot::ZYX,
    };
    let (a, b, c) = q.as_dquat().normalize().to_euler(rot);
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

fn write_frame(skeleton: &Skeleton, rots: &[Quat], trans: &[Vec3], line: &mut String) {
    for (j, joint) in skeleton.joints().iter().enumerate() {
        let order = joint.channels.euler_order();
        let angles = euler_degrees(rots[j], order);
        for &c in joint.channels.as_slice() {
            let v = if c.is_rotation() {
                let k = order.iter().position(|&a| a == c.axis()).unwrap_or(0);
                angles[k] as f32
            } else {
                trans[j][c.axis().index()]
            };
            push_number(line, v);
            line.push(' ');
        }
    }
}
