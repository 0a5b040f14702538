//! The Bevy layer: agents with an [`AgeWalk`] component walk the shared [`BaseClip`], each
//! deformed by its own age and foot-locked in the world.
//!
//! | item | what it is |
//! |---|---|
//! | item | kind | what it is |
//! |---|---|---|
//! | [`AgeWalkPlugin`] | plugin | the asset and loader, the resources, the systems in [`AgeWalkSystems`] |
//! | [`BaseClip`] | asset | a walk ready to share (`.bvh` loader [`BaseClipLoader`]; shipped ones in [`SHIPPED_CLIPS`]) |
//! | [`AgeWalkClip`] | resource | the clip every agent walks unless it has a [`WalkClip`] |
//! | [`AgeWalk`] | component, input | who walks: an age, or parameters |
//! | [`WalkMode`] | component, input | locked feet, root motion, or on the spot |
//! | [`WalkSteering`] | component, input | desired heading, turn rate, cadence factor |
//! | [`WalkClip`] | component, input | this agent's own clip |
//! | [`Stature`] | component, input | this agent's height: skeleton and motion scaled, cadence by Froude |
//! | [`Walker`] | component, state | phase, heading, parameters walked, blend and lock state |
//! | [`WalkerPose`] | component, output | the joints and the planted feet's anchors |
//! | [`AgeWalkSettings`] | resource | global lock switch, blend time, longest step, fingers, SIMD lanes |
//!
//! Systems run in [`PostUpdate`](bevy::app::PostUpdate) (or the schedule given to the plugin), before Bevy's transform
//! propagation, in order: resolve (clips and parameters) → advance phase → animate (one pass per
//! agent: sample, deform, forward kinematics, stance lock, joints and transform). Steering goes
//! in [`Update`](bevy::app::Update); readers go after [`AgeWalkSystems::Animate`]. Agents are processed in
//! parallel (give the compute pool every core: [`crowd_task_pools`]) and nothing allocates per
//! frame once an agent's buffers have their size. Joint output is a per-agent pose buffer
//! ([`WalkerPose::world`]), not joint entities: one component write per agent instead of one
//! per joint; a renderer reads it. The agent's [`Transform`](bevy::prelude::Transform) is its
//! ground point and heading: see the [`Transform` contract](components).

mod asset;
pub mod components;
pub mod feet;
mod plugin;
mod reflect;
pub mod systems;

pub use asset::{BaseClip, BaseClipError, BaseClipLoader};
pub use components::{
    AgeSpec, AgeWalk, AnimateEvery, GaitState, MAX_ANIMATE_EVERY, RateDistances,
    SPEED_FACTOR_RANGE, START_SPEED_MPS, STOP_SPEED_MPS, Stature, TEMPO_SCALE_RANGE,
    TURN_ON_SPOT_ABOVE_RAD, TURN_ON_SPOT_AFTER_S, TURN_ON_SPOT_CADENCE, TURN_ON_SPOT_WITHIN_RAD,
    WALK_OFF_ABOVE_RAD, WALK_OFF_WITHIN_RAD, WalkClip, WalkMode, WalkSteering, Walker, WalkerPose,
};
pub use plugin::{
    AgeWalkClip, AgeWalkPlugin, AgeWalkSettings, AgeWalkSystems, AgeWalkTiming, ClipLoadStatus,
    ClipRevisions, SHIPPED_CLIPS, SharedClip,
};

/// Adds `clip` to the app's assets and makes it the shared [`AgeWalkClip`] every agent walks
/// (the app needs [`AgeWalkPlugin`] already). Returns its handle.
pub fn share_clip(app: &mut bevy::app::App, clip: BaseClip) -> bevy::asset::Handle<BaseClip> {
    let handle = app
        .world_mut()
        .resource_mut::<bevy::asset::Assets<BaseClip>>()
        .add(clip);
    app.insert_resource(AgeWalkClip(handle.clone()));
    handle
}

/// Spawns `n` agents of mixed ages (20-95, cycling, a posture drawn per agent) on a 2 m grid of
/// 100 per row, facing +Z with spread-out phases: the fixed workload of the benchmarks and the
/// profiling example. Returns their entities in order.
///
/// The agents' own [`Transform`](bevy::prelude::Transform)s place them; they face +Z.
pub fn spawn_age_grid(
    world: &mut bevy::ecs::world::World,
    n: usize,
) -> Vec<bevy::ecs::entity::Entity> {
    spawn_age_grid_range(world, 0..n)
}

/// The agents `range` of [`spawn_age_grid`]'s sequence (agent `i` is the same whatever else is
/// spawned), for building a crowd piece by piece.
pub fn spawn_age_grid_range(
    world: &mut bevy::ecs::world::World,
    range: std::ops::Range<usize>,
) -> Vec<bevy::ecs::entity::Entity> {
    use bevy::prelude::*;
    range
        .map(|i| {
            let walk = AgeWalk::from_age_spec(AgeSpec {
                years: 20.0 + (i * 37 % 76) as f32,
                sex: None,
                seed: Some(i as u64),
            });
            let pos = Vec3::new((i % 100) as f32 * 2.0, 0.0, (i / 100) as f32 * 2.0);
            world
                .spawn((
                    walk,
                    Walker::at_phase((i as f32 * 0.618).fract()),
                    Transform::from_translation(pos),
                ))
                .id()
        })
        .collect()
}

/// Bevy's task pools sized for a crowd: `compute_threads` (default: one per core) for the
/// compute pool that runs the walkers' parallel systems. Bevy's own default gives the I/O and
/// async pools a quarter of the cores each, at least one thread apiece, which on a 2-core
/// machine leaves the compute pool a single thread: the crowd then runs on one core (20,000
/// agents took 21 ms a frame instead of 11 ms here). Use it with `DefaultPlugins` too:
/// `DefaultPlugins.set(agewalk::ecs::crowd_task_pools(None))`.
pub fn crowd_task_pools(compute_threads: Option<usize>) -> bevy::app::TaskPoolPlugin {
    use bevy::app::{TaskPoolOptions, TaskPoolPlugin, TaskPoolThreadAssignmentPolicy};
    let n = compute_threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let mut options = TaskPoolOptions::default();
    options.compute = TaskPoolThreadAssignmentPolicy {
        min_threads: n,
        max_threads: n,
        ..options.compute
    };
    TaskPoolPlugin {
        task_pool_options: options,
    }
}

/// A headless app ready to walk agents: `MinimalPlugins` (with [`crowd_task_pools`]), `TransformPlugin`, `AssetPlugin` and
/// [`AgeWalkPlugin`], a fixed time step of `step_s` seconds per `app.update()`, and `clip` as the
/// shared [`AgeWalkClip`]. Spawn agents and call `update()`; the first update has a zero step.
///
/// ```no_run
/// use agewalk::ecs::{headless_app, AgeWalk, BaseClip, WalkerPose};
/// use bevy::prelude::*;
/// let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
/// let mut app = headless_app(clip, 1.0 / 60.0);
/// let agent = app.world_mut().spawn((AgeWalk::from_age(80.0), Transform::default())).id();
/// for _ in 0..120 {
///     app.update();
/// }
/// let head = app.world().get::<WalkerPose>(agent).unwrap().world.positions[16];
/// ```
pub fn headless_app(clip: BaseClip, step_s: f64) -> bevy::app::App {
    headless_app_with_threads(clip, step_s, None)
}

/// As [`headless_app`], with `compute_threads` worker threads for the parallel systems (`None`:
/// one per core, see [`crowd_task_pools`]).
pub fn headless_app_with_threads(
    clip: BaseClip,
    step_s: f64,
    compute_threads: Option<usize>,
) -> bevy::app::App {
    use bevy::prelude::*;
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins.set(crowd_task_pools(compute_threads)),
        TransformPlugin,
        AssetPlugin::default(),
        AgeWalkPlugin::default(),
    ))
    .insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
        std::time::Duration::from_secs_f64(step_s),
    ));
    share_clip(&mut app, clip);
    app
}
