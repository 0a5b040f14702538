//! The systems of [`super::AgeWalkPlugin`], in the order of [`super::AgeWalkSystems`]. Each is
//! a parallel pass over the agents that touches only that agent's components (per-thread
//! scratch buffers carry nothing from one agent to the next), so results do not depend on
//! thread scheduling. The fused [`animate`] pass is split into named steps (`place_at_spawn`,
//! `follow_teleport`, `move_feet`, `write_world_joints`, `write_transform`) that it calls in
//! order.

use bevy::prelude::*;
use bevy::utils::Parallel;
use glam::Quat;

use super::asset::BaseClip;
use super::components::{
    AgeWalk, AnimateEvery, ClipKey, GaitState, RateStep, SPEED_FACTOR_RANGE, SPEED_RESPONSE_S,
    START_SPEED_MPS, STOP_SPEED_MPS, Stature, TURN_ON_SPOT_ABOVE_RAD, TURN_ON_SPOT_AFTER_S,
    TURN_ON_SPOT_CADENCE, TURN_ON_SPOT_WITHIN_RAD, TURN_WISH_FRAMES, WALK_OFF_ABOVE_RAD,
    WALK_OFF_WITHIN_RAD, WalkClip, WalkMode, WalkSteering, Walker, WalkerPose,
};
use super::plugin::{AgeWalkSettings, ClipLoadStatus, ClipRevisions, SharedClip};
use crate::age::stature::{SCALE_RANGE, froude_tempo, stature_m};
use crate::age::{AgeParams, JointSet, LANES, LaneScratch, ModelScratch, PostureType};
use crate::locomotion::{FootLock, LegSolves, LockInput, smoothstep};
use crate::motion::ModelPose;
use crate::motion::contact::Support;
use crate::motion::cycle::GaitCycle;
use crate::motion::roles::Side;

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// The parameters part-way (`t` in 0..1) from `a` to `b`, eased (smoothstep) so that nothing
/// starts or stops moving abruptly: the body hangs from the planted foot, so a parameter that
/// changed at a constant rate from one frame to the next would jolt the pelvis. A change of
/// posture type goes through curvature 0: the old type straightens in the first half, the new
/// one bends in the second, each eased.
pub fn blend_params(a: &AgeParams, b: &AgeParams, t: f32) -> AgeParams {
    let t = t.clamp(0.0, 1.0);
    let e = smoothstep(t);
    let (posture, curvature) = if a.posture == b.posture {
        (
            b.posture,
            lerp(a.effective_curvature(), b.effective_curvature(), e),
        )
    } else if t < 0.5 {
        (
            a.posture,
            a.effective_curvature() * (1.0 - smoothstep(2.0 * t)),
        )
    } else {
        (
            b.posture,
            b.effective_curvature() * smoothstep(2.0 * t - 1.0),
        )
    };
    AgeParams {
        posture,
        curvature,
        stride_reduction: lerp(a.stride_reduction, b.stride_reduction, e),
        arm_reduction: Some(lerp(a.arm(), b.arm(), e)),
        tempo: lerp(a.tempo, b.tempo, e),
        double_support: lerp(a.double_support, b.double_support, e),
        step_width: lerp(a.step_width, b.step_width, e),
        foot_clearance: lerp(a.foot_clearance, b.foot_clearance, e),
    }
}

/// Keeps the load status of the shared clip, logging a failure once with its file and line.
pub fn track_clip_load(
    clip: SharedClip,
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

/// Counts each clip's changes ([`AssetEvent`] added, modified, removed) in [`ClipRevisions`]:
/// agents bound to an older revision are re-bound by [`resolve_params`].
pub fn track_clip_changes(
    mut events: MessageReader<AssetEvent<BaseClip>>,
    mut revisions: ResMut<ClipRevisions>,
) {
    for event in events.read() {
        let id = match *event {
            AssetEvent::Added { id } | AssetEvent::Modified { id } | AssetEvent::Removed { id } => {
                id
            }
            _ => continue,
        };
        let r = revisions.0.entry(id).or_insert(0);
        *r = r.wrapping_add(1);
    }
}

/// An agent as [`resolve_params`] sees it.
type ResolveAgent<'a> = (
    Entity,
    Ref<'a, AgeWalk>,
    Option<&'a WalkClip>,
    Option<Ref<'a, Stature>>,
    &'a mut Walker,
);

/// Binds each agent to its clip (its [`WalkClip`], else the shared [`super::AgeWalkClip`]) and
/// turns its [`AgeWalk`] into target parameters (through that clip's age model for an age),
/// starting the blend towards them; the first time, the agent starts with them. An agent whose
/// clip changed (another clip, a hot reload, a replaced asset) is re-bound: its deformation is
/// prepared again for the new skeleton and its age resolved by the new clip's model, while its
/// planted feet stay where they are. An agent whose clip is not loaded (or was removed) waits.
pub fn resolve_params(
    clips: SharedClip,
    revisions: Res<ClipRevisions>,
    settings: Res<AgeWalkSettings>,
    mut agents: Query<ResolveAgent>,
) {
    let shared = clips.handle().map(|h| (h.id(), revisions.get(h.id())));
    agents
        .par_iter_mut()
        .for_each(|(entity, walk, own, stature, mut walker)| {
            let key = match own {
                Some(c) => ClipKey {
                    id: c.0.id(),
                    revision: revisions.get(c.0.id()),
                },
                None => match shared {
                    Some((id, revision)) => ClipKey { id, revision },
                    None => return,
                },
            };
            // Most frames change nothing: skip without touching the walker mutably.
            let stature_changed = stature.as_ref().is_some_and(|s| s.is_changed());
            if !walk.is_changed()
                && !stature_changed
                && walker.resolved.as_ref().is_some_and(|r| r.1 == key)
            {
                return;
            }
            let walk = *walk;
            let height = stature.map(|s| s.0);
            let height_bits = height.map(f32::to_bits);
            if walker.resolved == Some((walk, key, height_bits)) {
                return;
            }
            let Some(base) = clips.assets().get(key.id) else {
                return; // not loaded yet, or removed: wait
            };
            if walker.clip.is_some_and(|k| k != key) {
                debug!("agewalk: agent {entity} re-bound to clip {:?}", key.id);
            }
            walker.clip = Some(key);
            walker.prepared_for = None;
            // The body's size: its height over the clip's.
            let scale = match height {
                Some(h) if h.is_finite() && h > 0.0 => {
                    let s = h / base.standing_height_m;
                    let c = s.clamp(SCALE_RANGE.0, SCALE_RANGE.1);
                    if c != s {
                        warn!(
                            "agewalk: agent {entity}: stature {h} m is {s:.2} times the clip's \
                             {:.2} m; using {c:.2}",
                            base.standing_height_m
                        );
                    }
                    c
                }
                Some(h) => {
                    warn!(
                        "agewalk: agent {entity}: stature {h} m is not a height; using the clip's"
                    );
                    1.0
                }
                None => 1.0,
            };
            walker.scale_target = scale;
            let wanted = match walk {
                AgeWalk::Age(a) => match height {
                    // The same speed norm whatever the height: against the mean height of the
                    // sex at 20–29.
                    Some(_) => base.age_model.params_at_scale(
                        a.years,
                        a.sex,
                        a.seed,
                        scale,
                        stature_m(25.0, a.sex) / base.standing_height_m,
                    ),
                    None => base.age_model.params(a.years, a.sex, a.seed),
                },
                AgeWalk::Params(p) => p,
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
            walker.resolved = Some((walk, key, height_bits));
        });
}

/// The clip an agent is bound to, if it is loaded.
fn bound_clip<'a>(clips: &'a Assets<BaseClip>, w: &Walker) -> Option<&'a BaseClip> {
    w.clip.and_then(|k| clips.get(k.id))
}

/// How far through the other foot's swing (0 at lift-off, 1 at touch-down) a walker may turn
/// on its planted foot: in the last part the swinging foot is coming down.
const TURN_UNTIL_SWING: f32 = 0.93;

/// The heading closes on the wanted one with this time constant (s), at most at the turn rate:
/// a turn's last few degrees are taken up over a few frames, not all in one.
const TURN_RESPONSE_S: f32 = 0.05;

/// A wanted turn larger than this (radians, about 140°) keeps the way the body was turning,
/// even where the other way is now the shorter (see `Walker::turn_sign`).
pub(crate) const KEEP_TURNING_ABOVE_RAD: f32 = 2.4;

/// The largest angular acceleration of the heading (rad/s²): a 2 rad/s turn reverses over 3
/// frames at 60 a second. (30 was tried: fewer jolts still, but the bottleneck jammed on 14 of
/// 40 seeds, 6 before; at 150 the jolts' share fell by a sixth only.)
const TURN_ACCEL_RAD_S2: f32 = 80.0;

/// The shortest time step walked (s): a shorter frame's time is carried to the next. The lock
/// measures velocities over a step, and over a few nanoseconds the rounding of positions made
/// them metres a second: a frame of 4 ns every 37 frames threw a pelvis 280 m off its ground
/// point, one of 1 µs 5 cm.
pub const MIN_STEP_S: f32 = 5e-4;

/// Advances each agent's clock: the time step (capped, so a hitch slows rather than teleports;
/// under [`MIN_STEP_S`], carried to the next frame), the parameter blend, the turn towards the
/// desired heading and the gait phase.
pub fn advance_phase(
    time: Res<Time>,
    clips: Res<Assets<BaseClip>>,
    settings: Res<AgeWalkSettings>,
    mut frame: Local<u32>,
    mut carried: Local<f32>,
    mut agents: Query<AdvancedAgent>,
) {
    let delta = time.delta_secs().clamp(0.0, settings.max_step_s) + *carried;
    let frame_dt = if delta < MIN_STEP_S {
        *carried = delta;
        0.0
    } else {
        *carried = 0.0;
        delta.min(settings.max_step_s)
    };
    // The share of the wanted turn taken this frame (`TURN_RESPONSE_S`).
    let frame_turn_share = 1.0 - (-frame_dt / TURN_RESPONSE_S).exp();
    *frame = frame.wrapping_add(1);
    let frame = *frame;
    // A lower update rate walks several frames in one step: at most as many as fit in the
    // longest step (a walk of 0.27 s in one step, every 4th frame at 15 a second, tore the
    // bodies apart).
    let fit = if frame_dt > 0.0 {
        (settings.max_step_s / frame_dt + 1e-3)
            .floor()
            .clamp(1.0, 255.0) as u8
    } else {
        u8::MAX
    };
    agents
        .par_iter_mut()
        .for_each(|(entity, mut w, steer, every, transform)| {
            if w.resolved.is_none() {
                return;
            }
            // An agent at a lower update rate walks on to its next computed frame in one step,
            // or is shown part-way there (which needs nothing else of it).
            let every = every.map_or(1, |e| e.effective()).min(fit);
            let dt = if every > 1 || w.rate.in_use() {
                let moved = w.written.is_some_and(|t| t != *transform);
                let phase_set = w.phase.to_bits() != w.phase_written.to_bits();
                // A new clip (another skeleton, a reload): no segment between two clips' poses.
                let reclipped = w.rate.clip != w.clip;
                w.rate.clip = w.clip;
                // A new size is taken at once, as at every frame (the body grows about its
                // ground point in one frame; spread over a segment, planted feet glided).
                let rescaled = w.scale_target != w.scale;
                let restart = moved || phase_set || reclipped || rescaled || !w.started;
                let tick = frame.wrapping_add(entity.index_u32());
                match w
                    .rate
                    .begin_frame(every, tick, frame_dt, settings.max_step_s, restart)
                {
                    Some(walk) => walk,
                    None => return,
                }
            } else {
                frame_dt
            };
            let Some(base) = bound_clip(&clips, &w) else {
                return;
            };
            let turn_share = if dt == frame_dt {
                frame_turn_share
            } else {
                1.0 - (-dt / TURN_RESPONSE_S).exp()
            };
            advance_walker(&mut w, steer, base, dt, turn_share, &settings);
        });
}

/// An agent as [`advance_phase`] sees it.
type AdvancedAgent<'a> = (
    Entity,
    &'a mut Walker,
    &'a WalkSteering,
    Option<&'a AnimateEvery>,
    &'a Transform,
);

/// [`advance_phase`] for one agent over a time step of `dt`.
fn advance_walker(
    w: &mut Walker,
    steer: &WalkSteering,
    base: &BaseClip,
    dt: f32,
    turn_share: f32,
    settings: &AgeWalkSettings,
) {
    let cycle = base.cycle();
    w.time_step = dt;
    if w.blend < 1.0 {
        w.blend = if settings.blend_s > 0.0 {
            (w.blend + dt / settings.blend_s).min(1.0)
        } else {
            1.0
        };
        w.current = blend_params(&w.from, &w.target, w.blend);
    }
    let wish = follow_wish(w, steer.desired_heading);
    // Turn on one foot only: in double support the body cannot turn about one planted foot
    // without dragging the other. (Before the first frame the heading comes from the spawn
    // transform, in `animate`.)
    let mut turned = false;
    if w.started
        && let Some(desired) = wish
    {
        let at = base.generator.deformer.base_phase(&w.prepared, w.phase);
        // In single support, and not while the swinging foot comes down: the turn swings
        // it about the planted one (at 2 rad/s, 9 mm a frame at 27 cm), and in a slow
        // stride it is already within a centimetre of the floor then, so it would be
        // dragged as it lands.
        let swing = swinging_foot(cycle, at).map(|side| (side, cycle.swing_progress(side, at)));
        let may_turn =
            swing.is_some_and(|(_, progress)| progress.is_none_or(|p| p <= TURN_UNTIL_SWING));
        // Stopping, standing or starting, the swinging foot is being brought down beside
        // the other (the stand blend): both are on the ground, so no turn. Stepping on the
        // spot, it is lifted in turn (the lock holds the swinging foot's clearance at any
        // stride), once the feet have left their flat stance and the steps have begun.
        let stepping = w.gait == GaitState::Turning && w.flat_feet <= 0.0 && w.gait_ramp >= 0.5;
        if may_turn && (w.stand_blend <= 0.0 || stepping) {
            let mut turn = wrap_angle(desired - w.heading);
            if w.gait == GaitState::Turning
                && turn.abs() > KEEP_TURNING_ABOVE_RAD
                && turn * w.turn_sign < 0.0
            {
                turn += std::f32::consts::TAU * w.turn_sign;
            }
            if turn != 0.0 {
                w.turn_sign = turn.signum();
            }
            let max = steer.turn_rate.max(0.0) * dt;
            let step = (turn * turn_share).clamp(-max, max);
            // What is left of this foot's turn (the swinging foot at TURN_UNTIL_SWING), at
            // this cadence.
            let turn_left_s = swing.and_then(|(side, progress)| {
                let [stance] = cycle.stance(side) else {
                    return None;
                };
                let (p, cycles_per_s) = (progress?, w.tempo / cycle.duration());
                (cycles_per_s > 0.0).then(|| {
                    (TURN_UNTIL_SWING - p).max(0.0) * (1.0 - stance.length()) / cycles_per_s
                })
            });
            let step = accelerate_turn(w.heading_rate, step, turn, turn_left_s, dt);
            w.heading_rate = if dt > 0.0 { step / dt } else { 0.0 };
            w.heading = wrap_angle(w.heading + step);
            turned = true;
        }
    }
    if !turned {
        // Not turning this frame (double support, the swinging foot coming down, no wish):
        // the next turn starts from rest.
        w.heading_rate = 0.0;
    }
    // The phase accumulates in f64 (an f32 sum drifted 5e-4 cycles an hour in the soak);
    // a phase set from outside since the last frame restarts it.
    // A body of another size walks at the clip's Froude number: cadence over √scale.
    let base_tempo = steer.effective_tempo_scale() * froude_tempo(w.scale);
    w.free_speed = base.age_model.speed_of(&w.current, cycle.speed()) * base_tempo * w.scale;
    w.gait_factor = follow_speed(w, steer, dt, cycle);
    // Stepping on the spot has its own cadence (its stride is none). The closing step of
    // a stop is a brisk one: its cadence rises, as its stride shrinks, to at least
    // CLOSING_STEP_CADENCE (at the walk ratio's cadence for the speed where a walk stops,
    // about a third of the walk's, it took a second and a half).
    let cadence = match w.gait {
        GaitState::Turning => w.gait_factor.sqrt().max(TURN_ON_SPOT_CADENCE),
        GaitState::Stopping if w.swing_landed => {
            let slow = w.gait_factor.sqrt();
            let s = w.stand_blend;
            slow + (slow.max(CLOSING_STEP_CADENCE) - slow) * s * s * (3.0 - 2.0 * s)
        }
        _ => w.gait_factor.sqrt(),
    };
    // A change of gait state changes that at once (a stop turning into a turn on the
    // spot: 0.35 -> 0.75, and the body, carried by the stance leg at twice the rate,
    // jolted 15 mm in the frame): it follows at most at CADENCE_RATE_PER_S.
    let cadence = if w.started {
        let max = CADENCE_RATE_PER_S * dt;
        w.cadence + (cadence - w.cadence).clamp(-max, max)
    } else {
        cadence
    };
    w.cadence = cadence;
    let tempo = w.current.tempo * base_tempo * cadence * w.gait_ramp;
    w.tempo = tempo;
    if w.phase.to_bits() != w.phase_written.to_bits() {
        w.phase_acc = f64::from(w.phase);
    }
    let acc = w.phase_acc + f64::from(dt) * f64::from(tempo) / f64::from(cycle.duration());
    // `rem_euclid(1.0)` bit for bit: a step past 1 comes back by 1 exactly (as `fmod` does).
    w.phase_acc = if (0.0..1.0).contains(&acc) {
        acc
    } else if (1.0..2.0).contains(&acc) {
        acc - 1.0
    } else {
        acc.rem_euclid(1.0)
    };
    let phase = w.phase_acc as f32;
    let phase = if phase < 1.0 { phase } else { 0.0 };
    // Coming to rest, the cadence stops in double support: a phase that would lift a foot
    // is held (else a stop at the short double support of steps on the spot froze with a
    // foot in the air).
    if w.gait == GaitState::Stopping && w.ramp_falling {
        let deformer = &base.generator.deformer;
        let both = |p: f32| both_down(cycle, deformer.base_phase(&w.prepared, p));
        if both(w.phase) && !both(phase) {
            w.phase_acc = f64::from(w.phase);
            w.gait_ramp = 0.0;
            w.tempo = 0.0;
            w.phase_written = w.phase;
            return;
        }
    }
    w.phase = phase;
    w.phase_written = w.phase;
}

/// The wanted speed followed: the speed factor smoothed towards the steering's, and the
/// stop/start state machine ([`GaitState`]) with its ramp on the cadence. Returns the speed
/// factor walked.
fn follow_speed(w: &mut Walker, steer: &WalkSteering, dt: f32, cycle: &GaitCycle) -> f32 {
    let target = steer.effective_speed_factor();
    // A critically damped spring with about the response time of a first-order lag of
    // SPEED_RESPONSE_S (63 % of a step in that time), but a continuous rate: a rate that jumped
    // when the wish changed would jump the stride's rate, and with it the stance leg's angles.
    if SPEED_RESPONSE_S > 0.0 {
        let omega = 2.15 / SPEED_RESPONSE_S;
        let accel = omega * omega * (target - w.speed_factor) - 2.0 * omega * w.speed_factor_rate;
        w.speed_factor_rate += accel * dt;
        w.speed_factor += w.speed_factor_rate * dt;
        if !(SPEED_FACTOR_RANGE.0..=SPEED_FACTOR_RANGE.1).contains(&w.speed_factor)
            || !w.speed_factor.is_finite()
        {
            w.speed_factor = w
                .speed_factor
                .clamp(SPEED_FACTOR_RANGE.0, SPEED_FACTOR_RANGE.1);
            w.speed_factor = if w.speed_factor.is_finite() {
                w.speed_factor
            } else {
                target
            };
            w.speed_factor_rate = 0.0;
        }
    } else {
        w.speed_factor = target;
        w.speed_factor_rate = 0.0;
    }
    let wanted = w.speed_factor * w.free_speed;
    // A walk that is slow by its own parameters is walked, not stopped: the thresholds are at
    // most a fraction of the free speed.
    let stop_below = STOP_SPEED_MPS.min(0.5 * w.free_speed);
    let start_above = START_SPEED_MPS.min(0.7 * w.free_speed);
    // Both feet down at the phase shown (the stop happens in double support).
    let both = both_down(cycle, w.cycle_phase);
    // The body has taken up its last change of pivot foot (it stands still once the pose does).
    let settled = w.lock.as_ref().is_none_or(FootLock::is_settled);
    // The stride asked for shrinks over about one step, each leg's steps following as it swings
    // (the feet coming side by side); once both legs are at rest and both feet are down, the
    // cadence comes to rest within about a tenth of a second. Starting, both grow back over the
    // first steps.
    const SHRINK_S: f32 = 0.25;
    const STOP_S: f32 = 0.12;
    const START_S: f32 = 0.5;
    // How far the walker faces from where it is asked to face.
    let off = steer
        .desired_heading
        .map_or(0.0, |d| wrap_angle(d - w.heading).abs());
    let walk = wanted >= start_above;
    // Stopped or stopping, a walker turns on the spot: stepping, as people do (the turn is
    // about the planted foot, so it needs steps), and before it walks off far from its facing.
    let far = off > TURN_ON_SPOT_ABOVE_RAD && (!walk || off > WALK_OFF_ABOVE_RAD);
    w.turn_wanted_s = if far { w.turn_wanted_s + dt } else { 0.0 };
    let turn = far && w.turn_wanted_s >= TURN_ON_SPOT_AFTER_S;
    // Facing its way, a walker turning on the spot takes a step with each foot (each landing
    // with the body's heading) before it stops.
    let landed = both && !w.last_both;
    w.last_both = both;
    w.turn_steps = match (w.gait, off < TURN_ON_SPOT_WITHIN_RAD) {
        (GaitState::Turning, true) => w.turn_steps.saturating_add(u8::from(landed)),
        _ => 0,
    };
    let was = w.gait;
    // First the feet leave their flat stance (each pitching about its support point, so
    // nothing slides) while the cadence stays at rest (or comes to rest, from a stop cut
    // short), then the cadence comes up: a foot that lifted off while still pitched flat would
    // lose that pitch in one frame and jump. Returns whether the steps have begun.
    let step_from_flat = |w: &mut Walker| {
        w.flat_feet = (w.flat_feet - dt / SHRINK_S).max(0.0);
        if w.flat_feet > 0.0 {
            w.gait_ramp = (w.gait_ramp - dt / STOP_S).max(0.0);
            false
        } else {
            w.gait_ramp = (w.gait_ramp + dt / START_S).min(1.0);
            true
        }
    };
    w.gait = match w.gait {
        GaitState::Walking if wanted < stop_below => GaitState::Stopping,
        GaitState::Stopping | GaitState::Standing if turn => GaitState::Turning,
        GaitState::Stopping if walk => GaitState::Starting,
        GaitState::Stopping if w.gait_ramp <= 0.0 && settled => GaitState::Standing,
        GaitState::Standing if walk => GaitState::Starting,
        GaitState::Starting
            if w.gait_ramp >= 1.0 && w.stand_blend <= 0.0 && w.first_step_landed =>
        {
            GaitState::Walking
        }
        GaitState::Starting if wanted < stop_below => GaitState::Stopping,
        GaitState::Turning if walk && off < WALK_OFF_WITHIN_RAD => GaitState::Starting,
        // Not while the feet leave their flat stance: the pitch would turn back at once.
        GaitState::Turning
            if !walk
                && off < TURN_ON_SPOT_WITHIN_RAD
                && w.flat_feet <= 0.0
                && w.turn_steps >= 2 =>
        {
            GaitState::Stopping
        }
        g => g,
    };
    if w.gait != was {
        w.ramp_falling = false;
        w.first_step_landed = false;
        // A stop asked for (or called off) in double support, in the first half of a swing (the
        // stance foot still under the body) or with the stride already shrinking changes the
        // steps at once; later in a swing, once that swing has landed.
        w.swing_landed = w.stand_blend > 0.0
            || swinging_foot(cycle, w.cycle_phase).is_none_or(|side| {
                cycle
                    .swing_progress(side, w.cycle_phase)
                    .is_none_or(|p| p <= CLOSE_STEP_BEFORE_SWING)
            });
    }
    w.swing_landed |= both;
    match w.gait {
        GaitState::Walking => {
            w.gait_ramp = 1.0;
            w.stand_blend = 0.0;
            w.flat_feet = 0.0;
        }
        GaitState::Stopping => {
            if w.swing_landed {
                w.stand_blend = (w.stand_blend + dt / SHRINK_S).min(1.0);
            }
            let legs_at_rest = w.leg_scale < 0.02;
            // The cadence comes to rest with both feet down (once begun, it goes on).
            w.ramp_falling |= w.stand_blend >= 1.0 && legs_at_rest && both;
            if w.ramp_falling {
                w.gait_ramp = (w.gait_ramp - dt / STOP_S).max(0.0);
            }
            // The feet are pitched flat once the cadence has stopped (the phase, and with it
            // which feet are down, no longer changes).
            if w.gait_ramp <= 0.0 {
                w.flat_feet = (w.flat_feet + dt / SHRINK_S).min(1.0);
            }
        }
        GaitState::Standing => {
            w.gait_ramp = 0.0;
            w.stand_blend = 1.0;
            w.flat_feet = (w.flat_feet + dt / SHRINK_S).min(1.0);
        }
        GaitState::Starting => {
            if step_from_flat(w) {
                w.stand_blend = (w.stand_blend - dt / SHRINK_S).max(0.0);
            }
            // The first step is a short one (a first step to full length from feet side by
            // side threw the body forwards, 2.9 mm a frame per frame): its stride at most
            // FIRST_STEP_STRIDE, the rest free once it has landed. The cap changes only in
            // double support, where the stride is not taken up (a stride still changing at
            // touch-down would stop the body's extra speed in one frame).
            w.first_step_landed |= landed && w.stand_blend < 1.0;
        }
        GaitState::Turning => {
            // The stride shrinks to none as in a stop (the feet coming side by side); from a
            // stand, the steps begin as in a start.
            w.stand_blend = (w.stand_blend + dt / SHRINK_S).min(1.0);
            step_from_flat(w);
        }
    }
    // Walking on at a slow step while stopping or starting.
    w.speed_factor.max(match w.gait {
        GaitState::Walking => 0.0,
        _ => (stop_below / w.free_speed.max(0.1)).min(1.0),
    })
}

/// The time constant (s) over which the legs' scaling coasts to a stop when a swing is let
/// land at the stride it has (see `Walker::leg_rate`).
const LEG_COAST_S: f32 = 0.015;

/// A stop asked for later than this in a swing (its progress, 0 to 1) lets that swing land at
/// its stride (see `Walker::swing_landed`): a stop closes the feet over the next step.
const CLOSE_STEP_BEFORE_SWING: f32 = 0.5;

/// The longest first step of a start, as a fraction of the walk's stride.
const FIRST_STEP_STRIDE: f32 = 0.6;

/// The least cadence of a stop's closing step, as a fraction of the age's walking cadence.
const CLOSING_STEP_CADENCE: f32 = 0.6;

/// Both feet down at `phase` (double support).
fn both_down(cycle: &GaitCycle, phase: f32) -> bool {
    Side::BOTH
        .into_iter()
        .all(|side| cycle.support_at(side, phase).is_some())
}

/// The foot that swings at `phase` while the other is planted; `None` in double support (or
/// with neither foot down).
fn swinging_foot(cycle: &GaitCycle, phase: f32) -> Option<Side> {
    match Side::BOTH.map(|side| cycle.support_at(side, phase).is_some()) {
        [true, false] => Some(Side::Right),
        [false, true] => Some(Side::Left),
        _ => None,
    }
}

/// The heading the walker turns towards: the mean direction of the last [`TURN_WISH_FRAMES`]
/// wishes (`desired`, one a frame); wishes that cancel out (opposite ways in turn) keep the
/// last mean. Without a wish (or a non-finite one) the past wishes are forgotten.
fn follow_wish(w: &mut Walker, desired: Option<f32>) -> Option<f32> {
    let Some(d) = desired.filter(|d| d.is_finite()) else {
        w.wish_seen = 0;
        return None;
    };
    w.wish_recent[w.wish_seen % TURN_WISH_FRAMES] = Vec2::new(d.sin(), d.cos());
    w.wish_seen += 1;
    let n = w.wish_seen.min(TURN_WISH_FRAMES);
    let sum: Vec2 = w.wish_recent[..n].iter().copied().sum();
    if sum.length_squared() > 0.04 * (n * n) as f32 {
        w.wish_mean = sum.x.atan2(sum.y);
    }
    Some(w.wish_mean)
}

/// The legs' swing factor moved towards `stride` while one foot is planted and the other
/// swings, along a smoothstep over the rest of that swing (so that it gets there by touch-down
/// and the swinging foot's motion stays smooth), in a start growing at most as fast as a change
/// of `MAX_START_STRIDE_GROWTH_PER_SWING` over the swing, and in a swing landing as a stop turns
/// into a turn on the spot shrinking at most as fast as `MAX_LANDING_SHRINK_PER_SWING` over it;
/// in double support it is kept, so that the planted feet keep their distance. Before the first
/// frame it takes `stride` at once.
fn follow_stride(w: &mut Walker, cycle: &GaitCycle, phase: f32, stride: f32) {
    if !w.started {
        w.leg_scale = stride;
        return;
    }
    let Some(swinging) = swinging_foot(cycle, phase) else {
        w.swing_seen = 0.0;
        w.swing_shrink_capped = false;
        return;
    };
    let change = match cycle.swing_progress(swinging, phase) {
        Some(p) => {
            let smooth = |x: f32| x * x * (3.0 - 2.0 * x);
            // A new swing begins at 0 (also when no double support was seen between).
            let from = if p >= w.swing_seen {
                w.swing_seen
            } else {
                w.swing_shrink_capped = false;
                0.0
            };
            let (h0, h1) = (smooth(from), smooth(p));
            w.swing_seen = p;
            let k = if h0 < 1.0 {
                ((h1 - h0) / (1.0 - h0)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            // What is left of the way is taken up along the swing's smoothstep. In a start
            // the wanted stride still grows during the first swings (the wanted speed rising),
            // and what it grew late in a swing was taken up in the swing's last frames, at
            // touch-down: the stance leg's angles, changing that fast, carried the body over
            // the planted foot at up to 32 mm a frame, stopping in one (a ground-point jolt of
            // 34 mm in the bottleneck). While starting, a longer stride is taken up at most as
            // fast as a change of the whole stride over this swing makes now (a constant wish
            // of up to that is not held back), the rest left to the next swing. Not while
            // walking or for a shorter stride: capped there too, the gait lagged the avoidance
            // model's speeds and the counterflow jammed on 6 of 40 seeds (2 without the cap),
            // the bottleneck's walkers pressed on into the walls.
            // A stop that turns into a turn on the spot late in a swing (`swing_landed`
            // false) shrank the landing step over that swing's last frames: the stance leg,
            // straightening that fast, drew the body back over the planted foot at up to 15 mm
            // a frame, stopping at touch-down (the worst jolts left in every scenario). There
            // the shorter stride is taken up at most as fast, the rest over the next swing,
            // to the swing's end whatever the state becomes (a start called at its last
            // frame took up what was left in one: 57 mm).
            let change = (stride - w.leg_scale) * k;
            let share = (h1 - h0).max(0.0);
            w.swing_shrink_capped |= w.gait == GaitState::Turning && !w.swing_landed;
            let change = if w.swing_shrink_capped {
                change.max(-share * MAX_LANDING_SHRINK_PER_SWING)
            } else {
                change
            };
            if w.gait == GaitState::Starting {
                change.min(share * MAX_START_STRIDE_GROWTH_PER_SWING)
            } else {
                change
            }
        }
        // A foot whose stance is not one interval: over about a swing's time.
        None => (stride - w.leg_scale) * (w.time_step / 0.3).min(1.0),
    };
    w.leg_scale += change;
}

/// The heading's step this frame (rad): `step`, what the turn share and the turn rate ask
/// for, with the heading's rate changing at most at [`TURN_ACCEL_RAD_S2`] from `rate` (rad/s,
/// the last frame's) and no faster than what still stops within the `turn` left and within
/// `stop_within_s` (what is left of this foot's turn). Without it, a wish swinging from one
/// side to the other reversed a 2 rad/s turn in one frame, and a turn cut off as the swinging
/// foot came down stopped in one, the body swinging about the planted foot at once: most of
/// the ground points' jolts over 5 mm (a share 2-6 times smaller since, in every scenario).
fn accelerate_turn(rate: f32, step: f32, turn: f32, stop_within_s: Option<f32>, dt: f32) -> f32 {
    let a = TURN_ACCEL_RAD_S2;
    let brake = (2.0 * a * turn.abs()).sqrt() * dt;
    let brake = brake.min(stop_within_s.map_or(f32::INFINITY, |t| a * t * dt));
    let step = step.clamp(-brake, brake);
    let dv = a * dt * dt;
    let prev = rate * dt;
    prev + (step - prev).clamp(-dv, dv)
}

/// How fast (per second) the cadence factor of a gait state may change (see
/// `Walker::cadence`): 0.35 to 0.75 takes 0.2 s.
const CADENCE_RATE_PER_S: f32 = 2.0;

/// The largest growth of [`Walker::leg_scale`] over one swing of a start, taken up along the
/// swing's smoothstep (see `follow_stride`).
const MAX_START_STRIDE_GROWTH_PER_SWING: f32 = 1.0;

/// The largest shrink of [`Walker::leg_scale`] over a swing that lands as a stop turns into a
/// turn on the spot, taken up along the swing's smoothstep (see `follow_stride`).
const MAX_LANDING_SHRINK_PER_SWING: f32 = 1.0;

fn wrap_angle(a: f32) -> f32 {
    crate::locomotion::wrap_angle(if a.is_finite() { a } else { 0.0 })
}

/// The heading (radians about +Y, 0 along +Z) of a rotation: the turn about +Y of its forward.
pub fn heading_of(rotation: Quat) -> f32 {
    let f = rotation * Vec3::Z;
    if f.x.abs() + f.z.abs() < 1e-6 {
        0.0
    } else {
        f.x.atan2(f.z)
    }
}

/// Per-thread buffers of [`animate`]: the model poses of one group of agents and the
/// deformation's scratch (one set per worker thread, not per agent).
#[derive(Default)]
pub struct AnimateScratch {
    models: [ModelPose; LANES],
    lanes: LaneScratch,
    scalar: ModelScratch,
}

/// One agent in [`animate`]'s frame: what it reads and writes, borrowed from the query.
struct Animated<'a> {
    clip: AssetId<BaseClip>,
    base: &'a BaseClip,
    mode: WalkMode,
    w: &'a mut Walker,
    p: &'a mut WalkerPose,
    transform: Mut<'a, Transform>,
}

/// Agents per task of [`animate`]: a few tasks per thread, in whole lane groups.
fn animate_batch(agents: usize, threads: usize) -> usize {
    agents
        .div_ceil(4 * threads.max(1))
        .next_multiple_of(LANES)
        .clamp(4 * LANES, 1024)
}

/// The first frame: the heading from the spawn rotation, the lock placed so that the pelvis is
/// above the spawn translation, the ground at its height.
fn place_at_spawn(
    w: &mut Walker,
    p: &mut WalkerPose,
    cycle: &GaitCycle,
    model: &ModelPose,
    spawn: &Transform,
) {
    w.heading = wrap_angle(heading_of(spawn.rotation));
    let heading = Quat::from_rotation_y(w.heading);
    let pelvis = heading * model.positions[cycle.joints().pelvis];
    w.lock = Some(FootLock::new(
        Vec3::new(
            spawn.translation.x - pelvis.x,
            0.0,
            spawn.translation.z - pelvis.z,
        ),
        heading,
    ));
    p.lock_ground = Some(spawn.translation.y);
    // The lock's space is the agent's at the spawn point, scaled about it.
    w.scale = w.scale_target;
    w.space_offset = spawn.translation * (1.0 - w.scale);
}

/// A new scale (its [`Stature`] changed): the map from the lock's space is changed so that the
/// pelvis's ground point stays where it is; the body grows or shrinks about it.
fn follow_scale(w: &mut Walker, p: &WalkerPose, pelvis: usize) {
    if w.scale_target == w.scale || w.lock.is_none() || p.world.positions.len() <= pelvis {
        return;
    }
    let here = p.world.positions[pelvis];
    let ground = Vec3::new(here.x, p.ground.unwrap_or(here.y), here.z);
    let in_lock = (ground - w.space_offset) / w.scale;
    w.scale = w.scale_target;
    w.space_offset = ground - in_lock * w.scale;
}

/// In a stop's closing step, a planted foot on its heel stays on it: the legs coming to rest
/// take the cycle's mean angles, which point the foot down, and where the base cycle rolls the
/// foot onto its ball the lock would let its pitch go, lifting the heel (47 mm) and with it the
/// body, which the other leg then could not reach as it landed (the body came down 5.6 mm in
/// one frame). The heel is held at the height it had when the base cycle lifted it.
fn hold_heels_at_rest<'a>(
    closing: bool,
    heel_held: &mut [Option<f32>; 2],
    mut input: LockInput<'a>,
) -> LockInput<'a> {
    for (i, side) in Side::BOTH.into_iter().enumerate() {
        match (input.support[i], heel_held[i]) {
            (Some(Support::Heel), _) => {
                heel_held[i] = Some(input.base_heights.support(side, Support::Heel));
            }
            (Some(Support::Toe), Some(h)) if closing => {
                input.support[i] = Some(Support::Heel);
                input.base_heights.support[i][0] = h;
            }
            _ => heel_held[i] = None,
        }
    }
    input
}

/// A transform written by someone else since the last frame moves the agent rigidly: the
/// translation's change shifts it (the ground too, by the change of `y`), the rotation's turn
/// about +Y turns it about its ground point.
fn follow_teleport(w: &mut Walker, p: &mut WalkerPose, now: &Transform) {
    let Some(written) = w.written else { return };
    if *now == written {
        return;
    }
    // In the lock's (clip-sized) space: `agent = A + scale · lock`.
    let shift = (now.translation - written.translation) / w.scale;
    let turn_angle = wrap_angle(heading_of(now.rotation) - w.heading);
    let turn = Quat::from_rotation_y(turn_angle);
    let centre = (written.translation - w.space_offset) / w.scale;
    if let Some(lock) = w.lock.as_mut() {
        lock.move_rigidly(centre, turn, shift);
    }
    w.heading = wrap_angle(w.heading + turn_angle);
    if let Some(g) = p.lock_ground.as_mut() {
        *g += shift.y;
    }
    w.last_pelvis = None;
}

/// Moves the feet and the body for one frame in the agent's mode: the stance lock, root motion
/// or walking on the spot. `model` is the deformed pose; it comes back with the lock's IK holds.
fn move_feet(
    w: &mut Walker,
    p: &mut WalkerPose,
    mode: WalkMode,
    lock_on: bool,
    base: &BaseClip,
    model: &mut ModelPose,
) -> LegSolves {
    let cycle = base.cycle();
    let deformer = &base.generator.deformer;
    let Some(lock) = w.lock.as_mut() else {
        return LegSolves::default();
    };
    lock.set_heading(Quat::from_rotation_y(w.heading));
    let ground = p.lock_ground.unwrap_or(0.0);
    let params = w.prepared.params();
    let input = LockInput::at_phase(
        cycle,
        deformer.flexion_axis(),
        deformer.base_phase(&w.prepared, w.phase),
        w.time_step,
        cycle.stride() * (1.0 - params.stride_reduction) * w.prepared.motion_scale().0 * w.tempo
            / cycle.duration(),
        ground - cycle.ground_y(),
    )
    .with_clearance(params.foot_clearance)
    .with_leg_swing(w.leg_scale)
    // Along a smoothstep: the feet's pitch, and with it the body's height, starts and ends
    // its change at rest (a linear ramp lifted the body 21 mm at a constant 0.11 m/s from a
    // stand, a jolt at each end).
    .with_stand(smoothstep(w.flat_feet));
    // While the closing step moves; once the cadence has stopped, the feet are pitched flat
    // about the supports the cycle gives (flattened about a held heel, the ball moved along
    // the floor: 0.5 mm a frame).
    let closing = w.gait == GaitState::Stopping && w.swing_landed && w.flat_feet <= 0.0;
    let input = hold_heels_at_rest(closing, &mut w.heel_held, input);
    match mode {
        WalkMode::Locked if lock_on => {
            let legs = lock.apply_feet(&input, model);
            p.planted = [lock.held(Side::Left), lock.held(Side::Right)];
            p.pivot = lock.anchor().map(|(s, _)| s);
            return legs;
        }
        WalkMode::InPlace => {
            let still = LockInput {
                travel_velocity: Vec3::ZERO,
                ..input
            };
            lock.root_motion(&still, model);
        }
        WalkMode::Locked | WalkMode::RootMotion => lock.root_motion(&input, model),
    }
    p.planted = [None, None];
    p.pivot = None;
    LegSolves::default()
}

/// The model pose into the agent's space: turned by the heading (a turn about +Y), moved by
/// the lock's offset, then mapped from the lock's space (`space_offset + scale · p`).
fn write_world_joints(
    heading: f32,
    offset: Vec3,
    (space_offset, scale): (Vec3, f32),
    model: &ModelPose,
    world: &mut ModelPose,
) {
    let n = model.positions.len();
    world.positions.resize(n, Vec3::ZERO);
    world.rotations.resize(n, Quat::IDENTITY);
    // The heading is a turn about +Y: two multiply-adds per point.
    let (sin, cos) = heading.sin_cos();
    let (sin, cos) = (sin * scale, cos * scale);
    let o = space_offset + offset * scale;
    for (out, &m) in world.positions.iter_mut().zip(&model.positions) {
        *out = Vec3::new(
            cos * m.x + sin * m.z + o.x,
            m.y * scale + o.y,
            cos * m.z - sin * m.x + o.z,
        );
    }
    // A turn about +Y times a rotation, written out: (0, s, 0, c) · (x, y, z, w).
    let (hs, hc) = (0.5 * heading).sin_cos();
    for (out, m) in world.rotations.iter_mut().zip(&model.rotations) {
        *out = Quat::from_xyzw(
            hc * m.x + hs * m.z,
            hc * m.y + hs * m.w,
            hc * m.z - hs * m.x,
            hc * m.w - hs * m.y,
        );
    }
}

/// The agent's [`Transform`] (its ground point under the pelvis and its heading; the scale is
/// left as it is) and its measured speed over the ground.
fn write_transform(
    w: &mut Walker,
    p: &mut WalkerPose,
    pelvis: usize,
    transform: &mut Mut<Transform>,
) {
    let here = p.world.positions[pelvis];
    if let Some(last) = w.last_pelvis
        && w.time_step > 0.0
    {
        let v = Vec2::new(here.x - last.x, here.z - last.z).length() / w.time_step;
        let k = (w.time_step / 2.0).min(1.0);
        w.speed = if w.speed == 0.0 {
            v
        } else {
            w.speed + (v - w.speed) * k
        };
    }
    w.last_pelvis = Some(here);
    let ground = w.space_offset.y + w.scale * p.lock_ground.unwrap_or(0.0);
    p.ground = Some(ground);
    let t = Transform {
        translation: Vec3::new(here.x, ground, here.z),
        rotation: Quat::from_rotation_y(w.heading),
        scale: transform.scale,
    };
    show_transform(w, transform, t);
}

/// One pass per agent, in parallel: sample the agent's base cycle at its phase, deform it by
/// its current parameters (prepared once per change, and again for a new clip), forward
/// kinematics, the stance lock (or root motion, or in place) and the joints in the agent's space
/// ([`WalkerPose::world`]), then the agent's [`Transform`] (the ground point under the pelvis,
/// turned to the heading) and its measured speed. The pivot foot stays where it was planted and
/// the body goes where the feet put it. See the [`Transform` contract](super::components).
///
/// The agents of one clip go through the deformation [`LANES`] at a time
/// ([`crate::age::Deformer::deform_model_lanes`], one agent per SIMD lane), then the lock per
/// agent ([`FootLock::apply_feet`]: where the feet are held), then the legs' solves of the
/// group's agents together ([`LegSolves::solve_x4`], the same leg of each agent per lane), then
/// each agent's output. A lane's result depends on its agent alone, so how the
/// agents fall into groups and tasks (the crowd's size and order, the number of threads)
/// changes no bit of any agent's joints.
pub fn animate(
    clips: Res<Assets<BaseClip>>,
    settings: Res<AgeWalkSettings>,
    scratch: Local<Parallel<AnimateScratch>>,
    mut agents: Query<(&WalkMode, &mut Walker, &mut WalkerPose, &mut Transform)>,
) {
    let joint_set = if settings.fingers {
        JointSet::All
    } else {
        JointSet::NoFingers
    };
    let mut animated: Vec<Animated> = Vec::with_capacity(agents.iter().len());
    // Agents at a lower update rate ([`AnimateEvery`]) not computed this frame.
    let mut between: Vec<Between> = Vec::new();
    for (mode, w, p, transform) in agents.iter_mut() {
        let Some(clip) = w.clip.filter(|_| w.resolved.is_some()).map(|k| k.id) else {
            continue;
        };
        if w.rate.in_use() && !w.rate.due {
            between.push((w.into_inner(), p.into_inner(), transform));
            continue;
        }
        let Some(base) = clips.get(clip) else {
            continue;
        };
        animated.push(Animated {
            clip,
            base,
            mode: *mode,
            w: w.into_inner(),
            p: p.into_inner(),
            transform,
        });
    }
    // Lanes share a skeleton: the agents grouped by clip (usually one, or already in order).
    if !animated.is_sorted_by_key(|a| a.clip) {
        animated.sort_by_key(|a| a.clip);
    }
    let pool = bevy::tasks::ComputeTaskPool::get();
    let batch = animate_batch(animated.len(), pool.thread_num());
    let (settings, scratch) = (&*settings, &*scratch);
    pool.scope(|tasks| {
        for chunk in animated.chunks_mut(batch) {
            tasks.spawn(async move {
                let mut rest = chunk;
                while let Some(first) = rest.first() {
                    let (clip, base) = (first.clip, first.base);
                    let n = rest
                        .iter()
                        .take(LANES)
                        .take_while(|a| a.clip == clip)
                        .count();
                    let (group, tail) = rest.split_at_mut(n);
                    rest = tail;
                    scratch.scope(|s| animate_group(group, base, settings, joint_set, s));
                }
            });
        }
        for chunk in between.chunks_mut(BETWEEN_BATCH) {
            tasks.spawn(async move {
                for (w, p, transform) in chunk {
                    show_between(w, p, transform);
                }
            });
        }
    });
}

/// An agent shown between two computed frames: its walker, pose and transform.
type Between<'a> = (&'a mut Walker, &'a mut WalkerPose, Mut<'a, Transform>);

/// Agents per task of the frames shown between computed ones (about 3,000 instructions each,
/// most of it moving the 31 joints).
const BETWEEN_BATCH: usize = 512;

/// An agent at a lower update rate, in a frame between two computed ones: its joints and
/// transform move their share of the way to the segment's end (even steps along it).
fn show_between(w: &mut Walker, p: &mut WalkerPose, transform: &mut Mut<Transform>) {
    let r = &w.rate;
    let Some(seg) = r.segment.as_deref().filter(|_| r.filled) else {
        return;
    };
    let s = r.step_share();
    p.world.move_towards(&seg.next, s);
    let (a, b) = (**transform, seg.next_transform);
    let shown = Transform {
        translation: a.translation + (b.translation - a.translation) * s,
        // Turns about +Y a few frames apart: the normalised lerp.
        rotation: a.rotation.lerp(b.rotation, s),
        scale: a.scale,
    };
    show_transform(w, transform, shown);
}

/// Writes the transform shown (only where it changes) and remembers it as the plugin's own, so
/// that it is not taken for a teleport.
fn show_transform(w: &mut Walker, transform: &mut Mut<Transform>, shown: Transform) {
    if **transform != shown {
        **transform = shown;
    }
    w.written = Some(shown);
}

/// Before a computed frame of an agent at a lower update rate. Entering it, the pose shown
/// now is kept to start the first segment; within it, the agent's state is at the end of the
/// segment shown, whose pelvis is the one thing of the pose before the frame that the frame
/// reads (a change of scale keeps its ground point): every joint is written anew.
fn before_compute(w: &mut Walker, p: &mut WalkerPose, transform: &Transform, pelvis: usize) {
    let r = &mut w.rate;
    if r.step == RateStep::Enter {
        let seg = r.segment.get_or_insert_with(Default::default);
        seg.next.clone_from(&p.world);
        seg.entered_from = *transform;
    } else if let Some(seg) = r.segment.as_deref().filter(|_| r.filled) {
        let next = &seg.next;
        if p.world.positions.len() == next.positions.len() && pelvis < next.positions.len() {
            p.world.positions[pelvis] = next.positions[pelvis];
        } else {
            p.world.clone_from(next);
        }
    }
}

/// After a computed frame of an agent at a lower update rate: the new pose ends the segment
/// to show, which starts at the pose kept (the last computed, or the one shown as the lower
/// rate began), and this frame is shown along it; a pose computed as it is (back at every
/// frame, or a teleport) is shown so, and back at every frame the pose kept is dropped.
fn after_compute(w: &mut Walker, p: &mut WalkerPose, transform: &mut Mut<Transform>) {
    let computed = **transform;
    let r = &mut w.rate;
    match r.step {
        RateStep::AsIs if r.every <= 1 => {
            *r = Default::default();
            return;
        }
        RateStep::AsIs => {
            r.filled = false;
            return;
        }
        RateStep::Enter | RateStep::Continue => {}
    }
    let Some(seg) = r.segment.as_deref_mut() else {
        return;
    };
    // The new pose to the segment's end, the pose kept (its start) to the agent's pose.
    std::mem::swap(&mut seg.next, &mut p.world);
    let start = match r.step {
        RateStep::Enter => seg.entered_from,
        _ => seg.next_transform,
    };
    seg.next_transform = computed;
    r.filled = true;
    let shown = Transform {
        scale: computed.scale,
        ..start
    };
    let entering = r.step == RateStep::Enter;
    show_transform(w, transform, shown);
    if entering {
        show_between(w, p, transform);
    }
}

/// [`animate`] for up to [`LANES`] agents of one clip: each agent's steps before the
/// deformation, the deformation of all of them at once, then each agent's lock and output.
fn animate_group(
    group: &mut [Animated],
    base: &BaseClip,
    settings: &AgeWalkSettings,
    joint_set: JointSet,
    s: &mut AnimateScratch,
) {
    let cycle = base.cycle();
    let deformer = &base.generator.deformer;
    let pelvis = cycle.joints().pelvis;
    for a in group.iter_mut() {
        let (w, p) = (&mut *a.w, &mut *a.p);
        if w.rate.in_use() {
            before_compute(w, p, &a.transform, pelvis);
        }
        if w.prepared_for != Some(w.current) || !w.prepared.is_for(deformer) {
            deformer.prepare(&w.current, &mut w.prepared);
            w.prepared_for = Some(w.current);
        }
        follow_teleport(w, p, &a.transform);
        follow_scale(w, p, pelvis);
        let at = deformer.base_phase(&w.prepared, w.phase);
        w.cycle_phase = at;
        // A slower wanted speed shortens the steps (the stride scales with the square root of
        // the speed factor), taken up while a foot swings; standing brings the arms to rest.
        let mut stride = w.gait_factor.sqrt() * (1.0 - smoothstep(w.stand_blend));
        // A stop asked for or called off late in a swing: that step lands at the stride it
        // has, the legs' scaling coasting to a stop rather than stopping in a frame.
        let coast = matches!(w.gait, GaitState::Stopping | GaitState::Starting) && !w.swing_landed;
        if coast {
            w.leg_rate *= (-w.time_step / LEG_COAST_S).exp();
            w.leg_scale = (w.leg_scale + w.leg_rate).max(0.0);
            stride = w.leg_scale;
            // The swing's progress is still followed (`follow_stride` goes on from it).
            let seen = swinging_foot(cycle, at)
                .and_then(|side| cycle.swing_progress(side, at))
                .unwrap_or(0.0);
            w.swing_shrink_capped &= seen >= w.swing_seen;
            w.swing_seen = seen;
        } else {
            if w.gait == GaitState::Starting && !w.first_step_landed {
                stride = stride.min(FIRST_STEP_STRIDE);
            }
            // Stopping or turning on the spot, the steps only shorten: a start called off late
            // in a swing (its stride still held back by the start's cap) and turned into a
            // turn on the spot lengthened the landing step 0.22 -> 0.34 in a frame (28 mm).
            if matches!(w.gait, GaitState::Stopping | GaitState::Turning) {
                stride = stride.min(w.leg_scale);
            }
            let before = w.leg_scale;
            follow_stride(w, cycle, at, stride);
            w.leg_rate = w.leg_scale - before;
        }
        w.prepared.set_motion_scale(w.leg_scale, stride);
    }
    // The spare lanes repeat the last agent; their poses are not used.
    let last = group.len() - 1;
    let lane = |k: usize| &*group[k.min(last)].w;
    if settings.lanes {
        let [m0, m1, m2, m3] = &mut s.models;
        deformer.deform_model_lanes(
            cycle,
            std::array::from_fn(|k| lane(k).cycle_phase),
            std::array::from_fn(|k| &lane(k).prepared),
            joint_set,
            &mut s.lanes,
            [m0, m1, m2, m3],
        );
    } else {
        for (a, model) in group.iter().zip(&mut s.models) {
            let w = &*a.w;
            deformer.deform_model(
                cycle,
                w.cycle_phase,
                &w.prepared,
                joint_set,
                &mut s.scalar,
                model,
            );
        }
    }
    // The feet, then the legs' solves of the group (in lanes), then each agent's output.
    let mut legs = [LegSolves::default(); LANES];
    for ((a, model), legs) in group.iter_mut().zip(&mut s.models).zip(&mut legs) {
        let (w, p) = (&mut *a.w, &mut *a.p);
        if w.lock.is_none() {
            place_at_spawn(w, p, cycle, model, &a.transform);
        }
        w.started = true;
        *legs = move_feet(w, p, a.mode, settings.lock, base, model);
    }
    let axis = deformer.flexion_axis();
    if settings.lanes {
        LegSolves::solve_x4(&legs, cycle, &mut s.models, axis);
    } else {
        for (legs, model) in legs.into_iter().zip(&mut s.models) {
            legs.solve(cycle, model, axis);
        }
    }
    for (a, model) in group.iter_mut().zip(&mut s.models) {
        let (w, p) = (&mut *a.w, &mut *a.p);
        let offset = w.lock.as_ref().map_or(Vec3::ZERO, FootLock::offset);
        let space = (w.space_offset, w.scale);
        write_world_joints(w.heading, offset, space, model, &mut p.world);
        for (_, anchor) in p.planted.iter_mut().flatten() {
            *anchor = space.0 + space.1 * *anchor;
        }
        write_transform(w, p, pelvis, &mut a.transform);
        if w.rate.in_use() {
            after_compute(w, p, &mut a.transform);
        }
    }
}

/// Posture types in the order a crowd's mix lists them (for UIs and tests).
pub const POSTURES: [Option<PostureType>; 5] = [
    None,
    Some(PostureType::Extended),
    Some(PostureType::SShaped),
    Some(PostureType::Flexed),
    Some(PostureType::HandOnKnee),
];
