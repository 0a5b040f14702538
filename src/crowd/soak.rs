//! The long-run check: a headless crowd (steering, mixed ages, the stance lock) walked for a
//! long simulated time, measuring what would betray a leak or a drift. `agewalk soak` and the
//! CI test (`tests/soak.rs`, two simulated minutes) run it.
//!
//! Checked every frame, per agent:
//! - **planted feet hold**: the independent plant check ([`crate::ecs::feet`]) finds plants
//!   from each foot's heel and ball trajectories in the output joints (not from the lock's
//!   anchors) and measures how far a planted point moves per frame and over its plant;
//! - **finite and in bounds**: every joint finite, every crowd agent's pelvis inside the plaza
//!   (plus a margin for agents turning at its edge);
//! - **no accumulator drift**: [`REFERENCE_AGENTS`] extra agents walk on the spot, far from the
//!   plaza, at constant tempos; their `f32` gait phase is compared with the closed form
//!   `phase₀ + frames · step · tempo / cycle` (a product in `f64`, not the system's running sum);
//! - **no jam** (each simulated second): no crowd agent's pelvis stays within
//!   [`SoakReport::HELD_WITHIN_M`] of one place for over [`SoakReport::HELD_BOUND_S`] (the
//!   plaza's wanderers wait for each other for seconds; walking straight into people standing,
//!   `agewalk soak --minutes 5 --no-detour`, agents were held over a minute 544 times, the
//!   longest 251 s; routing round them, the longest 26 s);
//!
//! and every simulated minute: the process's resident memory (Linux `/proc/self/statm`).

use std::time::Instant;

use bevy::platform::collections::HashMap;
use bevy::prelude::*;

use super::{CrowdAgent, CrowdConfig, CrowdDynamics, CrowdPlugin};
use crate::age::AgeParams;
use crate::ecs::feet::CrowdPlantCheck;
use crate::ecs::{AgeWalk, BaseClip, WalkMode, Walker, WalkerPose};

/// Agents walking on the spot at constant tempos, for the phase check.
pub const REFERENCE_AGENTS: usize = 4;
/// Their tempos.
const REFERENCE_TEMPOS: [f32; REFERENCE_AGENTS] = [0.7, 0.9, 1.0, 1.3];
/// Their starting phases.
const REFERENCE_PHASES: [f32; REFERENCE_AGENTS] = [0.0, 0.3, 0.55, 0.9];

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakConfig {
    /// The crowd (agents, seed, plaza size, age mix).
    pub crowd: CrowdConfig,
    /// Simulated time (s).
    pub seconds: f64,
    /// Time step (s). Default 1/60.
    pub step_s: f64,
    /// Compute threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Whether the crowd routes round people standing in its way
    /// ([`super::CrowdDynamics::detour`]; default on, as in the demo).
    pub detour: bool,
}

impl Default for SoakConfig {
    fn default() -> SoakConfig {
        SoakConfig {
            crowd: CrowdConfig {
                agents: 1000,
                ..CrowdConfig::default()
            },
            seconds: 3600.0,
            step_s: 1.0 / 60.0,
            threads: None,
            detour: true,
        }
    }
}

/// What a soak measured.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakReport {
    /// Agents walked.
    pub agents: usize,
    /// Frames run.
    pub frames: u64,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Worst horizontal move of a planted foot point between two frames (m), from the
    /// independent plant check.
    pub worst_planted_slide_m: f32,
    /// Worst horizontal distance of a planted foot point from where its plant began (m).
    pub worst_plant_drift_m: f32,
    /// Plants found (heel and ball points of every crowd agent).
    pub plants: u64,
    /// Point-frames inside plants.
    pub planted_frames: u64,
    /// Agent-frames with a non-finite joint (must be 0).
    pub non_finite_agent_frames: u64,
    /// Largest distance of a pelvis from the plaza's centre along x or z (m).
    pub max_extent_m: f32,
    /// Agent-frames with the pelvis outside the plaza plus [`SoakReport::BOUNDS_MARGIN_M`].
    pub out_of_bounds_agent_frames: u64,
    /// Worst difference of a reference agent's `f32` phase from the closed form (cycles).
    pub worst_phase_error: f64,
    /// Resident memory after the first simulated second and at the end (kB; 0 where
    /// `/proc/self/statm` cannot be read).
    pub rss_kb: (u64, u64),
    /// Resident memory at each simulated minute (kB).
    pub rss_by_minute_kb: Vec<u64>,
    /// The longest time a crowd agent's pelvis stayed within [`SoakReport::HELD_WITHIN_M`] of
    /// one place (s, sampled each simulated second): wanderers with random goals are held that
    /// long only by a jam.
    pub longest_held_s: f64,
    /// Times a crowd agent was held in place for over [`SoakReport::HELD_BOUND_S`] (an agent
    /// held twice, with a walk between, counts twice; must be 0).
    pub agents_held_long: u64,
}

impl SoakReport {
    /// How far past the plaza's edge a pelvis may be while turning back (m).
    pub const BOUNDS_MARGIN_M: f32 = 3.0;

    /// How far a planted point may get from where its plant began (m).
    pub const PLANT_DRIFT_BOUND_M: f32 = 2e-3;

    /// An agent that stays within this distance (m) of a place is held there.
    pub const HELD_WITHIN_M: f32 = 0.5;

    /// The longest an agent may be held in place (s): people wait for each other a few
    /// seconds; a minute is a jam.
    pub const HELD_BOUND_S: f64 = 60.0;

    /// Every check passed: planted feet moving at most `slide_bound_m` a frame and
    /// [`SoakReport::PLANT_DRIFT_BOUND_M`] over a plant, nothing non-finite or out of bounds,
    /// the phase within `1e-6` cycles of its closed form, no agent held in place for over
    /// [`SoakReport::HELD_BOUND_S`], and memory at the end at most 8 MiB above its value after
    /// the first second.
    pub fn problems(&self, slide_bound_m: f32) -> Vec<String> {
        let mut p = Vec::new();
        if self.worst_planted_slide_m.is_nan() || self.worst_planted_slide_m > slide_bound_m {
            p.push(format!(
                "a planted foot moved {:.3} mm in a frame (bound {:.3} mm)",
                self.worst_planted_slide_m * 1e3,
                slide_bound_m * 1e3
            ));
        }
        if self.worst_plant_drift_m.is_nan() || self.worst_plant_drift_m > Self::PLANT_DRIFT_BOUND_M
        {
            p.push(format!(
                "a planted foot moved {:.3} mm over its plant (bound {:.3} mm)",
                self.worst_plant_drift_m * 1e3,
                Self::PLANT_DRIFT_BOUND_M * 1e3
            ));
        }
        if self.plants == 0 {
            p.push("no foot was ever planted".into());
        }
        if self.non_finite_agent_frames > 0 {
            p.push(format!(
                "{} agent-frames had a non-finite joint",
                self.non_finite_agent_frames
            ));
        }
        if self.out_of_bounds_agent_frames > 0 {
            p.push(format!(
                "{} agent-frames left the plaza (furthest {:.2} m from the centre)",
                self.out_of_bounds_agent_frames, self.max_extent_m
            ));
        }
        if self.worst_phase_error.is_nan() || self.worst_phase_error > 1e-6 {
            p.push(format!(
                "the gait phase drifted {:.2e} cycles from its closed form",
                self.worst_phase_error
            ));
        }
        if self.agents_held_long > 0 {
            p.push(format!(
                "agents were held in place for over {:.0} s {} times (longest {:.0} s): a jam",
                Self::HELD_BOUND_S,
                self.agents_held_long,
                self.longest_held_s
            ));
        }
        let (start, end) = self.rss_kb;
        if start > 0 && end > start + 8 * 1024 {
            p.push(format!("resident memory grew from {start} kB to {end} kB"));
        }
        p
    }
}

/// Resident memory of this process in kB (Linux), 0 where it cannot be read.
pub fn resident_kb() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4)
}

/// Walks the crowd for the configured time and measures it. `progress` is called once per
/// simulated minute with the report so far.
pub fn run(
    clip: &BaseClip,
    config: &SoakConfig,
    mut progress: impl FnMut(&SoakReport),
) -> SoakReport {
    let cycle_s = f64::from(clip.cycle().duration());
    let pelvis = clip.cycle().joints().pelvis;
    let mut app =
        crate::ecs::headless_app_with_threads(clip.clone(), config.step_s, config.threads);
    app.add_plugins(CrowdPlugin)
        .insert_resource(config.crowd.clone())
        .insert_resource(CrowdDynamics {
            detour: config.detour,
            ..CrowdDynamics::default()
        });
    app.finish();
    app.cleanup();
    // The reference agents: on the spot, far from the plaza, at constant tempos.
    let far = 10.0 * config.crowd.half_size.max(10.0);
    let references: Vec<(Entity, f64, f64)> = (0..REFERENCE_AGENTS)
        .map(|i| {
            let tempo = REFERENCE_TEMPOS[i];
            let e = app
                .world_mut()
                .spawn((
                    AgeWalk::from_params(AgeParams {
                        tempo,
                        ..AgeParams::default()
                    }),
                    WalkMode::InPlace,
                    Walker::at_phase(REFERENCE_PHASES[i]),
                    Transform::from_xyz(far + 3.0 * i as f32, 0.0, far),
                ))
                .id();
            (e, f64::from(REFERENCE_PHASES[i]), f64::from(tempo))
        })
        .collect();
    let frames = (config.seconds / config.step_s).round().max(1.0) as u64;
    let per_minute = (60.0 / config.step_s).round().max(1.0) as u64;
    let half = config.crowd.half_size;
    let mut report = SoakReport {
        agents: config.crowd.agents,
        frames: 0,
        simulated_s: 0.0,
        wall_s: 0.0,
        worst_planted_slide_m: 0.0,
        worst_plant_drift_m: 0.0,
        plants: 0,
        planted_frames: 0,
        non_finite_agent_frames: 0,
        max_extent_m: 0.0,
        out_of_bounds_agent_frames: 0,
        worst_phase_error: 0.0,
        rss_kb: (0, 0),
        rss_by_minute_kb: Vec::new(),
        longest_held_s: 0.0,
        agents_held_long: 0,
    };
    // Per crowd agent: where it was last seen more than `HELD_WITHIN_M` from the place before,
    // the frame then, and whether it has been counted as held long.
    let mut held: HashMap<Entity, (Vec3, u64, bool)> = HashMap::default();
    let per_second = (1.0 / config.step_s).round().max(1.0) as u64;
    let mut feet = CrowdPlantCheck::default();
    for (e, ..) in &references {
        feet.ignore(*e);
    }
    let mut crowd = app
        .world_mut()
        .query_filtered::<(Entity, &WalkerPose), bevy::ecs::query::With<CrowdAgent>>();
    // Frames in which the reference agents' phase advanced (the first update has no time step).
    let mut stepped = 0u64;
    let step = f64::from(config.step_s as f32);
    let start = Instant::now();
    for frame in 1..=frames {
        app.update();
        feet.observe(app.world_mut());
        let sample = frame.is_multiple_of(per_second);
        for (e, p) in crowd.iter(app.world()) {
            if p.world.positions.is_empty() {
                continue;
            }
            if !p.world.is_finite() {
                report.non_finite_agent_frames += 1;
                continue;
            }
            let at = p.world.positions[pelvis];
            if sample {
                let (place, since, counted) = held.entry(e).or_insert((at, frame, false));
                let flat = Vec3::new(at.x - place.x, 0.0, at.z - place.z);
                if flat.length() > SoakReport::HELD_WITHIN_M {
                    (*place, *since, *counted) = (at, frame, false);
                }
                let held_s = (frame - *since) as f64 * config.step_s;
                report.longest_held_s = report.longest_held_s.max(held_s);
                if held_s > SoakReport::HELD_BOUND_S && !*counted {
                    *counted = true;
                    report.agents_held_long += 1;
                }
            }
            let extent = at.x.abs().max(at.z.abs());
            report.max_extent_m = report.max_extent_m.max(extent);
            if extent > half + SoakReport::BOUNDS_MARGIN_M {
                report.out_of_bounds_agent_frames += 1;
            }
        }
        let world = app.world();
        if references
            .iter()
            .all(|(e, ..)| world.get::<Walker>(*e).is_some_and(|w| w.time_step() > 0.0))
        {
            stepped += 1;
        }
        for &(e, phase0, tempo) in &references {
            let Some(w) = world.get::<Walker>(e) else {
                report.worst_phase_error = f64::NAN;
                continue;
            };
            let want = (phase0 + stepped as f64 * step * tempo / cycle_s).rem_euclid(1.0);
            let d = (f64::from(w.phase) - want).abs();
            let d = d.min(1.0 - d);
            if d.is_nan() || report.worst_phase_error.is_nan() {
                report.worst_phase_error = f64::NAN;
            } else if d > report.worst_phase_error {
                report.worst_phase_error = d;
            }
        }
        if frame == (1.0 / config.step_s).round() as u64 {
            report.rss_kb.0 = resident_kb();
        }
        report.frames = frame;
        report.simulated_s = frame as f64 * config.step_s;
        if frame.is_multiple_of(per_minute) || frame == frames {
            let r = if frame == frames {
                feet.finish()
            } else {
                feet.report_so_far()
            };
            report.worst_planted_slide_m = r.worst_slide_m;
            report.worst_plant_drift_m = r.worst_drift_m;
            report.plants = r.plants as u64;
            report.planted_frames = r.planted_frames as u64;
            report.rss_kb.1 = resident_kb();
            if frame.is_multiple_of(per_minute) {
                report.rss_by_minute_kb.push(report.rss_kb.1);
            }
            report.wall_s = start.elapsed().as_secs_f64();
            progress(&report);
        }
    }
    if report.rss_kb.0 == 0 {
        report.rss_kb.0 = report.rss_kb.1;
    }
    report.wall_s = start.elapsed().as_secs_f64();
    report
}
