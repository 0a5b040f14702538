//! Helpers shared by the integration tests: the shipped clips, loaded once per test binary; the
//! independent planted-foot check run over an app; the "no jump" measure of a trajectory.

#![allow(dead_code, reason = "each test binary uses a part of the helpers")]

use std::sync::OnceLock;

use agewalk::ecs::BaseClip;
use agewalk::ecs::feet::CrowdPlantCheck;
use agewalk::gait::PlantReport;
use bevy::prelude::*;

/// The shipped walk (CMU `35_01`), as an ECS clip.
pub fn shipped() -> &'static BaseClip {
    static CLIP: OnceLock<BaseClip> = OnceLock::new();
    CLIP.get_or_init(|| BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap())
}

/// The second shipped walk (CMU `07_01`).
pub fn shipped_07() -> &'static BaseClip {
    static CLIP: OnceLock<BaseClip> = OnceLock::new();
    CLIP.get_or_init(|| BaseClip::from_file(agewalk::asset_path("assets/mocap/07_01.bvh")).unwrap())
}

/// The largest per-frame slide a planted foot may show (m), at 60 frames a second.
pub const SLIDE_BOUND_M: f32 = 0.5e-3;

/// The largest change of a body point's velocity between two frames (second difference of its
/// positions, m) a walk may show without a visible pop. A normal walk at 60 Hz stays near 1 mm
/// (the pelvis accelerates at about 3 m/s²); a 5 mm pop makes at least 5 mm.
pub const JUMP_BOUND_M: f32 = 2.5e-3;

/// The largest second difference of a trajectory (m): `|(p₂ − p₁) − (p₁ − p₀)|` over every three
/// frames in a row.
pub fn max_second_difference(trail: &[Vec3]) -> f32 {
    trail
        .windows(3)
        .map(|w| ((w[2] - w[1]) - (w[1] - w[0])).length())
        .fold(0.0f32, f32::max)
}

/// Runs `frames` updates, watching every agent's feet with the independent plant check, and
/// returns its report (`after_each` runs after each update, with the frame number).
pub fn run_watching_feet(
    app: &mut App,
    frames: usize,
    mut after_each: impl FnMut(&mut App, usize),
) -> PlantReport {
    let mut feet = CrowdPlantCheck::default();
    for f in 0..frames {
        app.update();
        feet.observe(app.world_mut());
        after_each(app, f);
    }
    feet.finish()
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift).
pub struct Rng(pub u64);

impl Rng {
    /// The next number.
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

pub mod variants;

/// The rows of a whitespace-separated table of numbers (`trajectories.txt`, `agents.txt`),
/// `#` comment lines left out.
pub fn numeric_rows(text: &str) -> Vec<Vec<f32>> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}
