//! The components of an agent: [`AgeWalk`] (what the user sets), [`Walker`] (its walking state)
//! and [`WalkerPose`] (its pose buffers and the world-space joints the renderer and tests read).

use bevy::prelude::*;

use crate::age::{AgeParams, PreparedDeform, Sex};
use crate::locomotion::FootLock;
use crate::motion::contact::Support;
use crate::motion::{ModelPose, Side};

/// An age in years, with the optional sex (speed norms) and seed (posture draw).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgeSpec {
    /// Age in years.
    pub years: f32,
    /// Sex for the speed norms; `None` takes their mean.
    pub sex: Option<Sex>,
    /// Seed for the posture type drawn from the age's mix; `None` takes the most likely type.
    pub seed: Option<u64>,
}

/// An agent that walks like a person of some age. Spawning one with a [`Transform`] (its start
/// position on the ground and facing) is all it takes; the required [`Walker`] and
/// [`WalkerPose`] fill in the rest.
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
#[derive(Component, Clone, Debug, PartialEq)]
#[require(Walker, WalkerPose, Transform)]
pub struct AgeWalk {
    /// Take the parameters from this age (through the clip's calibrated age model); `None`
    /// uses [`AgeWalk::params`].
    pub age: Option<AgeSpec>,
    /// The parameters when no age is given (clamped into range, with a warning, if needed).
    pub params: AgeParams,
    /// The stance-foot lock for this agent (also needs the global
    /// [`super::AgeWalkSettings::lock`]); off plays the clip's root motion instead.
    pub lock: bool,
    /// Walk on the spot, as on a treadmill (no travel, no lock): for line-ups that compare walks.
    pub in_place: bool,
}

impl Default for AgeWalk {
    /// The unchanged walk of the base clip, foot-locked.
    fn default() -> AgeWalk {
        AgeWalk::from_params(AgeParams::default())
    }
}

impl AgeWalk {
    /// Walks like a person of `years` (mean of the sexes, most likely posture).
    pub fn from_age(years: f32) -> AgeWalk {
        AgeWalk::from_age_spec(AgeSpec {
            years,
            sex: None,
            seed: None,
        })
    }

    /// Walks like the person `spec` describes.
    pub fn from_age_spec(spec: AgeSpec) -> AgeWalk {
        AgeWalk {
            age: Some(spec),
            params: AgeParams::default(),
            lock: true,
            in_place: false,
        }
    }

    /// Walks with these parameters.
    pub fn from_params(params: AgeParams) -> AgeWalk {
        AgeWalk {
            age: None,
            params,
            lock: true,
            in_place: false,
        }
    }

    /// The same, walking on the spot (see [`AgeWalk::in_place`]).
    pub fn on_the_spot(mut self) -> AgeWalk {
        self.in_place = true;
        self
    }

    /// The same, with the stance lock on or off.
    pub fn with_lock(mut self, on: bool) -> AgeWalk {
        self.lock = on;
        self
    }
}

/// The walking state of an agent. Steering writes [`Walker::desired_heading`]; everything else
/// is kept by the [`super::AgeWalkPlugin`]'s systems.
#[derive(Component, Clone, Debug)]
pub struct Walker {
    /// Gait cycle phase in [0, 1); phase 0 is the left foot's plant. Set it at spawn to
    /// desynchronise a crowd.
    pub phase: f32,
    /// Facing and walking direction: radians about +Y, 0 along +Z.
    pub heading: f32,
    /// Where steering wants to face; the heading turns towards it at [`Walker::turn_rate`].
    pub desired_heading: f32,
    /// Fastest turn, radians per second. Default 1 (about 57°/s, a brisk walking turn; the body
    /// turns about the planted foot, so a faster turn kinks the pelvis path at each step).
    pub turn_rate: f32,
    /// Cadence factor from steering (multiplies the age's tempo). Default 1.
    pub tempo_scale: f32,
    /// The parameters walked this frame (blending towards the target after a change).
    pub current: AgeParams,
    pub(crate) from: AgeParams,
    pub(crate) target: AgeParams,
    pub(crate) blend: f32,
    pub(crate) resolved: Option<AgeWalk>,
    pub(crate) lock: Option<FootLock>,
    pub(crate) step: f32,
    pub(crate) started: bool,
    pub(crate) last_pelvis: Option<Vec3>,
    pub(crate) speed: f32,
    pub(crate) prepared: PreparedDeform,
    pub(crate) prepared_for: Option<AgeParams>,
    pub(crate) phase_acc: f64,
    pub(crate) phase_written: f32,
}

impl Default for Walker {
    fn default() -> Walker {
        Walker {
            phase: 0.0,
            heading: 0.0,
            desired_heading: 0.0,
            turn_rate: 1.0,
            tempo_scale: 1.0,
            current: AgeParams::default(),
            from: AgeParams::default(),
            target: AgeParams::default(),
            blend: 1.0,
            resolved: None,
            lock: None,
            step: 0.0,
            started: false,
            last_pelvis: None,
            speed: 0.0,
            prepared: PreparedDeform::default(),
            prepared_for: None,
            phase_acc: 0.0,
            phase_written: f32::NAN,
        }
    }
}

impl Walker {
    /// A walker facing `heading` (radians about +Y) at cycle phase `phase`.
    pub fn new(heading: f32, phase: f32) -> Walker {
        Walker {
            heading,
            desired_heading: heading,
            phase: phase.rem_euclid(1.0),
            ..Walker::default()
        }
    }

    /// The time step the systems took this frame (s).
    pub fn step(&self) -> f32 {
        self.step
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
}

/// An agent's output (its buffers reused every frame, so nothing allocates): every joint's
/// world position and rotation, and the world anchors of its planted feet. The intermediate
/// poses live in per-thread scratch, not per agent.
#[derive(Component, Clone, Debug, Default)]
pub struct WalkerPose {
    pub(crate) ground: Option<f32>,
    /// Joints in the world (positions in metres, rotations), in skeleton order.
    pub world: ModelPose,
    /// Per foot (left, right): its support and world anchor while planted and locked.
    pub planted: [Option<(Support, Vec3)>; 2],
    /// The pivot foot, if one is planted.
    pub pivot: Option<Side>,
}
