//! Headless ECS tests of the walkers on the shipped clip: planted feet stay put in the world
//! (also while turning, with jittery frame times and after a hitch), speeds follow age, runtime
//! changes blend without jumps, runs are deterministic, and the lock is what removes the skating.
//! The feet are judged by the independent plant check (`agewalk::ecs::feet`), which finds plants
//! in the output joints and never looks at the lock's anchors.

mod common;

use std::time::Duration;

use agewalk::age::model::speed_ratio;
use agewalk::age::{AgeParams, PostureType};
use agewalk::ecs::{AgeSpec, AgeWalk, AgeWalkSettings, WalkMode, WalkSteering, Walker, WalkerPose};
use agewalk::motion::Side;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use common::{JUMP_BOUND_M, SLIDE_BOUND_M, max_second_difference, run_watching_feet, shipped};

const DT: f64 = 1.0 / 60.0;

fn app() -> App {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT);
    app.finish();
    app.cleanup();
    app
}

use common::Rng;

fn spawn_crowd(app: &mut App, n: usize, seed: u64) -> Vec<Entity> {
    let mut rng = Rng(seed | 1);
    (0..n)
        .map(|i| {
            let age = 20.0 + 75.0 * rng.next();
            let walk = AgeWalk::from_age_spec(AgeSpec {
                years: age,
                sex: None,
                seed: Some(i as u64 + seed),
            });
            let heading = std::f32::consts::TAU * rng.next();
            let pos = Vec3::new(40.0 * rng.next() - 20.0, 0.0, 40.0 * rng.next() - 20.0);
            app.world_mut()
                .spawn((
                    walk,
                    Walker::at_phase(rng.next()),
                    Transform::from_translation(pos).with_rotation(Quat::from_rotation_y(heading)),
                ))
                .id()
        })
        .collect()
}

fn ground_point(app: &App, e: Entity) -> Vec3 {
    app.world().get::<Transform>(e).unwrap().translation
}

fn pelvis(app: &App, e: Entity) -> Vec3 {
    let p = app.world().get::<WalkerPose>(e).unwrap();
    p.world.positions[shipped().cycle().joints().pelvis]
}

fn assert_all_finite(app: &mut App) {
    let mut q = app.world_mut().query::<&WalkerPose>();
    for pose in q.iter(app.world()) {
        assert!(pose.world.is_finite(), "a joint transform is NaN");
    }
}

#[test]
fn two_hundred_agents_keep_planted_feet_within_half_a_millimetre() {
    let mut app = app();
    spawn_crowd(&mut app, 200, 7);
    let report = run_watching_feet(&mut app, 601, |app, _| assert_all_finite(app));
    println!("200 agents, 600 frames: {report:?}");
    // Each agent plants each foot's heel and ball about every 1.1 s: some 4 × 9 plants.
    assert!(report.plants > 200 * 4 * 6, "{report:?}");
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot moved {:.3} mm in a frame",
        report.worst_slide_m * 1000.0
    );
    assert!(
        report.worst_drift_m <= 1e-3,
        "a planted foot moved {:.3} mm over its plant",
        report.worst_drift_m * 1000.0
    );
}

#[test]
fn older_agents_walk_slower_at_the_age_models_ratios() {
    let mut app = app();
    let ages = [25.0, 45.0, 65.0, 75.0, 85.0];
    let agents: Vec<Entity> = ages
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            app.world_mut()
                .spawn((
                    AgeWalk::from_age(a),
                    Transform::from_xyz(3.0 * i as f32, 0.0, 0.0),
                ))
                .id()
        })
        .collect();
    for _ in 0..121 {
        app.update();
    }
    let start: Vec<Vec3> = agents.iter().map(|&e| ground_point(&app, e)).collect();
    let frames = 600;
    for _ in 0..frames {
        app.update();
    }
    let speed: Vec<f32> = agents
        .iter()
        .zip(&start)
        .map(|(&e, s)| {
            let g = ground_point(&app, e);
            Vec2::new(g.x - s.x, g.z - s.z).length() / (frames as f32 * DT as f32)
        })
        .collect();
    println!("speeds by age 25/45/65/75/85: {speed:?}");
    assert!(
        speed[4] < speed[0],
        "an 85-year-old walks slower than a 25-year-old: {speed:?}"
    );
    for (i, &age) in ages.iter().enumerate() {
        let ratio = speed[i] / speed[0];
        let norm = speed_ratio(age, None);
        assert!(
            (ratio - norm).abs() <= 0.05 * norm,
            "age {age}: speed ratio {ratio:.3}, model {norm:.3} ({speed:?})"
        );
    }
}

#[test]
fn turning_about_the_planted_foot_keeps_it_fixed() {
    let mut app = app();
    let agents = spawn_crowd(&mut app, 30, 11);
    app.update();
    let start: Vec<f32> = agents
        .iter()
        .map(|&e| app.world().get::<Walker>(e).unwrap().heading())
        .collect();
    // Each agent's desired heading swings 90° to its left and back, every 4 s.
    let report = run_watching_feet(&mut app, 721, |app, f| {
        let swing = if ((f + 1) / 240) % 2 == 0 {
            std::f32::consts::FRAC_PI_2
        } else {
            0.0
        };
        for (&e, h) in agents.iter().zip(&start) {
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .desired_heading = Some(h + swing);
        }
        if f == 238 || f == 478 {
            for (&e, h) in agents.iter().zip(&start) {
                let heading = app.world().get::<Walker>(e).unwrap().heading();
                let want = h + if f == 238 {
                    std::f32::consts::FRAC_PI_2
                } else {
                    0.0
                };
                let err = (heading - want + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                    - std::f32::consts::PI;
                assert!(
                    err.abs() < 0.05,
                    "frame {f}: heading {heading}, wanted {want}"
                );
            }
        }
    });
    println!("turning: {report:?}");
    assert!(report.plants > 30 * 4 * 6, "{report:?}");
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot moved {:.3} mm in a frame while turning",
        report.worst_slide_m * 1000.0
    );
}

#[test]
fn jittery_frames_keep_the_bound_and_a_hitch_does_not_teleport() {
    let mut app = app();
    let agents = spawn_crowd(&mut app, 30, 5);
    let mut rng = Rng(99);
    let mut feet = agewalk::ecs::feet::CrowdPlantCheck::default();
    for _ in 0..400 {
        let dt = 0.005 + 0.045 * rng.next();
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            dt,
        )));
        app.update();
        feet.observe(app.world_mut());
    }
    let report = feet.report_so_far();
    println!("jittery frames: {report:?}");
    assert!(report.plants > 30 * 4 * 3, "{report:?}");
    // Frames of up to 50 ms: the bound as a speed, 0.5 mm per 1/60 s.
    assert!(
        report.worst_slide_mps <= SLIDE_BOUND_M * 60.0,
        "a planted foot slid at {:.1} mm/s with jittery frames",
        report.worst_slide_mps * 1000.0
    );
    let before: Vec<Vec3> = agents.iter().map(|&e| ground_point(&app, e)).collect();
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
        250,
    )));
    app.update();
    let settings = app.world().resource::<AgeWalkSettings>().clone();
    for (&e, b) in agents.iter().zip(&before) {
        let moved = (ground_point(&app, e) - *b).length();
        assert!(
            moved < 2.0 * settings.max_step_s + 0.02,
            "a 250 ms hitch moved an agent {moved:.3} m"
        );
    }
}

#[test]
fn changing_age_at_runtime_blends_without_a_jump() {
    let mut app = app();
    let e = app
        .world_mut()
        .spawn((AgeWalk::from_age(25.0), Transform::default()))
        .id();
    let mut trail = Vec::new();
    let mut steady = Vec::new();
    for f in 0..400 {
        if f == 150 {
            *app.world_mut().get_mut::<AgeWalk>(e).unwrap() = AgeWalk::from_params(AgeParams {
                posture: Some(PostureType::HandOnKnee),
                curvature: 1.0,
                stride_reduction: 0.5,
                ..Default::default()
            });
        }
        if f == 300 {
            *app.world_mut().get_mut::<AgeWalk>(e).unwrap() = AgeWalk::from_age(90.0);
        }
        app.update();
        // The first frames start the walk from a standstill of the lock's holds.
        if f >= 10 {
            trail.push(pelvis(&app, e));
            if f < 150 {
                steady.push(pelvis(&app, e));
            }
        }
    }
    let (worst, normal) = (
        max_second_difference(&trail),
        max_second_difference(&steady),
    );
    println!(
        "pelvis second difference: {:.2} mm while changing, {:.2} mm in a steady walk",
        worst * 1e3,
        normal * 1e3
    );
    assert!(
        worst <= JUMP_BOUND_M,
        "the pelvis jumped: {:.2} mm of second difference",
        worst * 1000.0
    );
    let current = *app.world().get::<Walker>(e).unwrap().current();
    assert_eq!(
        current.posture,
        Some(PostureType::Flexed),
        "the change to age 90 has blended in"
    );
}

#[test]
fn the_jump_bound_fails_a_five_millimetre_pop() {
    // A real walk's pelvis, with one frame moved 5 mm: the measure must see it.
    let mut app = app();
    let e = app
        .world_mut()
        .spawn((AgeWalk::from_age(40.0), Transform::default()))
        .id();
    let mut trail = Vec::new();
    for _ in 0..200 {
        app.update();
        trail.push(pelvis(&app, e));
    }
    let trail = &trail[10..];
    assert!(max_second_difference(trail) <= JUMP_BOUND_M);
    let mut popped = trail.to_vec();
    for p in &mut popped[100..] {
        p.x += 0.005;
    }
    assert!(
        max_second_difference(&popped) > JUMP_BOUND_M,
        "{:.2} mm",
        max_second_difference(&popped) * 1e3
    );
}

#[test]
fn same_seed_same_crowd_bit_for_bit() {
    let run = |seed| {
        let mut app = app();
        let agents = spawn_crowd(&mut app, 60, seed);
        for _ in 0..600 {
            app.update();
        }
        agents
            .iter()
            .flat_map(|&e| {
                app.world()
                    .get::<WalkerPose>(e)
                    .unwrap()
                    .world
                    .positions
                    .clone()
            })
            .map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert!(a == b, "two runs with the same seed differ");
    assert_eq!(a.len(), c.len());
    assert!(a != c, "another seed gives the same crowd");
}

/// Mean horizontal movement per frame (mm) of the feet while the base cycle says they are planted.
fn mean_support_motion(app: &mut App, frames: usize) -> f32 {
    let cycle = shipped().cycle();
    type Feet = [Option<(agewalk::motion::contact::Support, Vec3)>; 2];
    let mut last: Vec<Feet> = Vec::new();
    let (mut sum, mut n) = (0.0f32, 0usize);
    for _ in 0..frames {
        app.update();
        let mut q = app.world_mut().query::<(&Walker, &WalkerPose)>();
        let now: Vec<Feet> = q
            .iter(app.world())
            .map(|(w, p)| {
                Side::BOTH.map(|side| {
                    cycle
                        .support_at(side, w.phase)
                        .map(|s| (s, cycle.support_point(&p.world, side, s)))
                })
            })
            .collect();
        for (a, b) in last.iter().zip(&now) {
            for i in 0..2 {
                // The same point in both frames (not across a heel-to-toe switch).
                if let (Some((sa, x)), Some((sb, y))) = (a[i], b[i])
                    && sa == sb
                {
                    sum += Vec2::new(y.x - x.x, y.z - x.z).length();
                    n += 1;
                }
            }
        }
        last = now;
    }
    1000.0 * sum / n.max(1) as f32
}

fn flexed_walkers(app: &mut App, mode: WalkMode) {
    let params = AgeParams {
        posture: Some(PostureType::Flexed),
        curvature: 1.0,
        stride_reduction: 0.5,
        ..Default::default()
    };
    for i in 0..10 {
        app.world_mut().spawn((
            AgeWalk::from_params(params),
            mode,
            Walker::at_phase(i as f32 / 10.0),
            Transform::from_xyz(i as f32, 0.0, 0.0),
        ));
    }
}

#[test]
fn the_lock_is_what_removes_the_skating() {
    let measure = |mode| {
        let mut app = app();
        flexed_walkers(&mut app, mode);
        mean_support_motion(&mut app, 300)
    };
    let (on, off) = (measure(WalkMode::Locked), measure(WalkMode::RootMotion));
    println!("planted-foot motion: lock on {on:.3} mm/frame, off {off:.3} mm/frame");
    assert!(
        off > 10.0 * on.max(0.05) && off > 1.0,
        "lock on {on:.2} mm/frame, off {off:.2} mm/frame"
    );
    // The global switch does the same as the mode.
    let mut global = app();
    global.world_mut().resource_mut::<AgeWalkSettings>().lock = false;
    flexed_walkers(&mut global, WalkMode::Locked);
    let global_off = mean_support_motion(&mut global, 300);
    assert!((global_off - off).abs() < 1e-3, "{global_off} vs {off}");
}

#[test]
fn the_independent_foot_check_fails_a_drifting_lock_and_root_motion() {
    // Locked walkers, the whole body (anchors included) pushed 1 mm a frame sideways through
    // the Transform: a lock whose anchors slide. The check must see the 1 mm.
    let mut drifting = app();
    flexed_walkers(&mut drifting, WalkMode::Locked);
    let mut q = drifting
        .world_mut()
        .query_filtered::<Entity, With<AgeWalk>>();
    let agents: Vec<Entity> = q.iter(drifting.world()).collect();
    let report = run_watching_feet(&mut drifting, 300, |app, _| {
        for &e in &agents {
            app.world_mut()
                .get_mut::<Transform>(e)
                .unwrap()
                .translation
                .x += 0.001;
        }
    });
    println!("drifting lock: {report:?}");
    assert!(report.plants > 10 * 4 * 3, "{report:?}");
    assert!(
        (report.worst_slide_m - 0.001).abs() < 2e-4,
        "the 1 mm drift was measured as {:.3} mm",
        report.worst_slide_m * 1e3
    );
    // Root motion: the feet skate and bob; what the check counts as planted moves more than
    // the bound, or too few plants are found for a walk of this length.
    let mut sliding = app();
    flexed_walkers(&mut sliding, WalkMode::RootMotion);
    let report = run_watching_feet(&mut sliding, 300, |_, _| {});
    println!("root motion: {report:?}");
    assert!(
        report.worst_slide_m > 2.0 * SLIDE_BOUND_M || report.plants < 10 * 4 * 3,
        "root motion passed the foot check: {report:?}"
    );
    // And the same walkers locked pass it, with the plants a walk of 5 s has.
    let mut locked = app();
    flexed_walkers(&mut locked, WalkMode::Locked);
    let report = run_watching_feet(&mut locked, 300, |_, _| {});
    assert!(report.plants > 10 * 4 * 3, "{report:?}");
    assert!(report.worst_slide_m <= SLIDE_BOUND_M, "{report:?}");
}
