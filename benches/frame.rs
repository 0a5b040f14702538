//! One whole frame of the demo app — the walk simulation, the bone-buffer fill and Bevy's
//! render-world CPU work (extract, prepare, queue) — for a crowd drawn two ways:
//!
//! - `frame/agewalk/N`: the skinned bodies (one entity per agent, GPU skinning from one buffer);
//! - `frame/agewalk_separation/N`: the same steered by the former separation rule instead of
//!   the demo's collision-free speed model (until 2026-12-25 the demo's; a baseline in the
//!   same run);
//! - `frame/agewalk_no_detour/N`: the demo's steering without the way round people standing
//!   (`CrowdDynamics::detour` off: what routing round costs in the frame);
//! - `frame/agewalk_rate_lod/N`: `frame/agewalk` with the demo's update-rate level of detail
//!   (`RateDistances::DEMO`: walks beyond 20 m from the camera computed every 2nd frame,
//!   beyond 40 m every 4th); `frame/agewalk` computes every walk every frame, the headline;
//! - `frame/boxes/N`: the old box mannequins (about 25 entities per agent);
//! - `frame/bevy_skinned/N`: Bevy's own path for the same bodies: the base cycle as an
//!   `AnimationClip` played by an `AnimationPlayer` on each agent's 31 joint entities, the
//!   body's finest level of detail (the same humanoid mesh, Bevy's joint attributes) as a
//!   `SkinnedMesh` of those joints, one shared `StandardMaterial`; plain playback (no ageing, no
//!   lock, no steering), so it does less simulation than `frame/agewalk`;
//! - `frame/agewalk_walk_only/N`: our walkers on a grid without the crowd's steering, with our
//!   bodies: the like-for-like of `bevy_skinned` (ageing and the lock on top);
//! - `frame/walk_no_draw/N`: the same walkers, nothing drawn (the simulation, the schedule and
//!   an empty render world): subtracted from `agewalk_walk_only`, what drawing costs.
//!
//! No window: the camera renders into a 64 × 64 image and looks away from the crowd, so under
//! Mesa's software Vulkan the rasteriser has nearly nothing to do while extraction, uploads and
//! culling still happen. The light casts no shadows (shadow maps would be rasterised). Needs the `demo` feature and a Vulkan adapter (lavapipe is fine):
//! `cargo bench --features demo --bench frame`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::time::Duration;

use agewalk::crowd::{CrowdConfig, CrowdDynamics, CrowdPlugin, Steering};
use agewalk::ecs::{AgeWalkPlugin, BaseClip};
use agewalk::render::{BodyPlugin, BoxMannequinPlugin, OffscreenPlugin, RateDistances};
use bevy::mesh::skinning::{SkinnedMesh, SkinnedMeshInverseBindposes};
use bevy::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "common/bevy_rig.rs"]
mod bevy_rig;
use bevy_rig::BevyWalk;

/// How a frame's crowd is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Drawn {
    /// The crowd demo (steering) with our bodies.
    Bodies,
    /// The same steered by the former separation rule.
    BodiesSeparation,
    /// The demo's steering without the way round people standing.
    BodiesNoDetour,
    /// The demo with far walks computed less often.
    BodiesRateLod,
    /// The same with the box mannequins.
    Boxes,
    /// Bevy's animation and skinning.
    BevySkinned,
    /// Walkers on a grid (no steering) with our bodies: like for like with `BevySkinned`.
    WalkOnly,
    /// The same walkers, nothing drawn: the simulation and an empty render world.
    WalkNoDraw,
}

/// The offscreen app with its camera (looking away from the crowd) and light, at 60 Hz.
fn offscreen_app() -> App {
    let mut app = App::new();
    app.add_plugins(agewalk::render::offscreen_plugins())
        .add_plugins(OffscreenPlugin {
            width: 64,
            height: 64,
            frames: u32::MAX,
        })
        .insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
            Duration::from_secs_f64(1.0 / 60.0),
        ))
        .add_systems(Startup, |mut commands: Commands| {
            commands.spawn((
                // No shadow maps: under a software rasteriser they would rasterise every body
                // four times (one per cascade) and swamp the CPU work measured here.
                DirectionalLight::default(),
                Transform::from_xyz(10.0, 20.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
            ));
            // Looking straight up: the crowd is behind the camera.
            commands.spawn((
                Camera3d::default(),
                Transform::from_xyz(0.0, 3.0, 0.0).looking_at(Vec3::new(0.0, 10.0, 0.1), Vec3::Z),
            ));
        });
    app
}

fn app(agents: usize, drawn: Drawn) -> App {
    let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    if drawn == Drawn::BevySkinned {
        return bevy_skinned_app(&clip, agents);
    }
    let mut app = offscreen_app();
    if matches!(drawn, Drawn::WalkOnly | Drawn::WalkNoDraw) {
        app.add_plugins(AgeWalkPlugin::default());
        if drawn == Drawn::WalkOnly {
            app.add_plugins(BodyPlugin);
        }
        agewalk::ecs::share_clip(&mut app, clip);
        agewalk::ecs::spawn_age_grid(app.world_mut(), agents);
        return warm(app);
    }
    app.add_plugins((AgeWalkPlugin::default(), CrowdPlugin))
        .insert_resource(CrowdConfig {
            agents,
            half_size: (agents as f32).sqrt() * 0.9,
            ..default()
        });
    if drawn == Drawn::BodiesSeparation {
        app.insert_resource(CrowdDynamics {
            steering: Steering::Separation,
            ..default()
        });
    }
    if drawn == Drawn::BodiesNoDetour {
        app.insert_resource(CrowdDynamics {
            detour: false,
            ..default()
        });
    }
    if drawn == Drawn::Boxes {
        app.add_plugins(BoxMannequinPlugin);
    } else {
        app.add_plugins(BodyPlugin);
    }
    if drawn == Drawn::BodiesRateLod {
        app.insert_resource(RateDistances::DEMO);
    }
    agewalk::ecs::share_clip(&mut app, clip);
    warm(app)
}

fn warm(mut app: App) -> App {
    app.finish();
    app.cleanup();
    for _ in 0..30 {
        app.update();
    }
    app
}

/// Bevy's skinned path: per agent an animated rig of joint entities and a `SkinnedMesh` of the
/// body, bound in the same neutral pose as ours.
fn bevy_skinned_app(clip: &BaseClip, agents: usize) -> App {
    let mut app = offscreen_app();
    let g = &clip.generator;
    let pose = agewalk::body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    let [body, _, _] = agewalk::body::build_lods(&agewalk::body::bind_input(&g.base, &pose));
    let mesh = agewalk::render::bevy_skinned_body_mesh(&body);
    // A joint's inverse bind pose: the inverse of its model transform in the bind pose.
    let inverse_bindposes: Vec<Mat4> = pose
        .positions
        .iter()
        .zip(&pose.rotations)
        .map(|(&t, &r)| Mat4::from_rotation_translation(r, t).inverse())
        .collect();
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<Mesh>>().add(mesh);
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from_color(Color::srgb(0.6, 0.5, 0.45)));
    let inverse_bindposes = world
        .resource_mut::<Assets<SkinnedMeshInverseBindposes>>()
        .add(SkinnedMeshInverseBindposes::from(inverse_bindposes));
    let walk = BevyWalk::new(world, clip);
    let side = (agents as f32).sqrt().ceil() as usize;
    for i in 0..agents {
        let pos = Vec3::new((i % side) as f32 * 1.8, 0.0, (i / side) as f32 * 1.8);
        let joints = walk.spawn(world, clip, i, pos);
        world.spawn((
            Mesh3d(mesh.clone()),
            MeshMaterial3d(material.clone()),
            SkinnedMesh {
                inverse_bindposes: inverse_bindposes.clone(),
                joints,
            },
            Transform::from_translation(pos),
        ));
    }
    let mut app = warm(app);
    BevyWalk::check_players_play(&mut app, clip, agents);
    app
}

fn frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    for n in [1000usize, 10_000] {
        for (name, drawn) in [
            ("agewalk", Drawn::Bodies),
            ("agewalk_separation", Drawn::BodiesSeparation),
            ("agewalk_no_detour", Drawn::BodiesNoDetour),
            ("agewalk_rate_lod", Drawn::BodiesRateLod),
            ("boxes", Drawn::Boxes),
            ("bevy_skinned", Drawn::BevySkinned),
            ("agewalk_walk_only", Drawn::WalkOnly),
            ("walk_no_draw", Drawn::WalkNoDraw),
        ] {
            let mut app = app(n, drawn);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| app.update());
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
