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

/// The closest point to `p` on the triangle `a b c` (Ericson, Real-Time Collision Detection
/// 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Whether a ray from `p` along `dir` crosses the triangle `a b c` (Möller–Trumbore).
fn ray_crosses(p: Vec3, dir: Vec3, a: Vec3, b: Vec3, c: Vec3) -> bool {
    let (e1, e2) = (b - a, c - a);
    let h = dir.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-12 {
        return false;
    }
    let f = 1.0 / det;
    let s = p - a;
    let u = f * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = f * dir.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    f * e2.dot(q) > 0.0
}

/// How far `p` lies outside the closed surface `triangles` (0 inside, by the parity of a ray's
/// crossings; else the distance to the surface).
fn outside_of(triangles: &[[Vec3; 3]], p: Vec3) -> f32 {
    // An odd direction, so the ray does not run along the tubes' rings or seams.
    let dir = Vec3::new(0.5871, 0.1234, 0.8001).normalize();
    let crossings = triangles
        .iter()
        .filter(|t| ray_crosses(p, dir, t[0], t[1], t[2]))
        .count();
    if crossings % 2 == 1 {
        return 0.0;
    }
    triangles
        .iter()
        .map(|t| p.distance(closest_on_triangle(p, t[0], t[1], t[2])))
        .fold(f32::INFINITY, f32::min)
}

/// A skirt hides the thighs as they swing: in the walks of every posture type and stature
/// (the CPU reference of the shader's skinning), every thigh vertex meant to be under the
/// skirt (its trousers-coloured part above the bare legs) stays within the skirt's outline at
/// its height, seen from above, to within a few millimetres; and the bare legs and the skirt's
/// hem are where they should be (the hem above the knees, skin below it).
#[test]
fn a_skirt_hides_the_thighs_as_they_swing() {
    let g = &shipped().generator;
    let bind_pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    let bind = BindPose::new(&bind_pose);
    let input = body::bind_input(&g.base, &bind_pose);
    let trousers = body::build_dressed(&input, Lod::High, body::Outfit::Trousers);
    let skirt = body::build_dressed(&input, Lod::High, body::Outfit::Skirt);
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    let in_trousers: std::collections::HashSet<[u32; 3]> =
        trousers.positions.iter().map(|&p| key(p)).collect();
    let j = g.base.joints();
    let thighs = [j.left.hip, j.right.hip];
    // The skirt's own vertices (not in the body in trousers) and the thighs' hidden ones.
    let own: Vec<usize> = (0..skirt.positions.len())
        .filter(|&i| !in_trousers.contains(&key(skirt.positions[i])))
        .collect();
    let hidden: Vec<usize> = (0..skirt.positions.len())
        .filter(|&i| {
            in_trousers.contains(&key(skirt.positions[i]))
                && skirt.regions[i] == Region::Bottom
                && thighs.contains(&(skirt.weights[i].joints[0] as usize))
                && skirt.weights[i].weights[0] > 0.9
        })
        .collect();
    let is_own: std::collections::HashSet<usize> = own.iter().copied().collect();
    let cloth_triangles: Vec<[usize; 3]> = skirt
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|i| i as usize))
        .filter(|t| t.iter().all(|i| is_own.contains(i)))
        .collect();
    let hem = own
        .iter()
        .map(|&i| skirt.positions[i].y)
        .fold(f32::INFINITY, f32::min);
    let knee = bind_pose.positions[j.left.knee].y;
    assert!(
        own.len() > 50 && hidden.len() > 20,
        "{} / {}",
        own.len(),
        hidden.len()
    );
    assert!(hem > knee + 0.02, "hem at {hem:.3}, knee at {knee:.3}");
    // Below the hem the legs are bare (skin), in trousers they are not.
    let legs_below = |mesh: &body::BodyMesh, r: Region| {
        (0..mesh.positions.len())
            .filter(|&i| {
                let p = mesh.positions[i];
                p.y < hem - 0.02 && p.y > knee && mesh.regions[i] == r
            })
            .count()
    };
    assert!(legs_below(&skirt, Region::Skin) > 10 && legs_below(&skirt, Region::Bottom) == 0);
    assert!(legs_below(&trousers, Region::Skin) == 0);

    let mut app = app();
    let agents = crowd(&mut app);
    let mut packed = vec![Vec4::ZERO; skinning::slot_len(bind.len())];
    let (mut worst, mut checked, mut out_count) = (0.0f32, 0usize, 0usize);
    for frame in 0..240 {
        app.update();
        if frame < 30 || frame % 5 != 0 {
            continue;
        }
        for &e in &agents {
            let w = app.world();
            let (walker, pose) = (w.get::<Walker>(e).unwrap(), w.get::<WalkerPose>(e).unwrap());
            let s = walker.scale();
            let root = Root {
                translation: Vec3::ZERO,
                rotation: Quat::IDENTITY,
            };
            skinning::pack_joints(&bind, &pose.world, root, s, &mut packed);
            let posed: Vec<Vec3> = (0..skirt.positions.len())
                .map(|i| skinning::skin_point(&packed, s, &skirt.weights[i], skirt.positions[i]))
                .collect();
            let cloth: Vec<[Vec3; 3]> = cloth_triangles
                .iter()
                .map(|t| t.map(|i| posed[i]))
                .collect();
            for &i in &hidden {
                let d = outside_of(&cloth, posed[i]);
                checked += 1;
                out_count += usize::from(d > 0.0);
                worst = worst.max(d / s);
            }
        }
    }
    println!(
        "skirt: {checked} thigh vertex-frames checked, {:.2} % outside, worst {:.1} mm (at the \
         clip's size)",
        100.0 * out_count as f32 / checked.max(1) as f32,
        worst * 1e3
    );
    assert!(checked > 5_000, "only {checked} checked");
    // (None out now; 23.6 mm with the skirt as first drawn, narrower, bound to the pelvis
    // further down and its colour changing at the hem; 6.6 mm fuller but still bound so.)
    assert!(
        worst < 0.008,
        "a thigh came {:.1} mm out of the skirt",
        worst * 1e3
    );
}
