//! The systems of [`super::AgeWalkPlugin`], in the order of [`super::AgeWalkSystems`]. Each is
//! a parallel pass over the agents that touches only that agent's components (per-thread
//! scratch buffers carry nothing from one agent to the next), so results do not depend on
//! thread scheduling.

use bevy::prelude::*;
use bevy::utils::Parallel;
use glam::Quat;

use super::components::{AgeWalk, Walker, WalkerPose};
use super::plugin::{AgeWalkSettings, ClipLoadStatus};
use crate::age::{AgeParams, JointSet, ModelScratch, PostureType};
use crate::locomotion::{FootLock, LockInput};
use crate::motion::ModelPose;
use crate::motion::roles::Side;

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// The parameters part-way (`t` in 0..1) from `a` to `b`. A change of posture type goes through
/// curvature 0: the old type straightens in the first half, the new one bends in the second.
pub fn blend_params(a: &AgeParams, b: &AgeParams, t: f32) -> AgeParams {
    let t = t.clamp(0.0, 1.0);
    let (posture, curvature) = if a.posture == b.posture {
        (
            b.posture,
            lerp(a.effective_curvature(), b.effective_curvature(), t),
        )
    } else if t < 0.5 {
        (a.posture, a.effective_curvature() * (1.0 - 2.0 * t))
    } else {
        (b.posture, b.effective_curvature() * (2.0 * t - 1.0))
    };
    AgeParams {
        posture,
        curvature,
        stride_reduction: lerp(a.stride_reduction, b.stride_reduction, t),
        arm_reduction: Some(lerp(a.arm(), b.arm(), t)),
        tempo: lerp(a.tempo, b.tempo, t),
    }
}

/// Keeps the load status of the shared clip, logging a failure once with its file and line.
pub fn track_clip_load(
    clip: super::plugin::SharedClip,
    server: Res<AssetServer>,
    mut status: ResMut<ClipLoadStatus>,
) {
    let Some(handle) = clip.handle() else { return };
    let error = match server.get_load_state(handle) {
        Some(bevy::asset::LoadState::Failed(e)) => Some(e.to_string()),
        _ => None,
    };
    if error.is_some() && status.error != error {
        error!(
            "agewalk: the walk clip could not be loaded: {}",
            error.as_deref().unwrap_or("")
        );
    }
    let loaded = clip.get().is_some();
    if status.loaded != loaded || status.error != error {
        status.loaded = loaded;
        status.error = error;
    }
}

/// Turns each [`AgeWalk`] into target parameters (through the clip's age model for an age) and
/// starts the blend towards them; the first time, the agent starts with them.
pub fn resolve_params(
    clip: super::plugin::SharedClip,
    settings: Res<AgeWalkSettings>,
    mut agents: Query<(Entity, Ref<AgeWalk>, &mut Walker)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    agents
        .par_iter_mut()
        .for_each(|(entity, walk, mut walker)| {
            // Most frames change nothing: skip without touching the walker mutably.
            if walker.resolved.is_some() && !walk.is_changed() {
                return;
            }
            let walk = &*walk;
            if walker.resolved.as_ref() == Some(walk) {
                return;
            }
            let wanted = match walk.age {
                Some(a) => base.age_model.params(a.years, a.sex, a.seed),
                None => walk.params,
            };
            let (target, notes) = wanted.clamped();
            for n in notes {
                warn!("agewalk: agent {entity}: {n}");
            }
            if walker.started && settings.blend_s > 0.0 {
                walker.from = walker.current;
                walker.blend = 0.0;
            } else {
                walker.from = target;
                walker.current = target;
                walker.blend = 1.0;
            }
            walker.target = target;
            walker.resolved = Some(walk.clone());
        });
}

/// Advances each agent's clock: the time step (capped, so a hitch slows rather than teleports),
/// the parameter blend, the turn towards the desired heading and the gait phase.
pub fn advance_phase(
    time: Res<Time>,
    clip: super::plugin::SharedClip,
    settings: Res<AgeWalkSettings>,
    mut agents: Query<&mut Walker>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let cycle = base.cycle().duration();
    let dt = time.delta_secs().clamp(0.0, settings.max_step_s);
    agents.par_iter_mut().for_each(|mut w| {
        if w.resolved.is_none() {
            return;
        }
        w.step = dt;
        if w.blend < 1.0 {
            w.blend = if settings.blend_s > 0.0 {
                (w.blend + dt / settings.blend_s).min(1.0)
            } else {
                1.0
            };
            w.current = blend_params(&w.from, &w.target, w.blend);
        }
        // Turn on one foot only: in double support the body cannot turn about one planted foot
        // without dragging the other.
        let single = base.cycle().support_at(Side::Left, w.phase).is_some()
            != base.cycle().support_at(Side::Right, w.phase).is_some();
        if single {
            let turn = wrap_angle(w.desired_heading - w.heading);
            let max = w.turn_rate.max(0.0) * dt;
            w.heading = wrap_angle(w.heading + turn.clamp(-max, max));
        }
        // The phase accumulates in f64 (an f32 sum drifted 5e-4 cycles an hour in the soak);
        // a phase set from outside since the last frame restarts it.
        let tempo = w.current.tempo * w.tempo_scale.clamp(0.25, 4.0);
        if w.phase.to_bits() != w.phase_written.to_bits() {
            w.phase_acc = f64::from(w.phase);
        }
        w.phase_acc =
            (w.phase_acc + f64::from(dt) * f64::from(tempo) / f64::from(cycle)).rem_euclid(1.0);
        let phase = w.phase_acc as f32;
        w.phase = if phase < 1.0 { phase } else { 0.0 };
        w.phase_written = w.phase;
    });
}

fn wrap_angle(a: f32) -> f32 {
    let a = if a.is_finite() { a } else { 0.0 };
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// Per-thread buffers of [`animate`]: the frame's model pose and the deformation's scratch
/// (one set per worker thread, not per agent).
#[derive(Default)]
pub struct AnimateScratch {
    model: ModelPose,
    deform: ModelScratch,
}

/// One pass per agent, in parallel: sample the shared base cycle at the agent's phase, deform
/// it by the agent's current parameters (prepared once per change), forward kinematics, the
/// world-space stance lock (or root motion with the lock off) and the joints in the world
/// ([`super::WalkerPose::world`]), then the agent's [`Transform`] (the pelvis's position,
/// turned to the heading) and its measured speed. The pivot foot stays where it was planted and
/// the body goes where the feet put it; the first frame places the agent's pelvis over its
/// [`Transform`]'s position, on the ground at the transform's height.
pub fn animate(
    clip: super::plugin::SharedClip,
    settings: Res<AgeWalkSettings>,
    scratch: Local<Parallel<AnimateScratch>>,
    mut agents: Query<(&AgeWalk, &mut Walker, &mut WalkerPose, &mut Transform)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let generator = &base.generator;
    let cycle = &generator.base;
    let deformer = &generator.deformer;
    let pelvis = cycle.joints().pelvis;
    agents
        .par_iter_mut()
        .for_each(|(walk, mut w, mut p, mut transform)| {
            if w.resolved.is_none() {
                return;
            }
            let w = &mut *w;
            let p = &mut *p;
            if w.prepared_for != Some(w.current) {
                deformer.prepare(&w.current, &mut w.prepared);
                w.prepared_for = Some(w.current);
            }
            scratch.scope(|s| {
                let model = &mut s.model;
                let joint_set = if settings.fingers {
                    JointSet::All
                } else {
                    JointSet::NoFingers
                };
                deformer.deform_model(cycle, w.phase, &w.prepared, joint_set, &mut s.deform, model);
                let heading = Quat::from_rotation_y(w.heading);
                let lock = w.lock.get_or_insert_with(|| {
                    let root = heading * model.positions[0];
                    FootLock::new(
                        Vec3::new(
                            transform.translation.x - root.x,
                            0.0,
                            transform.translation.z - root.z,
                        ),
                        heading,
                    )
                });
                w.started = true;
                lock.set_heading(heading);
                let ground = *p.ground.get_or_insert(transform.translation.y);
                let params = w.prepared.params();
                let input = LockInput::at_phase(
                    cycle,
                    deformer.flexion_axis(),
                    w.phase,
                    w.step,
                    cycle.stride()
                        * (1.0 - params.stride_reduction)
                        * (params.tempo * w.tempo_scale)
                        / cycle.duration(),
                    ground - cycle.ground_y(),
                );
                if walk.in_place {
                    let still = LockInput {
                        travel_velocity: Vec3::ZERO,
                        ..input
                    };
                    lock.root_motion(&still, model);
                    p.planted = [None, None];
                    p.pivot = None;
                } else if walk.lock && settings.lock {
                    lock.apply(&input, model);
                    p.planted = [lock.held(Side::Left), lock.held(Side::Right)];
                    p.pivot = lock.anchor().map(|(s, _)| s);
                } else {
                    lock.root_motion(&input, model);
                    p.planted = [None, None];
                    p.pivot = None;
                }
                // Into the world.
                let n = model.positions.len();
                let world = &mut p.world;
                world.positions.resize(n, Vec3::ZERO);
                world.rotations.resize(n, Quat::IDENTITY);
                // The heading is a turn about +Y: two multiply-adds per point.
                let offset = lock.offset();
                let (sin, cos) = w.heading.sin_cos();
                for (out, &m) in world.positions.iter_mut().zip(&model.positions) {
                    *out = Vec3::new(
                        cos * m.x + sin * m.z + offset.x,
                        m.y + offset.y,
                        cos * m.z - sin * m.x + offset.z,
                    );
                }
                // A turn about +Y times a rotation, written out: (0, s, 0, c) · (x, y, z, w).
                let (hs, hc) = (0.5 * w.heading).sin_cos();
                for (out, m) in world.rotations.iter_mut().zip(&model.rotations) {
                    *out = Quat::from_xyzw(
                        hc * m.x + hs * m.z,
                        hc * m.y + hs * m.w,
                        hc * m.z - hs * m.x,
                        hc * m.w - hs * m.y,
                    );
                }
                // The agent's own transform and its speed over the ground.
                let here = world.positions[pelvis];
                if let Some(last) = w.last_pelvis
                    && w.step > 0.0
                {
                    let v = Vec2::new(here.x - last.x, here.z - last.z).length() / w.step;
                    let k = (w.step / 2.0).min(1.0);
                    w.speed = if w.speed == 0.0 {
                        v
                    } else {
                        w.speed + (v - w.speed) * k
                    };
                }
                w.last_pelvis = Some(here);
                let t = Transform::from_translation(here).with_rotation(heading);
                if *transform != t {
                    *transform = t;
                }
            });
        });
}

/// Posture types in the order a crowd's mix lists them (for UIs and tests).
pub const POSTURES: [Option<PostureType>; 5] = [
    None,
    Some(PostureType::Extended),
    Some(PostureType::SShaped),
    Some(PostureType::Flexed),
    Some(PostureType::HandOnKnee),
];
