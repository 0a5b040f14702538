//! The update-rate level of detail ([`AnimateEvery`]): agents computed every 2nd or 4th frame
//! and shown interpolated between. Judged from the output joints each frame (the independent
//! plant check, the pelvis's path), against the same crowd computed every frame.

mod common;

use agewalk::ecs::{AnimateEvery, WalkSteering, Walker, WalkerPose};
use bevy::prelude::*;
use common::{SLIDE_BOUND_M, max_second_difference, run_watching_feet, shipped};

const DT: f64 = 1.0 / 60.0;

/// The largest per-frame slide the plant check may read at rates below every other frame
/// (m): a landing's last frames, sampled every 3 or 4 frames (see the first test).
const LANDING_BLUR_BOUND_M: f32 = 8e-3;

fn crowd(n: usize, threads: Option<usize>) -> (App, Vec<Entity>) {
    let mut app = agewalk::ecs::headless_app_with_threads(shipped().clone(), DT, threads);
    app.finish();
    app.cleanup();
    let agents = agewalk::ecs::spawn_age_grid(app.world_mut(), n);
    (app, agents)
}

fn set_every(app: &mut App, agents: &[Entity], every: impl Fn(usize) -> u8) {
    for (i, &e) in agents.iter().enumerate() {
        *app.world_mut().get_mut::<AnimateEvery>(e).unwrap() = AnimateEvery(every(i));
    }
}

/// Every 90 frames each agent is asked to face a new way (turns of up to about 100 degrees).
fn steer(app: &mut App, agents: &[Entity], frame: usize) {
    if !frame.is_multiple_of(90) {
        return;
    }
    for (i, &e) in agents.iter().enumerate() {
        let k = (frame / 90 + i) as f32;
        let heading = (k * 1.7).sin() * 1.8;
        app.world_mut()
            .get_mut::<WalkSteering>(e)
            .unwrap()
            .desired_heading = Some(heading);
    }
}

fn pelvis(app: &App, e: Entity) -> Vec3 {
    let p = app.world().get::<WalkerPose>(e).unwrap();
    p.world.positions[shipped().cycle().joints().pelvis]
}

/// What a run of a 40-agent crowd at `every` shows: the plant report, the pelvis paths, the
/// headings at the end and the share of agent-frames computed.
struct Run {
    feet: agewalk::gait::PlantReport,
    trails: Vec<Vec<Vec3>>,
    headings: Vec<f32>,
    computed: f32,
}

/// `frames` frames of a 40-agent crowd at `every`, steered to a new way every 90 frames for
/// the first `turning` frames.
fn run_at(every: u8, frames: usize, turning: usize) -> Run {
    let (mut app, agents) = crowd(40, None);
    set_every(&mut app, &agents, |_| every);
    let mut trails = vec![Vec::new(); agents.len()];
    let mut computed = 0usize;
    let feet = run_watching_feet(&mut app, frames, |app, f| {
        if f + 1 < turning {
            steer(app, &agents, f + 1);
        }
        for (trail, &e) in trails.iter_mut().zip(&agents) {
            trail.push(pelvis(app, e));
            computed += usize::from(app.world().get::<Walker>(e).unwrap().computed_this_frame());
        }
    });
    let headings = agents
        .iter()
        .map(|&e| app.world().get::<Walker>(e).unwrap().heading())
        .collect();
    Run {
        feet,
        trails,
        headings,
        computed: computed as f32 / (frames * agents.len()) as f32,
    }
}

/// The pelvis paths of a 40-agent crowd walking straight on for `frames` frames at `every`.
fn straight_at(every: u8, frames: usize) -> Vec<Vec<Vec3>> {
    let (mut app, agents) = crowd(40, None);
    set_every(&mut app, &agents, |_| every);
    let mut trails = vec![Vec::new(); agents.len()];
    for _ in 0..frames {
        app.update();
        for (trail, &e) in trails.iter_mut().zip(&agents) {
            trail.push(pelvis(&app, e));
        }
    }
    trails
}

#[test]
fn far_agents_are_shown_on_time() {
    let frames = 300;
    let full = straight_at(1, frames);
    for every in [2u8, 4] {
        let run = straight_at(every, frames);
        let mut worst = 0.0f32;
        let mut mean = 0.0f32;
        let (mut early, mut late) = (0.0f32, 0.0f32);
        let (mut early_lagged, mut late_lagged) = (0.0f32, 0.0f32);
        let lag = usize::from(every);
        for (t, f) in run.iter().zip(&full) {
            for k in 0..frames {
                let off = (t[k] - f[k]).length();
                worst = worst.max(off);
                mean += off / (frames * run.len()) as f32;
            }
            // The first second after the start, and the last; against the same frame and
            // against the full rate's `every` frames before (shown late by one interval).
            let n = (60 * run.len()) as f32;
            for k in 60..120 {
                early += (t[k] - f[k]).length() / n;
                early_lagged += (t[k] - f[k - lag]).length() / n;
            }
            for k in frames - 60..frames {
                late += (t[k] - f[k]).length() / n;
                late_lagged += (t[k] - f[k - lag]).length() / n;
            }
        }
        println!(
            "every {every}: the pelvis {:.1} mm from the full rate's in the same frame at \
             worst, {:.2} mm on average; in the second 1-2 s {:.2} mm ({:.2} mm from the \
             full rate's {lag} frames before), in the last second {:.2} mm ({:.2} mm)",
            worst * 1000.0,
            mean * 1000.0,
            early * 1000.0,
            early_lagged * 1000.0,
            late * 1000.0,
            late_lagged * 1000.0
        );
        // Shown late by one interval it would be 22 mm behind for each frame of lag, at
        // 1.3 m/s; it is on time within millimetres. What it is off grows slowly, as a landing
        // foot is anchored where the coarser samples find it (the walk over 3 s within 1 % of
        // the full rate's, see the test below).
        assert!(
            early < 0.2 * early_lagged,
            "every {every}: {early} m from the full rate's pelvis, {early_lagged} m from its \
             pelvis one interval before"
        );
        assert!(
            worst < 0.05,
            "every {every}: {worst} m from the full rate's pelvis"
        );
    }
}

#[test]
fn far_agents_computed_every_few_frames_keep_their_feet_and_their_walk() {
    let (frames, turning) = (600, 300);
    let full = run_at(1, frames, turning);
    assert_eq!(full.computed, 1.0);
    let full_jump = full
        .trails
        .iter()
        .map(|f| max_second_difference(&f[60..]))
        .fold(0.0, f32::max);
    for every in [2u8, 4] {
        let run = run_at(every, frames, turning);
        let report = run.feet;
        println!(
            "every {every}: {report:?}, computed {:.3} of agent-frames",
            run.computed
        );
        // Spread over the frames: about 1/every of the agents each frame.
        let want = 1.0 / f32::from(every);
        assert!(
            (run.computed - want).abs() < 0.02,
            "every {every}: {} of agent-frames computed",
            run.computed
        );
        assert!(
            report.plants >= full.feet.plants * 9 / 10,
            "{report:?} vs {:?}",
            full.feet
        );
        // A foot planted in two computed poses stands exactly still between them; a landing
        // is sampled every `every` frames, so its last approach (easing in at the full rate)
        // is shown at the interval's mean speed: at 4, a heel comes down its last 15 mm at
        // 15 mm a frame, and the plant check, which cannot tell touch-down from sliding,
        // reads a few millimetres in the landing frame.
        let bound = if every <= 2 {
            SLIDE_BOUND_M
        } else {
            LANDING_BLUR_BOUND_M
        };
        assert!(
            report.worst_slide_m <= bound,
            "every {every}: a planted foot slid {:.3} mm in a frame",
            report.worst_slide_m * 1000.0
        );
        assert!(
            report.mean_slide_m <= 0.1e-3,
            "every {every}: planted feet slid {:.4} mm a frame on average",
            report.mean_slide_m * 1000.0
        );
        // The same walk: how far each agent went in the last 3 s (straight on, the turns
        // over; its pelvis, not its path, which sways), shown on time, and where it faces.
        let (mut worst_ratio, mut mean_ratio, mut worst_heading) = (0.0f32, 0.0f32, 0.0f32);
        let from = frames - 180;
        for i in 0..run.trails.len() {
            let (t, f) = (&run.trails[i], &full.trails[i]);
            let ratio = (t[frames - 1] - t[from]).length() / (f[frames - 1] - f[from]).length();
            worst_ratio = worst_ratio.max((ratio - 1.0).abs());
            mean_ratio += ratio / run.trails.len() as f32;
            worst_heading = worst_heading.max((run.headings[i] - full.headings[i]).abs());
        }
        let gap = travel_gap(&run.trails, &full.trails, 60);
        // No pop between frames: the frames between are straight steps from one computed pose
        // to the next (the path's kinks add up `every` frames' change of velocity), and no
        // frame is shown twice or skipped (that would be a frame's travel off, about 20 mm).
        let jump = run
            .trails
            .iter()
            .map(|t| max_second_difference(&t[60..]))
            .fold(0.0, f32::max);
        println!(
            "every {every}: the last 3 s walked {mean_ratio:.4} of the full rate's on average, \
             {worst_ratio:.4} off at worst; headings {worst_heading:.5} rad off; worst second difference of the pelvis {:.2} mm \
             (every frame: {:.2} mm)",
            jump * 1000.0,
            full_jump * 1000.0
        );
        assert!(
            worst_ratio < 0.02,
            "every {every}: walked {worst_ratio} off"
        );
        assert!(
            (mean_ratio - 1.0).abs() < 0.005,
            "every {every}: walked {mean_ratio} of the full rate's"
        );
        assert!(
            worst_heading < 0.01,
            "every {every}: {worst_heading} rad off"
        );
        assert!(
            jump < f32::from(every) * full_jump.max(1e-3),
            "every {every}: a pop of {jump} m"
        );
        println!(
            "every {every}: a frame's travel within {:.2} mm of the full rate's",
            gap * 1000.0
        );
        assert!(
            gap < 8e-3,
            "every {every}: a frame's travel {gap} m off the full rate's"
        );
    }
}

/// The largest difference, frame by frame, between the pelvis's speeds (its travel in a frame)
/// on two paths of the same agents from frame `from` (m a frame): a frame shown twice, or a
/// catch-up, shows as the travel of a frame.
fn travel_gap(a: &[Vec<Vec3>], b: &[Vec<Vec3>], from: usize) -> f32 {
    let mut worst = 0.0f32;
    for (a, b) in a.iter().zip(b) {
        for k in from.max(1)..a.len().min(b.len()) {
            let (va, vb) = ((a[k] - a[k - 1]).length(), (b[k] - b[k - 1]).length());
            worst = worst.max((va - vb).abs());
        }
    }
    worst
}

#[test]
fn the_rate_changes_while_walking_without_a_jump() {
    let frames = 480;
    let run = |change: bool| {
        let (mut app, agents) = crowd(30, None);
        let mut trails = vec![Vec::new(); agents.len()];
        let report = run_watching_feet(&mut app, frames, |app, f| {
            steer(app, &agents, f + 1);
            match f + 1 {
                100 if change => set_every(app, &agents, |_| 4),
                200 if change => set_every(app, &agents, |i| 2 + (i % 2) as u8),
                300 if change => set_every(app, &agents, |_| 1),
                _ => {}
            }
            for (trail, &e) in trails.iter_mut().zip(&agents) {
                trail.push(pelvis(app, e));
            }
        });
        // Back at every frame, nothing is kept.
        for &e in &agents {
            assert!(app.world().get::<Walker>(e).unwrap().computed_this_frame());
        }
        (report, trails)
    };
    let (report, trails) = run(true);
    let (_, full) = run(false);
    println!("rates changing: {report:?}");
    assert!(report.worst_slide_m <= LANDING_BLUR_BOUND_M, "{report:?}");
    assert!(report.mean_slide_m <= 0.1e-3, "{report:?}");
    let second = |t: &[Vec<Vec3>]| {
        t.iter()
            .map(|t| max_second_difference(&t[30..]))
            .fold(0.0, f32::max)
    };
    let (jump, full_jump) = (second(&trails), second(&full));
    let gap = travel_gap(&trails, &full, 30);
    println!(
        "worst second difference of the pelvis {:.2} mm (every frame: {:.2} mm); its travel in \
         a frame within {:.2} mm of the full rate's",
        jump * 1000.0,
        full_jump * 1000.0,
        gap * 1000.0
    );
    // Shown in straight steps between poses computed every 4th frame, the path's kinks add up
    // four frames' change of velocity; a frame shown twice or skipped would differ from the
    // full rate's travel by a frame's (about 20 mm).
    assert!(
        jump < 4.0 * full_jump.max(1e-3),
        "a pop of {jump} m as the rate changed"
    );
    assert!(gap < 8e-3, "a frame's travel {gap} m off the full rate's");
}

#[test]
fn a_teleport_between_computed_frames_moves_the_agent_where_it_was_put() {
    let (mut app, agents) = crowd(8, None);
    set_every(&mut app, &agents, |_| 4);
    for _ in 0..121 {
        app.update();
    }
    let between = agents
        .iter()
        .copied()
        .find(|&e| !app.world().get::<Walker>(e).unwrap().computed_this_frame())
        .expect("an agent shown between computed frames");
    let before = app
        .world()
        .get::<WalkerPose>(between)
        .unwrap()
        .world
        .clone();
    let at = app.world().get::<Transform>(between).unwrap().translation;
    let shift = Vec3::new(5.0, 0.0, -3.0);
    app.world_mut()
        .get_mut::<Transform>(between)
        .unwrap()
        .translation = at + shift;
    app.update();
    let w = app.world().get::<Walker>(between).unwrap();
    assert!(
        w.computed_this_frame(),
        "a teleport computes the agent at once"
    );
    let now = app.world().get::<Transform>(between).unwrap().translation;
    // Where it was put, give or take one interval's walk (4 frames).
    let off = (now - (at + shift)).length();
    assert!(off < 0.1, "the agent is {off} m from where it was put");
    // The feet went with it: the foot on the ground is where it stood, moved by the shift.
    let after = &app.world().get::<WalkerPose>(between).unwrap().world;
    let joints = shipped().cycle().joints();
    let stood = [joints.left.ankle, joints.right.ankle]
        .into_iter()
        .map(|j| (after.positions[j] - before.positions[j] - shift).length())
        .fold(f32::INFINITY, f32::min);
    assert!(
        stood < 0.01,
        "neither foot stayed where it stood: {stood} m"
    );
}

#[test]
fn lower_rates_are_deterministic_over_threads_and_crowd_sizes() {
    let run = |threads: usize, n: usize| {
        let (mut app, agents) = crowd(n, Some(threads));
        set_every(&mut app, &agents, |i| 1 + (i % 4) as u8);
        for f in 0..150 {
            steer(&mut app, &agents, f);
            app.update();
        }
        agents
            .iter()
            .map(|&e| app.world().get::<WalkerPose>(e).unwrap().world.clone())
            .collect::<Vec<_>>()
    };
    let one = run(1, 37);
    let two = run(2, 37);
    assert_eq!(one, two, "1 and 2 threads differ");
    // A crowd of another size: the first 37 agents are the same agents, the same bits.
    let more = run(2, 42);
    assert_eq!(one[..], more[..37]);
    assert!(one.iter().all(|p| p.is_finite()));
}

#[test]
fn out_of_range_rates_are_clamped() {
    assert_eq!(AnimateEvery(0).effective(), 1);
    assert_eq!(AnimateEvery(3).effective(), 3);
    assert_eq!(
        AnimateEvery(200).effective(),
        agewalk::ecs::MAX_ANIMATE_EVERY
    );
}

/// The largest difference of a bone's length in the shown joints from the skeleton's (m) over
/// `frames` frames of 40 agents at `every`, `dt` apart, turning; and the share of agent-frames
/// computed.
fn bones_at(dt: f64, every: u8, frames: usize) -> (f32, f32) {
    let mut app = agewalk::ecs::headless_app_with_threads(shipped().clone(), dt, None);
    app.finish();
    app.cleanup();
    let agents = agewalk::ecs::spawn_age_grid(app.world_mut(), 40);
    set_every(&mut app, &agents, |_| every);
    let skel = shipped().cycle().skeleton();
    let (mut worst, mut computed) = (0.0f32, 0usize);
    for f in 0..frames {
        steer(&mut app, &agents, f + 1);
        app.update();
        for &e in &agents {
            let p = &app.world().get::<WalkerPose>(e).unwrap().world;
            for j in 0..skel.len() {
                if let Some(parent) = skel.parent(j) {
                    let got = (p.positions[j] - p.positions[parent]).length();
                    worst = worst.max((got - skel.joint(j).offset.length()).abs());
                }
            }
            computed += usize::from(app.world().get::<Walker>(e).unwrap().computed_this_frame());
        }
    }
    (worst, computed as f32 / (frames * agents.len()) as f32)
}

#[test]
fn slow_frames_lower_the_rate_so_that_no_step_is_longer_than_at_every_frame() {
    // At 15 frames a second a frame is already the longest step (`max_step_s`): every frame is
    // computed. (Walked in one step of 4 such frames, 0.27 s, the bodies came apart: bones
    // 3.9 m off their length.)
    let (full, _) = bones_at(1.0 / 15.0, 1, 300);
    let (slow, share) = bones_at(1.0 / 15.0, 4, 300);
    println!(
        "15 fps: bones off by {full} m at every frame, {slow} m asked for every 4th ({share} computed)"
    );
    assert_eq!(share, 1.0);
    assert!(slow <= full + 1e-3, "bones {slow} m off their length");
    // At 30, every 2nd frame at most.
    let (half, share) = bones_at(1.0 / 30.0, 4, 300);
    println!("30 fps: bones off by {half} m asked for every 4th ({share} computed)");
    assert!(
        (share - 0.5).abs() < 0.02,
        "{share} of agent-frames computed"
    );
    assert!(half <= full + 1e-3, "bones {half} m off their length");
}

#[test]
fn the_distance_rule_picks_rates_by_band_with_a_margin() {
    use agewalk::ecs::RateDistances;
    let demo = RateDistances::DEMO;
    let at = |d: f32, now: u8| demo.rate_at(d, AnimateEvery(now)).0;
    // Well inside a band: its rate, whatever the agent had.
    for now in [1, 2, 4] {
        assert_eq!(at(5.0, now), 1);
        assert_eq!(at(30.0, now), 2);
        assert_eq!(at(100.0, now), 4);
    }
    // Within 10 % of an edge (20 m, 40 m): the rate stays as it is, either way.
    for d in [18.5, 20.0, 21.5] {
        assert_eq!(at(d, 1), 1, "{d}");
        assert_eq!(at(d, 2), 2, "{d}");
    }
    for d in [36.5, 40.0, 43.5] {
        assert_eq!(at(d, 2), 2, "{d}");
        assert_eq!(at(d, 4), 4, "{d}");
    }
    // Past the margin it moves.
    assert_eq!(at(22.5, 1), 2);
    assert_eq!(at(17.5, 2), 1);
    assert_eq!(at(44.5, 2), 4);
    assert_eq!(at(35.5, 4), 2);
    // Off: every frame everywhere; a distance that is not a number keeps the rate.
    assert!(!RateDistances::OFF.is_on() && demo.is_on());
    assert_eq!(RateDistances::OFF.rate_at(1e6, AnimateEvery(4)).0, 1);
    assert_eq!(at(f32::NAN, 2), 2);
}

#[test]
fn a_new_clip_or_stature_at_a_lower_rate_keeps_the_body_whole() {
    use agewalk::ecs::{BaseClip, Stature, WalkClip};
    let (mut app, agents) = crowd(12, None);
    set_every(&mut app, &agents, |i| 2 + (i % 3) as u8);
    let other = app
        .world_mut()
        .resource_mut::<Assets<BaseClip>>()
        .add(common::shipped_07().clone());
    let report = run_watching_feet(&mut app, 360, |app, f| {
        // The frame after each change computes every agent changed: a new size or a new
        // skeleton is taken at once, as at every frame, not spread over a segment (which
        // glided planted feet 22 mm at the new size).
        // (Odd agents grow; even ones, of the clip's size, change clips: a clip of another
        // height would rescale them too.)
        let changed = match f {
            90 => 1,
            180 | 270 => 0,
            _ => 2,
        };
        for (k, &e) in agents.iter().enumerate() {
            if k % 2 == changed {
                let w = app.world().get::<Walker>(e).unwrap();
                assert!(w.computed_this_frame(), "frame {f}: agent {k} not computed");
            }
        }
        match f + 1 {
            // Odd ones taller, then another walk for the even ones, then back to the shared one.
            90 => {
                for &e in agents.iter().skip(1).step_by(2) {
                    app.world_mut().entity_mut(e).insert(Stature(1.85));
                }
            }
            180 => {
                for &e in agents.iter().step_by(2) {
                    app.world_mut()
                        .entity_mut(e)
                        .insert(WalkClip(other.clone()));
                }
            }
            270 => {
                for &e in agents.iter().step_by(2) {
                    app.world_mut().entity_mut(e).remove::<WalkClip>();
                }
            }
            _ => {}
        }
        for &e in &agents {
            let pose = &app.world().get::<WalkerPose>(e).unwrap().world;
            assert!(pose.is_finite(), "frame {f}: joints not finite");
            // The pose belongs to the agent's clip (its joint count) at every frame.
            let w = app.world().get::<Walker>(e).unwrap();
            let clips = app.world().resource::<Assets<BaseClip>>();
            let clip = clips.get(w.clip_id().unwrap()).unwrap();
            assert_eq!(
                pose.positions.len(),
                clip.cycle().skeleton().len(),
                "frame {f}"
            );
            // Whole: the pelvis within a body's height of the agent's ground point.
            let t = app.world().get::<Transform>(e).unwrap().translation;
            let pelvis = pose.positions[clip.cycle().joints().pelvis];
            assert!(
                (pelvis - t).length() < 1.5,
                "frame {f}: pelvis {pelvis} against the ground point {t}"
            );
        }
    });
    println!("stature and clips changing at lower rates: {report:?}");
    assert!(report.worst_slide_m <= LANDING_BLUR_BOUND_M, "{report:?}");
}

#[test]
fn frames_of_a_few_nanoseconds_do_not_throw_the_walk() {
    // Frames too short to walk (4 ns, 1 µs) now and then, at every frame and at lower rates:
    // the body stays over its ground point and the feet planted (a step of 4 ns threw a pelvis
    // 280 m off its ground point: the lock measures velocities over a step).
    use bevy::time::TimeUpdateStrategy;
    use std::time::Duration;
    for every in [1u8, 3] {
        let (mut app, agents) = crowd(12, None);
        set_every(&mut app, &agents, |_| every);
        let mut feet = agewalk::ecs::feet::CrowdPlantCheck::default();
        let mut worst = 0.0f32;
        for f in 0..400 {
            let dt = match f % 37 {
                5 => 4e-9,
                6 => 1e-6,
                _ => 1.0 / 60.0,
            };
            app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
                dt,
            )));
            app.update();
            feet.observe(app.world_mut());
            for &e in &agents {
                let pose = &app.world().get::<WalkerPose>(e).unwrap().world;
                let t = app.world().get::<Transform>(e).unwrap().translation;
                let pelvis = pose.positions[shipped().cycle().joints().pelvis];
                worst = worst.max((pelvis - t).length());
            }
        }
        let report = feet.finish();
        println!(
            "every {every} with frames of 4 ns and 1 µs: pelvis within {worst} m of the ground point; {report:?}"
        );
        assert!(
            worst < 1.05,
            "every {every}: pelvis {worst} m from its ground point"
        );
        let bound = if every <= 2 {
            SLIDE_BOUND_M
        } else {
            LANDING_BLUR_BOUND_M
        };
        assert!(report.worst_slide_m <= bound, "every {every}: {report:?}");
    }
}
