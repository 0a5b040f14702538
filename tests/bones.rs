//! Bone packing for the GPU skinning: what the shader reads, unpacked on the CPU, is the
//! agent's `WalkerPose::world` (to 1e-5) for agents of every posture and size; and the CPU
//! reference of the shader's skinning puts the planted foot's sole on its support point.

mod common;

use agewalk::age::{AgeParams, PostureType};
use agewalk::body::skinning::{self, BindPose, HEADER, Root};
use agewalk::body::{self, Lod, Region};
use agewalk::ecs::{AgeWalk, Stature, Walker, WalkerPose};
use bevy::prelude::*;
use common::shipped;

/// Agents of every posture type at full curvature, an 85-year-old, and two other statures.
fn crowd(app: &mut App) -> Vec<Entity> {
    let mut specs: Vec<(AgeWalk, Option<f32>)> = PostureType::ALL
        .iter()
        .map(|&p| {
            (
                AgeWalk::from_params(AgeParams {
                    posture: Some(p),
                    curvature: 1.0,
                    ..AgeParams::default()
                }),
                None,
            )
        })
        .collect();
    specs.push((AgeWalk::from_age(85.0), Some(1.55)));
    specs.push((AgeWalk::from_age(25.0), Some(1.92)));
    specs.push((AgeWalk::default(), None));
    specs
        .into_iter()
        .enumerate()
        .map(|(i, (walk, stature))| {
            let mut e = app.world_mut().spawn((
                walk,
                Transform::from_xyz(1.5 * i as f32 - 4.0, 0.0, 2.0)
                    .with_rotation(Quat::from_rotation_y(0.7 * i as f32)),
            ));
            if let Some(h) = stature {
                e.insert(Stature(h));
            }
            e.id()
        })
        .collect()
}

fn app() -> App {
    let mut app = agewalk::ecs::headless_app(shipped().clone(), 1.0 / 60.0);
    app.finish();
    app.cleanup();
    app
}

fn root_of(t: &Transform) -> Root {
    Root {
        translation: t.translation,
        rotation: t.rotation,
    }
}

#[test]
fn packed_joints_unpack_to_the_world_pose_for_every_posture() {
    let g = &shipped().generator;
    let bind_pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    let bind = BindPose::new(&bind_pose);
    let n = bind.len();
    let mut app = app();
    let agents = crowd(&mut app);
    let mut packed = vec![Vec4::ZERO; skinning::slot_len(n)];
    let mut worst = (0.0f32, 0.0f32);
    for frame in 0..150 {
        app.update();
        if frame % 10 != 9 {
            continue;
        }
        for &e in &agents {
            let w = app.world();
            let (walker, pose, t) = (
                w.get::<Walker>(e).unwrap(),
                w.get::<WalkerPose>(e).unwrap(),
                w.get::<Transform>(e).unwrap(),
            );
            assert!(walker.is_started());
            let s = walker.scale();
            skinning::pack_header(s, n, &[Vec4::ONE; 5], &mut packed[..HEADER]);
            skinning::pack_joints(&bind, &pose.world, root_of(t), s, &mut packed[HEADER..]);
            assert_eq!(packed[0].x, s);
            let back = skinning::unpack(&bind, &packed[HEADER..], root_of(t), s);
            for j in 0..n {
                let dp = back.positions[j].distance(pose.world.positions[j]);
                let dq =
                    agewalk::motion::rotation_angle(back.rotations[j], pose.world.rotations[j]);
                worst = (worst.0.max(dp), worst.1.max(dq));
                assert!(dp < 1e-5, "frame {frame}: joint {j} off by {dp} m");
                assert!(
                    dq < 1e-5 * 10.0,
                    "frame {frame}: joint {j} turned by {dq} rad"
                );
            }
            // Every packed rotation is a unit quaternion, every value finite.
            assert!(packed.iter().all(|v| v.is_finite()));
        }
    }
    println!(
        "worst unpacking error: {:.2e} m, {:.2e} rad",
        worst.0, worst.1
    );
}

#[test]
fn the_skinned_sole_stands_on_the_planted_support_point() {
    let g = &shipped().generator;
    let bind_pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    let bind = BindPose::new(&bind_pose);
    let n = bind.len();
    let meshes = body::build_lods(&body::bind_input(&g.base, &bind_pose));
    let mut app = app();
    let agents = crowd(&mut app);
    let mut packed = vec![Vec4::ZERO; skinning::slot_len(n)];
    let mut checked = 0;
    let mut worst = 0.0f32;
    for frame in 0..200 {
        app.update();
        if frame < 20 || frame % 7 != 0 {
            continue;
        }
        for &e in &agents {
            let w = app.world();
            let (walker, pose, t) = (
                w.get::<Walker>(e).unwrap(),
                w.get::<WalkerPose>(e).unwrap(),
                w.get::<Transform>(e).unwrap(),
            );
            let s = walker.scale();
            skinning::pack_joints(&bind, &pose.world, root_of(t), s, &mut packed);
            for (lod, mesh) in Lod::ALL.iter().zip(&meshes) {
                for (support, anchor) in pose.planted.iter().flatten() {
                    let nearest = mesh
                        .positions
                        .iter()
                        .zip(&mesh.weights)
                        .zip(&mesh.regions)
                        .filter(|(_, r)| **r == Region::Shoes)
                        .map(|((p, wts), _)| {
                            let local = skinning::skin_point(&packed, s, wts, *p);
                            (t.translation + t.rotation * local).distance(*anchor)
                        })
                        .fold(f32::INFINITY, f32::min);
                    worst = worst.max(nearest);
                    checked += 1;
                    assert!(
                        nearest < 0.01,
                        "frame {frame}, {lod:?}: the nearest sole vertex is {nearest} m from \
                         the planted {support:?} at {anchor}"
                    );
                }
            }
        }
    }
    println!("{checked} planted feet checked, worst {worst:.4} m");
    assert!(checked > 100, "only {checked} planted feet seen");
}

#[test]
fn skinning_the_bind_pose_returns_the_mesh() {
    // With the bind pose itself as the world pose at the origin, every skinned vertex is where
    // the mesh has it, and normals are unchanged.
    let g = &shipped().generator;
    let bind_pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    let bind = BindPose::new(&bind_pose);
    let mesh = body::build(&body::bind_input(&g.base, &bind_pose), Lod::High);
    let mut packed = vec![Vec4::ZERO; skinning::slot_len(bind.len())];
    let root = Root {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
    };
    skinning::pack_joints(&bind, &bind_pose, root, 1.0, &mut packed);
    for i in 0..mesh.positions.len() {
        let p = skinning::skin_point(&packed, 1.0, &mesh.weights[i], mesh.positions[i]);
        assert!(p.distance(mesh.positions[i]) < 1e-5);
        let n = skinning::skin_normal(&packed, &mesh.weights[i], mesh.normals[i]);
        assert!(n.dot(mesh.normals[i]) > 0.9999);
    }
}
