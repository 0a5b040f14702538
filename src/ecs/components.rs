//! The components of an agent. What the user writes — [`AgeWalk`] (who walks), [`WalkMode`] (how
//! the feet meet the ground), [`WalkSteering`] (where to face, how fast the cadence) and
//! optionally [`WalkClip`] (which clip) — is kept apart from what the plugin keeps: [`Walker`]
//! (phase, heading, blend and lock state; read it, do not write it but for the spawn phase) and
//! [`WalkerPose`] (the joints, the output).
//!
//! # The `Transform` contract
//! An agent's [`Transform`] is its **ground point under the pelvis** and its **heading**:
//! - at spawn, its translation places the agent (the pelvis goes above that point, the feet on the
//!   ground at its height) and its rotation sets the heading (only the turn about +Y counts; 0
//!   faces +Z);
//! - every frame the plugin writes it back: translation = the pelvis's horizontal position with
//!   `y` = the ground height, rotation = the heading about +Y;
//! - writing a new translation or rotation (between two frames) **teleports** the agent: the whole
//!   body, planted feet included, moves (and turns about the ground point) rigidly, with no foot
//!   sliding and no blend;
//! - an agent that is a child of another entity walks in its parent's space: its [`Transform`],
//!   [`WalkerPose::world`] and the planted anchors are all in the parent's coordinates (the world
//!   when it has no parent), and Bevy's propagation places it in the world.

use bevy::prelude::*;

use super::asset::BaseClip;
use super::systems::MIN_STEP_S;
use crate::age::{AgeParams, PreparedDeform, Sex};
use crate::locomotion::FootLock;
use crate::motion::contact::Support;
use crate::motion::{ModelPose, Side};

/// An age in years, with the optional sex (speed norms) and seed (posture draw).
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Debug, PartialEq, Clone)]
pub struct AgeSpec {
    /// Age in years.
    pub years: f32,
    /// Sex for the speed norms; `None` takes their mean.
    pub sex: Option<Sex>,
    /// Seed for the posture type drawn from the age's mix; `None` takes the most likely type.
    pub seed: Option<u64>,
}

impl AgeSpec {
    /// `years` old, mean of the sexes, most likely posture.
    pub fn years(years: f32) -> AgeSpec {
        AgeSpec {
            years,
            sex: None,
            seed: None,
        }
    }
}

/// Who an agent walks like: a person of some age, or a set of parameters. Spawning one with a
/// [`Transform`] (its ground point and facing, see the [module docs](self)) is all it takes;
/// the required components fill in the rest.
///
/// ```
/// # use bevy::prelude::*;
/// # use agewalk::ecs::AgeWalk;
/// # fn spawn(mut commands: Commands) {
/// commands.spawn((AgeWalk::from_age(85.0), Transform::from_xyz(2.0, 0.0, -3.0)));
/// # }
/// ```
///
/// Changing it at runtime blends the walk to the new parameters over
/// [`super::AgeWalkSettings::blend_s`], with no jump.
#[derive(Component, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
#[require(WalkMode, WalkSteering, Walker, WalkerPose, Transform, AnimateEvery)]
pub enum AgeWalk {
    /// A person of this age: the clip's calibrated age model gives the parameters.
    Age(AgeSpec),
    /// These parameters (clamped into range, with a warning, if needed).
    Params(AgeParams),
}

impl Default for AgeWalk {
    /// The unchanged walk of the base clip.
    fn default() -> AgeWalk {
        AgeWalk::Params(AgeParams::default())
    }
}

impl AgeWalk {
    /// Walks like a person of `years` (mean of the sexes, most likely posture).
    pub fn from_age(years: f32) -> AgeWalk {
        AgeWalk::Age(AgeSpec::years(years))
    }

    /// Walks like the person `spec` describes.
    pub fn from_age_spec(spec: AgeSpec) -> AgeWalk {
        AgeWalk::Age(spec)
    }

    /// Walks with these parameters.
    pub fn from_params(params: AgeParams) -> AgeWalk {
        AgeWalk::Params(params)
    }

    /// The age, when it walks by age.
    pub fn age(&self) -> Option<AgeSpec> {
        match self {
            AgeWalk::Age(a) => Some(*a),
            AgeWalk::Params(_) => None,
        }
    }
}

/// How an agent's feet meet the ground.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub enum WalkMode {
    /// The stance foot stays planted in the world; the body travels by its feet (also needs the
    /// global [`super::AgeWalkSettings::lock`]).
    #[default]
    Locked,
    /// The clip's own root motion at the walk's speed, feet not locked: shows the foot skating
    /// the lock removes.
    RootMotion,
    /// Walk on the spot, as on a treadmill (no travel, no lock): for line-ups that compare walks.
    InPlace,
}

/// The range [`WalkSteering::tempo_scale`] is clamped to, for the phase and the travel alike.
pub const TEMPO_SCALE_RANGE: (f32, f32) = (0.25, 4.0);

/// The range [`WalkSteering::speed_factor`] is clamped to.
pub const SPEED_FACTOR_RANGE: (f32, f32) = (0.0, 1.5);

/// Below this wanted speed (m/s) a walker stops and stands on both feet: no gait holds a walk
/// much slower (healthy walking has been recorded down to 0.14–0.28 m/s; most norms start at
/// 0.6 m/s), but a dense crowd shuffles on at about this speed: Weidmann's (1993) curve has
/// 0.16 m/s at 4 persons/m² and 0.09 at 4.5, which a crowd that stands below 0.15 m/s meets
/// only by stop and go. 0.12 since 2026-12-24 (was 0.15, and 0.2 before 2026-12-22); see
/// docs/CROWD.md, "The stop at 0.12 m/s".
pub const STOP_SPEED_MPS: f32 = 0.12;

/// A standing walker starts again above this wanted speed (m/s), a little above
/// [`STOP_SPEED_MPS`] so that it does not start and stop by turns. 0.2 since 2026-12-24 (was
/// 0.25): a standing agent waited for a gap ahead that allowed it (0.25 m at the model's time
/// gap of 1 s), which in a door's crowd came rarely.
pub const START_SPEED_MPS: f32 = 0.2;

/// A walker that is not walking (stopping or standing) and must face more than this far
/// (radians, about 17°) from where it faces turns on the spot: [`GaitState::Turning`]. (0.5
/// until 2026-12-22: an agent standing by a wall, facing 23° into it, was held below the start
/// speed by the wall on its facing line and never turned.)
pub const TURN_ON_SPOT_ABOVE_RAD: f32 = 0.3;

/// A walker turns on the spot once the wanted heading has been that far away this long (s):
/// a heading that a crowd's model swings to and fro from frame to frame is not followed by a
/// step.
pub const TURN_ON_SPOT_AFTER_S: f32 = 0.25;

/// A walker turning on the spot stops turning within this of the heading it wants (radians,
/// about 6°).
pub const TURN_ON_SPOT_WITHIN_RAD: f32 = 0.1;

/// A standing walker asked to walk off more than this far (radians, about 57°) from where it
/// faces turns on the spot first, and walks off once it faces within
/// [`WALK_OFF_WITHIN_RAD`]: people turn to face their way before the first step.
pub const WALK_OFF_ABOVE_RAD: f32 = 1.0;

/// See [`WALK_OFF_ABOVE_RAD`] (radians, about 34°).
pub const WALK_OFF_WITHIN_RAD: f32 = 0.6;

/// The cadence of stepping on the spot, as a fraction of the age's walking cadence.
pub const TURN_ON_SPOT_CADENCE: f32 = 0.75;

/// How fast the gait follows a change of the wanted speed: the time constant of the smoothing
/// (s), about a step.
pub const SPEED_RESPONSE_S: f32 = 0.4;

/// Where a walker is between walking and standing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Reflect)]
#[reflect(Debug, PartialEq, Clone, Default)]
pub enum GaitState {
    /// Walking.
    #[default]
    Walking,
    /// Slowed below [`STOP_SPEED_MPS`]: a step more than half through its swing lands at its
    /// stride, then the steps shrink to nothing over a brisk closing step, the feet coming to
    /// stand side by side, and the walker comes to rest at the next moment both feet are down.
    Stopping,
    /// Standing on both feet, planted, legs in the clip's neutral pose; the arms at rest.
    Standing,
    /// Starting again from standing: the steps growing (the first a short one) and the cadence
    /// rising over the first steps.
    Starting,
    /// Stepping on the spot to turn (a step turn): no stride, the feet lifted in turn at
    /// [`TURN_ON_SPOT_CADENCE`], the body turning about the planted foot while the other
    /// swings. Entered from stopping or standing when the wanted heading is more than
    /// [`TURN_ON_SPOT_ABOVE_RAD`] away (or, asked to walk, more than [`WALK_OFF_ABOVE_RAD`]);
    /// left for starting once the walker faces within [`WALK_OFF_WITHIN_RAD`] of its way and is
    /// asked to walk, or for stopping once it faces within [`TURN_ON_SPOT_WITHIN_RAD`]. It does
    /// not travel: a crowd's model sees it standing.
    Turning,
}

impl GaitState {
    /// Whether the walker stays where it is (standing, or stepping on the spot to turn): it
    /// does not travel, whatever its speed factor.
    pub fn on_the_spot(self) -> bool {
        matches!(self, GaitState::Standing | GaitState::Turning)
    }
}

/// What steering asks of an agent (written by the user's or the crowd's steering systems, read
/// by the plugin). Put steering systems before [`super::AgeWalkSystems::AdvancePhase`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub struct WalkSteering {
    /// Where to face, radians about +Y (0 along +Z); `None` keeps the current heading. The
    /// heading turns towards it at up to [`WalkSteering::turn_rate`], on one foot at a time,
    /// following the mean direction of the last few frames' wishes (a wish that flips between
    /// two directions every frame is walked between them, not turned back and forth).
    pub desired_heading: Option<f32>,
    /// Fastest turn, radians per second. Default 1 (about 57°/s, a brisk walking turn; the body
    /// turns about the planted foot, so a faster turn kinks the pelvis path at each step).
    pub turn_rate: f32,
    /// Cadence factor (multiplies the age's tempo), clamped to [`TEMPO_SCALE_RANGE`]. Default 1.
    pub tempo_scale: f32,
    /// Wanted walking speed as a fraction of the agent's free speed ([`Walker::free_speed`]),
    /// clamped to [`SPEED_FACTOR_RANGE`]. Default 1. The gait gets there as people do, by
    /// shortening its steps and slowing its cadence together: the walk ratio (step length over
    /// cadence) stays roughly constant across speeds (Sekiya et al. 1997), so stride and cadence
    /// each scale with the square root of the factor. The change is smoothed over
    /// [`SPEED_RESPONSE_S`]. Below [`STOP_SPEED_MPS`] the agent stops on both feet; above
    /// [`START_SPEED_MPS`] it starts again ([`GaitState`]).
    pub speed_factor: f32,
}

impl Default for WalkSteering {
    fn default() -> WalkSteering {
        WalkSteering {
            desired_heading: None,
            turn_rate: 1.0,
            tempo_scale: 1.0,
            speed_factor: 1.0,
        }
    }
}

impl WalkSteering {
    /// Steering that turns the agent towards `heading` (radians about +Y).
    pub fn towards(heading: f32) -> WalkSteering {
        WalkSteering {
            desired_heading: Some(heading),
            ..WalkSteering::default()
        }
    }

    /// The speed factor in effect (clamped; NaN counts as 1).
    pub fn effective_speed_factor(&self) -> f32 {
        if self.speed_factor.is_nan() {
            1.0
        } else {
            self.speed_factor
                .clamp(SPEED_FACTOR_RANGE.0, SPEED_FACTOR_RANGE.1)
        }
    }

    /// The tempo scale in effect (clamped; NaN counts as 1).
    pub fn effective_tempo_scale(&self) -> f32 {
        if self.tempo_scale.is_nan() {
            1.0
        } else {
            self.tempo_scale
                .clamp(TEMPO_SCALE_RANGE.0, TEMPO_SCALE_RANGE.1)
        }
    }
}

/// This agent's standing height (m). Its skeleton and motion are the clip's scaled by this
/// over the clip's own height ([`BaseClip::standing_height_m`]), its cadence divided by the
/// square root of that scale (the same Froude number: [`crate::age::stature`]), and, walking by
/// age, its stride set so that it walks at its age's speed norm whatever its height
/// ([`crate::age::AgeModel::params_at_scale`], against the mean height of its sex at 20–29).
/// Without it an agent has the clip's size. It may change at any time: the body grows or
/// shrinks about its ground point. Scales are clamped to [`crate::age::stature::SCALE_RANGE`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Reflect)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct Stature(pub f32);

/// The most frames between two computed walks of one agent ([`AnimateEvery`]).
pub const MAX_ANIMATE_EVERY: u8 = 8;

/// An update-rate level of detail: this agent's walk is computed every `n`th frame (1, the
/// default: every frame; clamped to 1..=[`MAX_ANIMATE_EVERY`], 0 counting as 1), and shown
/// in the frames between by moving its joints and [`Transform`] in even steps towards the
/// next computed pose. Each computed frame walks on to the time of the agent's next one (its
/// walk is that far ahead of what is shown), so the agent is shown on time; a joint standing
/// still in both poses (a planted foot) stands exactly still, but a landing, sampled every
/// `n` frames, comes down at the interval's mean speed rather than easing in (at 4, the plant
/// check reads a few millimetres in the landing frame; at 2, under half a millimetre). For
/// agents far from the camera, where nobody sees the lower rate; the crowd demo's renderer
/// sets it by the distance to the camera ([`RateDistances`]).
///
/// Agents' computed frames are spread by entity, so a crowd at `n = 4` computes about a
/// quarter of its walks each frame. A new `n` takes effect at the end of the interval shown
/// (within the old `n` frames), so the rate changes, to every frame too, without a jump;
/// writing the agent's [`Transform`], [`Walker::phase`], its clip or its [`Stature`] computes
/// it in that frame, shown as computed. The steering sees what is shown, and what it asks
/// takes effect from the agent's next computed frame: an agent at `n = 4` reacts up to 4
/// frames later. No step is longer than [`super::AgeWalkSettings::max_step_s`]: at a low
/// frame rate `n` is cut to what fits (every 2nd frame at 30 a second, every frame at 15).
///
/// With a renderer of your own, set it by the distance to your camera, for example with the
/// demo's distances:
///
/// ```
/// # use bevy::prelude::*;
/// # use agewalk::ecs::{AgeWalkSystems, AnimateEvery, RateDistances};
/// /// Your camera (or whatever the distances are measured from).
/// #[derive(Component)]
/// struct Viewer;
///
/// fn far_walks_less_often(
///     camera: Query<&GlobalTransform, With<Viewer>>,
///     mut agents: Query<(&Transform, &mut AnimateEvery)>,
/// ) {
///     let Ok(eye) = camera.single().map(|c| c.translation()) else { return };
///     for (t, mut every) in &mut agents {
///         let rate = RateDistances::DEMO.rate_at(t.translation.distance(eye), *every);
///         every.set_if_neq(rate);
///     }
/// }
/// # let mut app = App::new();
/// app.add_systems(PostUpdate, far_walks_less_often.before(AgeWalkSystems::Resolve));
/// # app.world_mut().spawn((Viewer, GlobalTransform::default()));
/// # let far = app.world_mut().spawn((Transform::from_xyz(100.0, 0.0, 0.0), AnimateEvery(1))).id();
/// # app.update();
/// # assert_eq!(app.world().get::<AnimateEvery>(far), Some(&AnimateEvery(4)));
/// ```
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Reflect)]
#[reflect(Component, Default, Debug, PartialEq, Clone)]
pub struct AnimateEvery(pub u8);

impl Default for AnimateEvery {
    fn default() -> AnimateEvery {
        AnimateEvery(1)
    }
}

impl AnimateEvery {
    /// The frames between computed walks in effect: the value clamped to
    /// 1..=[`MAX_ANIMATE_EVERY`].
    pub fn effective(self) -> u8 {
        self.0.clamp(1, MAX_ANIMATE_EVERY)
    }
}

/// Distances (m) from the camera beyond which an agent's walk is computed every 2nd and every
/// 4th frame only ([`AnimateEvery`], the update-rate level of detail), with a 10 % margin
/// against flicker. Off by default ([`RateDistances::OFF`]); the crowd demo uses
/// [`RateDistances::DEMO`]. The demo's renderer (`render::BodyPlugin`, with the `demo` feature)
/// applies it to the drawn agents each frame: while on, the rule owns their [`AnimateEvery`];
/// turned off, it sets them back to every frame once.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct RateDistances {
    /// Every frame → every 2nd frame.
    pub every_2: f32,
    /// Every 2nd → every 4th frame.
    pub every_4: f32,
}

impl RateDistances {
    /// Every agent computed every frame.
    pub const OFF: RateDistances = RateDistances {
        every_2: f32::INFINITY,
        every_4: f32::INFINITY,
    };

    /// The demo's: every 2nd frame beyond 20 m (a body is about 25 pixels tall there in a
    /// 720-pixel view, and the frames between differ from a computed walk by under a
    /// millimetre), every 4th beyond 40 m (the low mesh's distance, where a pixel is about
    /// 5 cm and a landing's blur, a few millimetres, is far below one).
    pub const DEMO: RateDistances = RateDistances {
        every_2: 20.0,
        every_4: 40.0,
    };

    /// Whether any agent is computed less often than every frame.
    pub fn is_on(&self) -> bool {
        self.every_2.is_finite() || self.every_4.is_finite()
    }

    /// The rate for an agent `d` metres from the camera whose rate is `now`: the rate of its
    /// distance band, where it is past a band's edge by 10 % of the edge either way; `now`
    /// within 10 % of an edge (against flicker). A distance that is not a number keeps `now`.
    pub fn rate_at(&self, d: f32, now: AnimateEvery) -> AnimateEvery {
        let band = |margin: f32| {
            if d > self.every_4 * margin {
                4
            } else if d > self.every_2 * margin {
                2
            } else {
                1
            }
        };
        match (band(1.1), band(0.9)) {
            _ if d.is_nan() => now,
            (a, b) if a == b => AnimateEvery(a),
            _ => now,
        }
    }
}

impl Default for RateDistances {
    fn default() -> RateDistances {
        RateDistances::OFF
    }
}

/// What a computed frame of an agent at a lower update rate does with its pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum RateStep {
    /// Shown as computed: at every frame again, or after a teleport (the frames at the lower
    /// rate start from it in the next frame).
    #[default]
    AsIs,
    /// The first of the lower rate: a segment from the pose shown in the last frame.
    Enter,
    /// The next segment, from the pose shown now (the last computed) to the new one.
    Continue,
}

/// What [`AnimateEvery`] keeps per agent between computed frames. The agent's walk is computed
/// ahead of the frames shown: each computed frame walks on to the time of the agent's next
/// computed frame, and the frames till then are shown part-way from the pose shown now to it,
/// so the agent is shown on time and a change of rate (to every frame too) takes effect at the
/// end of a segment without a jump.
#[derive(Clone, Debug, Default)]
pub(crate) struct RateState {
    /// The rate of the segment shown (0 or 1: none, every frame).
    pub(crate) every: u8,
    /// Computed this frame (set by `advance_phase` for agents at a lower rate), and how.
    pub(crate) due: bool,
    pub(crate) step: RateStep,
    /// How far the walk is ahead of the frame shown (s).
    pub(crate) ahead_s: f32,
    /// Frames of the segment shown so far, and its length in frames.
    pub(crate) since: u8,
    pub(crate) span: u8,
    /// The segment shown (made the first time the agent enters a lower rate, so an agent at
    /// every frame carries a pointer only).
    pub(crate) segment: Option<Box<RateSegment>>,
    /// The segment holds an end to show.
    pub(crate) filled: bool,
    /// The clip the agent walked at its last frame at a lower rate.
    pub(crate) clip: Option<ClipKey>,
}

/// The segment an agent at a lower update rate is shown along.
#[derive(Clone, Debug, Default)]
pub(crate) struct RateSegment {
    /// Its end (what the agent's state is at): pose and transform. Each frame shown moves the
    /// agent's pose its share of the way there.
    pub(crate) next: ModelPose,
    pub(crate) next_transform: Transform,
    /// The transform shown as the lower rate began (the first segment's start).
    pub(crate) entered_from: Transform,
}

impl RateState {
    /// Whether the agent's walk has any lower-rate state to follow or end.
    pub(crate) fn in_use(&self) -> bool {
        self.every > 1 || self.filled
    }

    /// A new frame of `dt` at `every` (the agent's tick `tick` spreads the computed frames
    /// over the crowd): the time to walk now (at most `max_step`), or `None` to show the frame
    /// part-way along the segment. A new rate takes effect at the end of the segment shown;
    /// `restart` (a teleport, a phase set from outside) computes at once.
    pub(crate) fn begin_frame(
        &mut self,
        every: u8,
        tick: u32,
        dt: f32,
        max_step: f32,
        restart: bool,
    ) -> Option<f32> {
        self.ahead_s -= dt;
        self.since = self.since.saturating_add(1);
        self.due = !self.filled || restart || self.since >= self.span;
        if !self.due {
            return None;
        }
        self.every = every;
        // On to the agent's next tick at the rate: `every` frames from a computed frame on
        // time, fewer to get on time.
        let span = every.max(1) - (tick % u32::from(every.max(1))) as u8;
        // Shown as computed: at every frame, after a teleport, and entering the lower rate on
        // the frame before a tick (the first segment starts from it).
        if every <= 1 || restart || (!self.filled && span == 1) {
            self.step = RateStep::AsIs;
            // Shown as it is, the walk is on time from now: a lead it had (a restart within a
            // segment) is kept as a few frames' head start rather than caught up by standing
            // still for them.
            let walk = (-self.ahead_s).clamp(0.0, max_step);
            self.ahead_s = 0.0;
            // (A lag under the shortest step is dropped: see `MIN_STEP_S`.)
            return Some(if walk < MIN_STEP_S { 0.0 } else { walk });
        }
        // Entering the lower rate, the segment starts at the pose shown in the last frame and
        // this frame is its first; the computed pose is that of the segment's last frame,
        // where the next segment starts.
        let (ahead, since) = if self.filled {
            self.step = RateStep::Continue;
            (f32::from(span) * dt, 0)
        } else {
            self.step = RateStep::Enter;
            (f32::from(span - 1) * dt, 1)
        };
        (self.since, self.span) = (since, span);
        // Never a longer step than at every frame (`every` is at most what fits); time not
        // walked for the cap is lost, as in a hitch.
        let walk = (ahead - self.ahead_s).clamp(0.0, max_step);
        // Under the shortest step nothing is walked, the lag kept (see `MIN_STEP_S`).
        let walk = if walk < MIN_STEP_S { 0.0 } else { walk };
        self.ahead_s = (self.ahead_s + walk).max(0.0);
        Some(walk)
    }

    /// The share of what is left of the segment that this frame moves (1 over the frames left,
    /// this one included): even steps along it.
    pub(crate) fn step_share(&self) -> f32 {
        1.0 / f32::from(self.span.saturating_sub(self.since).saturating_add(1))
    }
}

/// The clip this agent walks, instead of the shared [`super::AgeWalkClip`]. Adding, changing or
/// removing it switches the agent's walk at once, its planted feet kept where they are.
#[derive(Component, Clone, Debug, PartialEq, Eq, Reflect)]
#[reflect(Component, Debug, PartialEq, Clone)]
pub struct WalkClip(pub Handle<BaseClip>);

/// The clip an agent's state was made for: its asset and the number of times that asset had
/// changed (added, modified) when the state was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ClipKey {
    pub(crate) id: AssetId<BaseClip>,
    pub(crate) revision: u32,
}

/// The wanted heading is followed as its mean direction over this many frames (the mean of
/// unit vectors; 0.067 s at 60 frames a second). A crowd's wish that flips between two
/// directions frame by frame (its direction and an alternative taking turns) turned the body
/// back and forth at the full turn rate, 2 rad/s, every frame: the pelvis shimmied 8-9 mm a
/// frame per frame about the planted foot (two thirds of the bottleneck's frames over 5 mm).
/// A first-order low-pass of the wish strong enough to calm it (0.15 s) made the crowd react
/// late: 8 of 10 bottleneck seeds failed.
pub(crate) const TURN_WISH_FRAMES: usize = 4;

/// The walking state of an agent, kept by the [`super::AgeWalkPlugin`]'s systems. Read it; the
/// only field to write is [`Walker::phase`] at spawn (to desynchronise a crowd). Steering goes
/// through [`WalkSteering`], the agent's place and facing through its [`Transform`].
#[derive(Component, Clone, Debug, Reflect)]
#[reflect(Component, Default, Debug, Clone)]
pub struct Walker {
    /// Gait cycle phase in [0, 1); phase 0 is the left foot's plant. Set it at spawn to
    /// desynchronise a crowd; writing it later jumps the walk to that phase.
    pub phase: f32,
    pub(crate) heading: f32,
    pub(crate) current: AgeParams,
    pub(crate) from: AgeParams,
    pub(crate) target: AgeParams,
    pub(crate) blend: f32,
    #[reflect(ignore)]
    pub(crate) resolved: Option<(AgeWalk, ClipKey, Option<u32>)>,
    #[reflect(ignore)]
    pub(crate) clip: Option<ClipKey>,
    #[reflect(ignore)]
    pub(crate) lock: Option<FootLock>,
    pub(crate) time_step: f32,
    pub(crate) tempo: f32,
    pub(crate) started: bool,
    #[reflect(ignore)]
    pub(crate) written: Option<Transform>,
    pub(crate) last_pelvis: Option<Vec3>,
    pub(crate) speed: f32,
    #[reflect(ignore)]
    pub(crate) prepared: PreparedDeform,
    #[reflect(ignore)]
    pub(crate) prepared_for: Option<AgeParams>,
    pub(crate) phase_acc: f64,
    pub(crate) phase_written: f32,
    /// The base cycle's phase shown this frame (the clock phase re-timed for the double
    /// support).
    pub(crate) cycle_phase: f32,
    /// The speed factor walked (smoothed towards [`WalkSteering::speed_factor`]).
    pub(crate) speed_factor: f32,
    /// How fast the speed factor is changing (per second): it follows the steering as a
    /// critically damped spring, so that neither it nor its rate jumps.
    pub(crate) speed_factor_rate: f32,
    /// The speed factor the gait walks at (the smoothed one, or the slow step it stops and
    /// starts from): its square root scales the stride and the cadence.
    pub(crate) gait_factor: f32,
    /// Walking, stopping, standing or starting.
    pub(crate) gait: GaitState,
    /// The stop/start ramp on the cadence (1 walking, 0 standing).
    pub(crate) gait_ramp: f32,
    /// The factor on the cadence the gait state asks for (before the stop/start ramp),
    /// followed at a limited rate (see `CADENCE_RATE_PER_S`).
    pub(crate) cadence: f32,
    /// Stopping: the cadence has begun to come to rest (it begins only with both feet down,
    /// then goes on).
    pub(crate) ramp_falling: bool,
    /// How long (s) the wanted heading has been far enough away to turn on the spot for.
    pub(crate) turn_wanted_s: f32,
    /// Turning on the spot: the feet landed since the walker faced its way (it squares up
    /// both feet before it stops).
    pub(crate) turn_steps: u8,
    /// Both feet were down at the phase shown last frame.
    pub(crate) last_both: bool,
    /// The way the body last turned (+1, −1; 0 before any turn): turning on the spot, a turn
    /// wanted nearly opposite the facing goes on that way rather than the way the shorter arc
    /// points this frame (wishes either side of straight behind set it turning back and
    /// forth: an agent stood so in an empty corridor for 40 s).
    pub(crate) turn_sign: f32,
    /// How fast the heading turned in the last frame it turned (rad/s, + towards +heading);
    /// it changes at most at `TURN_ACCEL_RAD_S2`.
    pub(crate) heading_rate: f32,
    /// How far the legs are in the standing pose (0 walking, 1 standing): the stride shrinks to
    /// nothing over the last steps, so the feet come to stand side by side.
    pub(crate) stand_blend: f32,
    /// Whether the swing under way when the gait state last changed has landed (true at once
    /// where none was, or it had not yet passed `CLOSE_STEP_BEFORE_SWING`): until then that
    /// swing lands at the stride it has. A stop asked for late in a swing so lets that step
    /// land (the stance foot is behind the body then, and shrinking the legs to stand upright
    /// over it would pull the body back) and closes the feet over the next; a stop called off
    /// then lands it as it was going.
    pub(crate) swing_landed: bool,
    /// Starting, whether the first step (a short one) has landed.
    pub(crate) first_step_landed: bool,
    /// Per foot (left, right), planted on its heel: the base cycle's heel height then (model
    /// space), at which a stop's closing step keeps holding it (see `hold_heels_at_rest`).
    pub(crate) heel_held: [Option<f32>; 2],
    /// How flat the planted feet are pitched (0 as the walk has them, 1 flat on the floor): it
    /// changes only while the cadence is at rest, so no foot lifts off half flattened.
    pub(crate) flat_feet: f32,
    /// The speed walked at speed factor 1 (m/s).
    pub(crate) free_speed: f32,
    /// The factor on the legs' swing (the stride walked relative to the parameters'): it
    /// follows the stride asked for only while one foot is planted and the other swings (in
    /// double support a change would pull the planted feet apart or together).
    pub(crate) leg_scale: f32,
    /// How much [`Walker::leg_scale`] changed in the last frame: a swing that lands at its
    /// stride after a change of gait state (see `Walker::swing_landed`) lets that change die
    /// away over `LEG_COAST_S` instead of stopping it in one frame (that jolted the body
    /// forwards 2.4 mm a frame per frame at a stop).
    pub(crate) leg_rate: f32,
    /// The swinging foot's progress through its swing last frame (0 in double support).
    pub(crate) swing_seen: f32,
    /// This swing's shrinking stride is capped to the swing's own pace, to its end whatever the
    /// gait state becomes (set by a stop turning into a turn on the spot late in the swing;
    /// see `follow_stride`).
    pub(crate) swing_shrink_capped: bool,
    /// The last few wanted headings as directions (sin, cos), how many were seen since the
    /// wish began, and their mean (rad), which the heading follows.
    pub(crate) wish_recent: [Vec2; TURN_WISH_FRAMES],
    pub(crate) wish_seen: usize,
    pub(crate) wish_mean: f32,
    /// The body's size relative to the clip (from [`Stature`]; 1 without one).
    pub(crate) scale: f32,
    /// The scale [`Stature`] asks for, applied by `animate`.
    pub(crate) scale_target: f32,
    /// The map from the lock's (clip-sized) space to the agent's space: `A + scale · p`.
    pub(crate) space_offset: Vec3,
    /// The update-rate level of detail's state ([`AnimateEvery`]).
    #[reflect(ignore)]
    pub(crate) rate: RateState,
}

impl Default for Walker {
    fn default() -> Walker {
        Walker {
            phase: 0.0,
            heading: 0.0,
            current: AgeParams::default(),
            from: AgeParams::default(),
            target: AgeParams::default(),
            blend: 1.0,
            resolved: None,
            clip: None,
            lock: None,
            time_step: 0.0,
            tempo: 1.0,
            started: false,
            written: None,
            last_pelvis: None,
            speed: 0.0,
            prepared: PreparedDeform::default(),
            prepared_for: None,
            phase_acc: 0.0,
            phase_written: f32::NAN,
            cycle_phase: 0.0,
            speed_factor: 1.0,
            speed_factor_rate: 0.0,
            gait_factor: 1.0,
            gait: GaitState::Walking,
            gait_ramp: 1.0,
            cadence: 1.0,
            ramp_falling: false,
            turn_wanted_s: 0.0,
            turn_steps: 0,
            last_both: true,
            turn_sign: 0.0,
            heading_rate: 0.0,
            stand_blend: 0.0,
            swing_landed: false,
            first_step_landed: false,
            heel_held: [None; 2],
            flat_feet: 0.0,
            free_speed: 0.0,
            leg_scale: 1.0,
            leg_rate: 0.0,
            swing_seen: 0.0,
            swing_shrink_capped: false,
            wish_recent: [Vec2::ZERO; TURN_WISH_FRAMES],
            wish_seen: 0,
            wish_mean: 0.0,
            scale: 1.0,
            scale_target: 1.0,
            space_offset: Vec3::ZERO,
            rate: RateState::default(),
        }
    }
}

impl Walker {
    /// A walker starting at cycle phase `phase` (wrapped into [0, 1)).
    pub fn at_phase(phase: f32) -> Walker {
        Walker {
            phase: if phase.is_finite() {
                phase.rem_euclid(1.0)
            } else {
                0.0
            },
            ..Walker::default()
        }
    }

    /// Facing and walking direction: radians about +Y, 0 along +Z (from the spawn
    /// [`Transform`]'s rotation, then turned by steering).
    pub fn heading(&self) -> f32 {
        self.heading
    }

    /// The parameters walked this frame (blending towards the target after a change).
    pub fn current(&self) -> &AgeParams {
        &self.current
    }

    /// The parameters the walk is blending towards (equal to [`Walker::current`] once blended).
    pub fn target(&self) -> &AgeParams {
        &self.target
    }

    /// The time step the systems took this frame (s): the frame's delta, capped at
    /// [`super::AgeWalkSettings::max_step_s`].
    pub fn time_step(&self) -> f32 {
        self.time_step
    }

    /// The frame's time step.
    #[deprecated(note = "renamed `time_step` (a step is a footstep)")]
    pub fn step(&self) -> f32 {
        self.time_step
    }

    /// The cadence factor walked this frame: the parameters' tempo times the clamped
    /// [`WalkSteering::tempo_scale`].
    pub fn tempo(&self) -> f32 {
        self.tempo
    }

    /// The measured walking speed over the ground (m/s): the pelvis's horizontal travel, smoothed
    /// over about two seconds.
    pub fn speed(&self) -> f32 {
        self.speed
    }

    /// The foot lock's state (after the first frame).
    pub fn foot_lock(&self) -> Option<&FootLock> {
        self.lock.as_ref()
    }

    /// The base cycle's phase shown this frame: [`Walker::phase`] (the walk's clock) re-timed
    /// for the double support of its parameters ([`crate::age::timing`]); the foot contacts of
    /// the clip are looked up at this phase.
    pub fn cycle_phase(&self) -> f32 {
        self.cycle_phase
    }

    /// The speed this agent walks at when nothing slows it (m/s): its parameters' speed (from
    /// its clip's calibrated age model), at its size (Froude) and cadence factor.
    pub fn free_speed(&self) -> f32 {
        self.free_speed
    }

    /// The speed factor walked this frame (smoothed towards [`WalkSteering::speed_factor`]);
    /// the stride and the cadence each scale with its square root.
    pub fn speed_factor(&self) -> f32 {
        self.speed_factor
    }

    /// The factor on the legs' swing this frame (the stride walked relative to its parameters'):
    /// the stride asked for, taken up only while one foot swings.
    pub fn leg_scale(&self) -> f32 {
        self.leg_scale
    }

    /// Walking, stopping, standing or starting.
    pub fn gait_state(&self) -> GaitState {
        self.gait
    }

    /// The body's size relative to its clip (from [`Stature`]; 1 without one).
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// The clip the agent is bound to (its [`WalkClip`] or the shared one), once loaded.
    pub fn clip_id(&self) -> Option<AssetId<BaseClip>> {
        self.clip.map(|k| k.id)
    }

    /// The clip the agent is bound to and that clip's revision
    /// ([`super::ClipRevisions`]): what anything derived from its skeleton is keyed on.
    pub fn clip_key(&self) -> Option<(AssetId<BaseClip>, u32)> {
        self.clip.map(|k| (k.id, k.revision))
    }

    /// Whether the agent has walked a frame (it has a clip, parameters and a place).
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Whether the agent's walk was computed this frame: false only for a frame shown
    /// interpolated at a lower update rate ([`AnimateEvery`]).
    pub fn computed_this_frame(&self) -> bool {
        !self.rate.in_use() || self.rate.due
    }
}

/// An agent's output (its buffers reused every frame, so nothing allocates): every joint's
/// position and rotation in the agent's space (the world, or its parent's space; see the
/// [module docs](self)), and the anchors of its planted feet. The intermediate poses live in
/// per-thread scratch, not per agent.
#[derive(Component, Clone, Debug, Default, Reflect)]
#[reflect(Component, Default, Debug, Clone)]
pub struct WalkerPose {
    /// The ground height in the lock's (clip-sized) space.
    #[reflect(ignore)]
    pub(crate) lock_ground: Option<f32>,
    /// The ground height in the agent's space.
    #[reflect(ignore)]
    pub(crate) ground: Option<f32>,
    /// Joints (positions in metres, rotations), in skeleton order.
    #[reflect(ignore)]
    pub world: ModelPose,
    /// Per foot (left, right): its support and anchor while planted and locked.
    #[reflect(ignore)]
    pub planted: [Option<(Support, Vec3)>; 2],
    /// The pivot foot, if one is planted.
    #[reflect(ignore)]
    pub pivot: Option<Side>,
}

impl WalkerPose {
    /// The ground height under the agent (m), once it has walked a frame.
    pub fn ground(&self) -> Option<f32> {
        self.ground
    }
}
