//! The four-agents-at-once deformation (`Deformer::deform_model_lanes`) held to the readable
//! paths: to the scalar runtime (`deform_model`), to the reference (`Deformer::deform` then
//! forward kinematics), and to itself in every lane (a lane's joints depend on its own inputs
//! alone, bit for bit).

mod common;

use agewalk::age::{
    AgeParams, DeformScratch, JointSet, LANES, LaneScratch, ModelScratch, PreparedDeform,
};
use agewalk::ecs::systems::POSTURES;
use agewalk::ecs::{AgeWalk, AgeWalkClip, AgeWalkSettings, BaseClip, WalkClip, Walker, WalkerPose};
use agewalk::locomotion::WalkGenerator;
use agewalk::motion::{ModelPose, Pose, forward_kinematics, rotation_angle};

use bevy::prelude::*;
use common::Rng;

/// Parameters of case `i`: the posture types in turn, stride reductions over −0.25..1, with arm
/// reductions, step widths, double supports and this frame's motion scales mixed in.
fn case(i: usize, rng: &mut Rng) -> (AgeParams, f32, (f32, f32)) {
    let params = AgeParams {
        posture: POSTURES[i % POSTURES.len()],
        curvature: rng.next(),
        stride_reduction: -0.25 + 1.25 * rng.next(),
        arm_reduction: i.is_multiple_of(3).then(|| rng.next()),
        tempo: 0.5 + rng.next(),
        step_width: -0.05 + 0.2 * rng.next(),
        double_support: 0.5 * rng.next(),
        ..AgeParams::default()
    };
    // Every few cases the stride is left unscaled (a factor of exactly 1 in a lane beside
    // scaled ones), or the walker is standing (factors 0).
    let scale = match i % 7 {
        0 => (1.0, 1.0),
        1 => (0.0, 0.0),
        _ => (0.3 + rng.next(), 0.3 + rng.next()),
    };
    let params = if i.is_multiple_of(11) {
        AgeParams::default()
    } else {
        params
    };
    (params, rng.next(), scale)
}

/// Runs `cases` groups of four agents with random parameters through the lanes and hands each
/// agent's inputs and lane output to `check`.
fn for_each_lane(
    g: &WalkGenerator,
    groups: usize,
    seed: u64,
    mut check: impl FnMut(&PreparedDeform, f32, JointSet, &ModelPose),
) {
    let (base, d) = (&g.base, &g.deformer);
    let mut rng = Rng(seed);
    let mut prepared: [PreparedDeform; LANES] = Default::default();
    let mut out: [ModelPose; LANES] = Default::default();
    let mut scratch = LaneScratch::default();
    for group in 0..groups {
        let mut phases = [0.0; LANES];
        for k in 0..LANES {
            let (params, phase, (leg, arm)) = case(group * LANES + k, &mut rng);
            d.prepare(&params, &mut prepared[k]);
            prepared[k].set_motion_scale(leg, arm);
            phases[k] = d.base_phase(&prepared[k], phase);
        }
        let set = if group % 2 == 0 {
            JointSet::All
        } else {
            JointSet::NoFingers
        };
        let [a, b, c, e] = &mut out;
        d.deform_model_lanes(
            base,
            phases,
            [&prepared[0], &prepared[1], &prepared[2], &prepared[3]],
            set,
            &mut scratch,
            [a, b, c, e],
        );
        for k in 0..LANES {
            check(&prepared[k], phases[k], set, &out[k]);
        }
    }
}

#[test]
fn lanes_equal_the_scalar_runtime_for_every_posture_and_stride() {
    for clip in [common::shipped(), common::shipped_07()] {
        let g = &clip.generator;
        let (mut scalar, mut ms) = (ModelPose::default(), ModelScratch::default());
        let (mut worst_p, mut worst_r, mut n) = (0.0f32, 0.0f32, 0);
        for_each_lane(
            g,
            300,
            0x9e37_79b9_7f4a_7c15,
            |prepared, phase, set, lane| {
                g.deformer
                    .deform_model(&g.base, phase, prepared, set, &mut ms, &mut scalar);
                assert_eq!(lane.positions.len(), scalar.positions.len());
                for j in 0..lane.positions.len() {
                    assert!(lane.positions[j].is_finite() && lane.rotations[j].is_finite());
                    worst_p = worst_p.max((lane.positions[j] - scalar.positions[j]).length());
                    worst_r = worst_r.max(rotation_angle(lane.rotations[j], scalar.rotations[j]));
                }
                n += 1;
            },
        );
        println!(
            "lanes vs scalar runtime over {n} agents: {:.4} µm, {:.2e} rad",
            worst_p * 1e6,
            worst_r
        );
        assert!(worst_p < 10e-6, "positions differ by {worst_p} m");
        assert!(worst_r < 2e-5, "rotations differ by {worst_r} rad");
    }
}

/// The bound: within 1 mm and 0.2° of the readable reference (`Deformer::deform`, then
/// forward kinematics), for every posture type and stride reductions from −0.25 to 1.
#[test]
fn lanes_stay_within_a_millimetre_and_a_fifth_of_a_degree_of_the_reference() {
    let g = &common::shipped().generator;
    let (base, d) = (&g.base, &g.deformer);
    let skel = base.skeleton();
    let (mut sample, mut pose, mut ds) =
        (Pose::default(), Pose::default(), DeformScratch::default());
    let mut reference = ModelPose::default();
    let (mut worst_p, mut worst_r) = (0.0f32, 0.0f32);
    let mut strides = (f32::MAX, f32::MIN);
    for_each_lane(
        g,
        250,
        0x2545_f491_4f6c_dd1d,
        |prepared, phase, set, lane| {
            // The reference deforms one pose as prepared: unit motion scales, so compare only those
            // lanes, and only the joints computed.
            if prepared.motion_scale() != (1.0, 1.0) {
                return;
            }
            let params = prepared.params();
            strides = (
                strides.0.min(params.stride_reduction),
                strides.1.max(params.stride_reduction),
            );
            base.sample(phase, &mut sample);
            d.deform(base, &sample, params, &mut pose, &mut ds);
            forward_kinematics(skel, &pose, &mut reference);
            let hands = [base.joints().left.hand, base.joints().right.hand];
            for j in 0..skel.len() {
                let below_hand = hands
                    .iter()
                    .flatten()
                    .any(|&h| h != j && skel.is_ancestor(h, j));
                if set == JointSet::NoFingers && below_hand {
                    continue;
                }
                worst_p = worst_p.max((lane.positions[j] - reference.positions[j]).length());
                worst_r = worst_r.max(rotation_angle(lane.rotations[j], reference.rotations[j]));
            }
        },
    );
    println!(
        "lanes vs reference: {:.4} mm, {:.4}° (stride reductions {:.2}..{:.2})",
        worst_p * 1e3,
        worst_r.to_degrees(),
        strides.0,
        strides.1
    );
    assert!(strides.0 < -0.2 && strides.1 > 0.95, "{strides:?}");
    assert!(worst_p < 1e-3, "positions differ by {worst_p} m");
    assert!(
        worst_r < 0.2f32.to_radians(),
        "rotations differ by {worst_r} rad"
    );
}

/// An agent's joints are the same bits in any lane and beside any other agents (standing ones,
/// unscaled ones, other postures).
#[test]
fn a_lane_depends_on_its_own_inputs_alone() {
    let g = &common::shipped().generator;
    let (base, d) = (&g.base, &g.deformer);
    let mut rng = Rng(77);
    let mut prepared: Vec<PreparedDeform> = Vec::new();
    let mut phases = Vec::new();
    for i in 0..24 {
        let (params, phase, (leg, arm)) = case(i, &mut rng);
        let mut p = PreparedDeform::default();
        d.prepare(&params, &mut p);
        p.set_motion_scale(leg, arm);
        phases.push(d.base_phase(&p, phase));
        prepared.push(p);
    }
    let mut scratch = LaneScratch::default();
    let mut out: [ModelPose; LANES] = Default::default();
    let mut run = |lanes: [usize; LANES], out: &mut [ModelPose; LANES]| {
        let [a, b, c, e] = out;
        d.deform_model_lanes(
            base,
            lanes.map(|i| phases[i]),
            lanes.map(|i| &prepared[i]),
            JointSet::NoFingers,
            &mut scratch,
            [a, b, c, e],
        );
    };
    let bits = |p: &ModelPose| -> Vec<u32> {
        p.positions
            .iter()
            .flat_map(|v| v.to_array())
            .chain(p.rotations.iter().flat_map(|q| q.to_array()))
            .map(f32::to_bits)
            .collect()
    };
    for agent in 0..24 {
        run([agent; LANES], &mut out);
        let alone = bits(&out[0]);
        for lane in 0..LANES {
            let mut lanes = [(agent + 1) % 24, (agent + 7) % 24, (agent + 13) % 24, 0];
            lanes.rotate_left(LANES - 1 - lane);
            lanes[lane] = agent;
            lanes[(lane + 1) % LANES] = (agent + 2 * lane + 1) % 24;
            run(lanes, &mut out);
            assert_eq!(
                bits(&out[lane]),
                alone,
                "agent {agent} in lane {lane} among {lanes:?}"
            );
        }
    }
}

// ---- Through the ECS: the crowd's frame groups agents into lanes ----

/// A crowd of `n` agents of mixed ages (`spawn_age_grid`), after `before` other agents of the
/// same clip (which shift every later agent's lane), with agents of the second shipped clip
/// spawned between them (every other entity) when `interleave` is set; returns the bits of the
/// `n` agents' joints after `frames` frames.
fn crowd_bits(
    (before, n): (usize, usize),
    interleave: bool,
    threads: usize,
    lanes: bool,
    frames: usize,
) -> Vec<u32> {
    let mut app = agewalk::ecs::headless_app_with_threads(
        common::shipped().clone(),
        1.0 / 60.0,
        Some(threads),
    );
    app.world_mut().resource_mut::<AgeWalkSettings>().lanes = lanes;
    let other = interleave.then(|| {
        app.world_mut()
            .resource_mut::<Assets<BaseClip>>()
            .add(common::shipped_07().clone())
    });
    // Every agent names its clip, so that both kinds share one table and come to the frame in
    // spawn order, mixed.
    let shared = app.world().resource::<AgeWalkClip>().0.clone();
    let early = agewalk::ecs::spawn_age_grid_range(app.world_mut(), 500..500 + before);
    for e in early {
        app.world_mut()
            .entity_mut(e)
            .insert(WalkClip(shared.clone()));
    }
    let mut agents = Vec::new();
    for i in 0..n {
        let e = agewalk::ecs::spawn_age_grid_range(app.world_mut(), i..i + 1)[0];
        app.world_mut()
            .entity_mut(e)
            .insert(WalkClip(shared.clone()));
        agents.push(e);
        if let Some(h) = &other {
            app.world_mut().spawn((
                AgeWalk::default(),
                WalkClip(h.clone()),
                Walker::at_phase((i as f32 * 0.31).fract()),
                Transform::from_xyz(i as f32, 0.0, -20.0),
            ));
        }
    }
    app.finish();
    app.cleanup();
    for _ in 0..frames {
        app.update();
    }
    let world = app.world();
    let mut bits = Vec::new();
    for &e in &agents {
        let pose = world.get::<WalkerPose>(e).unwrap();
        assert!(world.get::<Walker>(e).unwrap().is_started());
        for (p, r) in pose.world.positions.iter().zip(&pose.world.rotations) {
            bits.extend(p.to_array().map(f32::to_bits));
            bits.extend(r.to_array().map(f32::to_bits));
        }
    }
    bits
}

/// An agent's joints are the same bits whatever the crowd around it: with 1 or 2 threads, with
/// a crowd size that is not a multiple of the lane width, with one to three agents before it
/// (each agent in another lane, beside other agents), and with agents of another clip spawned
/// between (the frame sorts the agents by clip).
#[test]
fn a_crowds_joints_do_not_depend_on_threads_size_or_neighbours() {
    let frames = 150;
    let base = crowd_bits((0, 37), false, 2, true, frames);
    assert!(base.len() > 37 * 100);
    let first_difference = |a: &[u32], b: &[u32]| a.iter().zip(b).position(|(x, y)| x != y);
    assert_eq!(
        first_difference(&base, &crowd_bits((0, 37), false, 1, true, frames)),
        None,
        "1 and 2 threads differ"
    );
    let bigger = crowd_bits((0, 42), false, 2, true, frames);
    assert_eq!(
        first_difference(&base, &bigger[..base.len()]),
        None,
        "37 and 42 agents differ"
    );
    for before in 1..LANES {
        let shifted = crowd_bits((before, 37), false, 2, true, frames);
        assert_eq!(
            first_difference(&base, &shifted),
            None,
            "{before} agents before them change them"
        );
    }
    let mixed = crowd_bits((0, 37), true, 2, true, frames);
    assert_eq!(mixed.len(), base.len());
    assert_eq!(
        first_difference(&base, &mixed),
        None,
        "agents of another clip between them change them"
    );
}

/// The lanes and the scalar path walk the same crowd: after 4 s of walking every joint of every
/// agent within 0.1 mm (the paths differ by under a micrometre a frame; the lock must not turn
/// that into a different step).
#[test]
fn the_crowd_walks_the_same_with_and_without_lanes() {
    let frames = 240;
    let lanes = crowd_bits((0, 41), false, 2, true, frames);
    let scalar = crowd_bits((0, 41), false, 2, false, frames);
    assert_eq!(lanes.len(), scalar.len());
    let value = |b: &[u32]| b.iter().map(|&x| f32::from_bits(x)).collect::<Vec<f32>>();
    let (l, s) = (value(&lanes), value(&scalar));
    // 7 values per joint: position (3), rotation (4).
    let mut worst_p = 0.0f32;
    let mut differ = 0;
    for (a, b) in l.chunks(7).zip(s.chunks(7)) {
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        worst_p = worst_p.max(d);
        differ += usize::from(a != b);
    }
    println!(
        "lanes vs scalar crowd: worst joint {:.4} mm, {differ} joints not bit-equal",
        worst_p * 1e3
    );
    assert!(worst_p < 1e-4, "{worst_p} m");
    // And the two paths are really two: some joints differ in their last bits.
    assert!(differ > 0);
}
