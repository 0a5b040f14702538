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
use bevy::animation::{AnimatedBy, AnimationTargetId, animated_field};
use bevy::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

const STEP: f64 = 1.0 / 60.0;

fn agewalk_app(clip: &BaseClip, n: usize, fingers: bool) -> App {
    let mut app = agewalk::ecs::headless_app(clip.clone(), STEP);
    app.world_mut().resource_mut::<AgeWalkSettings>().fingers = fingers;
    agewalk::ecs::spawn_age_grid(app.world_mut(), n);
    warm(app)
}

fn bevy_app(clip: &BaseClip, n: usize) -> App {
    let cycle = clip.cycle();
    let skel = cycle.skeleton();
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
    // Target ids hash each joint's root-to-joint path of names.
    let paths: Vec<Vec<Name>> = (0..skel.len())
        .map(|j| {
            let mut path = vec![Name::new(skel.joint(j).name.clone())];
            let mut p = skel.parent(j);
            while let Some(q) = p {
                path.push(Name::new(skel.joint(q).name.clone()));
                p = skel.parent(q);
            }
            path.reverse();
            path
        })
        .collect();
    let ids: Vec<AnimationTargetId> = paths
        .iter()
        .map(|p| AnimationTargetId::from_names(p.iter()))
        .collect();
    let frames = cycle.frame_count();
    let duration = cycle.duration();
    let domain = Interval::new(0.0, duration).unwrap();
    let mut anim = AnimationClip::default();
    // The loop closes on frame 0.
    let root_t: Vec<Vec3> = (0..=frames)
        .map(|f| cycle.translations(f % frames)[0])
        .collect();
    anim.add_curve_to_target(
        ids[0],
        AnimatableCurve::new(
            animated_field!(Transform::translation),
            SampleAutoCurve::new(domain, root_t).unwrap(),
        ),
    );
    for (j, id) in ids.iter().enumerate() {
        let rot: Vec<Quat> = (0..=frames)
            .map(|f| cycle.rotations(f % frames)[j])
            .collect();
        anim.add_curve_to_target(
            *id,
            AnimatableCurve::new(
                animated_field!(Transform::rotation),
                SampleAutoCurve::new(domain, rot).unwrap(),
            ),
        );
    }
    let world = app.world_mut();
    let anim = world.resource_mut::<Assets<AnimationClip>>().add(anim);
    let (graph, node) = AnimationGraph::from_clip(anim);
    let graph = world.resource_mut::<Assets<AnimationGraph>>().add(graph);
    for i in 0..n {
        let mut player = AnimationPlayer::default();
        player
            .play(node)
            .repeat()
            .seek_to((i as f32 * 0.618).fract() * duration);
        let pos = Vec3::new((i % 100) as f32 * 2.0, 0.0, (i / 100) as f32 * 2.0);
        let root = world
            .spawn((
                player,
                AnimationGraphHandle(graph.clone()),
                Transform::from_translation(pos),
            ))
            .id();
        let mut entities: Vec<Entity> = Vec::with_capacity(skel.len());
        for (j, id) in ids.iter().enumerate() {
            let parent = skel.parent(j).map_or(root, |p| entities[p]);
            let e = world
                .spawn((
                    Transform::from_translation(skel.joint(j).offset),
                    *id,
                    AnimatedBy(root),
                    ChildOf(parent),
                    paths[j].last().unwrap().clone(),
                ))
                .id();
            entities.push(e);
        }
    }
    let mut app = warm(app);
    // The players really play: a knee's rotation moves from one update to the next.
    let knee = cycle.joints().left.knee;
    let name = Name::new(skel.joint(knee).name.clone());
    let mut q = app.world_mut().query::<(&Name, &Transform)>();
    let mut rot = |app: &mut App| -> Vec<Quat> {
        q.iter(app.world())
            .filter(|(nm, _)| **nm == name)
            .map(|(_, t)| t.rotation)
            .collect()
    };
    let before = rot(&mut app);
    app.update();
    let after = rot(&mut app);
    assert_eq!(before.len(), n);
    let moved = before.iter().zip(&after).filter(|(a, b)| a != b).count();
    assert!(moved == n, "only {moved} of {n} players animate their knee");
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
