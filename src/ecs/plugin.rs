//! [`AgeWalkPlugin`]: the asset, the resources and the ordered systems.

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;
use bevy::transform::TransformSystems;

use super::asset::{BaseClip, BaseClipLoader};
use super::components::{AgeSpec, AgeWalk, WalkClip, WalkMode, WalkSteering, Walker, WalkerPose};
use super::systems;

/// The stages of an agent's frame, in order, in the plugin's schedule ([`PostUpdate`] by
/// default, before [`TransformSystems::Propagate`], so `GlobalTransform` shows this frame's
/// pose).
///
/// - Steering (writing [`WalkSteering`]) goes before [`AgeWalkSystems::Resolve`]: in [`Update`]
///   when the plugin runs in [`PostUpdate`], else `.before(AgeWalkSystems::Resolve)`.
/// - Readers of the joints ([`WalkerPose`], the agent's [`Transform`]) go
///   [`after`](IntoScheduleConfigs::after) [`AgeWalkSystems::Animate`]; those that need
///   `GlobalTransform` after [`TransformSystems::Propagate`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AgeWalkSystems {
    /// Track the clips (loading, changes); bind each agent to its clip; turn [`AgeWalk`]s into
    /// parameters.
    Resolve,
    /// Step the clock: time step, parameter blend, heading, gait phase.
    AdvancePhase,
    /// One pass per agent: sample the agent's base cycle at its phase, deform it by its age
    /// parameters, forward kinematics, the stance lock (or root motion, or in place), the joints
    /// into [`WalkerPose::world`] and the agent's [`Transform`] (ground point and heading) and
    /// measured speed. Fused so each agent's data is touched once per frame (see
    /// `docs/PERFORMANCE.md`). After this set every agent's joints and [`Transform`] are written.
    Animate,
}

/// The clip every agent walks unless it has its own [`WalkClip`]: set it to a loaded or added
/// [`BaseClip`] handle. Changing it switches every such agent's walk, planted feet kept.
#[derive(Resource, Clone, Debug, Reflect)]
#[reflect(Resource, Debug, Clone)]
pub struct AgeWalkClip(pub Handle<BaseClip>);

/// The shared clip as a system parameter: the [`AgeWalkClip`] handle (if set) and the asset
/// (once loaded).
#[derive(bevy::ecs::system::SystemParam)]
pub struct SharedClip<'w> {
    clip: Option<Res<'w, AgeWalkClip>>,
    clips: Res<'w, Assets<BaseClip>>,
}

impl SharedClip<'_> {
    /// The clip every agent without a [`WalkClip`] walks, once it is loaded.
    pub fn get(&self) -> Option<&BaseClip> {
        self.clip.as_ref().and_then(|c| self.clips.get(&c.0))
    }

    /// The handle of the shared clip, if one is set.
    pub fn handle(&self) -> Option<&Handle<BaseClip>> {
        self.clip.as_ref().map(|c| &c.0)
    }

    /// The clip an agent walks: its own `own` if it has one, else the shared one.
    pub fn for_agent(&self, own: Option<&WalkClip>) -> Option<&BaseClip> {
        match own {
            Some(c) => self.clips.get(&c.0),
            None => self.get(),
        }
    }

    /// The id of the clip an agent walks (loaded or not).
    pub fn id_for_agent(&self, own: Option<&WalkClip>) -> Option<AssetId<BaseClip>> {
        match own {
            Some(c) => Some(c.0.id()),
            None => self.handle().map(Handle::id),
        }
    }

    /// All loaded clips.
    pub fn assets(&self) -> &Assets<BaseClip> {
        &self.clips
    }
}

/// Global settings of the walkers.
#[derive(Resource, Clone, Debug, PartialEq, Reflect)]
#[reflect(Resource, Default, Debug, PartialEq, Clone)]
pub struct AgeWalkSettings {
    /// The stance-foot lock for every agent in [`WalkMode::Locked`]. Off plays the clip's root
    /// motion instead, to show the foot skating the lock removes.
    pub lock: bool,
    /// A parameter change blends in over this time (s), eased at both ends. Default 1 (a big
    /// change — upright to a full hand-on-knee bend — in less jolts the pelvis).
    pub blend_s: f32,
    /// The longest time step taken in one frame (s); a longer frame (a hitch) slows the walk
    /// instead of teleporting it. Default 1/15. (Frames shorter than
    /// [`super::systems::MIN_STEP_S`] are not walked alone: their time is carried to the next.)
    pub max_step_s: f32,
    /// Compute the joints below the hands (fingers, thumbs). Off by default: the crowd's
    /// renderer draws none, and they are about a fifth of a CMU skeleton's joints; skipped
    /// joints take their hand's position and rotation in [`WalkerPose::world`].
    pub fingers: bool,
    /// Deform four agents at once, one per SIMD lane
    /// ([`crate::age::Deformer::deform_model_lanes`]), and solve their legs four at a time
    /// ([`crate::locomotion::LegSolves::solve_x4`]). On by default; off deforms and solves
    /// each agent alone ([`crate::age::Deformer::deform_model`],
    /// [`crate::locomotion::LegSolves::solve`]), the scalar paths the lanes are tested against
    /// (the same joints to within a micrometre, not bit for bit).
    pub lanes: bool,
}

impl Default for AgeWalkSettings {
    fn default() -> AgeWalkSettings {
        AgeWalkSettings {
            lock: true,
            blend_s: 1.0,
            max_step_s: 1.0 / 15.0,
            fingers: false,
            lanes: true,
        }
    }
}

/// How long the walkers' systems took, from the start of [`AgeWalkSystems::Resolve`] to the end
/// of [`AgeWalkSystems::Animate`] (wall-clock, milliseconds).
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

/// How many times each clip asset has been added or modified (hot reloads, replacements): an
/// agent whose state was made for an older revision is re-bound to the new one.
#[derive(Resource, Clone, Debug, Default)]
pub struct ClipRevisions(pub(crate) bevy::platform::collections::HashMap<AssetId<BaseClip>, u32>);

impl ClipRevisions {
    /// The revision of a clip (0 before its first event).
    pub fn get(&self, id: AssetId<BaseClip>) -> u32 {
        self.0.get(&id).copied().unwrap_or(0)
    }
}

/// The shipped CMU walks, embedded in the library (so an app of any crate that depends on
/// agewalk finds them): `(name, asset path)`. Load them with the asset server, e.g.
/// `server.load(SHIPPED_CLIPS[0].1)`.
pub const SHIPPED_CLIPS: [(&str, &str); 2] = [
    ("35_01", "embedded://agewalk/mocap/35_01.bvh"),
    ("07_01", "embedded://agewalk/mocap/07_01.bvh"),
];

/// Puts the shipped clips into Bevy's `embedded://` asset source (needs `AssetPlugin` first).
/// Returns false, with an error logged, without it.
fn register_shipped_clips(app: &mut App) -> bool {
    use bevy::asset::io::embedded::EmbeddedAssetRegistry;
    let Some(registry) = app.world().get_resource::<EmbeddedAssetRegistry>() else {
        error!("agewalk: the shipped clips need AssetPlugin, added before AgeWalkPlugin");
        return false;
    };
    let files: [(&str, &'static [u8]); 2] = [
        (
            "agewalk/mocap/35_01.bvh",
            include_bytes!("../../assets/mocap/35_01.bvh"),
        ),
        (
            "agewalk/mocap/07_01.bvh",
            include_bytes!("../../assets/mocap/07_01.bvh"),
        ),
    ];
    for (path, bytes) in files {
        registry.insert_asset(
            crate::asset_path("assets").join(path),
            std::path::Path::new(path),
            bytes,
        );
    }
    true
}

/// Adds the [`BaseClip`] asset and its `.bvh` loader (with the shipped clips in Bevy's
/// `embedded://` source, [`SHIPPED_CLIPS`]), the resources ([`AgeWalkSettings`],
/// [`ClipLoadStatus`], [`ClipRevisions`], [`AgeWalkTiming`]), the reflection of the components,
/// and the walkers' systems in [`AgeWalkSystems`] order, in [`PostUpdate`] before
/// [`TransformSystems::Propagate`] (or the schedule given with [`AgeWalkPlugin::in_schedule`]).
/// Headless: it needs only `MinimalPlugins`, `TransformPlugin` and `AssetPlugin` (added before
/// it). With [`AgeWalkPlugin::clip_path`], it loads that file as the shared [`AgeWalkClip`].
#[derive(Clone, Debug)]
pub struct AgeWalkPlugin {
    /// A `.bvh` to load as the shared clip at startup: a path in the app's asset folder, or one
    /// of [`SHIPPED_CLIPS`].
    pub clip_path: Option<String>,
    /// The schedule the systems run in.
    pub schedule: Interned<dyn ScheduleLabel>,
}

impl Default for AgeWalkPlugin {
    fn default() -> AgeWalkPlugin {
        AgeWalkPlugin {
            clip_path: None,
            schedule: PostUpdate.intern(),
        }
    }
}

impl AgeWalkPlugin {
    /// The plugin loading the shipped CMU walk (subject 35, trial 1), embedded in the library.
    pub fn with_shipped_clip() -> AgeWalkPlugin {
        AgeWalkPlugin::with_clip(SHIPPED_CLIPS[0].1)
    }

    /// The plugin loading `path` (in the app's asset folder) as the shared clip.
    pub fn with_clip(path: impl Into<String>) -> AgeWalkPlugin {
        AgeWalkPlugin {
            clip_path: Some(path.into()),
            ..AgeWalkPlugin::default()
        }
    }

    /// The same, its systems in `schedule` (for example `FixedPostUpdate` for a fixed-rate
    /// simulation, or [`Update`]); they are still ordered before
    /// [`TransformSystems::Propagate`] where that runs in the same schedule.
    pub fn in_schedule(mut self, schedule: impl ScheduleLabel) -> AgeWalkPlugin {
        self.schedule = schedule.intern();
        self
    }
}

impl Plugin for AgeWalkPlugin {
    fn build(&self, app: &mut App) {
        let schedule = self.schedule;
        app.init_asset::<BaseClip>()
            .init_asset_loader::<BaseClipLoader>()
            .init_resource::<AgeWalkSettings>()
            .init_resource::<ClipLoadStatus>()
            .init_resource::<ClipRevisions>()
            .init_resource::<AgeWalkTiming>()
            .register_type::<AgeWalk>()
            .register_type::<AgeSpec>()
            .register_type::<WalkMode>()
            .register_type::<WalkSteering>()
            .register_type::<WalkClip>()
            .register_type::<super::components::Stature>()
            .register_type::<super::components::AnimateEvery>()
            .register_type::<Walker>()
            .register_type::<WalkerPose>()
            .register_type::<AgeWalkSettings>()
            .register_type::<AgeWalkClip>()
            .register_type::<crate::age::AgeParams>()
            .register_type::<crate::age::PostureType>()
            .register_type::<crate::age::Sex>()
            .configure_sets(
                schedule,
                (
                    AgeWalkSystems::Resolve,
                    AgeWalkSystems::AdvancePhase,
                    AgeWalkSystems::Animate,
                )
                    .chain()
                    .after(bevy::asset::AssetEventSystems)
                    .before(TransformSystems::Propagate),
            )
            .add_systems(
                schedule,
                (
                    (
                        systems::track_clip_load,
                        systems::track_clip_changes,
                        systems::resolve_params,
                    )
                        .chain()
                        .in_set(AgeWalkSystems::Resolve),
                    systems::advance_phase.in_set(AgeWalkSystems::AdvancePhase),
                    systems::animate.in_set(AgeWalkSystems::Animate),
                    timing_start.before(AgeWalkSystems::Resolve),
                    timing_end.after(AgeWalkSystems::Animate),
                ),
            );
        register_shipped_clips(app);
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
