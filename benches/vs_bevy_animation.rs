//! agewalk against Bevy's own animation stack, headless, in the same run.
//!
//! - `vs_bevy_animation/bevy_animation/N`: the shipped clip's base cycle as a Bevy
//!   `AnimationClip` (a rotation curve per joint and the root's translation, evenly sampled at
//!   the capture's 120 Hz), played by N `AnimationPlayer`s on N skeletons of 31 joint entities
//!   (`ChildOf` hierarchy) through `animate_targets` and transform propagation: plain playback,
//!   no deformation, no foot lock.
//! - `vs_bevy_animation/agewalk/N`: N agents of mixed ages (posture, stride and arm changes)
//!   with the world-space stance lock, the default settings (fingers not computed).
//! - `vs_bevy_animation/agewalk_all_joints/N`: the same with every joint computed
//!   (`AgeWalkSettings::fingers`), the like-for-like joint count.
//!
//! One `app.update()` per iteration at 60 Hz; each app is warmed up first. Run with
//! `cargo bench --no-default-features --bench vs_bevy_animation`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::time::Duration;

use agewalk::ecs::{AgeWalkSettings, BaseClip};
use bevy::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "common/bevy_rig.rs"]
mod bevy_rig;
use bevy_rig::BevyWalk;

const STEP: f64 = 1.0 / 60.0;

fn agewalk_app(clip: &BaseClip, n: usize, fingers: bool) -> App {
    let mut app = agewalk::ecs::headless_app(clip.clone(), STEP);
    app.world_mut().resource_mut::<AgeWalkSettings>().fingers = fingers;
    agewalk::ecs::spawn_age_grid(app.world_mut(), n);
    warm(app)
}

fn bevy_app(clip: &BaseClip, n: usize) -> App {
    let mut app = App::new();
    app.add_plugins((
        // The same task pools as agewalk's headless app: every core computes.
        MinimalPlugins.set(agewalk::ecs::crowd_task_pools(None)),
        TransformPlugin,
        AssetPlugin::default(),
        bevy::animation::AnimationPlugin,
    ))
    .insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
        Duration::from_secs_f64(STEP),
    ));
    let world = app.world_mut();
    let walk = BevyWalk::new(world, clip);
    for i in 0..n {
        let pos = Vec3::new((i % 100) as f32 * 2.0, 0.0, (i / 100) as f32 * 2.0);
        walk.spawn(world, clip, i, pos);
    }
    let mut app = warm(app);
    BevyWalk::check_players_play(&mut app, clip, n);
    app
}

fn warm(mut app: App) -> App {
    app.finish();
    app.cleanup();
    for _ in 0..10 {
        app.update();
    }
    app
}

fn benches(c: &mut Criterion) {
    let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let mut g = c.benchmark_group("vs_bevy_animation");
    g.sample_size(15)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for n in [1000usize, 10000] {
        let mut bevy = bevy_app(&clip, n);
        g.bench_with_input(BenchmarkId::new("bevy_animation", n), &n, |b, _| {
            b.iter(|| bevy.update());
        });
        drop(bevy);
        let mut ours = agewalk_app(&clip, n, false);
        g.bench_with_input(BenchmarkId::new("agewalk", n), &n, |b, _| {
            b.iter(|| ours.update());
        });
        drop(ours);
        let mut all = agewalk_app(&clip, n, true);
        g.bench_with_input(BenchmarkId::new("agewalk_all_joints", n), &n, |b, _| {
            b.iter(|| all.update());
        });
    }
    g.finish();
}

criterion_group!(vs, benches);
criterion_main!(vs);
