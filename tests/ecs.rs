//! Headless ECS tests of the walkers on the shipped clip: planted feet stay put in the world
//! (also while turning, with jittery frame times and after a hitch), speeds follow age, runtime
//! changes blend without jumps, runs are deterministic, and the lock is what removes the skating.

use std::sync::OnceLock;
use std::time::Duration;

use agewalk::age::model::speed_ratio;
use agewalk::age::{AgeParams, PostureType};
use agewalk::ecs::{AgeSpec, AgeWalk, AgeWalkSettings, BaseClip, Walker, WalkerPose};
use agewalk::motion::Side;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;

fn shipped() -> &'static BaseClip {
    static CLIP: OnceLock<BaseClip> = OnceLock::new();
    CLIP.get_or_init(|| BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap())
}

const DT: f64 = 1.0 / 60.0;

fn app() -> App {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT);
    app.finish();
    app.cleanup();
    app
}

/// Deterministic pseudo-random numbers in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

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
                    Walker::new(heading, rng.next()),
                    Transform::from_translation(pos),
                ))
                .id()
        })
        .collect()
}

/// Largest horizontal distance (m) of any planted foot's support point from its stored anchor,
/// over all agents; fails on any NaN.
fn worst_planted_drift(app: &mut App) -> f32 {
    let cycle = shipped().cycle();
    let mut q = app.world_mut().query::<&WalkerPose>();
    let mut worst = 0.0f32;
    for pose in q.iter(app.world()) {
        assert!(pose.world.is_finite(), "a joint transform is NaN");
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            if let Some((support, anchor)) = pose.planted[i] {
                let p = cycle.support_point(&pose.world, side, support);
                worst = worst.max(Vec2::new(p.x - anchor.x, p.z - anchor.z).length());
            }
        }
    }
    worst
}

fn pelvis(app: &App, e: Entity) -> Vec3 {
    app.world().get::<Transform>(e).unwrap().translation
}

#[test]
fn two_hundred_agents_keep_planted_feet_within_half_a_millimetre() {
    let mut app = app();
    spawn_crowd(&mut app, 200, 7);
    let mut worst = 0.0f32;
    let mut planted_seen = 0usize;
    for _ in 0..601 {
        app.update();
        worst = worst.max(worst_planted_drift(&mut app));
        let mut q = app.world_mut().query::<&WalkerPose>();
        planted_seen += q
            .iter(app.world())
            .filter(|p| p.planted.iter().any(Option::is_some))
            .count();
    }
    println!(
        "200 agents, 600 frames: worst planted-foot drift {:.4} mm",
        worst * 1000.0
    );
    assert!(
        planted_seen > 200 * 500,
        "feet were planted in {planted_seen} agent-frames"
    );
    assert!(
        worst <= 0.0005,
        "a planted foot moved {:.3} mm",
        worst * 1000.0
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
    let start: Vec<Vec3> = agents.iter().map(|&e| pelvis(&app, e)).collect();
    let frames = 600;
    for _ in 0..frames {
        app.update();
    }
    let speed: Vec<f32> = agents
        .iter()
        .zip(&start)
        .map(|(&e, s)| {
            Vec2::new(pelvis(&app, e).x - s.x, pelvis(&app, e).z - s.z).length()
                / (frames as f32 * DT as f32)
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
    let start: Vec<f32> = agents
        .iter()
        .map(|&e| app.world().get::<Walker>(e).unwrap().heading)
        .collect();
    let mut worst = 0.0f32;
    // Each agent's desired heading swings 90° to its left and back, every 4 s.
    for f in 0..721 {
        let swing = if (f / 240) % 2 == 0 {
            std::f32::consts::FRAC_PI_2
        } else {
            0.0
        };
        for (&e, h) in agents.iter().zip(&start) {
            app.world_mut()
                .get_mut::<Walker>(e)
                .unwrap()
                .desired_heading = h + swing;
        }
        app.update();
        worst = worst.max(worst_planted_drift(&mut app));
        if f == 239 || f == 479 {
            for (&e, h) in agents.iter().zip(&start) {
                let heading = app.world().get::<Walker>(e).unwrap().heading;
                let want = h + if f == 239 {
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
    }
    assert!(
        worst <= 0.0005,
        "a planted foot moved {:.3} mm while turning",
        worst * 1000.0
    );
}

#[test]
fn jittery_frames_keep_the_bound_and_a_hitch_does_not_teleport() {
    let mut app = app();
    let agents = spawn_crowd(&mut app, 30, 5);
    let mut rng = Rng(99);
    let mut worst = 0.0f32;
    for _ in 0..400 {
        let dt = 0.005 + 0.045 * rng.next();
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            dt,
        )));
        app.update();
        worst = worst.max(worst_planted_drift(&mut app));
    }
    assert!(
        worst <= 0.0005,
        "a planted foot moved {:.3} mm with jittery frames",
        worst * 1000.0
    );
    let before: Vec<Vec3> = agents.iter().map(|&e| pelvis(&app, e)).collect();
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
        250,
    )));
    app.update();
    let settings = app.world().resource::<AgeWalkSettings>().clone();
    for (&e, b) in agents.iter().zip(&before) {
        let moved = (pelvis(&app, e) - *b).length();
        assert!(
            moved < 2.0 * settings.max_step_s + 0.02,
            "a 250 ms hitch moved an agent {moved:.3} m"
        );
    }
    assert!(worst_planted_drift(&mut app) <= 0.0005);
}

#[test]
fn changing_age_at_runtime_blends_without_a_jump() {
    let mut app = app();
    let e = app
        .world_mut()
        .spawn((AgeWalk::from_age(25.0), Transform::default()))
        .id();
    let mut trail = Vec::new();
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
        trail.push(pelvis(&app, e));
    }
    let worst = trail
        .windows(3)
        .map(|w| ((w[2] - w[1]) - (w[1] - w[0])).length())
        .fold(0.0f32, f32::max);
    assert!(
        worst <= 0.02,
        "the root jumped {:.1} mm between frames",
        worst * 1000.0
    );
    let current = app.world().get::<Walker>(e).unwrap().current;
    assert_eq!(
        current.posture,
        Some(PostureType::Flexed),
        "the change to age 90 has blended in"
    );
}

#[test]
fn same_seed_same_crowd_bit_for_bit() {
    let run = || {
        let mut app = app();
        let agents = spawn_crowd(&mut app, 60, 3);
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
    assert!(run() == run(), "two runs with the same seed differ");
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

#[test]
fn the_lock_is_what_removes_the_skating() {
    let params = AgeParams {
        posture: Some(PostureType::Flexed),
        curvature: 1.0,
        stride_reduction: 0.5,
        ..Default::default()
    };
    let measure = |lock: bool| {
        let mut app = app();
        app.world_mut().resource_mut::<AgeWalkSettings>().lock = lock;
        for i in 0..10 {
            app.world_mut().spawn((
                AgeWalk::from_params(params),
                Walker::new(0.0, i as f32 / 10.0),
                Transform::from_xyz(i as f32, 0.0, 0.0),
            ));
        }
        mean_support_motion(&mut app, 300)
    };
    let (on, off) = (measure(true), measure(false));
    println!("planted-foot motion: lock on {on:.3} mm/frame, off {off:.3} mm/frame");
    assert!(
        off > 10.0 * on.max(0.05) && off > 1.0,
        "lock on {on:.2} mm/frame, off {off:.2} mm/frame"
    );
}
