//! The walkers' whole frame (resolve → phase → sample → deform → FK → stance lock → write),
//! headless, for a crowd of mixed ages, and the two ways of handing joints to a renderer.
//!
//! - `crowd_update/agewalk/N`: one `app.update()` with N agents (joints in each agent's
//!   `WalkerPose` buffer), the deformation four agents at a time in SIMD lanes;
//! - `crowd_update/agewalk_scalar/N`: the same with each agent deformed alone
//!   (`AgeWalkSettings::lanes` off), the baseline in the same run;
//! - `joint_output/entities/N`: the same plus copying every joint into its own entity's
//!   `GlobalTransform` (31 joint entities per agent), the alternative to the buffer;
//! - `crowd_update_lod/{every_1,every_2,every_4,mixed}/N`: the update-rate level of detail
//!   (`AnimateEvery`), never the headline figure: every agent computed every frame (the
//!   baseline in the same run), every 2nd, every 4th frame, and a crowd as a camera sees it
//!   (a quarter near at every frame, a quarter at every 2nd, half far at every 4th).
//!
//! Run with `cargo bench --bench ecs`.

#![allow(
    missing_docs,
    reason = "criterion's macros generate undocumented items"
)]

use std::time::Duration;

use agewalk::ecs::{AgeWalkSystems, BaseClip, WalkerPose};
use bevy::prelude::*;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

/// The joint entities of one agent, in skeleton order.
#[derive(Component)]
struct JointEntities(Vec<Entity>);

fn copy_to_joint_entities(
    agents: Query<(&WalkerPose, &JointEntities)>,
    mut joints: Query<&mut GlobalTransform>,
) {
    for (pose, ents) in &agents {
        for (j, &e) in ents.0.iter().enumerate() {
            if let (Ok(mut gt), Some(p), Some(r)) = (
                joints.get_mut(e),
                pose.world.positions.get(j),
                pose.world.rotations.get(j),
            ) {
                *gt = GlobalTransform::from(Transform::from_translation(*p).with_rotation(*r));
            }
        }
    }
}

fn crowd(clip: &BaseClip, n: usize, joint_entities: bool) -> App {
    crowd_with(clip, n, joint_entities, true)
}

/// A crowd whose agent `i` is computed every `every(i)`th frame.
fn crowd_every(clip: &BaseClip, n: usize, every: impl Fn(usize) -> u8) -> App {
    let mut app = agewalk::ecs::headless_app(clip.clone(), 1.0 / 60.0);
    let agents = agewalk::ecs::spawn_age_grid(app.world_mut(), n);
    for (i, agent) in agents.into_iter().enumerate() {
        app.world_mut()
            .entity_mut(agent)
            .insert(agewalk::ecs::AnimateEvery(every(i)));
    }
    app.finish();
    app.cleanup();
    for _ in 0..10 {
        app.update();
    }
    app
}

fn crowd_with(clip: &BaseClip, n: usize, joint_entities: bool, lanes: bool) -> App {
    let mut app = agewalk::ecs::headless_app(clip.clone(), 1.0 / 60.0);
    app.world_mut()
        .resource_mut::<agewalk::ecs::AgeWalkSettings>()
        .lanes = lanes;
    let joints = clip.cycle().skeleton().len();
    let agents = agewalk::ecs::spawn_age_grid(app.world_mut(), n);
    for agent in agents {
        if joint_entities {
            let ents: Vec<Entity> = (0..joints)
                .map(|_| app.world_mut().spawn(GlobalTransform::default()).id())
                .collect();
            app.world_mut()
                .entity_mut(agent)
                .insert(JointEntities(ents));
        }
    }
    if joint_entities {
        app.add_systems(
            PostUpdate,
            copy_to_joint_entities.after(AgeWalkSystems::Animate),
        );
    }
    app.finish();
    app.cleanup();
    for _ in 0..10 {
        app.update();
    }
    app
}

fn benches(c: &mut Criterion) {
    let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let mut g = c.benchmark_group("crowd_update");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    for n in [1000, 10000, 20000, 50000] {
        let mut app = crowd(&clip, n, false);
        g.bench_with_input(BenchmarkId::new("agewalk", n), &n, |b, _| {
            b.iter(|| app.update());
        });
        drop(app);
        let mut app = crowd_with(&clip, n, false, false);
        g.bench_with_input(BenchmarkId::new("agewalk_scalar", n), &n, |b, _| {
            b.iter(|| app.update());
        });
    }
    g.finish();
    let mut g = c.benchmark_group("crowd_update_lod");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    type Mix = fn(usize) -> u8;
    let mixes: [(&str, Mix); 4] = [
        ("every_1", |_| 1),
        ("every_2", |_| 2),
        ("every_4", |_| 4),
        // Near, middle, far: 1, 2, 4, 4 in turn.
        ("mixed", |i| [1, 2, 4, 4][i % 4]),
    ];
    for n in [10000, 20000, 50000] {
        for (name, mix) in mixes {
            let mut app = crowd_every(&clip, n, mix);
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| app.update());
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("joint_output");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    let n = 1000;
    let mut buffer = crowd(&clip, n, false);
    g.bench_with_input(BenchmarkId::new("buffer", n), &n, |b, _| {
        b.iter(|| buffer.update());
    });
    let mut entities = crowd(&clip, n, true);
    g.bench_with_input(BenchmarkId::new("entities", n), &n, |b, _| {
        b.iter(|| entities.update());
    });
    g.finish();
}

criterion_group!(ecs, benches);
criterion_main!(ecs);
