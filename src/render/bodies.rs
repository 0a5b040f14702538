//! The crowd's bodies: one entity per agent (its own entity: `Mesh3d`, `MeshMaterial3d`,
//! `MeshTag`, a fixed `Aabb`), no entity per bone. Each frame every agent's joints go from
//! [`WalkerPose::world`] into one flat array (in parallel), which the extract step writes into
//! the GPU storage buffer the body material skins from. The meshes (three levels of detail) are
//! made once per clip from its skeleton ([`crate::body`]); the nearest agents get the finest.

use bevy::asset::RenderAssetUsages;
use bevy::camera::primitives::Aabb;
use bevy::camera::visibility::NoAutoAabb;
use bevy::mesh::MeshTag;
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::render_asset::RenderAssets;
use bevy::render::renderer::RenderQueue;
use bevy::render::storage::{GpuShaderBuffer, ShaderBuffer};
use bevy::render::{Extract, ExtractSchedule, RenderApp};
use bevy::tasks::ComputeTaskPool;
use bevy::transform::TransformSystems;

use super::material::{BodyExtension, BodyLayout, BodyMaterial, SHADER_PATH, body_mesh};
use super::{DECADE_COLOURS, DebugDraw, DebugDrawPlugin, decade_index, drawn_age};
use crate::body::look::{Look, outfit_of};
use crate::body::skinning::{self, BindPose, HEADER, Root};
use crate::body::{self, Lod, Outfit};
use crate::crowd::CrowdAgent;
use crate::ecs::{
    AgeWalk, AgeWalkSystems, AnimateEvery, BaseClip, RateDistances, Walker, WalkerPose,
};

/// Distances (m) beyond which an agent is drawn at the medium and at the low level of detail.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct LodDistances {
    /// High → medium.
    pub medium: f32,
    /// Medium → low.
    pub low: f32,
}

impl Default for LodDistances {
    fn default() -> LodDistances {
        LodDistances {
            medium: 14.0,
            low: 40.0,
        }
    }
}

/// The meshes of one clip's body and what skinning needs of it.
#[derive(Debug)]
pub struct ClipBody {
    revision: u32,
    /// Per [`Outfit`] (trousers, skirt): high, medium, low.
    pub meshes: [[Handle<Mesh>; 3]; 2],
    /// Triangles per outfit and level.
    pub triangles: [[usize; 3]; 2],
    bind: BindPose,
}

impl ClipBody {
    /// The mesh an agent wearing `outfit` is drawn with at `lod`.
    pub fn mesh(&self, outfit: Outfit, lod: Lod) -> Handle<Mesh> {
        let o = match outfit {
            Outfit::Trousers => 0,
            Outfit::Skirt => 1,
        };
        self.meshes[o][lod_index(lod)].clone()
    }
}

/// Shared assets of the bodies: the material, the agents' buffer and each clip's meshes.
#[derive(Resource, Debug)]
pub struct BodyAssets {
    /// The one material every body is drawn with.
    pub material: Handle<BodyMaterial>,
    buffer: Handle<ShaderBuffer>,
    /// Agent slots the buffer holds.
    capacity: usize,
    /// Joints per slot the buffer's layout has room for.
    joints: usize,
    /// Per clip: its body.
    pub clips: HashMap<AssetId<BaseClip>, ClipBody>,
}

/// Every agent's slot, as the shader reads it (`vec4`s), and which agent holds which slot.
#[derive(Resource, Debug, Default)]
pub struct AgentBones {
    /// The flat array, [`BodyAssets`]' layout.
    pub data: Vec<Vec4>,
    /// `vec4`s per slot.
    pub stride: usize,
    /// The agent in each slot.
    slots: Vec<Option<Entity>>,
    free: Vec<u32>,
    of: HashMap<Entity, u32>,
}

impl AgentBones {
    fn take(&mut self, e: Entity) -> u32 {
        if let Some(&s) = self.of.get(&e) {
            return s;
        }
        let s = self.free.pop().unwrap_or_else(|| {
            self.slots.push(None);
            (self.slots.len() - 1) as u32
        });
        self.slots[s as usize] = Some(e);
        self.of.insert(e, s);
        s
    }

    fn release(&mut self, e: Entity) {
        if let Some(s) = self.of.remove(&e) {
            self.slots[s as usize] = None;
            self.free.push(s);
        }
    }

    /// Slots in use or freed (the highest slot + 1).
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True when no agent ever had a slot.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// An agent's body: the clip (and revision) it was made for, its level of detail and its look.
#[derive(Component, Debug)]
pub struct Body {
    clip: (AssetId<BaseClip>, u32),
    lod: Lod,
    outfit: Outfit,
    decade: usize,
    look: [Vec4; 5],
    by_age: [Vec4; 5],
}

/// Draws every agent as a smooth skinned body (one entity per agent, skinned on the GPU from
/// one bone buffer); keeps the debug drawing (skeleton lines, stance markers) and the "colour
/// by age" view.
#[derive(Clone, Debug, Default)]
pub struct BodyPlugin;

/// The bodies' systems, in [`PostUpdate`] after [`AgeWalkSystems::Animate`].
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BodySystems {
    /// Give new agents a body and a slot; free the slots of the gone.
    Attach,
    /// Pick each agent's level of detail.
    Lod,
    /// Pack every agent's joints into [`AgentBones`].
    Fill,
}

impl Plugin for BodyPlugin {
    fn build(&self, app: &mut App) {
        bevy::asset::embedded_asset!(app, "body.wgsl");
        let _ = SHADER_PATH;
        if !app.is_plugin_added::<DebugDrawPlugin>() {
            app.add_plugins(DebugDrawPlugin);
        }
        app.add_plugins(MaterialPlugin::<BodyMaterial>::default())
            .init_resource::<AgentBones>()
            .init_resource::<LodDistances>()
            .init_resource::<RateDistances>()
            .add_systems(Startup, setup)
            .configure_sets(
                PostUpdate,
                (BodySystems::Attach, BodySystems::Lod, BodySystems::Fill)
                    .chain()
                    .after(AgeWalkSystems::Animate)
                    .before(TransformSystems::Propagate),
            )
            .add_systems(
                PostUpdate,
                (
                    (free_slots, attach_bodies, recolour)
                        .chain()
                        .in_set(BodySystems::Attach),
                    (choose_lod, choose_rate).in_set(BodySystems::Lod),
                    fill_bones.in_set(BodySystems::Fill),
                ),
            );
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.add_systems(ExtractSchedule, upload_bones);
        }
    }
}

/// Initial room: agents and joints per agent (grown when exceeded).
const START_CAPACITY: usize = 1024;
const START_JOINTS: usize = 32;

fn setup(
    mut commands: Commands,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
    mut materials: ResMut<Assets<BodyMaterial>>,
) {
    let stride = skinning::slot_len(START_JOINTS);
    let buffer = buffers.add(agents_buffer(START_CAPACITY * stride));
    let material = materials.add(BodyMaterial {
        base: StandardMaterial {
            base_color: Color::WHITE,
            perceptual_roughness: 0.8,
            ..default()
        },
        extension: BodyExtension {
            agents: buffer.clone(),
            layout: layout(stride),
        },
    });
    commands.insert_resource(BodyAssets {
        material,
        buffer,
        capacity: START_CAPACITY,
        joints: START_JOINTS,
        clips: HashMap::default(),
    });
}

fn agents_buffer(vec4s: usize) -> ShaderBuffer {
    ShaderBuffer::with_size(vec4s * 16, RenderAssetUsages::RENDER_WORLD)
}

fn layout(stride: usize) -> BodyLayout {
    BodyLayout {
        stride: stride as u32,
        header: HEADER as u32,
        pad0: 0,
        pad1: 0,
    }
}

/// The box that holds a walking body of `scale` times the clip's size, in the agent's root
/// space (the ground point under the pelvis): arms and legs swing within a metre of it.
fn body_aabb(scale: f32) -> Aabb {
    let s = scale.max(0.5);
    Aabb::from_min_max(
        Vec3::new(-1.1, -0.3, -1.1) * s,
        Vec3::new(1.1, 2.3, 1.1) * s,
    )
}

fn free_slots(mut removed: RemovedComponents<Body>, mut bones: ResMut<AgentBones>) {
    for e in removed.read() {
        bones.release(e);
    }
}

/// An agent as the bodies see it.
type BodyAgent<'a> = (
    Entity,
    &'a AgeWalk,
    &'a Walker,
    Option<&'a CrowdAgent>,
    Option<&'a Body>,
);

/// An agent's colours, its colours by age, its decade and what it wears.
fn look_of(
    e: Entity,
    walk: &AgeWalk,
    crowd: Option<&CrowdAgent>,
) -> ([Vec4; 5], [Vec4; 5], usize, Outfit) {
    let age = drawn_age(walk, crowd);
    let seed = crowd.map_or(e.to_bits(), |c| c.index as u64 ^ 0xA6E_0000);
    let sex = crowd.map(|c| c.sex).or(walk.age().and_then(|a| a.sex));
    let look = Look::of(seed, age, sex);
    let decade = decade_index(age);
    (
        look.linear(),
        look.with_clothes(DECADE_COLOURS[decade]).linear(),
        decade,
        outfit_of(seed, sex),
    )
}

/// Gives every agent a body for its clip (a new one when the clip changes), a slot in the
/// agents' buffer and its look; grows the buffer when the slots or a skeleton outgrow it.
#[allow(clippy::too_many_arguments)]
fn attach_bodies(
    mut commands: Commands,
    mut assets: ResMut<BodyAssets>,
    mut bones: ResMut<AgentBones>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
    mut materials: ResMut<Assets<BodyMaterial>>,
    clips: Res<Assets<BaseClip>>,
    agents: Query<BodyAgent>,
) {
    let mut grown = false;
    for (e, walk, walker, crowd, old) in &agents {
        let Some(key) = walker.clip_key() else {
            continue;
        };
        if old.is_some_and(|b| b.clip == key) {
            continue;
        }
        let Some(base) = clips.get(key.0) else {
            continue;
        };
        let fresh = assets.clips.get(&key.0).is_none_or(|c| c.revision != key.1);
        if fresh {
            let g = &base.generator;
            let pose = body::neutral_pose(g.base.skeleton(), g.deformer.reference());
            let input = body::bind_input(&g.base, &pose);
            let lods = Outfit::ALL.map(|o| body::build_dressed_lods(&input, o));
            let triangles = lods
                .each_ref()
                .map(|l| l.each_ref().map(|m| m.triangle_count()));
            let handles = lods.map(|l| l.map(|m| meshes.add(body_mesh(&m))));
            info!(
                "body for {}: {:?} triangles (trousers, skirt; high, medium, low)",
                base.source.display(),
                triangles
            );
            assets.clips.insert(
                key.0,
                ClipBody {
                    revision: key.1,
                    meshes: handles,
                    triangles,
                    bind: BindPose::new(&pose),
                },
            );
            let joints = g.base.skeleton().len();
            if joints > assets.joints {
                assets.joints = joints;
                grown = true;
            }
        }
        let slot = bones.take(e);
        if slot as usize >= assets.capacity {
            assets.capacity = (2 * assets.capacity).max(slot as usize + 1);
            grown = true;
        }
        let (look, by_age, decade, outfit) = look_of(e, walk, crowd);
        let lod = old.map_or(Lod::Medium, |b| b.lod);
        commands.entity(e).insert((
            Body {
                clip: key,
                lod,
                outfit,
                decade,
                look,
                by_age,
            },
            Mesh3d(assets.clips[&key.0].mesh(outfit, lod)),
            MeshMaterial3d(assets.material.clone()),
            MeshTag(slot),
            body_aabb(walker.scale()),
            NoAutoAabb,
            Visibility::default(),
        ));
    }
    if grown {
        let stride = skinning::slot_len(assets.joints);
        let buffer = buffers.add(agents_buffer(assets.capacity * stride));
        assets.buffer = buffer.clone();
        if let Some(mut m) = materials.get_mut(&assets.material) {
            m.extension.agents = buffer;
            m.extension.layout = layout(stride);
        }
    }
}

fn lod_index(lod: Lod) -> usize {
    match lod {
        Lod::High => 0,
        Lod::Medium => 1,
        Lod::Low => 2,
    }
}

/// Agents whose age may have changed.
type AgeChanged = Or<(Changed<CrowdAgent>, Changed<AgeWalk>)>;

fn recolour(
    assets: Res<BodyAssets>,
    mut agents: Query<
        (
            Entity,
            &AgeWalk,
            Option<&CrowdAgent>,
            &mut Body,
            &mut Mesh3d,
        ),
        AgeChanged,
    >,
) {
    for (e, walk, crowd, mut body, mut mesh) in &mut agents {
        let (look, by_age, decade, outfit) = look_of(e, walk, crowd);
        if decade != body.decade || look != body.look {
            body.look = look;
            body.by_age = by_age;
            body.decade = decade;
        }
        if outfit != body.outfit
            && let Some(clip) = assets.clips.get(&body.clip.0)
        {
            body.outfit = outfit;
            mesh.0 = clip.mesh(outfit, body.lod);
        }
    }
}

/// Switches meshes by the distance to the camera (with a 10 % margin against flicker).
fn choose_lod(
    assets: Res<BodyAssets>,
    distances: Res<LodDistances>,
    cameras: Query<&GlobalTransform, With<Camera3d>>,
    mut agents: Query<(&Transform, &mut Body, &mut Mesh3d)>,
) {
    let Some(eye) = cameras.iter().next().map(|c| c.translation()) else {
        return;
    };
    for (t, mut body, mut mesh) in &mut agents {
        let d = t.translation.distance(eye);
        let wanted = |margin: f32| {
            if d > distances.low * margin {
                Lod::Low
            } else if d > distances.medium * margin {
                Lod::Medium
            } else {
                Lod::High
            }
        };
        // Move only when past the threshold by 10 % either way.
        let lod = match (wanted(1.1), wanted(0.9)) {
            (a, b) if a == b => a,
            _ => body.lod,
        };
        if lod != body.lod
            && let Some(clip) = assets.clips.get(&body.clip.0)
        {
            body.lod = lod;
            mesh.0 = clip.mesh(body.outfit, lod);
        }
    }
}

/// Sets each drawn agent's update rate by its distance to the camera ([`RateDistances`], with
/// a 10 % margin either way); turned off, sets them back to every frame once.
fn choose_rate(
    distances: Res<RateDistances>,
    mut was_on: Local<bool>,
    cameras: Query<&GlobalTransform, With<Camera3d>>,
    mut agents: Query<(&Transform, &mut AnimateEvery), With<Body>>,
) {
    if !distances.is_on() {
        if std::mem::take(&mut *was_on) {
            for (_, mut every) in &mut agents {
                every.set_if_neq(AnimateEvery(1));
            }
        }
        return;
    }
    *was_on = true;
    let Some(eye) = cameras.iter().next().map(|c| c.translation()) else {
        return;
    };
    agents.par_iter_mut().for_each(|(t, mut every)| {
        let rate = distances.rate_at(t.translation.distance(eye), *every);
        every.set_if_neq(rate);
    });
}

/// Packs every agent's joints and header into [`AgentBones`], slots split across the compute
/// threads.
fn fill_bones(
    assets: Res<BodyAssets>,
    draw: Res<DebugDraw>,
    mut bones: ResMut<AgentBones>,
    agents: Query<(&Walker, &WalkerPose, &Transform, &Body)>,
) {
    let stride = skinning::slot_len(assets.joints);
    let bones = &mut *bones;
    bones.stride = stride;
    let len = bones.slots.len() * stride;
    if bones.data.len() != len {
        bones.data.resize(len, Vec4::ZERO);
    }
    let by_age = draw.colour_by_age;
    let slots = &bones.slots;
    let pack = |first: usize, chunk: &mut [Vec4]| {
        for (i, out) in chunk.chunks_exact_mut(stride).enumerate() {
            let Some(e) = slots[first + i] else {
                continue;
            };
            let Ok((walker, pose, t, body)) = agents.get(e) else {
                continue;
            };
            let Some(clip) = assets.clips.get(&body.clip.0) else {
                continue;
            };
            let joints = clip.bind.len();
            if pose.world.positions.len() != joints {
                continue;
            }
            let colours = if by_age { &body.by_age } else { &body.look };
            let (head, rest) = out.split_at_mut(HEADER);
            skinning::pack_header(walker.scale(), joints, colours, head);
            let root = Root {
                translation: t.translation,
                rotation: t.rotation,
            };
            skinning::pack_joints(&clip.bind, &pose.world, root, walker.scale(), rest);
        }
    };
    let threads = ComputeTaskPool::get().thread_num().max(1);
    let per = bones.slots.len().div_ceil(threads).max(64);
    if bones.slots.len() <= per {
        pack(0, &mut bones.data);
        return;
    }
    let pack = &pack;
    ComputeTaskPool::get().scope(|s| {
        for (k, chunk) in bones.data.chunks_mut(per * stride).enumerate() {
            s.spawn(async move { pack(k * per, chunk) });
        }
    });
}

/// Extract: writes the packed slots into the GPU buffer the material binds (once it exists).
fn upload_bones(
    bones: Extract<Res<AgentBones>>,
    assets: Extract<Option<Res<BodyAssets>>>,
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    queue: Res<RenderQueue>,
) {
    let Some(assets) = assets.as_ref() else {
        return;
    };
    let Some(gpu) = buffers.get(&assets.buffer) else {
        return;
    };
    let bytes: &[u8] = bytemuck::cast_slice(&bones.data);
    let n = bytes.len().min(gpu.buffer.size() as usize);
    if n > 0 && bones.stride == skinning::slot_len(assets.joints) {
        queue.write_buffer(&gpu.buffer, 0, &bytes[..n]);
    }
}
