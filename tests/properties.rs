//! Property tests (proptest) over random valid parameters and random skeleton proportions:
//! generated walks keep their bones, stay finite, keep their feet on the ground and planted;
//! clips survive the BVH writer; the ECS never lets a bad parameter reach a transform.
//!
//! Case counts are proptest's `PROPTEST_CASES` (default per test below); a failure prints the
//! smallest case proptest could shrink it to.

use std::sync::OnceLock;

use agewalk::age::{AgeParams, PostureType};
use agewalk::gait;
use agewalk::locomotion::WalkGenerator;
use agewalk::motion::contact;
use agewalk::motion::cycle::{CycleParams, GaitCycle};
use agewalk::motion::skeleton::{Axis, Channel, Channels, Joint};
use agewalk::motion::{Clip, LoadOptions, LoadedClip, Skeleton, bvh, load_file, rotation_angle};
use glam::{EulerRot, Quat, Vec3};
use proptest::prelude::*;

fn shipped() -> &'static LoadedClip {
    static W: OnceLock<LoadedClip> = OnceLock::new();
    W.get_or_init(|| {
        load_file(
            agewalk::asset_path(agewalk::SHIPPED_CLIP),
            &LoadOptions::default(),
        )
        .unwrap()
    })
}

/// Body proportions relative to the captured subject.
#[derive(Clone, Copy, Debug)]
struct Proportions {
    size: f32,
    leg: f32,
    trunk: f32,
    arm: f32,
}

/// The shipped walk on a differently built body: thigh, shank and foot bones scaled by `leg`,
/// spine and neck by `trunk`, upper and lower arms by `arm`, everything (and the root's path)
/// by `size`. Same joint angles, same joint order.
fn reproportioned(walk: &LoadedClip, p: Proportions) -> Clip {
    let clip = &walk.clip;
    let j = &walk.joints;
    let skel = clip.skeleton();
    let mut factor = vec![1.0f32; skel.len()];
    for side in [&j.left, &j.right] {
        factor[side.knee] = p.leg;
        factor[side.ankle] = p.leg;
        if let Some(t) = side.toe {
            factor[t] = p.leg;
        }
        for j in side.forearm.into_iter().chain(side.hand) {
            factor[j] = p.arm;
        }
    }
    for &s in j.spine.iter().skip(1).chain(&j.neck).chain([&j.head]) {
        factor[s] = p.trunk;
    }
    let joints: Vec<Joint> = skel
        .joints()
        .iter()
        .enumerate()
        .map(|(i, jt)| Joint {
            offset: jt.offset * factor[i] * p.size,
            end_site: jt.end_site.map(|e| e * p.size),
            ..jt.clone()
        })
        .collect();
    let new_skel = Skeleton::new(joints).unwrap();
    let n = skel.len();
    let mut rotations = Vec::with_capacity(clip.frame_count() * n);
    let mut translations = Vec::with_capacity(clip.frame_count() * n);
    for f in 0..clip.frame_count() {
        rotations.extend_from_slice(clip.rotations(f));
        for (i, t) in clip.translations(f).iter().enumerate() {
            translations.push(if i == 0 {
                *t * p.size
            } else {
                new_skel.joint(i).offset
            });
        }
    }
    Clip::new(new_skel, clip.frame_time(), rotations, translations).unwrap()
}

fn proportions() -> impl Strategy<Value = Proportions> {
    (0.8f32..1.2, 0.88f32..1.12, 0.85f32..1.15, 0.85f32..1.15).prop_map(
        |(size, leg, trunk, arm)| Proportions {
            size,
            leg,
            trunk,
            arm,
        },
    )
}

fn params() -> impl Strategy<Value = AgeParams> {
    let posture = prop_oneof![
        Just(None),
        Just(Some(PostureType::Extended)),
        Just(Some(PostureType::SShaped)),
        Just(Some(PostureType::Flexed)),
        Just(Some(PostureType::HandOnKnee)),
    ];
    (
        (
            posture,
            0.0f32..=1.0,
            -0.25f32..=1.0,
            proptest::option::of(-0.25f32..=1.0),
            0.5f32..=1.5,
        ),
        (0.5f32..=2.0, -0.05f32..=0.15, 0.5f32..=1.5),
    )
        .prop_map(
            |(
                (posture, curvature, stride_reduction, arm_reduction, tempo),
                (double_support, step_width, foot_clearance),
            )| AgeParams {
                posture,
                curvature,
                stride_reduction,
                arm_reduction,
                tempo,
                double_support,
                step_width,
                foot_clearance,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// On any body and with any valid parameters: every bone keeps its length, nothing is NaN
    /// or infinite, no foot point goes more than 5 mm under the base cycle's ground, and the
    /// planted feet slide under 8 mm/s (measured by `gait` at the heel points the lock holds;
    /// the shipped body stays under 3.2 mm/s, the worst body found so far read 5.4 mm/s: the
    /// measure counts the heel-to-toe roll, the lock's anchors themselves hold to 0.003 mm).
    #[test]
    fn generated_walks_keep_bones_ground_and_plants(body in proportions(), p in params()) {
        let clip = reproportioned(shipped(), body);
        let base = GaitCycle::from_walk(&clip, &shipped().joints, &CycleParams::default())
            .map_err(|e| TestCaseError::fail(format!("{body:?}: {e}")))?;
        let g = WalkGenerator::new(base);
        let walk = g.generate(&p, 2);
        let skel = walk.skeleton();
        let ground = g.base.ground_y();
        for (f, m) in contact::model_poses(&walk).iter().enumerate() {
            prop_assert!(m.is_finite(), "frame {}", f);
            for (j, joint) in skel.joints().iter().enumerate().skip(1) {
                let len = (m.positions[j] - m.positions[joint.parent.unwrap()]).length();
                let want = joint.offset.length();
                prop_assert!((len - want).abs() <= 2e-5 * want.max(0.01), "frame {} joint {}: {} vs {}", f, j, len, want);
            }
            let low = g.base.lowest_foot_point(m);
            prop_assert!(low >= ground - 0.005, "frame {}: a foot {:.1} mm under the ground", f, (ground - low) * 1e3);
        }
        // The slide is measured where the walk still walks: with under a quarter of its stride
        // left, a slow swing is not told from a plant by the contact detector (stepping on the
        // spot), and the measure reads the swing. (Measuring it there too when the swing is at
        // least the clip's height was tried: proptest found 13.9 mm/s at a stride reduction of
        // 0.89 with clearance 1.34, tempo 0.5 and double support 0.5 on a small body — the case
        // in properties.proptest-regressions, reported as an open problem, not understood yet.)
        if p.stride_reduction <= 0.75 {
            let r = gait::analyze(&walk, g.base.joints(), &g.base.contact_params())
                .map_err(|e| TestCaseError::fail(format!("{p:?}: {e}")))?;
            prop_assert!(r.foot_slide_mm_s < 8.0, "slide {} mm/s", r.foot_slide_mm_s);
        }
    }
}

/// A random skeleton: a tree of 1-11 joints in depth-first order (the only order a BVH file can
/// hold: each joint's parent is on the path from the root to the joint before it), each with
/// three rotation channels in a random order (the root also with positions), random offsets
/// and end sites.
fn skeleton() -> impl Strategy<Value = Skeleton> {
    let orders = [
        [Axis::X, Axis::Y, Axis::Z],
        [Axis::X, Axis::Z, Axis::Y],
        [Axis::Y, Axis::X, Axis::Z],
        [Axis::Y, Axis::Z, Axis::X],
        [Axis::Z, Axis::X, Axis::Y],
        [Axis::Z, Axis::Y, Axis::X],
    ];
    proptest::collection::vec(
        (
            any::<prop::sample::Index>(),
            0usize..6,
            prop::array::uniform3(-50.0f32..50.0),
            any::<bool>(),
        ),
        1..12,
    )
    .prop_map(move |rows| {
        let mut path: Vec<usize> = Vec::new();
        let joints: Vec<Joint> = rows
            .iter()
            .enumerate()
            .map(|(i, (parent, order, offset, tip))| {
                let rot = orders[*order].map(|a| match a {
                    Axis::X => Channel::Xrotation,
                    Axis::Y => Channel::Yrotation,
                    Axis::Z => Channel::Zrotation,
                });
                let mut list = Vec::new();
                if i == 0 {
                    list.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
                }
                list.extend(rot);
                let parent = (i > 0).then(|| {
                    let depth = parent.index(path.len());
                    path.truncate(depth + 1);
                    path[depth]
                });
                path.push(i);
                Joint {
                    name: format!("joint {i}"),
                    parent,
                    offset: Vec3::from_array(*offset),
                    channels: Channels::new(list).unwrap(),
                    end_site: tip.then(|| Vec3::from_array(*offset) * 0.5),
                }
            })
            .collect();
        Skeleton::new(joints).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// `parse(write(clip))` is the clip: the same skeleton (names, parents, channels, offsets)
    /// and frame time, and every sample within 1e-4° and 1e-5 of its size, for random
    /// skeletons, channel orders and rotations (gimbal lock included).
    #[test]
    fn written_clips_read_back_the_same(skel in skeleton(), frames in 1usize..6, seed in any::<u64>()) {
        let mut rng = seed | 1;
        let mut u = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 40) as f32 / (1u64 << 24) as f32
        };
        let n = skel.len();
        let mut rotations = Vec::new();
        let mut translations = Vec::new();
        for _ in 0..frames {
            for j in 0..n {
                let q = if u() < 0.2 {
                    // Gimbal lock: the middle angle at ±90°.
                    Quat::from_euler(EulerRot::ZYX, u() * 6.0 - 3.0, std::f32::consts::FRAC_PI_2, u() * 6.0 - 3.0)
                } else {
                    Quat::from_euler(EulerRot::ZYX, u() * 6.0 - 3.0, u() * 3.0 - 1.5, u() * 6.0 - 3.0)
                };
                rotations.push(q.normalize());
                translations.push(if j == 0 {
                    Vec3::new(u() * 200.0 - 100.0, u() * 100.0, u() * 200.0 - 100.0)
                } else {
                    skel.joint(j).offset
                });
            }
        }
        let clip = Clip::new(skel.clone(), 1.0 / 120.0, rotations, translations).unwrap();
        let back = bvh::parse(&bvh::write(&clip)).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(back.frame_count(), frames);
        prop_assert!((back.frame_time() - clip.frame_time()).abs() < 1e-9);
        prop_assert_eq!(back.skeleton().len(), n);
        for (a, b) in skel.joints().iter().zip(back.skeleton().joints()) {
            prop_assert_eq!(&a.name, &b.name);
            prop_assert_eq!(a.parent, b.parent);
            prop_assert_eq!(&a.channels, &b.channels);
            prop_assert!((a.offset - b.offset).length() <= 1e-5 * a.offset.length().max(1.0));
            prop_assert_eq!(a.end_site.is_some(), b.end_site.is_some());
        }
        for f in 0..frames {
            for j in 0..n {
                let angle = rotation_angle(clip.rotations(f)[j], back.rotations(f)[j]).to_degrees();
                prop_assert!(angle < 1e-4, "frame {} joint {}: {}°", f, j, angle);
                let (t, tb) = (clip.translations(f)[j], back.translations(f)[j]);
                prop_assert!((t - tb).length() <= 1e-5 * t.length().max(1.0), "frame {} joint {}: {:?} vs {:?}", f, j, t, tb);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Whatever an agent is given (out of range, infinite or NaN), it walks with clamped
    /// parameters and every joint it writes is finite.
    #[test]
    fn no_parameter_reaches_a_transform_as_nan(
        raw in proptest::collection::vec(
            (prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(-1e9f32), -2.0f32..3.0], prop_oneof![Just(f32::NAN), -2.0f32..3.0], prop_oneof![Just(f32::NEG_INFINITY), 0.0f32..3.0]),
            4..8,
        )
    ) {
        use agewalk::ecs::{AgeWalk, WalkerPose};
        use bevy::prelude::*;
        static CLIP: OnceLock<agewalk::ecs::BaseClip> = OnceLock::new();
        let clip = CLIP.get_or_init(|| agewalk::ecs::BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap());
        let mut app = agewalk::ecs::headless_app(clip.clone(), 1.0 / 30.0);
        for (i, (curvature, stride_reduction, tempo)) in raw.iter().enumerate() {
            app.world_mut().spawn((
                AgeWalk::from_params(AgeParams {
                    posture: Some(PostureType::ALL[i % 4]),
                    curvature: *curvature,
                    stride_reduction: *stride_reduction,
                    arm_reduction: Some(*stride_reduction * 2.0),
                    tempo: *tempo,
                    ..AgeParams::default()
                }),
                Transform::from_xyz(i as f32 * 2.0, 0.0, 0.0),
            ));
        }
        for _ in 0..40 {
            app.update();
        }
        let mut q = app.world_mut().query::<(&WalkerPose, &Transform)>();
        for (p, t) in q.iter(app.world()) {
            prop_assert!(!p.world.positions.is_empty());
            prop_assert!(p.world.is_finite());
            prop_assert!(t.translation.is_finite() && t.rotation.is_finite());
        }
    }
}
