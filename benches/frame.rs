//! One whole frame of the demo app — the walk simulation, the bone-buffer fill and Bevy's
//! render-world CPU work (extract, prepare, queue) — for a crowd drawn two ways:
//!
//! - `frame/agewalk/N`: the skinned bodies (one entity per agent, GPU skinning from one buffer);
//! - `frame/boxes/N`: the old box mannequins (about 25 entities per agent).
//!
//! No window: the camera renders into a 64 × 64 image and looks away from the crowd, so under
//! Mesa's software Vulkan the rasteriser has nearly nothing to do while extraction, uploads and
//! culling still happen. The light casts no shadows (shadow maps would be rasterised). Needs the `demo` feature and a Vulkan adapter (lavapipe is fine):
//! `cargo bench --features demo --bench frame`. Bevy's own skinned path (`frame/bevy_skinned`)
//! is not here yet.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::time::Duration;

use agewalk::crowd::{CrowdConfig, CrowdPlugin};
use agewalk::ecs::{AgeWalkPlugin, BaseClip};
use agewalk::render::{BodyPlugin, BoxMannequinPlugin, OffscreenPlugin};
use bevy::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn app(agents: usize, boxes: bool) -> App {
    let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let mut app = App::new();
    app.add_plugins(agewalk::render::offscreen_plugins())
        .add_plugins(OffscreenPlugin {
            width: 64,
            height: 64,
            frames: u32::MAX,
        })
        .add_plugins((AgeWalkPlugin::default(), CrowdPlugin))
        .insert_resource(CrowdConfig {
            agents,
            half_size: (agents as f32).sqrt() * 0.9,
            ..default()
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
    if boxes {
        app.add_plugins(BoxMannequinPlugin);
    } else {
        app.add_plugins(BodyPlugin);
    }
    agewalk::ecs::share_clip(&mut app, clip);
    app.finish();
    app.cleanup();
    for _ in 0..30 {
        app.update();
    }
    app
}

fn frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(8));
    for n in [1000usize, 10_000] {
        for (name, boxes) in [("agewalk", false), ("boxes", true)] {
            let mut app = app(n, boxes);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| app.update())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, frame);
criterion_main!(benches);
