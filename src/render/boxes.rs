//! The old look of an agent, kept as a cheap debug view: a mannequin of boxes (one entity per
//! bone, a sphere for the head) built from the shared skeleton, driven by the agent's world
//! joints, coloured by the decade of its age ([`DECADE_COLOURS`]).

use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::transform::TransformSystems;

use super::{DECADE_COLOURS, DebugDrawPlugin, decade_index, drawn_age};
use crate::crowd::{CrowdAgent, CrowdSystems};
use crate::ecs::{AgeWalk, AgeWalkSystems, BaseClip, Walker, WalkerPose};
use crate::motion::roles::{JointMap, Side};
use crate::motion::skeleton::Skeleton;

/// Where a bone ends.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    Joint(usize),
    /// Along the joint's end site (or, without one, a fixed length along its bone).
    Tip(usize, f32),
}

/// One box of the mannequin: from a joint to an end, with a cross-section (m).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bone {
    from: usize,
    to: End,
    width: f32,
    depth: f32,
    head: bool,
}

/// The bones of the mannequin for a skeleton with these roles.
fn bones(skel: &Skeleton, j: &JointMap) -> Vec<Bone> {
    let b = |from, to, width, depth| Bone {
        from,
        to,
        width,
        depth,
        head: false,
    };
    let mut v = Vec::new();
    let chain: Vec<usize> = std::iter::once(j.pelvis)
        .chain(j.spine.iter().copied())
        .chain([j.neck[0]])
        .collect();
    for w in chain.windows(2) {
        if skel.joint(w[1]).offset.length() > 0.02 {
            v.push(b(w[0], End::Joint(w[1]), 0.30, 0.18));
        }
    }
    v.push(b(j.neck[0], End::Joint(j.head), 0.08, 0.08));
    v.push(Bone {
        from: j.head,
        to: End::Tip(j.head, 0.2),
        width: 0.2,
        depth: 0.2,
        head: true,
    });
    for side in Side::BOTH {
        let s = j.side(side);
        v.push(b(j.pelvis, End::Joint(s.hip), 0.14, 0.16));
        v.push(b(s.hip, End::Joint(s.knee), 0.13, 0.13));
        v.push(b(s.knee, End::Joint(s.ankle), 0.10, 0.10));
        match s.toe {
            Some(t) => {
                v.push(b(s.ankle, End::Joint(t), 0.09, 0.06));
                v.push(b(t, End::Tip(t, 0.05), 0.08, 0.04));
            }
            None => v.push(b(s.ankle, End::Tip(s.ankle, 0.15), 0.09, 0.06)),
        }
        // The arm's joints that are there, each a box to the next (the last to its tip).
        let arm: Vec<(usize, f32)> = [
            s.clavicle.map(|c| (c, 0.09)),
            s.upper_arm.map(|u| (u, 0.085)),
            s.forearm.map(|f| (f, 0.07)),
            s.hand.map(|h| (h, 0.07)),
        ]
        .into_iter()
        .flatten()
        .collect();
        if let Some(&(first, _)) = arm.first() {
            v.push(b(
                *j.spine.last().unwrap_or(&j.pelvis),
                End::Joint(first),
                0.08,
                0.08,
            ));
        }
        for w in arm.windows(2) {
            v.push(b(w[0].0, End::Joint(w[1].0), w[0].1, w[0].1));
        }
        if let Some(&(last, width)) = arm.last() {
            v.push(b(last, End::Tip(last, 0.09), width, 0.03));
        }
    }
    v
}

/// Shared meshes and materials, and the bone list of each clip's skeleton.
#[derive(Resource, Debug)]
pub struct MannequinAssets {
    cube: Handle<Mesh>,
    sphere: Handle<Mesh>,
    /// One material per decade.
    pub palette: Vec<Handle<StandardMaterial>>,
    /// Per clip (and the revision the list was made for): its bones.
    bones: HashMap<AssetId<BaseClip>, (u32, Vec<Bone>)>,
}

/// An agent's mannequin: its bone entities, in bone order, its decade, and the clip (and
/// revision) they were made for.
#[derive(Component, Debug)]
pub struct Mannequin {
    bones: Vec<Entity>,
    decade: usize,
    clip: (AssetId<BaseClip>, u32),
}

/// A bone entity of a mannequin.
#[derive(Component, Debug)]
pub struct MannequinBone;

/// Builds, colours and poses the box mannequins: a cheap debug view, one entity per bone.
#[derive(Clone, Debug, Default)]
pub struct BoxMannequinPlugin;

impl Plugin for BoxMannequinPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<DebugDrawPlugin>() {
            app.add_plugins(DebugDrawPlugin);
        }
        app.add_systems(Startup, setup_assets)
            .add_systems(Update, recolour.after(CrowdSystems::Populate))
            .add_systems(
                PostUpdate,
                (attach_mannequins, pose_mannequins)
                    .chain()
                    .after(AgeWalkSystems::Animate)
                    .before(TransformSystems::Propagate),
            );
    }
}

fn setup_assets(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let palette = DECADE_COLOURS
        .iter()
        .map(|c| {
            materials.add(StandardMaterial {
                base_color: Color::srgb_u8(c[0], c[1], c[2]),
                perceptual_roughness: 0.7,
                ..default()
            })
        })
        .collect();
    commands.insert_resource(MannequinAssets {
        cube: meshes.add(Cuboid::new(1.0, 1.0, 1.0)),
        sphere: meshes.add(Sphere::new(0.5).mesh().uv(16, 12)),
        palette,
        bones: HashMap::default(),
    });
}

/// An agent as the mannequins see it.
type MannequinAgent<'a> = (
    Entity,
    &'a AgeWalk,
    &'a Walker,
    Option<&'a CrowdAgent>,
    Option<&'a Mannequin>,
);

/// Gives every agent a mannequin for its clip's skeleton, and a new one when its clip changes
/// (another clip, a hot reload): the bone list is made per clip and revision.
fn attach_mannequins(
    mut commands: Commands,
    mut assets: ResMut<MannequinAssets>,
    clips: Res<Assets<BaseClip>>,
    agents: Query<MannequinAgent>,
) {
    for (e, walk, walker, crowd, old) in &agents {
        let Some(key) = walker.clip_key() else {
            continue;
        };
        if old.is_some_and(|m| m.clip == key) {
            continue;
        }
        let Some(base) = clips.get(key.0) else {
            continue;
        };
        let fresh = assets
            .bones
            .get(&key.0)
            .is_none_or(|(rev, _)| *rev != key.1);
        if fresh {
            let cycle = base.cycle();
            assets
                .bones
                .insert(key.0, (key.1, bones(cycle.skeleton(), cycle.joints())));
        }
        if let Some(m) = old {
            for &b in &m.bones {
                commands.entity(b).despawn();
            }
        }
        let decade = decade_index(drawn_age(walk, crowd));
        let specs = &assets.bones[&key.0].1;
        let bones: Vec<Entity> = specs
            .iter()
            .map(|b| {
                let mesh = if b.head {
                    assets.sphere.clone()
                } else {
                    assets.cube.clone()
                };
                commands
                    .spawn((
                        MannequinBone,
                        Mesh3d(mesh),
                        MeshMaterial3d(assets.palette[decade].clone()),
                        Transform::default(),
                        ChildOf(e),
                    ))
                    .id()
            })
            .collect();
        commands.entity(e).insert((
            Mannequin {
                bones,
                decade,
                clip: key,
            },
            Visibility::default(),
        ));
    }
}

/// Agents whose age may have changed.
type AgeChanged = Or<(Changed<CrowdAgent>, Changed<AgeWalk>)>;

fn recolour(
    assets: Res<MannequinAssets>,
    mut agents: Query<(&AgeWalk, Option<&CrowdAgent>, &mut Mannequin), AgeChanged>,
    mut materials: Query<&mut MeshMaterial3d<StandardMaterial>, With<MannequinBone>>,
) {
    for (walk, crowd, mut m) in &mut agents {
        let decade = decade_index(drawn_age(walk, crowd));
        if decade == m.decade {
            continue;
        }
        m.decade = decade;
        for &b in &m.bones {
            if let Ok(mut mat) = materials.get_mut(b) {
                mat.0 = assets.palette[decade].clone();
            }
        }
    }
}

fn pose_mannequins(
    assets: Res<MannequinAssets>,
    clips: Res<Assets<BaseClip>>,
    agents: Query<(&WalkerPose, &Transform, &Mannequin)>,
    mut bone_transforms: Query<&mut Transform, (With<MannequinBone>, Without<Mannequin>)>,
) {
    for (pose, agent_t, m) in &agents {
        let (Some(base), Some((_, specs))) = (clips.get(m.clip.0), assets.bones.get(&m.clip.0))
        else {
            continue;
        };
        let skel = base.cycle().skeleton();
        let w = &pose.world;
        if w.positions.len() != skel.len() || specs.len() != m.bones.len() {
            continue;
        }
        let to_local = agent_t.compute_affine().inverse();
        let right = agent_t.rotation * Vec3::X;
        for (spec, &e) in specs.iter().zip(&m.bones) {
            let a = w.positions[spec.from];
            let b = match spec.to {
                End::Joint(j) => w.positions[j],
                End::Tip(j, len) => match skel.joint(j).end_site {
                    Some(tip) => w.positions[j] + w.rotations[j] * tip,
                    None => {
                        let dir = skel.parent(j).map_or(Vec3::Y, |p| {
                            (w.positions[j] - w.positions[p]).normalize_or(Vec3::Y)
                        });
                        w.positions[j] + dir * len
                    }
                },
            };
            let axis = b - a;
            let len = axis.length();
            let Ok(mut t) = bone_transforms.get_mut(e) else {
                continue;
            };
            if !len.is_finite() || len < 1e-4 {
                t.scale = Vec3::splat(1e-4);
                continue;
            }
            let y = axis / len;
            let x = (right - y * right.dot(y)).normalize_or(y.any_orthonormal_vector());
            let world = Transform {
                translation: (a + b) * 0.5,
                rotation: Quat::from_mat3(&Mat3::from_cols(x, y, x.cross(y))),
                scale: if spec.head {
                    Vec3::splat(spec.width)
                } else {
                    Vec3::new(spec.width, len, spec.depth)
                },
            };
            let local = Transform::from_matrix(Mat4::from(to_local) * world.to_matrix());
            *t = if spec.head {
                Transform {
                    scale: Vec3::splat(spec.width),
                    ..local
                }
            } else {
                local
            };
        }
    }
}
