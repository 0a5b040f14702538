//! Benchmarks of the motion core on the shipped CMU walk (31 joints, 359 frames at 120 fps).
//!
//! Each group has a baseline measured in the same run, so ratios survive a noisy machine:
//! - `parse`: the full BVH reader against the floor of any text reader (splitting the text into
//!   words and parsing every number as `f64`);
//! - `fk`: forward kinematics of one frame against copying that frame's pose;
//! - `pose_pipeline`: one agent's frame without Bevy (sample → deform → FK → stance lock →
//!   world joints) per posture type (curvature 1, stride reduction 0.3), against the reference
//!   deformation (`Deformer::deform` + forward kinematics, no lock) of the same poses;
//! - `deform_four`: the runtime deformation (sample → scale → bend → FK) of four agents of
//!   different postures and phases: `scalar` (four `deform_model` calls) against `lanes` (one
//!   `deform_model_lanes` call, one agent per SIMD lane), the same poses;
//! - `leg_ik`: the stance lock's two-bone leg IK on 64 deformed poses of the shipped walk, each
//!   ankle moved by 0.1–20 mm as the lock's holds move it: `f32` (the runtime's solve) against
//!   `f64_reference` (the law of cosines in `f64`, the solve it replaced), both after
//!   `copy_only` (restoring the pose, the part of each that is not IK); and the lock's way
//!   since the legs are solved once a frame: the foot carried, then the leg solved, one leg at
//!   a time (`carried_f32`) or the same leg of four poses in SIMD lanes (`carried_x4`);
//! - `clip_load`: reading the shipped clip and cutting its base cycle (what a loaded clip needs
//!   before the first agent walks), and the whole asset with its age-model calibration.
//!
//! Run with `cargo bench --no-default-features --bench motion`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::hint::black_box;

use agewalk::age::{
    AgeParams, DeformScratch, JointSet, LANES, LaneScratch, ModelScratch, PostureType,
    PreparedDeform,
};
use agewalk::locomotion::{FootLock, LockInput, WalkGenerator};
use agewalk::motion::cycle::{CycleParams, GaitCycle};
use agewalk::motion::ik::{
    carry_end, solve_leg_to_end, solve_legs_to_end_x4, two_bone_ik, two_bone_ik_reference,
};
use agewalk::motion::{LoadOptions, ModelPose, Pose, Side, bvh, forward_kinematics};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::{Quat, Vec3};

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

fn generator() -> WalkGenerator {
    let walk = agewalk::motion::load_file(
        agewalk::asset_path(agewalk::SHIPPED_CLIP),
        &LoadOptions::default(),
    )
    .unwrap();
    WalkGenerator::new(
        GaitCycle::from_walk(&walk.clip, &walk.joints, &CycleParams::default()).unwrap(),
    )
}

/// One agent's frame as the ECS runs it.
struct Agent {
    prepared: PreparedDeform,
    lock: FootLock,
    phase: f32,
    model: ModelPose,
    world: ModelPose,
    scratch: ModelScratch,
}

impl Agent {
    fn step(&mut self, g: &WalkGenerator, dt: f32) {
        let (base, d) = (&g.base, &g.deformer);
        self.phase = (self.phase + dt / base.duration()).fract();
        let phase = self.phase;
        d.deform_model(
            base,
            phase,
            &self.prepared,
            JointSet::NoFingers,
            &mut self.scratch,
            &mut self.model,
        );
        let p = self.prepared.params();
        let input = LockInput::at_phase(
            base,
            d.flexion_axis(),
            phase,
            dt,
            base.stride() * (1.0 - p.stride_reduction) / base.duration(),
            0.0,
        );
        self.lock.apply(&input, &mut self.model);
        let heading = self.lock.heading();
        let n = self.model.positions.len();
        self.world.positions.resize(n, Vec3::ZERO);
        self.world.rotations.resize(n, Quat::IDENTITY);
        for j in 0..n {
            self.world.positions[j] = self.lock.to_world(self.model.positions[j]);
            self.world.rotations[j] = heading * self.model.rotations[j];
        }
    }
}

fn pose_pipeline(c: &mut Criterion) {
    let g = generator();
    let mut group = c.benchmark_group("pose_pipeline");
    let dt = 1.0 / 60.0;
    let cases = [
        ("upright", None),
        ("extended", Some(PostureType::Extended)),
        ("s_shaped", Some(PostureType::SShaped)),
        ("flexed", Some(PostureType::Flexed)),
        ("hand_on_knee", Some(PostureType::HandOnKnee)),
    ];
    for (name, posture) in cases {
        let params = AgeParams {
            posture,
            curvature: if posture.is_some() { 1.0 } else { 0.0 },
            stride_reduction: 0.3,
            ..AgeParams::default()
        };
        let mut agent = Agent {
            prepared: PreparedDeform::default(),
            lock: FootLock::default(),
            phase: 0.0,
            model: ModelPose::default(),
            world: ModelPose::default(),
            scratch: ModelScratch::default(),
        };
        g.deformer.prepare(&params, &mut agent.prepared);
        group.bench_function(BenchmarkId::new("agent_frame", name), |b| {
            b.iter(|| {
                agent.step(&g, dt);
                black_box(&agent.world);
            });
        });
        let (mut sample, mut pose, mut scratch, mut model) = (
            Pose::default(),
            Pose::default(),
            DeformScratch::default(),
            ModelPose::default(),
        );
        let mut phase = 0.0f32;
        group.bench_function(BenchmarkId::new("reference_deform_fk", name), |b| {
            b.iter(|| {
                phase = (phase + dt / g.base.duration()).fract();
                g.base.sample(phase, &mut sample);
                g.deformer
                    .deform(&g.base, &sample, &params, &mut pose, &mut scratch);
                forward_kinematics(g.base.skeleton(), &pose, &mut model);
                black_box(&model);
            });
        });
    }
    group.finish();
}

fn deform_four(c: &mut Criterion) {
    let g = generator();
    let (base, d) = (&g.base, &g.deformer);
    let postures = [
        Some(PostureType::Extended),
        Some(PostureType::SShaped),
        Some(PostureType::Flexed),
        None,
    ];
    let prepared: [PreparedDeform; LANES] = std::array::from_fn(|k| {
        let mut p = PreparedDeform::default();
        let params = AgeParams {
            posture: postures[k],
            curvature: if postures[k].is_some() { 0.8 } else { 0.0 },
            stride_reduction: 0.1 * k as f32 + 0.1,
            ..AgeParams::default()
        };
        d.prepare(&params, &mut p);
        p
    });
    let step = 1.0 / 60.0 / base.duration();
    let mut group = c.benchmark_group("deform_four");
    let mut phases = [0.0, 0.23, 0.51, 0.78];
    let mut scalar: [ModelPose; LANES] = Default::default();
    let mut ms = ModelScratch::default();
    group.bench_function("scalar", |b| {
        b.iter(|| {
            for k in 0..LANES {
                phases[k] = (phases[k] + step).fract();
                d.deform_model(
                    base,
                    phases[k],
                    &prepared[k],
                    JointSet::NoFingers,
                    &mut ms,
                    &mut scalar[k],
                );
            }
            black_box(&scalar);
        });
    });
    let mut lanes: [ModelPose; LANES] = Default::default();
    let mut ls = LaneScratch::default();
    group.bench_function("lanes", |b| {
        b.iter(|| {
            for p in &mut phases {
                *p = (*p + step).fract();
            }
            let [a, b2, c2, e] = &mut lanes;
            d.deform_model_lanes(
                base,
                phases,
                [&prepared[0], &prepared[1], &prepared[2], &prepared[3]],
                JointSet::NoFingers,
                &mut ls,
                [a, b2, c2, e],
            );
            black_box(&lanes);
        });
    });
    group.finish();
}

fn leg_ik(c: &mut Criterion) {
    let g = generator();
    let (base, d) = (&g.base, &g.deformer);
    let mut prepared = PreparedDeform::default();
    d.prepare(&AgeParams::default(), &mut prepared);
    let mut ms = ModelScratch::default();
    // Deformed poses through the cycle, each with a side and a target a little off its ankle.
    let cases: Vec<(ModelPose, Side, Vec3)> = (0..64)
        .map(|i| {
            let mut m = ModelPose::default();
            let phase = i as f32 / 64.0;
            d.deform_model(base, phase, &prepared, JointSet::NoFingers, &mut ms, &mut m);
            let side = if i % 2 == 0 { Side::Left } else { Side::Right };
            let ankle = m.positions[base.joints().side(side).ankle];
            let size = [1e-4, 1e-3, 5e-3, 2e-2][i % 4];
            let dir = Vec3::new((i as f32 * 0.7).sin(), (i as f32 * 1.3).cos(), 0.5).normalize();
            (m, side, ankle + dir * size)
        })
        .collect();
    let mut work = cases[0].0.clone();
    let axis = d.flexion_axis();
    let restore = |work: &mut ModelPose, m: &ModelPose| {
        work.positions.copy_from_slice(&m.positions);
        work.rotations.copy_from_slice(&m.rotations);
    };
    let mut group = c.benchmark_group("leg_ik");
    group.bench_function("copy_only", |b| {
        b.iter(|| {
            for (m, _, _) in &cases {
                restore(&mut work, m);
                black_box(&work);
            }
        });
    });
    type Ik = fn(&mut ModelPose, &agewalk::motion::ik::LegChain, Vec3, Vec3);
    let solves: [(&str, Ik); 2] = [
        ("f32", two_bone_ik),
        ("f64_reference", two_bone_ik_reference),
    ];
    for (name, solve) in solves {
        group.bench_function(name, |b| {
            b.iter(|| {
                for (m, side, target) in &cases {
                    restore(&mut work, m);
                    solve(&mut work, base.leg_chain(*side), black_box(*target), axis);
                    black_box(&work);
                }
            });
        });
    }
    // The lock's way since 2026-12-25: the foot carried to its place, the leg solved after,
    // one leg at a time or the same leg of four poses in SIMD lanes (the same 64 solves).
    group.bench_function("carried_f32", |b| {
        b.iter(|| {
            for (m, side, target) in &cases {
                restore(&mut work, m);
                let chain = base.leg_chain(*side);
                let from = work.positions[chain.joints[2]];
                carry_end(&mut work, chain, black_box(*target));
                solve_leg_to_end(&mut work, chain, from, axis);
                black_box(&work);
            }
        });
    });
    let mut four: [ModelPose; 4] = std::array::from_fn(|k| cases[k].0.clone());
    group.bench_function("carried_x4", |b| {
        b.iter(|| {
            // Cases alternate sides: eight at a time are four left legs and four right.
            for eight in cases.chunks(8) {
                for side in [0, 1] {
                    let chain = base.leg_chain(eight[side].1);
                    let from = std::array::from_fn(|k| {
                        let (m, _, target) = &eight[2 * k + side];
                        restore(&mut four[k], m);
                        let from = four[k].positions[chain.joints[2]];
                        carry_end(&mut four[k], chain, black_box(*target));
                        Some(from)
                    });
                    solve_legs_to_end_x4(&mut four, chain, from, axis);
                    black_box(&four);
                }
            }
        });
    });
    group.finish();
}

fn clip_load(c: &mut Criterion) {
    let path = agewalk::asset_path(agewalk::SHIPPED_CLIP);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut g = c.benchmark_group("clip_load");
    g.sample_size(20);
    g.bench_function("parse_and_cycle_35_01", |b| {
        b.iter(|| {
            let walk =
                agewalk::motion::load_str(black_box(&text), &LoadOptions::default()).unwrap();
            GaitCycle::from_walk(&walk.clip, &walk.joints, &CycleParams::default()).unwrap()
        });
    });
    g.bench_function("asset_with_age_model_35_01", |b| {
        b.iter(|| agewalk::ecs::BaseClip::from_bytes(black_box(text.as_bytes()), &path).unwrap());
    });
    g.finish();
}

criterion_group!(
    benches,
    parse,
    fk,
    pose_pipeline,
    deform_four,
    leg_ik,
    clip_load
);
criterion_main!(benches);
