//! The body mesh generator on the shipped skeletons and on the layouts of other studios (no
//! hands, no toes, one spine joint, ...): skin weights, vertices near their bones, every bone of
//! the legs, trunk and arms covered, the standing height, normals pointing out, and the
//! triangle budget of each level of detail.

mod common;

use agewalk::body::{self, BodyMesh, Lod, Region};
use agewalk::locomotion::WalkGenerator;
use agewalk::motion::cycle::{CycleParams, GaitCycle};
use agewalk::motion::{LoadOptions, ModelPose, Side, load_str};
use common::variants;
use glam::Vec3;

/// The shipped clips and every variant layout, as generators.
fn generators() -> Vec<(String, WalkGenerator)> {
    let mut v = vec![
        ("35_01".to_string(), common::shipped().generator.clone()),
        ("07_01".to_string(), common::shipped_07().generator.clone()),
    ];
    for (name, text) in variants::all() {
        let l = load_str(&text, &LoadOptions::default()).unwrap();
        let base = GaitCycle::from_walk(&l.clip, &l.joints, &CycleParams::default()).unwrap();
        v.push((name.to_string(), WalkGenerator::new(base)));
    }
    v
}

/// The segments of joint `j`'s bone: to each child and to its end site.
fn segments(skel: &agewalk::motion::Skeleton, pose: &ModelPose, j: usize) -> Vec<(Vec3, Vec3)> {
    let a = pose.positions[j];
    let mut v: Vec<(Vec3, Vec3)> = skel
        .children(j)
        .iter()
        .map(|&c| (a, pose.positions[c]))
        .collect();
    if skel.joint(j).end_site.is_some() {
        v.push((a, pose.end_site(skel, j)));
    }
    if v.is_empty() {
        v.push((a, a));
    }
    v
}

fn closest_on(seg: (Vec3, Vec3), p: Vec3) -> Vec3 {
    let d = seg.1 - seg.0;
    let t = if d.length_squared() < 1e-12 {
        0.0
    } else {
        ((p - seg.0).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    };
    seg.0 + d * t
}

fn distance_to_bone(
    skel: &agewalk::motion::Skeleton,
    pose: &ModelPose,
    j: usize,
    p: Vec3,
) -> (f32, Vec3) {
    segments(skel, pose, j)
        .into_iter()
        .map(|s| {
            let c = closest_on(s, p);
            (c.distance(p), c)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// The neutral pose's height (as `BaseClip::standing_height_m` measures it).
fn standing_height(g: &WalkGenerator, pose: &ModelPose) -> f32 {
    let skel = g.base.skeleton();
    let top = (0..skel.len())
        .map(|j| pose.positions[j].y.max(pose.end_site(skel, j).y))
        .fold(f32::NEG_INFINITY, f32::max);
    top - g.base.lowest_foot_point(pose)
}

/// The joints that must own vertices: pelvis, head, spine and neck joints whose bone has
/// length, the legs, and the arm joints the skeleton has.
fn required_bones(g: &WalkGenerator, pose: &ModelPose) -> Vec<usize> {
    let j = g.base.joints();
    let mut chain = vec![j.pelvis];
    chain.extend(&j.spine);
    chain.extend(&j.neck);
    chain.push(j.head);
    let mut v = vec![j.pelvis, j.head];
    for w in chain.windows(2) {
        if pose.positions[w[0]].distance(pose.positions[w[1]]) > 0.01 {
            v.push(w[0]);
        }
    }
    for side in Side::BOTH {
        let s = j.side(side);
        v.extend([s.hip, s.knee, s.ankle]);
        v.extend(s.toe);
        v.extend(s.upper_arm);
        v.extend(s.forearm);
        v.extend(s.hand);
    }
    v
}

fn check(name: &str, g: &WalkGenerator, lod: Lod, mesh: &BodyMesh, pose: &ModelPose) {
    let skel = g.base.skeleton();
    let n = mesh.positions.len();
    assert!(
        n > 0 && mesh.indices.len().is_multiple_of(3),
        "{name} {lod:?}: empty mesh"
    );
    assert_eq!(mesh.normals.len(), n);
    assert_eq!(mesh.weights.len(), n);
    assert_eq!(mesh.regions.len(), n);
    assert!(mesh.indices.iter().all(|&i| (i as usize) < n));
    // Weights: at most four, positive, summing to 1, of real joints; near their bones.
    let mut owned = vec![0.0f32; skel.len()];
    let mut worst = 0.0f32;
    for (i, w) in mesh.weights.iter().enumerate() {
        let sum: f32 = w.weights.iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-5,
            "{name} {lod:?}: vertex {i} weights sum to {sum}"
        );
        assert!(w.weights.iter().all(|x| *x >= 0.0));
        assert!(w.pairs().count() <= 4);
        for (j, x) in w.pairs() {
            assert!(j < skel.len());
            owned[j] = owned[j].max(x);
            if x >= 0.05 {
                let (d, _) = distance_to_bone(skel, pose, j, mesh.positions[i]);
                worst = worst.max(d);
                assert!(
                    d < 0.25,
                    "{name} {lod:?}: vertex {i} is {d:.3} m from its bone {} ({x:.2})",
                    skel.joint(j).name
                );
            }
        }
    }
    for j in required_bones(g, pose) {
        assert!(
            owned[j] >= 0.25,
            "{name} {lod:?}: bone {} has no vertices (largest weight {:.2})",
            skel.joint(j).name,
            owned[j]
        );
    }
    // Height: the sole at the lowest foot point, the top at the top of the head.
    let (lo, hi) = mesh.vertical_extent();
    let h = standing_height(g, pose);
    let ground = g.base.lowest_foot_point(pose);
    assert!(
        (lo - ground).abs() < 0.01,
        "{name} {lod:?}: sole at {lo:.3}, ground {ground:.3}"
    );
    assert!(
        ((hi - lo) - h).abs() < 0.03,
        "{name} {lod:?}: mesh height {:.3} m, standing height {h:.3} m",
        hi - lo
    );
    // Normals point out: the closed tubes enclose a positive volume, and nearly every normal
    // points away from the bone its vertex mostly follows.
    assert!(
        mesh.signed_volume() > 0.02,
        "{name} {lod:?}: volume {}",
        mesh.signed_volume()
    );
    let mut out = 0;
    let mut counted = 0;
    for i in 0..n {
        let j = mesh.weights[i].joints[0] as usize;
        let (d, c) = distance_to_bone(skel, pose, j, mesh.positions[i]);
        if d < 0.005 {
            continue;
        }
        counted += 1;
        if mesh.normals[i].dot(mesh.positions[i] - c) > 0.0 {
            out += 1;
        }
    }
    let share = out as f32 / counted as f32;
    assert!(
        share > 0.95,
        "{name} {lod:?}: only {:.1} % of normals point out",
        100.0 * share
    );
    // Every region is there.
    for r in Region::ALL {
        assert!(mesh.regions.contains(&r), "{name} {lod:?}: no {r:?}");
    }
    println!(
        "{name} {lod:?}: {} triangles, {n} vertices, height {:.3} m (standing {h:.3}), farthest \
         vertex from its bone {worst:.3} m, {:.1} % normals out",
        mesh.triangle_count(),
        hi - lo,
        100.0 * share
    );
}

#[test]
fn bodies_of_every_layout_are_well_formed() {
    for (name, g) in generators() {
        let pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
        let input = body::bind_input(&g.base, &pose);
        for outfit in body::Outfit::ALL {
            for lod in Lod::ALL {
                let mesh = body::build_dressed(&input, lod, outfit);
                check(&format!("{name} {outfit:?}"), &g, lod, &mesh, &pose);
            }
        }
    }
}

#[test]
fn levels_of_detail_keep_their_budgets() {
    let g = &common::shipped().generator;
    let pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    for outfit in body::Outfit::ALL {
        let [high, medium, low] =
            body::build_dressed_lods(&body::bind_input(&g.base, &pose), outfit);
        let (h, m, l) = (
            high.triangle_count(),
            medium.triangle_count(),
            low.triangle_count(),
        );
        println!("{outfit:?} triangles: {h} / {m} / {l}");
        assert!((2400..=3600).contains(&h), "{outfit:?} high: {h}");
        assert!((450..=800).contains(&m), "{outfit:?} medium: {m}");
        assert!((80..=190).contains(&l), "{outfit:?} low: {l}");
    }
}

#[test]
fn the_sole_runs_through_the_support_points() {
    use agewalk::motion::contact::Support;
    let g = &common::shipped().generator;
    let pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
    for lod in Lod::ALL {
        let mesh = body::build(&body::bind_input(&g.base, &pose), lod);
        for side in Side::BOTH {
            for support in [Support::Heel, Support::Toe] {
                let target = g.base.support_point(&pose, side, support);
                let d = mesh
                    .positions
                    .iter()
                    .zip(&mesh.regions)
                    .filter(|(_, r)| **r == Region::Shoes)
                    .map(|(p, _)| p.distance(target))
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    d < 0.002,
                    "{lod:?} {side:?} {support:?}: nearest sole vertex {d} m away"
                );
            }
        }
    }
}
