//! The gait obeys a wanted speed: slowed by `WalkSteering::speed_factor`, an agent shortens its
//! steps and slows its cadence together (both measured from its feet), stops on both feet below
//! a walking speed and starts again, its planted feet locked throughout (the independent check).

mod common;

use agewalk::ecs::{AgeWalk, GaitState, WalkSteering, Walker, WalkerPose};
use bevy::prelude::*;
use common::{JUMP_BOUND_M, SLIDE_BOUND_M, max_second_difference, shipped};

const DT: f32 = 1.0 / 60.0;

/// Touch-downs of each foot found from the output joints: a heel point coming to rest low after
/// moving (lower than 1 cm over its lowest, slower than 0.1 m/s).
#[derive(Default)]
struct Steps {
    last: [Option<Vec3>; 2],
    lowest: [f32; 2],
    down: [bool; 2],
    /// (time, foot, position)
    touchdowns: Vec<(f32, usize, Vec3)>,
}

impl Steps {
    fn observe(&mut self, t: f32, heels: [Vec3; 2]) {
        for (i, p) in heels.into_iter().enumerate() {
            let v = self.last[i].map_or(f32::INFINITY, |q| {
                Vec2::new(p.x - q.x, p.z - q.z).length() / DT
            });
            if self.last[i].is_none() {
                self.lowest[i] = p.y;
            }
            self.lowest[i] = self.lowest[i].min(p.y);
            let down = p.y < self.lowest[i] + 0.01 && v < 0.1;
            if down && !self.down[i] && t > 1.5 {
                self.touchdowns.push((t, i, p));
            }
            self.down[i] = down;
            self.last[i] = Some(p);
        }
    }

    /// Mean stride (m) and cadence (steps/min) from successive touch-downs of the same foot.
    fn stride_and_cadence(&self) -> (f32, f32) {
        let (mut lengths, mut times) = (Vec::new(), Vec::new());
        for foot in 0..2 {
            let own: Vec<_> = self.touchdowns.iter().filter(|t| t.1 == foot).collect();
            for w in own.windows(2) {
                lengths.push(Vec2::new(w[1].2.x - w[0].2.x, w[1].2.z - w[0].2.z).length());
                times.push(w[1].0 - w[0].0);
            }
        }
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
        (mean(&lengths), 120.0 / mean(&times))
    }
}

fn heels(app: &App, e: Entity) -> [Vec3; 2] {
    let pose = app.world().get::<WalkerPose>(e).unwrap();
    let p = agewalk::ecs::feet::foot_points(shipped(), pose, 1.0);
    [p[0], p[2]]
}

/// A headless app with one walker of 40 at the origin, held at `factor` of its free speed.
fn forty_year_old_at(factor: f32) -> (App, Entity) {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let e = app
        .world_mut()
        .spawn((
            AgeWalk::from_age(40.0),
            WalkSteering {
                speed_factor: factor,
                ..default()
            },
            Transform::default(),
        ))
        .id();
    (app, e)
}

fn walk_at(factor: f32) -> (f32, f32, f32, f32) {
    let (mut app, e) = forty_year_old_at(factor);
    let mut steps = Steps::default();
    for f in 0..900 {
        app.update();
        steps.observe(f as f32 * DT, heels(&app, e));
    }
    let (stride, cadence) = steps.stride_and_cadence();
    let w = app.world().get::<Walker>(e).unwrap();
    (stride, cadence, w.speed(), w.free_speed())
}

#[test]
fn a_slowed_walker_shortens_its_steps_and_slows_its_cadence_together() {
    let (s1, c1, v1, free) = walk_at(1.0);
    let (s2, c2, v2, _) = walk_at(0.5);
    println!(
        "free: stride {s1:.3} m, cadence {c1:.1}/min, {v1:.3} m/s (predicted {free:.3}); at 0.5: stride {s2:.3} m, cadence {c2:.1}/min, {v2:.3} m/s"
    );
    assert!(
        (v1 - free).abs() < 0.05 * free,
        "the free speed is predicted: {v1} vs {free}"
    );
    assert!((v2 / v1 - 0.5).abs() < 0.05, "speed ratio {}", v2 / v1);
    let root = 0.5f32.sqrt();
    assert!(
        (s2 / s1 - root).abs() < 0.08,
        "stride ratio {} (√0.5 = {root:.3})",
        s2 / s1
    );
    assert!(
        (c2 / c1 - root).abs() < 0.08,
        "cadence ratio {} (√0.5 = {root:.3})",
        c2 / c1
    );
}

/// A walker slowed to a third of its free speed puts its feet down on the floor they stand
/// on: neither heel nor ball under its height standing flat, measured from the output joints.
/// Its legs swing at √⅓ of the stride, their angles scaled towards the cycle's mean, whose
/// ankle points the foot down: held by the heel, the foot sank its ball into the floor (the
/// lock kept the foot's points only above the floor, under which the clip's balls stand 16 and
/// 24 mm when flat): 17.9 % of the point-frames over 5 mm, 11 mm deep.
#[test]
fn a_slowed_walker_lands_its_feet_on_the_floor_it_stands_on() {
    let (mut app, e) = forty_year_old_at(1.0 / 3.0);
    let mut depth = agewalk::ecs::feet::FloorDepth::default();
    let mut check = agewalk::ecs::feet::CrowdPlantCheck::default();
    for f in 0..900 {
        app.update();
        check.observe(app.world_mut());
        if f < 120 {
            continue;
        }
        let pose = app.world().get::<WalkerPose>(e).unwrap();
        let points = agewalk::ecs::feet::foot_points(shipped(), pose, 1.0);
        depth.observe(shipped(), &points, pose.ground().unwrap_or(0.0), 1.0);
    }
    let report = check.finish();
    println!(
        "slowed to a third: deepest heel or ball under its flat height {:.1} mm; over 5 mm in {:.2} % of point-frames; {report:?}",
        depth.deepest_m * 1e3,
        depth.under_5mm_share() * 100.0
    );
    assert_eq!(depth.point_frames, 4 * 780);
    assert!(
        depth.under_5mm_share() < 0.01,
        "{:.2} % of foot points over 5 mm under their flat height",
        depth.under_5mm_share() * 100.0
    );
    assert!(
        depth.deepest_m < 0.01,
        "a foot point {:.1} mm under its flat height",
        depth.deepest_m * 1e3
    );
    assert!(report.plants > 10, "{report:?}");
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
}

/// A headless app with one walker of 70 at the origin.
fn seventy_year_old() -> (App, Entity) {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let e = app
        .world_mut()
        .spawn((AgeWalk::from_age(70.0), Transform::default()))
        .id();
    (app, e)
}

#[test]
fn a_walker_stops_on_both_feet_and_starts_again_with_its_feet_planted() {
    let (mut app, e) = seventy_year_old();
    let pelvis = shipped().cycle().joints().pelvis;
    let mut trail = Vec::new();
    let mut states = Vec::new();
    let mut stood_still = 0usize;
    let mut last_ground: Option<Vec3> = None;
    let mut restart = Steps::default();
    let report = common::run_watching_feet(&mut app, 900, |app, f| {
        if f >= 440 {
            restart.observe(f as f32 * DT, heels(app, e));
        }
        // Slowed to a stop for 4 s, then free again.
        let factor = if (200..440).contains(&f) { 0.0 } else { 1.0 };
        app.world_mut()
            .get_mut::<WalkSteering>(e)
            .unwrap()
            .speed_factor = factor;
        let w = app.world().get::<Walker>(e).unwrap();
        states.push(w.gait_state());
        let g = app.world().get::<Transform>(e).unwrap().translation;
        if w.gait_state() == GaitState::Standing {
            if let Some(l) = last_ground {
                assert!((g - l).length() < 1e-4, "frame {f}: a standing agent moved");
            }
            stood_still += 1;
            // Both feet planted, side by side: both heels on the ground (once the feet have
            // been pitched flat, over the first quarter second), close together.
            let [l, r] = heels(app, e);
            if stood_still > 20 {
                assert!(
                    l.y.max(r.y) < 0.02,
                    "frame {f}: heels at {} and {}",
                    l.y,
                    r.y
                );
            }
            let apart = Vec2::new(l.x - r.x, l.z - r.z).length();
            assert!(apart < 0.3, "frame {f}: the heels stand {apart:.2} m apart");
        }
        last_ground = Some(g);
        if f >= 10 {
            trail.push(app.world().get::<WalkerPose>(e).unwrap().world.positions[pelvis]);
        }
    });
    println!("stood {stood_still} frames; {report:?}");
    // The stop window is 4 s; slowing, the last short steps and the stop take about 2 s.
    assert!(stood_still > 90, "the agent stood {stood_still} frames");
    assert!(states.contains(&GaitState::Starting));
    assert_eq!(*states.last().unwrap(), GaitState::Walking);
    assert!(app.world().get::<Walker>(e).unwrap().speed() > 0.8);
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
    let jump = max_second_difference(&trail);
    println!("pelvis second difference {:.2} mm", jump * 1e3);
    assert!(jump <= JUMP_BOUND_M, "{:.2} mm", jump * 1e3);
    // The start's first step is a short one (the heels' touch-downs, each step from the other
    // foot's last; the first two are the feet standing side by side).
    let mut at = [None::<f32>; 2];
    let mut lengths = Vec::new();
    for &(_, foot, p) in &restart.touchdowns {
        if let Some(other) = at[1 - foot] {
            lengths.push(p.z - other);
        }
        at[foot] = Some(p.z);
    }
    println!("steps from the stand: {lengths:.3?}");
    assert!(lengths.len() >= 6, "{lengths:?}");
    let steady = lengths[lengths.len() - 3..].iter().sum::<f32>() / 3.0;
    assert!(
        lengths[1] > 0.2 * steady && lengths[1] < 0.8 * steady,
        "first step {:.3} m, steady {steady:.3} m",
        lengths[1]
    );
}

/// Twelve walkers of 25, 3 m apart, each with the frame its stop is asked for: 150, then
/// `every` frames later for each next one (different moments of the step).
fn young_walkers_stopping(every: usize) -> (App, Vec<(Entity, usize)>) {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let agents = (0..12)
        .map(|k| {
            let e = app
                .world_mut()
                .spawn((
                    AgeWalk::from_age(25.0),
                    Transform::from_xyz(3.0 * k as f32, 0.0, 0.0),
                ))
                .id();
            (e, 150 + every * k)
        })
        .collect();
    (app, agents)
}

/// Stops from full speed (a young walker, the longest steps), at twelve moments of the step:
/// the feet stay planted while the body comes to rest over both. Measured from the output
/// joints: no foot that stands still (its heel and ball move under 1 mm a frame) hangs from a
/// straight leg (hip to ankle at 0.9999 of thigh plus shank, where the IK gives up), and the
/// independent plant check's slide bound. (Before the lock lowered the body to keep both
/// planted feet in reach, 124 such frames: the leading heel of a stop lifted by up to 11 mm
/// and slid up to 0.5 mm a frame, as the capture's double support does not keep scaled legs as
/// far apart as their anchors.)
#[test]
fn a_stop_from_full_speed_keeps_both_feet_planted_and_in_reach() {
    use agewalk::motion::Side;
    let (mut app, agents) = young_walkers_stopping(5);
    let mut stood = vec![false; agents.len()];
    let mut last: Vec<Option<[Vec3; 4]>> = vec![None; agents.len()];
    let (mut hanging, mut still_frames) = (Vec::new(), 0usize);
    let report = common::run_watching_feet(&mut app, 420, |app, f| {
        for (k, &(e, stop)) in agents.iter().enumerate() {
            let pose = app.world().get::<WalkerPose>(e).unwrap();
            let p = agewalk::ecs::feet::foot_points(shipped(), pose, 1.0);
            if let Some(q) = last[k] {
                for (side, foot) in [(Side::Left, 0), (Side::Right, 2)] {
                    let moved = |i: usize| Vec2::new(p[i].x - q[i].x, p[i].z - q[i].z).length();
                    if moved(foot).max(moved(foot + 1)) >= 1e-3 {
                        continue;
                    }
                    still_frames += 1;
                    let [h, kn, a] = shipped().cycle().leg_chain(side).joints;
                    let x = &pose.world.positions;
                    let stretch = (x[a] - x[h]).length()
                        / ((x[kn] - x[h]).length() + (x[a] - x[kn]).length());
                    if stretch > 0.9999 {
                        hanging.push((k, f, side));
                    }
                }
            }
            last[k] = Some(p);
            let factor = if f >= stop { 0.0 } else { 1.0 };
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .speed_factor = factor;
            let w = app.world().get::<Walker>(e).unwrap();
            stood[k] |= w.gait_state() == GaitState::Standing;
        }
    });
    println!(
        "stops from full speed: {report:?}; {} of {still_frames} still-foot frames on a straight leg",
        hanging.len()
    );
    assert!(stood.iter().all(|&s| s), "{stood:?}");
    assert!(report.plants > 12 * 8, "{} plants", report.plants);
    assert!(still_frames > 3000, "{still_frames}");
    assert!(hanging.len() <= 12, "feet out of reach: {hanging:?}");
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
}

/// A run of frames near the floor is a plant when its point's median move along the floor is
/// under this (m a frame), as in `docs/measure_bvh_blender.py`: a closing step's ball swings
/// within 7 mm of its standing height at 14 mm a frame, which a height window alone takes for a
/// plant once the ball no longer sinks under that height.
const STILL_MEDIAN_M: f32 = 1e-3;

/// A run of frames near the floor (`points` over `run`) trimmed to the frames within 5 mm of
/// its lowest, as in `docs/measure_bvh_blender.py`: a landing ball comes down through the
/// 2 cm window over 6-8 frames, still moving, before it stands.
fn settled(points: &[Vec3], run: std::ops::Range<usize>) -> std::ops::Range<usize> {
    let low = points.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let down = |p: &Vec3| p.y - low <= 0.005;
    let first = points.iter().position(down).unwrap_or(0);
    let last = points.iter().rposition(down).unwrap_or(0);
    run.start + first..run.start + last + 1
}

/// The median of `v` (0 if empty).
fn median(v: &[f32]) -> f32 {
    let mut v = v.to_vec();
    v.sort_by(f32::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

/// The runs of `true` at least `shortest` long, as `start..end`.
fn runs(flags: &[bool], shortest: usize) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (k, &f) in flags.iter().chain([&false]).enumerate() {
        match (f, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if k - s >= shortest {
                    out.push(s..k);
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The closing step of a stop lands a leg at rest, its foot pointing down, ball first: the
/// ball stays where it came down while the heel follows. Measured as an animator's tool would,
/// from the toe joints alone (as `docs/measure_bvh_blender.py` does on the recorded BVH): a
/// ball is planted over each run of at least 10 frames within 2 cm of its lowest, and moves at
/// most 0.5 mm along the floor in any frame of it but the first 3 and last 2. Twenty-four
/// walkers of 30 to 76, each stopped at another moment of the step. (Each run is trimmed to
/// its frames within 5 mm of its lowest, and a run whose ball moves more than 1 mm a frame at
/// the median is a low swing, not a plant: both since the balls stand at their own flat height
/// and no longer sink up to 24 mm under it, which put landings and low swings outside the
/// window.) (Held by the heel from
/// touch-down, the foot was pitched about the raised heel to keep its ball on the floor, and the
/// ball slid 0.70 mm in a frame as the heel came down; in rimea7's recordings, in Blender,
/// 0.64-0.74 mm in 6 of 50 walks.)
#[test]
fn a_stop_s_closing_step_lands_on_the_ball_and_keeps_it_still() {
    use agewalk::motion::Side;
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let agents: Vec<(Entity, usize)> = (0..24)
        .map(|k| {
            let e = app
                .world_mut()
                .spawn((
                    AgeWalk::from_age(30.0 + 2.0 * k as f32),
                    Transform::from_xyz(3.0 * k as f32, 0.0, 0.0),
                ))
                .id();
            (e, 150 + 3 * k)
        })
        .collect();
    let toes = Side::BOTH.map(|s| shipped().cycle().joints().side(s).toe.unwrap());
    let mut balls = vec![[Vec::new(), Vec::new()]; agents.len()];
    for f in 0..420 {
        app.update();
        for (k, &(e, stop)) in agents.iter().enumerate() {
            let pose = app.world().get::<WalkerPose>(e).unwrap();
            for (i, &t) in toes.iter().enumerate() {
                balls[k][i].push(pose.world.positions[t]);
            }
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .speed_factor = if f >= stop { 0.0 } else { 1.0 };
        }
    }
    let (mut worst, mut planted) = (0.0f32, 0usize);
    for ball in balls.iter().flatten() {
        let lowest = ball.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        let low: Vec<bool> = ball.iter().map(|p| p.y - lowest < 0.02).collect();
        for run in runs(&low, 10) {
            let run = settled(&ball[run.clone()], run);
            if run.len() < 10 {
                continue;
            }
            let moves: Vec<f32> = (run.start + 3..run.end - 2)
                .map(|k| {
                    let d = ball[k] - ball[k - 1];
                    Vec2::new(d.x, d.z).length()
                })
                .collect();
            // A swing low over the floor is no plant: a plant's ball is still most of the time.
            if median(&moves) > STILL_MEDIAN_M {
                continue;
            }
            worst = moves.iter().copied().fold(worst, f32::max);
            planted += moves.len();
        }
    }
    println!(
        "balls planted in {planted} frames, the largest move along the floor {:.3} mm",
        worst * 1e3
    );
    assert!(planted > 24 * 2 * 100, "{planted} planted frames");
    assert!(
        worst <= SLIDE_BOUND_M,
        "a planted ball slid {:.3} mm in a frame",
        worst * 1e3
    );
}

/// A wish that flips between two directions every frame (a crowd model's direction and an
/// alternative taking turns; measured in the bottleneck, where two thirds of the pelvis's jolts
/// over 5 mm were such flips) does not shake the body: the walker goes between them, its
/// pelvis's ground point moving smoothly, measured from the output joints. (Turned at the full
/// turn rate towards each wish in turn, the body shimmied about the planted foot: 8-9 mm a frame
/// per frame.)
#[test]
fn a_wish_that_flips_every_frame_does_not_shake_the_body() {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let e = app
        .world_mut()
        .spawn((AgeWalk::from_age(25.0), Transform::default()))
        .id();
    app.world_mut()
        .get_mut::<WalkSteering>(e)
        .unwrap()
        .turn_rate = 2.0;
    let pelvis = shipped().cycle().joints().pelvis;
    let mut trail = Vec::new();
    for f in 0..480 {
        if f >= 120 {
            let flip = if f % 2 == 0 { 0.3 } else { -0.3 };
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .desired_heading = Some(flip);
        }
        app.update();
        if f >= 150 {
            let p = app.world().get::<WalkerPose>(e).unwrap().world.positions[pelvis];
            trail.push(Vec3::new(p.x, 0.0, p.z));
        }
    }
    let jolt = max_second_difference(&trail);
    let heading = app.world().get::<Walker>(e).unwrap().heading();
    println!(
        "flipping wish: pelvis second difference {:.2} mm, heading {heading:.3}",
        jolt * 1e3
    );
    assert!(heading.abs() < 0.1, "heading {heading}");
    assert!(
        jolt <= JUMP_BOUND_M,
        "pelvis second difference {:.2} mm",
        jolt * 1e3
    );
}

/// A stop asked for late in a swing lets that step land where it was going and closes the
/// feet with the next step, as people stop: measured from the output joints, the swinging heel
/// of every such stop (of twelve, from full speed, at different moments of the step) only
/// moves forwards until it lands, and lands ahead of where it was when the stop began. (Before,
/// the stop shrank the step that was landing: the foot was drawn back up to 75 mm over its
/// last frames, and the pelvis jolted 3.4 mm a frame per frame as it came down.)
#[test]
fn a_stop_asked_late_in_a_swing_lets_that_step_land_and_closes_with_the_next() {
    late_stops(false);
}

/// The same stops called off as soon as they begin: the walker starts again (its first step
/// short) while that step is still landing, and lands it as it was going (a start's short first
/// step was taken up by the swing under way).
#[test]
fn a_stop_called_off_late_in_a_swing_lands_that_step_as_it_was_going() {
    late_stops(true);
}

/// Twelve stops from full speed; `call_off`: the wish comes back once each walker is stopping.
fn late_stops(call_off: bool) {
    use agewalk::motion::Side;
    let (mut app, agents) = young_walkers_stopping(3);
    // Per agent: the swinging foot when its stop began late in a swing, its heel's furthest
    // forward position so far, how far it came back from that, its first position, and how far
    // through its swing it was.
    type LateStop = (usize, f32, f32, f32, f32);
    let mut late: Vec<Option<LateStop>> = vec![None; agents.len()];
    let mut seen_stopping = vec![false; agents.len()];
    let mut landed = vec![false; agents.len()];
    let mut last: Vec<Option<[Vec3; 2]>> = vec![None; agents.len()];
    let mut trail: Vec<Vec<Vec3>> = vec![Vec::new(); agents.len()];
    let pelvis = shipped().cycle().joints().pelvis;
    common::run_watching_feet(&mut app, 400, |app, f| {
        for (k, &(e, stop)) in agents.iter().enumerate() {
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .speed_factor = if f >= stop && !(call_off && seen_stopping[k]) {
                0.0
            } else {
                1.0
            };
            let w = app.world().get::<Walker>(e).unwrap();
            let h = heels(app, e);
            if !seen_stopping[k] && w.gait_state() == GaitState::Stopping {
                seen_stopping[k] = true;
                let cycle = shipped().cycle();
                for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
                    if let Some(p) = cycle
                        .swing_progress(side, w.cycle_phase())
                        .filter(|&p| p > 0.55)
                    {
                        late[k] = Some((i, h[i].z, 0.0, h[i].z, p));
                    }
                }
            }
            if let (Some((i, furthest, back, ..)), Some(q)) = (late[k].as_mut(), last[k])
                && !landed[k]
            {
                let p = h[*i];
                *furthest = furthest.max(p.z);
                *back = back.max(*furthest - p.z);
                // Landed: the heel stands still.
                landed[k] = Vec2::new(p.x - q[*i].x, p.z - q[*i].z).length() < 1e-4;
            }
            last[k] = Some(h);
            if seen_stopping[k] {
                trail[k].push(app.world().get::<WalkerPose>(e).unwrap().world.positions[pelvis]);
            }
        }
    });
    let checked: Vec<(usize, f32, f32, f32)> = late
        .iter()
        .enumerate()
        .filter_map(|(k, l)| {
            l.map(|(_, furthest, back, from, progress)| (k, back, furthest - from, progress))
        })
        .collect();
    println!("late stops (agent, drawn back m, forward m, swing progress): {checked:?}");
    assert!(
        checked.len() >= 3,
        "only {} stops late in a swing",
        checked.len()
    );
    for &(k, back, forward, progress) in &checked {
        assert!(
            back < 0.002,
            "agent {k}: the landing foot was drawn back {back:.4} m"
        );
        // A stop that began in the swing's last tenth has only millimetres of it left.
        let least = if progress < 0.9 { 0.01 } else { 0.0 };
        assert!(
            forward > least,
            "agent {k}: the step landed only {forward:.4} m on ({progress:.2} through its swing)"
        );
    }
    let jump = trail
        .iter()
        .map(|t| max_second_difference(t))
        .fold(0.0f32, f32::max);
    println!(
        "pelvis second difference from the stop on {:.2} mm",
        jump * 1e3
    );
    // Called off, the walker starts again at once, and where its stride grows fastest to the
    // end of a swing the growth stops as the foot lands: 2.55 mm with the start at 0.2 m/s
    // (agent 7, its stride growing 0.013 a frame to the landing), 2.13 at 0.25 m/s, where the
    // restart fell at another moment of the step. The steady walk peaks at 2.1 mm; a visible
    // pop makes 5 mm.
    let bound = if call_off { 3.0e-3 } else { JUMP_BOUND_M };
    assert!(jump <= bound, "{:.2} mm", jump * 1e3);
}

/// The facing (radians about +Y, 0 along +Z) of a walker's feet in its output joints: the mean
/// direction from each heel point to its ball (the feet's toe-out cancels).
fn feet_facing(app: &App, e: Entity) -> f32 {
    let pose = app.world().get::<WalkerPose>(e).unwrap();
    let p = agewalk::ecs::feet::foot_points(shipped(), pose, 1.0);
    let d = (p[1] - p[0]).normalize() + (p[3] - p[2]).normalize();
    d.x.atan2(d.z)
}

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// Walks 2 s, then is slowed to a stop; once it stands, `after_standing(app, e, frames
/// standing so far, frame)` steers it. Returns the plant check's report, the states seen and
/// the pelvis trail.
fn stand_then(
    frames: usize,
    mut after_standing: impl FnMut(&mut App, Entity, usize),
) -> (
    agewalk::gait::PlantReport,
    Vec<GaitState>,
    Vec<Vec3>,
    App,
    Entity,
) {
    let (mut app, e) = seventy_year_old();
    let pelvis = shipped().cycle().joints().pelvis;
    let (mut states, mut trail) = (Vec::new(), Vec::new());
    let mut since: Option<usize> = None;
    let report = common::run_watching_feet(&mut app, frames, |app, f| {
        let w = app.world().get::<Walker>(e).unwrap();
        states.push(w.gait_state());
        if since.is_none() && w.gait_state() == GaitState::Standing {
            since = Some(f);
        }
        if f >= 10 {
            trail.push(app.world().get::<WalkerPose>(e).unwrap().world.positions[pelvis]);
        }
        if f == 200 {
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .speed_factor = 0.0;
        }
        if let Some(s) = since {
            after_standing(app, e, f - s);
        }
    });
    (report, states, trail, app, e)
}

/// A standing walker asked to face another way (and not to walk) turns on the spot by stepping:
/// measured from its output joints, its feet end up facing the new way, its ground point stays
/// within a step of where it stood, both feet step, and its planted feet hold (the independent
/// check; before the lock carried a foot's pitch onto the floor across its heel-to-ball switch,
/// 0.8 mm a frame at each step of a turn on the spot), and its body moves smoothly, in height
/// too. Without the step turn it stands on, facing the old way.
#[test]
fn a_standing_walker_turns_on_the_spot_by_stepping() {
    let want = 2.5f32;
    let mut at_stand: Option<(Vec3, f32)> = None;
    let mut steps = Steps::default();
    // The largest fall of a foot point (heels and balls) in one frame onto the floor (ending
    // within 6 mm of it), from the output joints.
    let (mut feet_before, mut landing_drop) = (None::<[Vec3; 4]>, 0.0f32);
    // How far its heels and balls go under their flat heights while it turns (legs at rest:
    // before their ankles rested flat, the feet pointed down and landed ball first, the ball
    // up to 24 mm under its floor).
    let mut depth = agewalk::ecs::feet::FloorDepth::default();
    let (report, states, trail, app, e) = stand_then(900, |app, e, standing| {
        let pose = app.world().get::<WalkerPose>(e).unwrap();
        let points = agewalk::ecs::feet::foot_points(shipped(), pose, 1.0);
        if standing >= 30 {
            depth.observe(shipped(), &points, pose.ground().unwrap_or(0.0), 1.0);
        }
        if let (Some(before), true) = (feet_before, standing >= 30) {
            for (b, p) in before.iter().zip(&points) {
                if p.y < 0.006 {
                    landing_drop = landing_drop.max(b.y - p.y);
                }
            }
        }
        feet_before = Some(points);
        if standing == 30 {
            let g = app.world().get::<Transform>(e).unwrap().translation;
            at_stand = Some((g, feet_facing(app, e)));
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .desired_heading = Some(want);
        }
        if standing >= 30 {
            steps.observe(standing as f32 * DT, heels(app, e));
        }
    });
    let (stood_at, facing_before) = at_stand.expect("the walker stood");
    let moved = Vec2::new(
        app.world().get::<Transform>(e).unwrap().translation.x - stood_at.x,
        app.world().get::<Transform>(e).unwrap().translation.z - stood_at.z,
    )
    .length();
    let facing = feet_facing(&app, e);
    let feet: Vec<usize> = steps.touchdowns.iter().map(|t| t.1).collect();
    println!(
        "turn on the spot: feet facing {facing_before:.3} -> {facing:.3} rad (asked {want}); moved {moved:.3} m; touch-downs {feet:?}; {report:?}"
    );
    assert!(
        wrap(facing_before).abs() < 0.2,
        "it stood facing {facing_before}"
    );
    assert!(
        wrap(facing - want).abs() < 0.2,
        "its feet face {facing:.3} rad, not {want}"
    );
    assert!(states.contains(&GaitState::Turning));
    assert_eq!(*states.last().unwrap(), GaitState::Standing);
    assert!(moved < 0.25, "it moved {moved:.3} m turning on the spot");
    assert!(
        feet.contains(&0) && feet.contains(&1) && feet.len() >= 3,
        "steps: {feet:?}"
    );
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
    let jump = max_second_difference(&trail);
    let flat: Vec<Vec3> = trail.iter().map(|p| Vec3::new(p.x, 0.0, p.z)).collect();
    let across = max_second_difference(&flat);
    println!(
        "pelvis second difference {:.2} mm over the ground, {:.2} mm in all",
        across * 1e3,
        jump * 1e3
    );
    // Over the ground and in height: each step on the spot lands a leg at rest, its foot
    // pointing down, and the body comes down for it over the end of the swing (7.4 mm a frame
    // per frame in the touch-down frame before, 3.9 mm with the lowering eased but not begun
    // before touch-down).
    assert!(
        jump <= JUMP_BOUND_M,
        "pelvis second difference {:.2} mm",
        jump * 1e3
    );
    // Each step on the spot lands a leg at rest, its foot pointing down; the swing held it by
    // its toe tip, the stance by its heel, and the foot came down 40 mm in the touch-down frame
    // (39.9 mm in the bottleneck); now the landing point comes to its stance height over the
    // swing's last tenth.
    println!(
        "largest landing drop in a frame: {:.1} mm",
        landing_drop * 1e3
    );
    println!(
        "turning: deepest heel or ball under its flat height {:.1} mm, over 5 mm in {:.2} % of point-frames",
        depth.deepest_m * 1e3,
        depth.under_5mm_share() * 100.0
    );
    assert!(depth.point_frames > 1000);
    assert!(
        depth.deepest_m < 0.005,
        "a foot point {:.1} mm under its flat height",
        depth.deepest_m * 1e3
    );
    assert!(
        landing_drop < 0.02,
        "a foot came down {:.1} mm in one frame onto the floor",
        landing_drop * 1e3
    );
}

/// A standing walker asked to face behind itself, by wishes either side of straight behind by
/// turns (a crowd's model does that, its direction and its alternatives taking turns), turns
/// one way round: turning on the spot it keeps the way it began to turn rather than the way the
/// shorter arc points this frame. Measured from the feet's facing in the output joints. (Turning
/// the shorter way, it turned back and forth in place: in the counterflow an agent stood so,
/// facing a wall, in an empty corridor for 40 s.)
#[test]
fn a_walker_turning_round_on_the_spot_keeps_its_way_while_the_wish_swings_behind_it() {
    let (mut last, mut turned, mut began) = (None::<f32>, 0.0f32, false);
    let (report, states, ..) = stand_then(900, |app, e, standing| {
        if standing < 30 {
            return;
        }
        began = true;
        let facing = feet_facing(app, e);
        if let Some(l) = last {
            turned += wrap(facing - l);
        }
        last = Some(facing);
        // Straight behind where it faces now, 0.5 rad to one side or the other, swapped every
        // quarter of a second.
        let side = if (standing / 15) % 2 == 0 { 0.5 } else { -0.5 };
        let heading = app.world().get::<Walker>(e).unwrap().heading();
        app.world_mut()
            .get_mut::<WalkSteering>(e)
            .unwrap()
            .desired_heading = Some(heading + std::f32::consts::PI + side);
    });
    println!("turning round: the feet turned {turned:.3} rad in all; {report:?}");
    assert!(began, "the walker stood");
    assert!(states.contains(&GaitState::Turning));
    assert!(
        turned.abs() > std::f32::consts::PI,
        "the feet turned {turned:.3} rad in all: back and forth, not round"
    );
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
}

/// A turn on the spot called off in mid-step (the wanted heading back to where the walker
/// faces, as a crowd's model may swing it) comes to a stand on both feet: the cadence comes to
/// rest only once both are down. Measured from the output joints: whenever it has stood a
/// third of a second, both heels are on the floor. (When a stop let the cadence fall in single
/// support whenever it had not reached full cadence, it stood on one foot, the other 7 cm in
/// the air.)
#[test]
fn a_turn_on_the_spot_called_off_in_mid_step_stands_on_both_feet() {
    let (mut standing_run, mut checked, mut worst) = (0usize, 0usize, 0.0f32);
    let (report, states, _, _, _) = stand_then(2400, |app, e, standing| {
        // From a stand, every 3 s: ask to face 1.2 rad away, then 0.75 s later to face where
        // it faces now (mid-step by then).
        let k = standing % 180;
        let heading = app.world().get::<Walker>(e).unwrap().heading();
        if standing >= 30 && (k == 0 || k == 45) {
            app.world_mut()
                .get_mut::<WalkSteering>(e)
                .unwrap()
                .desired_heading = Some(if k == 0 { heading + 1.2 } else { heading });
        }
        let w = app.world().get::<Walker>(e).unwrap();
        standing_run = if w.gait_state() == GaitState::Standing {
            standing_run + 1
        } else {
            0
        };
        if standing_run > 20 {
            let [l, r] = heels(app, e);
            worst = worst.max(l.y.max(r.y));
            checked += 1;
        }
    });
    let turns = states
        .windows(2)
        .filter(|w| w[0] != GaitState::Turning && w[1] == GaitState::Turning)
        .count();
    println!(
        "{turns} turns begun; {checked} standing frames checked, highest heel {:.1} mm; {report:?}",
        worst * 1e3
    );
    assert!(turns >= 8, "{turns} turns on the spot begun");
    assert!(checked > 200, "{checked} standing frames");
    assert!(worst < 0.02, "a heel {:.1} mm up standing", worst * 1e3);
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "a planted foot slid {:.3} mm",
        report.worst_slide_m * 1e3
    );
}

/// A wish that swings from one side to the other and back (±1 rad every half second, as the
/// speed model's wish does passing someone; turn rate 2 rad/s as in the crowd) turns the
/// heading back at a bounded angular acceleration: the ground point (the agent's transform,
/// what a trajectory records) changes its frame's step by at most 8.5 mm (6.1–7.9 mm for these
/// six walkers; the walk's own sway makes about 2 mm), while the heading follows the wish (a
/// range of over 0.8 rad). Before the heading's acceleration was bounded and its turn braked
/// before each foot's turn ends, the 2 rad/s turn reversed or stopped in one frame and the
/// body swung about the planted foot at once: 12.7–18.7 mm.
#[test]
fn a_wish_swinging_side_to_side_turns_the_heading_back_at_a_bounded_acceleration() {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), DT as f64);
    let agents: Vec<Entity> = (0..6)
        .map(|k| {
            app.world_mut()
                .spawn((
                    AgeWalk::from_age(25.0 + 10.0 * k as f32),
                    Transform::from_xyz(4.0 * k as f32, 0.0, 0.0),
                    WalkSteering {
                        turn_rate: 2.0,
                        ..default()
                    },
                ))
                .id()
        })
        .collect();
    let mut trails = vec![Vec::new(); agents.len()];
    let (mut lowest, mut highest) = (vec![0.0f32; agents.len()], vec![0.0f32; agents.len()]);
    for f in 0..600 {
        for (k, &e) in agents.iter().enumerate() {
            if f >= 120 {
                // Each agent at its own moment of the step.
                let side = if ((f + 5 * k) / 30) % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                app.world_mut()
                    .get_mut::<WalkSteering>(e)
                    .unwrap()
                    .desired_heading = Some(side);
            }
        }
        app.update();
        for (k, &e) in agents.iter().enumerate() {
            if f >= 150 {
                let t = app.world().get::<Transform>(e).unwrap().translation;
                trails[k].push(Vec3::new(t.x, 0.0, t.z));
                let h = app.world().get::<Walker>(e).unwrap().heading();
                lowest[k] = lowest[k].min(h);
                highest[k] = highest[k].max(h);
            }
        }
    }
    let jolts: Vec<f32> = trails.iter().map(|t| max_second_difference(t)).collect();
    println!(
        "swinging wish: ground-point second differences (mm) {:.2?}, headings {lowest:.2?} to {highest:.2?}",
        jolts.iter().map(|j| j * 1e3).collect::<Vec<_>>()
    );
    for k in 0..agents.len() {
        assert!(
            highest[k] - lowest[k] > 0.8,
            "agent {k}: heading only {:.2} to {:.2}",
            lowest[k],
            highest[k]
        );
        assert!(
            jolts[k] <= 0.0085,
            "agent {k}: the ground point jolted {:.2} mm a frame per frame",
            jolts[k] * 1e3
        );
    }
}

/// A stop that turns into a turn on the spot late in a swing shrinks the landing step no
/// faster than the swing lands it, the rest over the next step: twelve young walkers asked to
/// stop and face 2.5 rad away at different moments of the step, measured from their ground
/// points (the root's translation). Before, the turn on the spot shrank the landing
/// step over its last frames (the legs' factor 0.41 -> 0.16 in eight frames in the
/// counterflow), the body carried on and stopped at touch-down: a second difference of the
/// ground point of 12-19 mm a frame per frame in four of these seven (4.2-5.7 mm now).
#[test]
fn a_stop_turning_into_a_turn_on_the_spot_late_in_a_swing_lands_that_step_smoothly() {
    use agewalk::motion::Side;
    let (mut app, agents) = young_walkers_stopping(2);
    for &(e, _) in &agents {
        app.world_mut()
            .get_mut::<WalkSteering>(e)
            .unwrap()
            .turn_rate = 2.0;
    }
    let mut trails = vec![Vec::new(); agents.len()];
    let mut last_state = vec![GaitState::Walking; agents.len()];
    // Agents whose turn on the spot began from a stop late in a swing.
    let mut late = vec![false; agents.len()];
    let cycle = shipped().cycle();
    let report = common::run_watching_feet(&mut app, 500, |app, f| {
        for (k, &(e, stop)) in agents.iter().enumerate() {
            if f == stop {
                let heading = app.world().get::<Walker>(e).unwrap().heading();
                let mut steer = app.world_mut().get_mut::<WalkSteering>(e).unwrap();
                steer.speed_factor = 0.0;
                steer.desired_heading = Some(heading + 2.5);
            }
            let w = app.world().get::<Walker>(e).unwrap();
            let state = w.gait_state();
            if state == GaitState::Turning && last_state[k] == GaitState::Stopping {
                late[k] |= Side::BOTH.into_iter().any(|side| {
                    cycle
                        .swing_progress(side, w.cycle_phase())
                        .is_some_and(|p| p > 0.5)
                });
            }
            last_state[k] = state;
            if f >= stop {
                let t = app.world().get::<Transform>(e).unwrap().translation;
                trails[k].push(Vec3::new(t.x, 0.0, t.z));
            }
        }
    });
    let jolts: Vec<f32> = trails.iter().map(|t| max_second_difference(t)).collect();
    println!(
        "stop into a turn: late in a swing {late:?}, ground-point second differences (mm) {:.2?}",
        jolts.iter().map(|j| j * 1e3).collect::<Vec<_>>()
    );
    assert!(
        late.iter().filter(|l| **l).count() >= 3,
        "only {} turns from a stop late in a swing",
        late.iter().filter(|l| **l).count()
    );
    // (The others, 4.9-7.9 mm, jolt where the heading's turn while walking is braked at the
    // end of the foot's turn, the body slowing: not this case, and the same before.)
    for (k, j) in jolts.iter().enumerate().filter(|(k, _)| late[*k]) {
        assert!(
            *j <= 0.0065,
            "agent {k}: the ground point jolted {:.2} mm a frame per frame",
            j * 1e3
        );
    }
    assert!(
        report.worst_slide_m <= SLIDE_BOUND_M,
        "slide {:.3} mm",
        report.worst_slide_m * 1e3
    );
}
