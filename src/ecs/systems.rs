//! The systems of [`super::AgeWalkPlugin`], in the order of [`super::AgeWalkSystems`]. Each is
//! a parallel pass over the agents that touches only that agent's components, so results do not
//! depend on thread scheduling.

use bevy::prelude::*;
use glam::Quat;

use super::components::{AgeWalk, Walker, WalkerPose};
use super::plugin::{AgeWalkSettings, ClipLoadStatus};
use crate::age::{AgeParams, PostureType};
use crate::locomotion::{FootLock, LockInput};
use crate::motion::forward_kinematics;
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
    mut agents: Query<(Entity, &AgeWalk, &mut Walker)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    for (entity, walk, mut walker) in &mut agents {
        if walker.resolved.as_ref() == Some(walk) {
            continue;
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
    }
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
        let tempo = w.current.tempo * w.tempo_scale.clamp(0.25, 4.0);
        w.phase = (w.phase + dt * tempo / cycle).rem_euclid(1.0);
    });
}

fn wrap_angle(a: f32) -> f32 {
    let a = if a.is_finite() { a } else { 0.0 };
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// Samples the shared base cycle at each agent's phase (and the undeformed pose's forward
/// kinematics, which gives the ground heights).
pub fn sample_cycle(
    clip: super::plugin::SharedClip,
    mut agents: Query<(&Walker, &mut WalkerPose)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let cycle = base.cycle();
    agents.par_iter_mut().for_each(|(w, mut p)| {
        if w.resolved.is_none() {
            return;
        }
        let p = &mut *p;
        cycle.sample(w.phase, &mut p.sample);
        forward_kinematics(cycle.skeleton(), &p.sample, &mut p.base_model);
    });
}

/// Deforms each sampled pose by the agent's current parameters.
pub fn deform_pose(clip: super::plugin::SharedClip, mut agents: Query<(&Walker, &mut WalkerPose)>) {
    let Some(base) = clip.get() else {
        return;
    };
    let generator = &base.generator;
    agents.par_iter_mut().for_each(|(w, mut p)| {
        if w.resolved.is_none() {
            return;
        }
        let p = &mut *p;
        generator.deformer.deform(
            &generator.base,
            &p.sample,
            &w.current,
            &mut p.pose,
            &mut p.scratch,
        );
    });
}

/// Forward kinematics of each deformed pose, in the agent's model space.
pub fn pose_kinematics(
    clip: super::plugin::SharedClip,
    mut agents: Query<(&Walker, &mut WalkerPose)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let skel = base.cycle().skeleton();
    agents.par_iter_mut().for_each(|(w, mut p)| {
        if w.resolved.is_none() {
            return;
        }
        let p = &mut *p;
        forward_kinematics(skel, &p.pose, &mut p.model);
    });
}

/// The world-space stance lock: the pivot foot stays where it was planted and the body goes
/// where the feet put it (or, with the lock off, the clip's root motion carries the body). The
/// first frame places the agent's pelvis over its [`Transform`]'s position, on the ground at the
/// transform's height.
pub fn stance_lock(
    clip: super::plugin::SharedClip,
    settings: Res<AgeWalkSettings>,
    mut agents: Query<(&AgeWalk, &mut Walker, &mut WalkerPose, &Transform)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let generator = &base.generator;
    let cycle = &generator.base;
    agents
        .par_iter_mut()
        .for_each(|(walk, mut w, mut p, transform)| {
            if w.resolved.is_none() {
                return;
            }
            let w = &mut *w;
            let p = &mut *p;
            let heading = Quat::from_rotation_y(w.heading);
            let lock = w.lock.get_or_insert_with(|| {
                let root = heading * p.model.positions[0];
                FootLock::new(
                    Vec3::new(
                        transform.translation.x - root.x,
                        0.0,
                        transform.translation.z - root.z,
                    ),
                    heading,
                )
            });
            if !w.started {
                w.started = true;
            }
            lock.set_heading(heading);
            let ground = *p.ground.get_or_insert(transform.translation.y);
            let input = LockInput {
                base: cycle,
                flexion_axis: generator.deformer.flexion_axis(),
                base_model: &p.base_model,
                support: [
                    cycle.support_at(Side::Left, w.phase),
                    cycle.support_at(Side::Right, w.phase),
                ],
                support_speed: [
                    cycle.support_speed_at(Side::Left, w.phase),
                    cycle.support_speed_at(Side::Right, w.phase),
                ],
                dt: w.step,
                travel_velocity: cycle.stride()
                    * (1.0 - w.current.stride_reduction)
                    * (w.current.tempo * w.tempo_scale)
                    / cycle.duration(),
                height_bias: ground - cycle.ground_y(),
            };
            if walk.in_place {
                let still = LockInput {
                    travel_velocity: Vec3::ZERO,
                    ..input
                };
                lock.root_motion(&still, &p.model);
                p.planted = [None, None];
                p.pivot = None;
            } else if walk.lock && settings.lock {
                lock.apply(&input, &mut p.pose, &mut p.model);
                p.planted = [lock.held(Side::Left), lock.held(Side::Right)];
                p.pivot = lock.anchor().map(|(s, _)| s);
            } else {
                lock.root_motion(&input, &p.model);
                p.planted = [None, None];
                p.pivot = None;
            }
        });
}

/// Writes each agent's joints into the world and its [`Transform`] (the pelvis's position,
/// turned to the heading).
pub fn write_transforms(
    clip: super::plugin::SharedClip,
    mut agents: Query<(&mut Walker, &mut WalkerPose, &mut Transform)>,
) {
    let Some(base) = clip.get() else {
        return;
    };
    let pelvis = base.cycle().joints().pelvis;
    agents
        .par_iter_mut()
        .for_each(|(mut w, mut p, mut transform)| {
            let w = &mut *w;
            let Some(lock) = &w.lock else { return };
            let p = &mut *p;
            let n = p.model.positions.len();
            p.world.positions.resize(n, Vec3::ZERO);
            p.world.rotations.resize(n, Quat::IDENTITY);
            let heading = lock.heading();
            for j in 0..n {
                p.world.positions[j] = lock.to_world(p.model.positions[j]);
                p.world.rotations[j] = heading * p.model.rotations[j];
            }
            let here = p.world.positions[pelvis];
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
}

/// Posture types in the order a crowd's mix lists them (for UIs and tests).
pub const POSTURES: [Option<PostureType>; 5] = [
    None,
    Some(PostureType::Extended),
    Some(PostureType::SShaped),
    Some(PostureType::Flexed),
    Some(PostureType::HandOnKnee),
];
