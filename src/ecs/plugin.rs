//! [`AgeWalkPlugin`]: the asset, the resources and the ordered systems.

use bevy::prelude::*;

use super::asset::{BaseClip, BaseClipLoader};
use super::systems;

/// The stages of an agent's frame, in order, in [`Update`]. Put steering
/// [`before`](IntoScheduleConfigs::before) [`AgeWalkSystems::AdvancePhase`] (it writes
/// [`super::Walker::desired_heading`]) and anything that reads the joints after
/// [`AgeWalkSystems::WriteTransforms`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AgeWalkSystems {
    /// Track the shared clip's loading; turn [`super::AgeWalk`]s into parameters.
    Resolve,
    /// Step the clock: time step, parameter blend, heading, gait phase.
    AdvancePhase,
    /// One pass per agent: sample the shared base cycle at its phase, deform it by its age
    /// parameters, forward kinematics, the world-space stance lock (or root motion with the lock
    /// off), the joints into [`super::WalkerPose::world`] and the agent's [`Transform`] (pelvis
    /// position and heading) and measured speed. Fused so each agent's data is touched once per
    /// frame (see `docs/PERFORMANCE.md`).
    Animate,
    /// After this set every agent's joints and [`Transform`] are written: read them from
    /// systems placed [`after`](IntoScheduleConfigs::after) it. (It holds no system of its own
    /// since the writes moved into [`AgeWalkSystems::Animate`].)
    WriteTransforms,
}

/// The shared clip every agent walks: set it to a loaded or added [`BaseClip`] handle.
#[derive(Resource, Clone, Debug)]
pub struct AgeWalkClip(pub Handle<BaseClip>);

/// The shared clip as a system parameter: the [`AgeWalkClip`] handle (if set) and the asset
/// (once loaded).
#[derive(bevy::ecs::system::SystemParam)]
pub struct SharedClip<'w> {
    clip: Option<Res<'w, AgeWalkClip>>,
    clips: Res<'w, Assets<BaseClip>>,
}

impl SharedClip<'_> {
    /// The clip every agent walks, once it is loaded.
    pub fn get(&self) -> Option<&BaseClip> {
        self.clip.as_ref().and_then(|c| self.clips.get(&c.0))
    }

    /// The handle of the shared clip, if one is set.
    pub fn handle(&self) -> Option<&Handle<BaseClip>> {
        self.clip.as_ref().map(|c| &c.0)
    }
}

/// Global settings of the walkers.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct AgeWalkSettings {
    /// The stance-foot lock for every agent (each [`super::AgeWalk::lock`] too). Off plays the
    /// clip's root motion instead, to show the foot skating the lock removes.
    pub lock: bool,
    /// A parameter change blends in over this time (s). Default 0.6.
    pub blend_s: f32,
    /// The longest time step taken in one frame (s); a longer frame (a hitch) slows the walk
    /// instead of teleporting it. Default 1/15.
    pub max_step_s: f32,
    /// Compute the joints below the hands (fingers, thumbs). Off by default: the crowd's
    /// mannequins draw none, and they are about a fifth of a CMU skeleton's joints; skipped
    /// joints take their hand's position and rotation in [`super::WalkerPose::world`].
    pub fingers: bool,
}

impl Default for AgeWalkSettings {
    fn default() -> AgeWalkSettings {
        AgeWalkSettings {
            lock: true,
            blend_s: 0.6,
            max_step_s: 1.0 / 15.0,
            fingers: false,
        }
    }
}

/// How long the walkers' systems took, from the start of [`AgeWalkSystems::Resolve`] to the end
/// of [`AgeWalkSystems::WriteTransforms`] (wall-clock, milliseconds).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct AgeWalkTiming {
    /// Last frame.
    pub last_ms: f32,
    /// Smoothed over about 30 frames.
    pub smoothed_ms: f32,
    started: Option<std::time::Instant>,
}

fn timing_start(mut t: ResMut<AgeWalkTiming>) {
    t.started = Some(std::time::Instant::now());
}

fn timing_end(mut t: ResMut<AgeWalkTiming>) {
    if let Some(start) = t.started.take() {
        let ms = start.elapsed().as_secs_f32() * 1000.0;
        t.last_ms = ms;
        t.smoothed_ms = if t.smoothed_ms == 0.0 {
            ms
        } else {
            t.smoothed_ms + (ms - t.smoothed_ms) / 30.0
        };
    }
}

/// Whether the shared clip is there, and the load error if it failed (for an app to show).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ClipLoadStatus {
    /// The clip is loaded.
    pub loaded: bool,
    /// The load failed: the error, naming the file and line.
    pub error: Option<String>,
}

/// Adds the [`BaseClip`] asset and its `.bvh` loader, the [`AgeWalkSettings`] and
/// [`ClipLoadStatus`] resources, and the walkers' systems in [`Update`], in the order of
/// [`AgeWalkSystems`]. Headless: it needs only `MinimalPlugins`, `TransformPlugin` and
/// `AssetPlugin`. With `clip_path`, it loads that file (relative to the asset folder) as the
/// shared [`AgeWalkClip`].
#[derive(Clone, Debug, Default)]
pub struct AgeWalkPlugin {
    /// A `.bvh` to load as the shared clip at startup.
    pub clip_path: Option<String>,
}

impl AgeWalkPlugin {
    /// The plugin loading the shipped CMU walk (`mocap/35_01.bvh` in `assets/`).
    pub fn with_shipped_clip() -> AgeWalkPlugin {
        AgeWalkPlugin {
            clip_path: Some("mocap/35_01.bvh".into()),
        }
    }
}

impl Plugin for AgeWalkPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<BaseClip>()
            .init_asset_loader::<BaseClipLoader>()
            .init_resource::<AgeWalkSettings>()
            .init_resource::<ClipLoadStatus>()
            .init_resource::<AgeWalkTiming>()
            .configure_sets(
                Update,
                (
                    AgeWalkSystems::Resolve,
                    AgeWalkSystems::AdvancePhase,
                    AgeWalkSystems::Animate,
                    AgeWalkSystems::WriteTransforms,
                )
                    .chain(),
            )
            .add_systems(
                Update,
                (
                    (systems::track_clip_load, systems::resolve_params)
                        .chain()
                        .in_set(AgeWalkSystems::Resolve),
                    systems::advance_phase.in_set(AgeWalkSystems::AdvancePhase),
                    systems::animate.in_set(AgeWalkSystems::Animate),
                    timing_start.before(AgeWalkSystems::Resolve),
                    timing_end.after(AgeWalkSystems::WriteTransforms),
                ),
            );
        if let Some(path) = &self.clip_path {
            let path = path.clone();
            app.add_systems(
                Startup,
                move |mut commands: Commands, server: Res<AssetServer>| {
                    commands.insert_resource(AgeWalkClip(server.load(path.clone())));
                },
            );
        }
    }
}
