//! Benchmarks of the motion core on the shipped CMU walk (31 joints, 359 frames at 120 fps).
//!
//! Each group has a baseline measured in the same run, so ratios survive a noisy machine:
//! - `parse`: the full BVH reader against the floor of any text reader (splitting the text into
//!   words and parsing every number as `f64`);
//! - `fk`: forward kinematics of one frame against copying that frame's pose.
//!
//! Run with `cargo bench --bench motion`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::hint::black_box;

use agewalk::motion::{ModelPose, Pose, bvh, forward_kinematics};
use criterion::{Criterion, criterion_group, criterion_main};

fn parse(c: &mut Criterion) {
    let text = std::fs::read_to_string(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let mut g = c.benchmark_group("parse");
    g.bench_function("baseline_split_and_parse_numbers", |b| {
        b.iter(|| {
            let mut sum = 0.0f64;
            for w in black_box(&text).split_whitespace() {
                if let Ok(v) = w.parse::<f64>() {
                    sum += v;
                }
            }
            sum
        });
    });
    g.bench_function("bvh_parse_35_01", |b| {
        b.iter(|| bvh::parse(black_box(&text)).unwrap());
    });
    let clip = bvh::parse(&text).unwrap();
    g.bench_function("bvh_write_35_01", |b| {
        b.iter(|| bvh::write(black_box(&clip)));
    });
    g.finish();
}

fn fk(c: &mut Criterion) {
    let clip = bvh::read_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let skel = clip.skeleton();
    let pose = clip.pose(100);
    let mut copy = Pose::default();
    let mut model = ModelPose::for_skeleton(skel);
    let mut g = c.benchmark_group("fk");
    g.bench_function("baseline_copy_pose", |b| {
        b.iter(|| {
            clip.pose_into(black_box(100), &mut copy);
            black_box(&copy);
        });
    });
    g.bench_function("forward_kinematics_31_joints", |b| {
        b.iter(|| {
            forward_kinematics(skel, black_box(&pose), &mut model);
            black_box(&model);
        });
    });
    g.finish();
}

criterion_group!(benches, parse, fk);
criterion_main!(benches);
