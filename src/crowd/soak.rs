//! The long-run check: a headless crowd (steering, mixed ages, the stance lock) walked for a
//! long simulated time, measuring what would betray a leak or a drift. `agewalk soak` and the
//! CI test (`tests/soak.rs`, two simulated minutes) run it.
//!
//! Checked every frame, per agent:
//! - **planted feet hold**: each planted foot's support point against the world anchor it was
//!   planted at (the worst horizontal distance is reported);
//! - **finite and in bounds**: every joint finite, every pelvis inside the plaza (plus a margin
//!   for agents turning at its edge);
//! - **no accumulator drift**: the agent's `f32` gait phase against a fresh `f64` sum of the
//!   same per-frame advances (step × tempo / cycle), kept here from the agent's first frame;
//!
//! and every simulated minute: the process's resident memory (Linux `/proc/self/statm`).

use std::time::Instant;

use bevy::prelude::*;

use super::{CrowdConfig, CrowdPlugin};
use crate::ecs::{BaseClip, Walker, WalkerPose};
use crate::motion::Side;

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
    /// Worst horizontal distance of a planted foot from its anchor (m).
    pub worst_planted_drift_m: f32,
    /// Agent-frames with at least one foot planted and locked.
    pub planted_agent_frames: u64,
    /// Agent-frames with a non-finite joint (must be 0).
    pub non_finite_agent_frames: u64,
    /// Largest distance of a pelvis from the plaza's centre along x or z (m).
    pub max_extent_m: f32,
    /// Agent-frames with the pelvis outside the plaza plus [`SoakReport::BOUNDS_MARGIN_M`].
    pub out_of_bounds_agent_frames: u64,
    /// Worst difference of an agent's `f32` phase from the `f64` recomputation (cycles).
    pub worst_phase_error: f64,
    /// Resident memory after the first simulated second and at the end (kB; 0 where
    /// `/proc/self/statm` cannot be read).
    pub rss_kb: (u64, u64),
    /// Resident memory at each simulated minute (kB).
    pub rss_by_minute_kb: Vec<u64>,
}

impl SoakReport {
    /// How far past the plaza's edge a pelvis may be while turning back (m).
    pub const BOUNDS_MARGIN_M: f32 = 3.0;

    /// Every check passed: planted feet within `drift_bound_m`, nothing non-finite or out of
    /// bounds, the phase within `1e-6` cycles of its recomputation, and memory at the end at
    /// most 8 MiB above its value after the first second.
    pub fn problems(&self, drift_bound_m: f32) -> Vec<String> {
        let mut p = Vec::new();
        if self.worst_planted_drift_m.is_nan() || self.worst_planted_drift_m > drift_bound_m {
            p.push(format!(
                "a planted foot moved {:.3} mm (bound {:.3} mm)",
                self.worst_planted_drift_m * 1e3,
                drift_bound_m * 1e3
            ));
        }
        if self.planted_agent_frames == 0 {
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
                "the gait phase drifted {:.2e} cycles from its f64 recomputation",
                self.worst_phase_error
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
    let cycle = clip.cycle().clone();
    let cycle_s = f64::from(cycle.duration());
    let mut app =
        crate::ecs::headless_app_with_threads(clip.clone(), config.step_s, config.threads);
    app.add_plugins(CrowdPlugin)
        .insert_resource(config.crowd.clone());
    app.finish();
    app.cleanup();
    let frames = (config.seconds / config.step_s).round().max(1.0) as u64;
    let per_minute = (60.0 / config.step_s).round().max(1.0) as u64;
    let half = config.crowd.half_size;
    let mut report = SoakReport {
        agents: config.crowd.agents,
        frames: 0,
        simulated_s: 0.0,
        wall_s: 0.0,
        worst_planted_drift_m: 0.0,
        planted_agent_frames: 0,
        non_finite_agent_frames: 0,
        max_extent_m: 0.0,
        out_of_bounds_agent_frames: 0,
        worst_phase_error: 0.0,
        rss_kb: (0, 0),
        rss_by_minute_kb: Vec::new(),
    };
    // Per agent (by entity): the f64 phase.
    let mut phase64: bevy::platform::collections::HashMap<Entity, f64> = Default::default();
    let mut query = app.world_mut().query::<(Entity, &Walker, &WalkerPose)>();
    let start = Instant::now();
    for frame in 1..=frames {
        app.update();
        for (e, w, p) in query.iter(app.world()) {
            if w.foot_lock().is_none() {
                continue;
            }
            // The phase, accumulated afresh in f64 from the same per-frame advance.
            let tempo = f64::from(w.current.tempo * w.tempo_scale.clamp(0.25, 4.0));
            let advance = f64::from(w.step()) * tempo / cycle_s;
            let ph = phase64.entry(e).or_insert(f64::from(w.phase) - advance);
            *ph = (*ph + advance).rem_euclid(1.0);
            let d = (f64::from(w.phase) - *ph).abs();
            report.worst_phase_error = report.worst_phase_error.max(d.min(1.0 - d));
            if !p.world.is_finite() {
                report.non_finite_agent_frames += 1;
                continue;
            }
            let pelvis = p.world.positions[cycle.joints().pelvis];
            let extent = pelvis.x.abs().max(pelvis.z.abs());
            report.max_extent_m = report.max_extent_m.max(extent);
            if extent > half + SoakReport::BOUNDS_MARGIN_M {
                report.out_of_bounds_agent_frames += 1;
            }
            let mut planted = false;
            for (i, side) in Side::BOTH.into_iter().enumerate() {
                if let Some((s, anchor)) = p.planted[i] {
                    let q = cycle.support_point(&p.world, side, s);
                    let drift = Vec2::new(q.x - anchor.x, q.z - anchor.z).length();
                    report.worst_planted_drift_m = report.worst_planted_drift_m.max(drift);
                    planted = true;
                }
            }
            report.planted_agent_frames += u64::from(planted);
        }
        if frame == (1.0 / config.step_s).round() as u64 {
            report.rss_kb.0 = resident_kb();
        }
        report.frames = frame;
        report.simulated_s = frame as f64 * config.step_s;
        if frame.is_multiple_of(per_minute) || frame == frames {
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
