//! Long-run reliability, headless: the soak (a crowd walked for simulated minutes, checking
//! planted feet, bounds, the phase accumulator and memory; `agewalk soak` runs the hour) and
//! determinism across runs and worker-thread counts.

use agewalk::crowd::soak::{self, SoakConfig, SoakReport};
use agewalk::crowd::{CrowdConfig, CrowdPlugin};
use agewalk::ecs::{BaseClip, Walker, WalkerPose};
use bevy::prelude::*;

fn shipped() -> BaseClip {
    BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap()
}

/// The CI version of the hour-long soak: 1,000 agents for two simulated minutes.
#[test]
fn two_minute_soak_of_a_thousand_agents_passes_every_check() {
    let config = SoakConfig {
        crowd: CrowdConfig {
            agents: 1000,
            ..CrowdConfig::default()
        },
        seconds: 120.0,
        ..SoakConfig::default()
    };
    let report = soak::run(&shipped(), &config, |_| {});
    println!("{report:#?}");
    assert_eq!(report.frames, 7200);
    assert_eq!(report.rss_by_minute_kb.len(), 2);
    // Each agent plants each foot's heel and ball about once a cycle (1.1 s) while it walks: 109
    // a point in 120 s at the free speed; the speed model slows walkers at crossings and has
    // them wait a few seconds in the plaza's dense centre, so fewer (78 a point measured).
    assert!(report.plants > 1000 * 4 * 70, "{} plants", report.plants);
    let problems = report.problems(0.5e-3);
    assert!(problems.is_empty(), "{problems:?}");
    // Agents wait for each other in the plaza's dense centre (the problems above include any
    // held in place for over a minute: walking straight into those standing, 138 of 1,000 were
    // held over 20 s within two minutes); the measure sees them wait at all.
    assert!(report.longest_held_s >= 1.0, "{} s", report.longest_held_s);
}

/// The checks can fail: a report with a moved foot, a stray agent, a drifted phase, a jam or
/// grown memory lists each.
#[test]
fn soak_checks_report_each_problem() {
    let good = SoakReport {
        agents: 1,
        frames: 1,
        simulated_s: 1.0,
        wall_s: 1.0,
        worst_planted_slide_m: 1e-5,
        worst_plant_drift_m: 1e-4,
        plants: 1,
        planted_frames: 1,
        non_finite_agent_frames: 0,
        max_extent_m: 1.0,
        out_of_bounds_agent_frames: 0,
        worst_phase_error: 1e-6,
        rss_kb: (10_000, 10_100),
        rss_by_minute_kb: vec![10_100],
        longest_held_s: 12.0,
        agents_held_long: 0,
    };
    assert!(good.problems(0.5e-3).is_empty());
    let bad = SoakReport {
        worst_planted_slide_m: 1e-3,
        worst_plant_drift_m: 3e-3,
        non_finite_agent_frames: 3,
        out_of_bounds_agent_frames: 2,
        worst_phase_error: f64::NAN,
        rss_kb: (10_000, 30_000),
        longest_held_s: 95.0,
        agents_held_long: 3,
        ..good.clone()
    };
    assert_eq!(bad.problems(0.5e-3).len(), 7, "{:?}", bad.problems(0.5e-3));
}

/// Everything an agent's future depends on and everything it shows, as bits.
fn state(app: &mut App) -> Vec<u32> {
    let mut q = app.world_mut().query::<(
        &agewalk::crowd::CrowdAgent,
        &Walker,
        &WalkerPose,
        &Transform,
    )>();
    let mut rows: Vec<_> = q.iter(app.world()).collect();
    rows.sort_by_key(|(a, ..)| a.index);
    let mut bits = Vec::new();
    for (a, w, p, t) in rows {
        bits.push(a.index);
        bits.extend([w.phase, w.heading(), w.tempo(), w.speed()].map(f32::to_bits));
        bits.extend(t.translation.to_array().map(f32::to_bits));
        bits.extend(t.rotation.to_array().map(f32::to_bits));
        for (pos, rot) in p.world.positions.iter().zip(&p.world.rotations) {
            bits.extend(pos.to_array().map(f32::to_bits));
            bits.extend(rot.to_array().map(f32::to_bits));
        }
    }
    bits
}

fn run(clip: &BaseClip, threads: usize, frames: usize, seed: u64) -> Vec<u32> {
    let mut app = agewalk::ecs::headless_app_with_threads(clip.clone(), 1.0 / 60.0, Some(threads));
    app.add_plugins(CrowdPlugin).insert_resource(CrowdConfig {
        agents: 150,
        seed,
        half_size: 12.0,
        ..CrowdConfig::default()
    });
    for _ in 0..frames {
        app.update();
    }
    state(&mut app)
}

/// Same seed, same state after 10,000 frames (2.8 simulated minutes of a steering crowd), bit
/// for bit: twice with two worker threads and once with one.
#[test]
fn same_seed_gives_bitwise_equal_state_across_runs_and_thread_counts() {
    let clip = shipped();
    let two = run(&clip, 2, 10_000, 7);
    let again = run(&clip, 2, 10_000, 7);
    let one = run(&clip, 1, 10_000, 7);
    assert!(two.len() > 150 * 100, "{} values", two.len());
    let first_difference = |a: &[u32], b: &[u32]| a.iter().zip(b).position(|(x, y)| x != y);
    assert_eq!(first_difference(&two, &again), None, "two runs differ");
    assert_eq!(two.len(), again.len());
    assert_eq!(first_difference(&two, &one), None, "1 and 2 threads differ");
    assert_eq!(two.len(), one.len());
    // And the state is not trivially constant: another seed, same length, walks elsewhere.
    let other = run(&clip, 2, 10_000, 8);
    assert_eq!(other.len(), two.len());
    assert_ne!(
        first_difference(&two, &other),
        None,
        "another seed gives the same state"
    );
}
