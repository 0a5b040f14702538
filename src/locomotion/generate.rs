//! Whole aged walks: the base cycle sampled, deformed, travelling forward and foot-locked (the
//! paper's §2.4 done offline, plus a second-foot hold by IK), as a [`Clip`] of the base skeleton.

use glam::{Quat, Vec3};

use super::{PivotSelector, smoothstep, wrap_angle};
use crate::age::{AgeParams, Deformer, JointSet, ModelScratch, PreparedDeform};
use crate::motion::clip::Clip;
use crate::motion::contact::Support;
use crate::motion::cycle::{BaseHeights, GaitCycle, add_travel, travel_carrier};
use crate::motion::ik::{
    carry_end, leg_reach_from, reachable_shift_within, solve_leg_to_end, solve_legs_to_end_x4,
    turn_end, turn_to_height,
};
use crate::motion::pose::{ModelPose, Pose, local_pose_from_model};
use crate::motion::roles::Side;

/// A base clip with its deformer: everything needed to generate aged walks.
#[derive(Clone, Debug)]
pub struct WalkGenerator {
    /// The base cycle.
    pub base: GaitCycle,
    /// Its deformer.
    pub deformer: Deformer,
}

impl WalkGenerator {
    /// Prepares generation from a base cycle.
    pub fn new(base: GaitCycle) -> WalkGenerator {
        let deformer = Deformer::new(&base);
        WalkGenerator { base, deformer }
    }

    /// See [`generate_walk`].
    pub fn generate(&self, params: &AgeParams, cycles: usize) -> Clip {
        generate_walk(&self.base, &self.deformer, params, cycles)
    }
}

/// How long the hold of a lifted foot fades out (s).
const RELEASE_S: f32 = 0.1;

/// How long a new pivot's IK hold fades out while the body takes it up (s).
const HANDOVER_S: f32 = 0.25;

/// How long a lifted foot's yaw hold fades out (s): the foot turns back to the pose's own yaw
/// about the point it last stood on, early in its swing.
const YAW_RELEASE_S: f32 = 0.15;

/// How long a planted foot's pitch onto the floor fades out for once its support changes (s):
/// heel to ball, or lifting off.
const PITCH_RELEASE_S: f32 = 0.15;

/// How far through its swing (0 to 1) a swinging foot begins to be reached for: the body
/// comes down for its landing from there on ([`FootLock::lowering_to_reach`]).
const LAND_REACH_FROM: f32 = 0.6;

/// How far through its swing (0 to 1) a leg at rest begins to bring its foot to the height its
/// landing point will be held at ([`LockInput::with_leg_swing`]). From 0.9 the largest drop of
/// a landing foot in one frame is 16 mm (40 mm before; bottleneck seed 1); from 0.8 or 0.85 it
/// is 10-12 mm, but the ring at 4 /m² slid a planted foot 0.57 mm a frame (0.38 before, bound
/// 0.5): the heel comes down early while the foot still moves.
const LAND_HEIGHT_FROM: f32 = 0.9;

/// Within this distance (m) of a straight leg, the body's lowering for the other planted foot
/// to reach its hold eases in ([`FootLock::lowering_to_reach`]).
const REACH_EASE_M: f32 = 0.01;

/// A foot that comes down with its ball at most this high above its flat height and its heel
/// higher than that above its own (m) lands on its ball ([`FootLock::land_toe_first`]).
const TOE_FIRST_M: f32 = 1e-3;
/// A foot landed on its ball goes over to its heel once the heel is down to this height above
/// the height the heel is held at (m).
const TOE_FIRST_END_M: f32 = 2e-4;
/// Only legs nearly at rest land on the ball first ([`LockInput::leg_swing`] under this): in a
/// jam's short slow steps (a leg swing of about 0.45) the heel, held up until it came down,
/// often never did before the step rolled on to the ball, and the walker went on tiptoe.
const TOE_FIRST_LEG_SWING: f32 = 0.1;

/// Over how long (s) from the heel's plant its foot's ball is brought up from the floor to
/// its own flat height (see [`FootLock::apply`]'s floor pass).
const BALL_UP_S: f32 = 0.1;

/// How far into its swing (0 to 1) a foot lifted by a leg near rest is held by its ball (see
/// [`FootLock::apply`]).
const BALL_SWING_UNTIL: f32 = 0.5;

/// How far (m) above its flat height a held heel has risen when a foot whose ball is held up
/// on its floor rolls on to the ball.
const HEEL_RISE_M: f32 = 2e-3;

/// How close (m) to its flat height the base pose's ball must be for a foot to roll on to it
/// early: in early stance the base pose's ball is still coming down.
const BALL_DOWN_M: f32 = 1e-3;

/// The natural frequency (rad/s) of the spring the body's height follows the ball's hold by
/// after an early roll.
const ROLL_SPRING_RAD_S: f32 = 12.0;

/// A hold fading out smoothly: from `start`, leaving at `rate` (per second), to zero with zero
/// speed after the fade's duration (a cubic Hermite curve), so neither the held point's place
/// nor its speed jumps when the fade begins or ends.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Fade {
    start: Vec3,
    rate: Vec3,
    /// Time since the fade began (s).
    t: f32,
}

/// The fastest rate a fade starts with (m/s): a hold that moved faster (a glitch) is not
/// carried on.
const MAX_FADE_RATE: f32 = 3.0;

impl Fade {
    fn new(start: Vec3, rate: Vec3) -> Fade {
        Fade {
            start,
            rate: rate.clamp_length_max(MAX_FADE_RATE),
            t: 0.0,
        }
    }

    /// The hold's value after `t` of a fade lasting `duration` (s).
    fn value(&self, duration: f32) -> Vec3 {
        let u = (self.t / duration).clamp(0.0, 1.0);
        let h00 = (1.0 + 2.0 * u) * (1.0 - u) * (1.0 - u);
        let h10 = u * (1.0 - u) * (1.0 - u);
        self.start * h00 + self.rate * (h10 * duration)
    }

    /// Turned by a rotation (a teleport).
    fn turned(self, turn: Quat) -> Fade {
        Fade {
            start: turn * self.start,
            rate: turn * self.rate,
            ..self
        }
    }
}

/// The yaw (radians about +Y, 0 along +Z) of a foot in a model pose: the direction from its heel
/// point to its ball.
fn foot_yaw(base: &GaitCycle, model: &ModelPose, side: Side) -> f32 {
    let v = base.support_point(model, side, Support::Toe)
        - base.support_point(model, side, Support::Heel);
    v.x.atan2(v.z)
}

/// The yaw of a turn about +Y.
fn yaw_of(q: Quat) -> f32 {
    let f = q * Vec3::Z;
    f.x.atan2(f.z)
}

fn horizontal(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// One frame's inputs to [`FootLock::apply`].
#[derive(Clone, Copy, Debug)]
pub struct LockInput<'a> {
    /// The base cycle (support points, heel offsets).
    pub base: &'a GaitCycle,
    /// The deformer's flexion axis (the IK's fallback bending plane).
    pub flexion_axis: Vec3,
    /// The undeformed base pose's foot heights at this phase, model space
    /// ([`GaitCycle::base_heights_at`]): the ground heights the feet are held to.
    pub base_heights: BaseHeights,
    /// The base cycle's phase.
    pub phase: f32,
    /// Support of the left and right foot at this phase.
    pub support: [Option<Support>; 2],
    /// How fast each foot's support point moves in the source capture at this phase (m/s); see
    /// [`GaitCycle::support_speed_at`].
    pub support_speed: [f32; 2],
    /// Seconds since the last frame.
    pub dt: f32,
    /// The walk's steady travel (model space, m/s): what the body moves by when no planted foot
    /// carries it (a switch of pivot with the old one already lifted, or the lock switched off).
    pub travel_velocity: Vec3,
    /// World height of the base cycle's model-space `y = 0`: the ground's height minus the base
    /// cycle's own ground height (0 offline, where the clip keeps its heights).
    pub height_bias: f32,
    /// The swinging foot's height above the floor as a factor of the base pose's
    /// ([`crate::age::AgeParams::foot_clearance`]); 1 leaves the swing as it is.
    pub clearance: f32,
    /// How far the walker is standing (0 walking, 1 standing): planted feet are pitched flat
    /// onto the floor and held at their flat heights, by this fraction.
    pub stand: f32,
    /// The walk's own factor on the leg swing (1 the walk's full stride, 0 legs at rest: a step
    /// on the spot, the closing step of a stop; see [`LockInput::with_leg_swing`]).
    pub leg_swing: f32,
}

impl<'a> LockInput<'a> {
    /// The inputs at `phase` of `base`: its foot heights, supports and support speeds there, with
    /// the given time step, travel velocity and height bias.
    pub fn at_phase(
        base: &'a GaitCycle,
        flexion_axis: Vec3,
        phase: f32,
        dt: f32,
        travel_velocity: Vec3,
        height_bias: f32,
    ) -> LockInput<'a> {
        LockInput {
            base,
            flexion_axis,
            base_heights: base.base_heights_at(phase),
            phase,
            support: Side::BOTH.map(|s| base.support_at(s, phase)),
            support_speed: Side::BOTH.map(|s| base.support_speed_at(s, phase)),
            dt,
            travel_velocity,
            height_bias,
            clearance: 1.0,
            stand: 0.0,
            leg_swing: 1.0,
        }
    }

    /// The same with the walk's factor on the leg swing, `leg_swing` (1 its full stride, 0 legs
    /// at rest). The swing holds a foot by its lowest point at the base pose's lowest height,
    /// and the stance by its support point at the base pose's height for it; where the foot's
    /// angle differs from the base pose's (legs scaled towards rest), the two disagree, and a
    /// foot pointing down came down about 4 cm in the touch-down frame. By `1 − leg_swing` of
    /// the way, over the end of the swing, the point it lands on is brought to the height it
    /// will be held at, and over the first half the ball is held no lower than the stance
    /// held it (a foot lifted flat by legs near rest fell 3 cm at lift-off).
    pub fn with_leg_swing(mut self, leg_swing: f32) -> LockInput<'a> {
        self.leg_swing = unit_or(leg_swing, 1.0);
        self
    }

    /// The same with `stand` (0 walking … 1 standing, see [`LockInput::stand`]).
    pub fn with_stand(mut self, stand: f32) -> LockInput<'a> {
        self.stand = unit_or(stand, 0.0);
        self
    }

    /// The height a planted foot's support point is held at: the base pose's, blended towards
    /// its flat height by [`LockInput::stand`] (model space, before the height bias).
    pub fn support_height(&self, side: Side, support: Support) -> f32 {
        let h = self.base_heights.support(side, support);
        if self.stand > 0.0 {
            h + (self.base.flat_height(side, support) - h) * self.stand
        } else {
            h
        }
    }

    /// The same with the swinging foot's clearance factor `clearance`.
    pub fn with_clearance(mut self, clearance: f32) -> LockInput<'a> {
        self.clearance = if clearance.is_finite() {
            clearance
        } else {
            1.0
        };
        self
    }
}

/// The stance-foot lock, in the world.
///
/// The pose is in place in model space; the lock owns the map from model space to the world, a
/// heading (a turn about +Y) and an offset. Each frame the offset is solved so the pivot foot's
/// support point stays on its anchor in the world (horizontally) and at the height it has in the
/// base pose (vertically): the agent travels by its own feet, and a change of heading turns the
/// body about the planted foot. The other planted foot is held on its own anchor by two-bone IK
/// and released smoothly when it lifts; a swinging foot is lifted by IK wherever it would pass
/// lower than in the base pose. The same lock makes the offline walks ([`generate_walk`]) and
/// runs per agent in the ECS.
#[derive(Clone, Debug)]
pub struct FootLock {
    selector: PivotSelector,
    anchor: Vec3,
    offset: Vec3,
    heading: Quat,
    /// The yaw of `heading` (rad; [`yaw_of`]), kept beside it: the foot-yaw hold needs it each
    /// frame, and the heading changes only when the body turns.
    heading_yaw: f32,
    held: [Option<(Support, Vec3)>; 2],
    /// Per foot: its IK hold (while planted, the displacement and its rate; after it lifts,
    /// fading out over [`RELEASE_S`]).
    release: [Fade; 2],
    /// The new pivot's IK hold, fading out over [`HANDOVER_S`] while the body takes it up.
    handover: Fade,
    /// The body's height across a change of pivot point (in `y`): the new point's base height
    /// need not put the body where the old one did (a deformed foot's heel and ball are not at
    /// their base pose's heights at once), so the difference fades out over [`HANDOVER_S`].
    settle: Fade,
    /// Since the last change of pivot, an early roll on to the ball: the body's height follows
    /// the ball's hold through a spring instead of `settle` (until it has caught up), the
    /// pivot's foot held on the floor through it. The spring's state: the body's height and
    /// vertical speed, and the hold's height in the last frame (model offset, m and m/s).
    roll_body: Option<(f32, f32, f32)>,
    /// The body's height and vertical speed in the last frame.
    last_height: Option<(f32, f32)>,

    /// Per foot while planted: its yaw in the world, held from the plant.
    yaw: [Option<f32>; 2],
    /// Per foot: the yaw correction (model space, rad, in `x`) and its rate, fading out over
    /// [`YAW_RELEASE_S`] once the foot lifts.
    yaw_release: [Fade; 2],
    /// Per foot: the pitch it was turned by onto the floor in the last frame (rad about the
    /// flexion axis) and the support it had then.
    pitch: [(f32, Option<Support>); 2],
    /// Per foot: that pitch (in `x`), fading out over [`PITCH_RELEASE_S`] once its support
    /// changed.
    pitch_release: [Fade; 2],
    /// Per foot: planted on its ball while its heel comes down ([`FootLock::land_toe_first`]).
    toe_first: [Option<f32>; 2],
    /// Per foot: where the last frame left its heel point and ball (world), `None` before the
    /// first frame.
    feet_at: [Option<[Vec3; 2]>; 2],
    /// The pivot's landing on its ball ended this frame: it is anchored afresh.
    reanchor: bool,
    /// Per foot held by its heel: for how long (s) so far (0 in the frame of its plant).
    heel_held_s: [Option<f32>; 2],
    /// Per foot: how far (m) under its flat height its ball was when its heel was planted.
    ball_short: [f32; 2],
    /// The pivot rolls on to its ball from the next frame: the body's height (model offset)
    /// that would have held the ball this frame, from which the spring of `roll_body` takes the
    /// hold's speed in the frame of the switch.
    roll_raw: Option<f32>,
    /// Per foot held by its heel: its ball is down on its floor while the heel rises, so the
    /// foot rolls on to its ball before the base cycle does (see [`FootLock::apply`]).
    rolled: [bool; 2],
    fresh: bool,
}

/// The shortest step (s) the lock measures a speed over (the body's height, a hold's, a foot's
/// yaw correction): over a shorter one the rounding of positions reads as metres a second
/// (4 ns steps threw the pelvis 26 mm further in the next frame, 280 m through the ECS before
/// it carried such frames over). A shorter step keeps the last speed (the height's) or takes
/// none (a hold's, a yaw's: they fade from rest).
pub const RATE_MIN_DT_S: f32 = 1e-4;

/// The legs' solves of one lock frame, put off to its end: each hold, turn or lift of a foot
/// moves the foot's joints at once ([`carry_end`]) and remembers where the ankle was before
/// the first move, and each leg is solved once, for where its foot ended
/// ([`LegSolves::solve`]). The lock moved feet up to five times a frame (a turned yaw, a
/// released pitch, a flattened stance, the hold, the floor), each by a solve of its own
/// (3.2 solves an agent-frame walking). Only the ankle and the foot's joints are read between
/// the moves, and those are where the solves would have put them; the leg's reach is taken from
/// its bones' lengths before the moves.
#[derive(Clone, Copy, Debug, Default)]
#[must_use = "the legs are solved by `LegSolves::solve`"]
pub struct LegSolves {
    /// Per leg (left, right) whose foot moved: where its ankle was before (model space).
    from: [Option<Vec3>; 2],
}

impl LegSolves {
    /// Moves leg `i`'s foot (`side`'s) so its ankle is at `target` (model space).
    fn move_ankle(&mut self, base: &GaitCycle, model: &mut ModelPose, side: Side, target: Vec3) {
        let chain = base.leg_chain(side);
        let i = usize::from(side == Side::Right);
        self.from[i].get_or_insert(model.positions[chain.joints[2]]);
        carry_end(model, chain, target);
    }

    /// How far `side`'s hip reaches (see [`crate::motion::ik::leg_reach`]).
    fn reach(&self, base: &GaitCycle, model: &ModelPose, side: Side) -> f32 {
        let chain = base.leg_chain(side);
        let i = usize::from(side == Side::Right);
        let from = self.from[i].unwrap_or(model.positions[chain.joints[2]]);
        leg_reach_from(model, chain, from)
    }

    /// Solves at once each leg whose foot moved out of its reach (the solve then brings the
    /// foot back to where the leg ends), so that [`LegSolves::solve`] moves no foot.
    fn solve_out_of_reach(&mut self, base: &GaitCycle, model: &mut ModelPose, flexion_axis: Vec3) {
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let Some(from) = self.from[i] else { continue };
            let chain = base.leg_chain(side);
            let [hip, knee, ankle] = chain.joints;
            let (h, k) = (model.positions[hip], model.positions[knee]);
            let (la, lb) = ((k - h).length(), (from - k).length());
            // The solve's own limits (see `two_bone_ik`).
            let d = (model.positions[ankle] - h).length();
            if d > (la - lb).abs() + 1e-5 && d < la + lb - 1e-5 {
                continue;
            }
            solve_leg_to_end(model, chain, from, flexion_axis);
            self.from[i] = None;
        }
    }

    /// [`LegSolves::solve`] for four poses of one base cycle at once, the same leg of the
    /// four in SIMD lanes ([`solve_legs_to_end_x4`]); `solves[k]` is `models[k]`'s.
    pub fn solve_x4(
        solves: &[LegSolves; 4],
        base: &GaitCycle,
        models: &mut [ModelPose; 4],
        flexion_axis: Vec3,
    ) {
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let from = solves.map(|l| l.from[i]);
            solve_legs_to_end_x4(models, base.leg_chain(side), from, flexion_axis);
        }
    }

    /// Solves each leg whose foot moved, for where its foot is now (`flexion_axis`: the knee's
    /// bending axis, for a leg straight along its target).
    pub fn solve(self, base: &GaitCycle, model: &mut ModelPose, flexion_axis: Vec3) {
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            if let Some(from) = self.from[i] {
                solve_leg_to_end(model, base.leg_chain(side), from, flexion_axis);
            }
        }
    }
}

impl Default for FootLock {
    fn default() -> FootLock {
        FootLock::new(Vec3::ZERO, Quat::IDENTITY)
    }
}

impl FootLock {
    /// A lock whose model space starts at `offset` in the world, turned by `heading`.
    pub fn new(offset: Vec3, heading: Quat) -> FootLock {
        FootLock {
            selector: PivotSelector::new(),
            anchor: Vec3::ZERO,
            offset,
            heading,
            heading_yaw: yaw_of(heading),
            held: [None; 2],
            release: [Fade::default(); 2],
            handover: Fade::default(),
            settle: Fade::default(),
            roll_body: None,
            last_height: None,

            yaw: [None; 2],
            yaw_release: [Fade::default(); 2],
            pitch: [(0.0, None); 2],
            pitch_release: [Fade {
                t: PITCH_RELEASE_S,
                ..Fade::default()
            }; 2],
            toe_first: [None; 2],
            feet_at: [None; 2],
            reanchor: false,
            heel_held_s: [None; 2],
            ball_short: [0.0; 2],
            roll_raw: None,
            rolled: [false; 2],
            fresh: true,
        }
    }

    /// Whether the body has taken up the last change of pivot (its handover and height fades
    /// have run out): with the pose held still, the body then stays still.
    pub fn is_settled(&self) -> bool {
        self.handover.t >= HANDOVER_S && self.settle.t >= HANDOVER_S
    }

    /// World position of the model-space origin.
    pub fn offset(&self) -> Vec3 {
        self.offset
    }

    /// Model-to-world rotation.
    pub fn heading(&self) -> Quat {
        self.heading
    }

    /// Turns the body; the next [`FootLock::apply`] keeps the planted foot where it is, so the
    /// turn happens about it.
    pub fn set_heading(&mut self, heading: Quat) {
        if heading != self.heading {
            self.heading = heading;
            self.heading_yaw = yaw_of(heading);
        }
    }

    /// The world position of a model-space point.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.heading * p + self.offset
    }

    /// The world anchor of the pivot foot, if one is planted.
    pub fn anchor(&self) -> Option<(Side, Vec3)> {
        self.selector.current().map(|p| (p.side, self.anchor))
    }

    /// The world anchor of a planted foot (its support and where that point is held; the height
    /// is the base pose's at the last frame), `None` in swing.
    pub fn held(&self, side: Side) -> Option<(Support, Vec3)> {
        self.held[usize::from(side == Side::Right)]
    }

    /// Moves the whole body rigidly (a teleport): everything the lock holds in the world — the
    /// model-to-world map, the pivot's and the held feet's anchors, the holds being released —
    /// turns by `turn` (a turn about +Y) about `centre` and then shifts by `shift`. Planted feet
    /// stay planted, at their moved places.
    pub fn move_rigidly(&mut self, centre: Vec3, turn: Quat, shift: Vec3) {
        let map = |p: Vec3| centre + turn * (p - centre) + shift;
        self.offset = map(self.offset);
        self.heading = (turn * self.heading).normalize();
        self.heading_yaw = yaw_of(self.heading);
        self.anchor = map(self.anchor);
        for held in self.held.iter_mut().flatten() {
            held.1 = map(held.1);
        }
        for r in &mut self.release {
            *r = r.turned(turn);
        }
        self.handover = self.handover.turned(turn);
        if let Some((y, vy)) = self.last_height {
            self.last_height = Some((y + shift.y, vy));
        }
        let angle = yaw_of(turn);
        for y in self.yaw.iter_mut().flatten() {
            *y = wrap_angle(*y + angle);
        }
    }

    /// Holds each planted foot's yaw in the world from its plant (so a flat foot does not swivel
    /// on the ground, also while the body turns above it: the leg twists instead), turning the
    /// foot about its heel point and the leg by IK to its new ankle; a lifted foot's
    /// correction fades out. Runs on the deformed pose before anything else is locked.
    fn hold_foot_yaw(&mut self, input: &LockInput, model: &mut ModelPose, legs: &mut LegSolves) {
        let base = input.base;
        let heading = self.heading_yaw;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            // Always about the heel point: the same centre before and after a heel-to-toe
            // switch and into the release, so the foot's place never jumps when it changes.
            let turn = match (input.support[i], self.yaw[i]) {
                (Some(_), Some(held)) => {
                    let c = wrap_angle(held - heading - foot_yaw(base, model, side));
                    let last = self.yaw_release[i].start.x;
                    let rate = if input.dt >= RATE_MIN_DT_S {
                        (c - last) / input.dt
                    } else {
                        0.0
                    };
                    self.yaw_release[i] = Fade::new(Vec3::X * c, Vec3::X * rate.clamp(-3.0, 3.0));
                    c
                }
                (Some(_), None) => {
                    self.yaw[i] = Some(wrap_angle(foot_yaw(base, model, side) + heading));
                    self.yaw_release[i] = Fade::default();
                    0.0
                }
                (None, _) => {
                    self.yaw[i] = None;
                    self.yaw_release[i].t += input.dt;
                    self.yaw_release[i].value(YAW_RELEASE_S).x
                }
            };
            if turn.abs() < 1e-7 || !turn.is_finite() {
                continue;
            }
            let centre = base.support_point(model, side, Support::Heel);
            turn_foot_about(base, model, legs, side, centre, Quat::from_rotation_y(turn));
        }
    }

    /// A foot whose ball touched the floor before its heel (a leg at rest points the foot
    /// down: the closing step of a stop, a step on the spot) is held by its ball where it came
    /// down until the heel is down too (to within [`TOE_FIRST_END_M`] of the height the heel
    /// is held at), then by its heel. Held by the heel from touch-down, such a foot was pitched
    /// about the raised heel to keep its ball on the floor, and as the heel came down the ball
    /// slid along the floor (0.6-0.7 mm in a frame, found in Blender from rimea7's recorded
    /// walks). Judged from where the last frame put the feet (`FootLock::feet_at`), for legs
    /// nearly at rest ([`TOE_FIRST_LEG_SWING`]): the ball down to within [`TOE_FIRST_M`] of its
    /// flat height (or under it) and the heel higher above its own by more than that. The ball
    /// is held at the height it came down at. Turns `input`'s supports and heights into the
    /// ones the lock holds this frame (`None`: `input`'s own).
    fn land_toe_first<'a>(&mut self, input: &LockInput<'a>) -> Option<LockInput<'a>> {
        if self.feet_at == [None; 2] && self.toe_first == [None; 2] {
            return None;
        }
        let base = input.base;
        let mut out = None::<LockInput<'a>>;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let is_pivot = self.selector.current().is_some_and(|p| p.side == side);
            let Some([heel, ball]) = self.feet_at[i].map(|p| p.map(|p| p.y - input.height_bias))
            else {
                self.toe_first[i] = None;
                continue;
            };
            if input.support[i] != Some(Support::Heel) {
                // The cycle moves on to the ball (or lifts the foot) before the heel is down:
                // the ball's height is the cycle's from now on, taken up as at a change of
                // support (the body's height fades over to it).
                self.reanchor |= self.toe_first[i].take().is_some() && is_pivot;
                continue;
            }
            let held = match self.toe_first[i] {
                Some(h) if heel - input.support_height(side, Support::Heel) > TOE_FIRST_END_M => h,
                Some(_) => {
                    // The heel takes over where the last frame left it: its hold from the
                    // ball's would move the foot by the difference of flattening it about
                    // the one point or the other (2 mm).
                    self.toe_first[i] = None;
                    self.reanchor |= is_pivot;
                    if let Some([heel, _]) = self.feet_at[i] {
                        self.held[i] = Some((Support::Heel, heel));
                    }
                    continue;
                }
                None if self.held[i].is_none() && input.leg_swing < TOE_FIRST_LEG_SWING => {
                    let ball_up = ball - base.flat_height(side, Support::Toe);
                    let heel_up = heel - base.flat_height(side, Support::Heel);
                    if ball_up > TOE_FIRST_M || heel_up <= ball_up + TOE_FIRST_M {
                        continue;
                    }
                    *self.toe_first[i].insert(ball)
                }
                None => continue,
            };
            let changed = out.get_or_insert(*input);
            changed.support[i] = Some(Support::Toe);
            changed.base_heights.support[i][1] = held;
        }
        out
    }

    /// Carries on each foot's pitch onto the floor (from [`pitch_onto_floor`]) once its support
    /// changes, fading out over [`PITCH_RELEASE_S`]: a foot whose heel held it while its
    /// ball was pitched up onto the floor (a deformed ankle points the foot down more than the
    /// base pose's heel height allows: the stride scaled to nothing, stepping on the spot)
    /// would otherwise take its own pitch at once when the ball takes over, its heel jumping
    /// 5 mm and its ball sliding 0.9 mm in that frame. Turns about the heel point, as the yaw
    /// hold does, so the foot's place does not jump as the turn's centre would. Starts this
    /// frame's record of the pitch applied.
    fn release_pitch(&mut self, input: &LockInput, model: &mut ModelPose, legs: &mut LegSolves) {
        let axis = input.flexion_axis.normalize_or(Vec3::X);
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let (last, support) = self.pitch[i];
            if support != input.support[i] && last != 0.0 {
                self.pitch_release[i] = Fade::new(Vec3::X * last, Vec3::ZERO);
            }
            let r = &mut self.pitch_release[i];
            let angle = if r.t < PITCH_RELEASE_S {
                r.t += input.dt;
                r.value(PITCH_RELEASE_S).x
            } else {
                0.0
            };
            self.pitch[i] = (angle, input.support[i]);
            if angle.abs() < 1e-7 || !angle.is_finite() {
                continue;
            }
            let centre = input.base.support_point(model, side, Support::Heel);
            turn_foot_about(
                input.base,
                model,
                legs,
                side,
                centre,
                Quat::from_axis_angle(axis, angle),
            );
        }
    }

    /// Forgets all anchors: the next [`FootLock::apply`] plants afresh where the feet are.
    pub fn release_all(&mut self) {
        let (offset, heading) = (self.offset, self.heading);
        *self = FootLock::new(offset, heading);
    }

    /// Moves the body by root motion instead of locking (the lock switched off): the offset
    /// travels by the input's travel velocity and the lowest foot point keeps the base pose's
    /// height.
    /// `model` must be the forward kinematics of the frame's pose.
    pub fn root_motion(&mut self, input: &LockInput, model: &ModelPose) {
        self.offset += horizontal(self.heading * input.travel_velocity) * input.dt;
        let dy =
            input.base_heights.lowest + input.height_bias - input.base.lowest_foot_point(model);
        if dy.is_finite() {
            self.offset.y = dy;
        }
        self.release_all();
    }

    /// Where foot `i`'s support point `s` is held this frame (world), `now` being where the
    /// pose puts it and `ground` the height it is held at: its horizontal position held from
    /// the plant (a heel-to-toe switch keeps the hold's displacement, so nothing pops), `now`
    /// for a new plant.
    fn hold_of(&self, i: usize, s: Support, now: Vec3, ground: f32) -> Vec3 {
        let mut anchor = match self.held[i] {
            Some((held_s, a)) if held_s == s => a,
            Some(_) => now + self.release[i].start,
            None => now,
        };
        anchor.y = ground;
        anchor
    }

    /// How far the body must come down (m, 0 or more) for the other foot, the one that is not
    /// the pivot, to reach its hold with a leg not quite straight. In double support the
    /// scaled leg angles do not keep the feet as far apart as the capture did; where the
    /// trailing foot is the pivot and the leading one was planted further out (a stop, a step
    /// shortened on landing), the leading leg could not reach its anchor and its heel lifted
    /// off and slid (up to 11 mm up, 0.5 mm along, in a stop from full speed). Lowering the
    /// body bends the pivot's knee instead, which its IK does.
    ///
    /// A swinging foot is reached for before it lands: over the last part of its swing
    /// ([`LAND_REACH_FROM`] on) the body comes down, along a smoothstep, by what that leg would
    /// need to put its landing point (the support it lands on) on the floor below where the
    /// pose has it. Else the lowering came all at once in the frame after touch-down (a leg
    /// at rest, pointing its foot down, lands short: 3.9 to 5.6 mm in one frame at the end of
    /// a stop), a jolt in the body's height.
    fn lowering_to_reach(
        &self,
        input: &LockInput,
        model: &ModelPose,
        legs: &LegSolves,
        pivot: Side,
    ) -> f32 {
        let base = input.base;
        let mut lower = 0.0f32;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            if side == pivot {
                continue;
            }
            let (s, weight) = match input.support[i] {
                Some(s) => (s, 1.0),
                None => {
                    let weight =
                        landing_ramp(base.swing_progress(side, input.phase), LAND_REACH_FROM);
                    if weight <= 0.0 {
                        continue;
                    }
                    (landing_support(base, side), weight)
                }
            };
            let support = self.to_world(base.support_point(model, side, s));
            let ground = input.support_height(side, s) + input.height_bias;
            // A swinging foot is held on the floor below where the pose has it.
            let held = match input.support[i] {
                Some(_) => self.hold_of(i, s, support, ground),
                None => Vec3::new(support.x, ground, support.z),
            };
            let chain = base.leg_chain(side);
            let [hip, _, ankle] = chain.joints;
            let reach = legs.reach(base, model, side);
            // Where the ankle must go for the support point to be on its anchor.
            let target = self.to_world(model.positions[ankle]) + (held - support);
            let from = self.to_world(model.positions[hip]) - target;
            let across = from.x * from.x + from.z * from.z;
            if across >= reach * reach || from.y <= 0.0 {
                continue;
            }
            // How far the hip is above where the leg would be straight (negative: slack). The
            // body comes down smoothly as the leg nears straight, from REACH_EASE_M short of
            // it (a quadratic blend of 0 and the excess, continuous in its rate): a limit that
            // took hold only at the straight leg stopped a rising body in one frame (4.4 mm a
            // frame per frame as a foot left its flat stance for its ball at a start).
            let excess = from.y - (reach * reach - across).sqrt();
            let eased = if excess >= REACH_EASE_M {
                excess
            } else if excess > -REACH_EASE_M {
                (excess + REACH_EASE_M).powi(2) / (4.0 * REACH_EASE_M)
            } else {
                continue;
            };
            lower = lower.max(weight * eased);
        }
        if lower.is_finite() { lower } else { 0.0 }
    }

    /// Locks one frame. `model` is the deformed pose in place (model space, the forward
    /// kinematics of the frame's pose); on return it carries the IK holds.
    /// World = `heading · model + offset`.
    pub fn apply(&mut self, input: &LockInput, model: &mut ModelPose) {
        self.apply_feet(input, model)
            .solve(input.base, model, input.flexion_axis);
    }

    /// [`FootLock::apply`] up to the legs' solves: on return the feet are where the lock
    /// holds them and the thighs and shanks as `model` had them; [`LegSolves::solve`] (for the
    /// same `model`) turns the legs to them. The world's feet and the lock's state are final.
    pub fn apply_feet(&mut self, input: &LockInput, model: &mut ModelPose) -> LegSolves {
        let mut legs = LegSolves::default();
        let landing;
        let mut input = match self.land_toe_first(input) {
            Some(changed) => {
                landing = changed;
                &landing
            }
            None => input,
        };
        let rolling;
        if self.rolled != [false; 2] {
            let mut changed = *input;
            for i in 0..2 {
                if changed.support[i] == Some(Support::Heel) && self.rolled[i] {
                    changed.support[i] = Some(Support::Toe);
                } else {
                    self.rolled[i] = false;
                }
            }
            rolling = changed;
            input = &rolling;
        }
        let base = input.base;
        let first_frame = self.fresh;
        let roll_raw = self.roll_raw.take();
        self.hold_foot_yaw(input, model, &mut legs);
        self.release_pitch(input, model, &mut legs);
        if input.stand > 0.0 {
            flatten_planted_feet(input, model, &mut legs);
        }
        let before = self.selector.current();
        let (pivot, mut changed) =
            self.selector
                .update(input.support, input.support_speed, input.dt);
        changed |= self.fresh || std::mem::take(&mut self.reanchor);
        let mut pivot_hold = Vec3::ZERO;
        match pivot {
            Some(pv) => {
                let p = base.support_point(model, pv.side, pv.support);
                let i = usize::from(pv.side == Side::Right);
                if changed {
                    let carried = self.handover.value(HANDOVER_S);
                    // Carry the body through the switch on the old pivot's point while that foot
                    // is still down, else by the walk's own travel.
                    match before.filter(|_| !self.fresh) {
                        Some(old)
                            if input.support[usize::from(old.side == Side::Right)].is_some() =>
                        {
                            let q = self.heading * base.support_point(model, old.side, old.support)
                                + carried;
                            self.offset.x = self.anchor.x - q.x;
                            self.offset.z = self.anchor.z - q.z;
                        }
                        _ if !self.fresh => {
                            self.offset += self.heading * (input.travel_velocity * input.dt);
                        }
                        _ => {}
                    }
                    match self.held[i] {
                        // A foot held by IK takes the body over: it stays on its anchor, and its IK
                        // hold as it is now (with the body carried) is handed over to fade out
                        // while the body takes up the difference.
                        Some((s, a))
                            if s == pv.support && before.is_some_and(|b| b.side != pv.side) =>
                        {
                            self.anchor = a;
                            // Its hold as it would be now (it moved on since the last frame),
                            // leaving at the rate it was moving at.
                            let r = self.release[i];
                            self.handover = Fade::new(r.start + r.rate * input.dt, r.rate);
                        }
                        _ => {
                            // Plant the new point where the body's carry puts it.
                            if before.is_some_and(|b| b.side == pv.side) {
                                // Same foot, heel to toe: its hand-over hold carries on.
                                self.anchor = self.to_world(p) + carried;
                            } else {
                                self.anchor = self.to_world(p);
                                self.handover = Fade::default();
                            }
                        }
                    }
                }
                let mut d = self.handover.value(HANDOVER_S);
                // A hold the leg cannot reach (a long frame at a takeover) is cut short: the body
                // follows the planted foot instead of the foot leaving its anchor.
                let chain = base.leg_chain(pv.side);
                let reach = legs.reach(base, model, pv.side);
                let reachable = self.heading
                    * reachable_shift_within(model, chain, reach, self.heading.inverse() * d);
                if (reachable - d).length_squared() > 1e-12 {
                    d = reachable;
                }
                pivot_hold = d;
                let hp = self.heading * p + d;
                self.offset.x = self.anchor.x - hp.x;
                self.offset.z = self.anchor.z - hp.z;
                let target_y = input.support_height(pv.side, pv.support) + input.height_bias;
                let raw_y = target_y - (p.y + d.y);
                if changed && let Some((y, vy)) = self.last_height {
                    // Continue the body's height as it was moving; fade the difference out.
                    self.settle = Fade::new(Vec3::Y * (y + vy * input.dt - raw_y), Vec3::ZERO);
                    // An early roll on to the ball (see `roll_body`).
                    self.roll_body = roll_raw.map(|r| (y, vy, r));
                }
                let mut settle = self.settle.value(HANDOVER_S).y;
                if let Some((y, vy, raw_before)) = self.roll_body {
                    // Rolled early on to the ball: the body's height follows the ball's hold
                    // through a critically damped spring, from the height and speed it had,
                    // until the next change of pivot, and the leg takes up the difference (the
                    // ball stays on the floor). The hold's height moves otherwise than the
                    // heel's did, and continued at the old speed and faded over, the body's
                    // height changed its speed by 3.8 mm a frame in a frame (an age change in
                    // `tests/ecs.rs`); the base cycle's own heel-off comes where they agree.
                    let v_raw = if input.dt >= RATE_MIN_DT_S {
                        (raw_y - raw_before) / input.dt
                    } else {
                        0.0
                    };
                    let w = ROLL_SPRING_RAD_S;
                    let a = w * w * (raw_y - y) + 2.0 * w * (v_raw - vy);
                    let vy = vy + a * input.dt;
                    let y = y + vy * input.dt;
                    self.roll_body = Some((y, vy, raw_y));
                    settle = y - raw_y;
                    pivot_hold.y -= settle;
                    // Caught up (within 0.2 mm and 0.3 mm a frame): the hold's own height.
                    if settle.abs() < 2e-4 && (vy - v_raw).abs() < 0.02 {
                        self.roll_body = None;
                        self.settle.t = HANDOVER_S;
                    }
                }
                self.offset.y = raw_y + settle;
                self.settle.t += input.dt;
                self.handover.t += input.dt;
            }
            None => {
                let dy =
                    input.base_heights.lowest + input.height_bias - base.lowest_foot_point(model);
                if dy.is_finite() {
                    self.offset.y = dy;
                }
            }
        }
        if let Some(pv) = pivot {
            self.offset.y -= self.lowering_to_reach(input, model, &legs, pv.side);
        }
        self.fresh = false;
        if self.offset.is_nan() {
            self.offset = Vec3::ZERO;
        }
        if input.dt >= RATE_MIN_DT_S {
            let vy = self
                .last_height
                .map_or(0.0, |(y, _)| (self.offset.y - y) / input.dt);
            self.last_height = Some((self.offset.y, vy));
        }
        let to_model = self.heading.inverse();
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let sj = base.joints().side(side);
            let is_pivot = pivot.is_some_and(|p| p.side == side);
            let shift_model = match input.support[i] {
                Some(s) => {
                    let w = self.to_world(base.support_point(model, side, s));
                    let ground = input.support_height(side, s) + input.height_bias;
                    let was_held = self.held[i].is_some();
                    let anchor = self.hold_of(i, s, w, ground);
                    self.held[i] = Some((s, anchor));
                    // The pivot's hold is the handover, as applied above.
                    let d = if is_pivot { pivot_hold } else { anchor - w };
                    let rate = if was_held && input.dt >= RATE_MIN_DT_S {
                        (d - self.release[i].start) / input.dt
                    } else {
                        Vec3::ZERO
                    };
                    self.release[i] = Fade::new(d, rate);
                    to_model * d
                }
                None => {
                    self.held[i] = None;
                    self.release[i].t += input.dt;
                    let mut shift = to_model * self.release[i].value(RELEASE_S);
                    // A swinging foot's lowest point (heel, ball or tip) is held at the base
                    // pose's height above the floor times the clearance factor: the deformation's
                    // own change of swing height (scaled leg angles lower it, a bent knee raises
                    // it) is taken out, and below 1 the foot swings lower (the very old).
                    // The factor acts in mid-swing (where the clearance is measured), fading to
                    // none at lift-off and touch-down, so the foot lands as steeply as it did.
                    let floor = base.ground_y() + input.height_bias;
                    let low = base.foot_lowest_point(model, side) + self.offset.y;
                    let progress = base.swing_progress(side, input.phase);
                    let window = progress.map_or(0.0, |s| (std::f32::consts::PI * s).sin());
                    let k = 1.0 + (input.clearance - 1.0) * window;
                    let wanted = floor
                        + k * (input.base_heights.foot_lowest(side) + input.height_bias - floor)
                            .max(0.0);
                    let mut rise = wanted - low;
                    // A leg near rest lifts its foot flat (its ankle scaled towards a flat
                    // stand): its lowest point is then the heel, well under the base pose's
                    // ball, which left the floor last. Over the first half of the swing the
                    // ball is held no lower than the base pose's, as the stance held it (held
                    // by its lowest point alone, the foot fell 3 cm at lift-off and swung along
                    // the floor).
                    let hold_ball = (1.0 - input.leg_swing)
                        * (1.0 - smoothstep(progress.unwrap_or(1.0) / BALL_SWING_UNTIL));
                    if hold_ball > 0.0 {
                        let ball = base.support_point(model, side, Support::Toe).y + self.offset.y;
                        let want_ball =
                            input.support_height(side, Support::Toe) + input.height_bias;
                        // (The released hold, `shift`, already moves it part of the way.)
                        rise = rise.max((want_ball - ball - shift.y) * hold_ball);
                    }
                    // A leg at rest lands its foot at the height the stance will hold its
                    // landing point at (see `LockInput::with_leg_swing`), brought there over
                    // the end of the swing along a smoothstep.
                    let weight = (1.0 - input.leg_swing) * landing_ramp(progress, LAND_HEIGHT_FROM);
                    if weight > 0.0 {
                        let s = landing_support(base, side);
                        let at = base.support_point(model, side, s).y + self.offset.y;
                        let landing = input.support_height(side, s) + input.height_bias - at;
                        rise += (landing - rise) * weight;
                    }
                    shift.y += rise;
                    shift
                }
            };
            // Under a hundredth of a millimetre is left alone (invisible, and the IK's cost).
            if shift_model.length_squared() > 1e-10 && shift_model.is_finite() {
                let target = model.positions[sj.ankle] + shift_model;
                legs.move_ankle(base, model, side, target);
            }
        }
        // Nothing goes through the floor. A planted foot whose other point (the ball while the
        // heel holds, the heel while the ball does) would go under it — a foot angle scaled
        // towards the mean can tip one under — is pitched about its support point until that
        // point touches the floor (the body does not move: a clamp on the body would jolt it);
        // a swinging foot under it is lifted by IK; a toe tip under it is turned up onto it at
        // the toe joint, as toes flex when pressed down.
        let floor = base.ground_y() + input.height_bias - self.offset.y;
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let held_before = self.heel_held_s[i];
            self.heel_held_s[i] = (input.support[i] == Some(Support::Heel))
                .then(|| held_before.map_or(0.0, |t| t + input.dt));
            let sj = base.joints().side(side);
            // A foot whose ankle is higher than any of its points reach is clear of the floor.
            if model.positions[sj.ankle].y - base.foot_reach(side) > floor {
                continue;
            }
            // A foot held by its heel keeps its ball no lower than its own flat height, not
            // only above the floor: the clip's balls stand 16 and 24 mm above the floor when
            // flat, and a foot pitched down by leg angles scaled towards the cycle's mean
            // (slow steps, the old, a stop's closing step) sank its forefoot into the floor
            // by up to that much. A ball that came down under that height before the heel's
            // plant is brought up over the heel's first BALL_UP_S (not snatched up at
            // touch-down); one still above it stops on it as it comes down.
            let mut other_floor = floor;
            let mut ball_up = 0.0;
            if let Some(held_s) = self.heel_held_s[i] {
                let flat = floor + base.flat_above_floor(side, Support::Toe).max(0.0);
                if held_before.is_none() {
                    // Nothing to come up from on the lock's first frame: it starts on its floor.
                    let ball = base.support_point(model, side, Support::Toe).y;
                    self.ball_short[i] = if first_frame {
                        0.0
                    } else {
                        (flat - ball).max(0.0)
                    };
                }
                ball_up = smoothstep(held_s / BALL_UP_S);
                other_floor = flat - self.ball_short[i] * (1.0 - ball_up);
            }
            if let Some(s) = input.support[i] {
                let theta = pitch_onto_floor(
                    base,
                    model,
                    &mut legs,
                    side,
                    s,
                    other_floor,
                    input.flexion_axis,
                );
                self.pitch[i].0 += theta;
                // The ball, held up on its floor at full weight while the heel held above its
                // own flat height rises (late stance): the foot turns about its ball from the
                // next frame on, as a foot rolls, instead of at the base cycle's heel-off
                // (pitched about the rising heel, the ball was drawn back along the floor,
                // 0.2-0.8 mm a frame, and the hand-over at heel-off moved it 0.7-1.0 mm).
                if s == Support::Heel && ball_up >= 1.0 && theta != 0.0 {
                    let heel_up = input.support_height(side, Support::Heel)
                        - base.flat_height(side, Support::Heel);
                    // The base pose's ball down on the floor too (not still coming down).
                    let ball_down = input.support_height(side, Support::Toe)
                        - base.flat_height(side, Support::Toe)
                        < BALL_DOWN_M;
                    if ball_down && heel_up > HEEL_RISE_M && !self.rolled[i] {
                        self.rolled[i] = true;
                        // The body's height were the ball the pivot now (see `roll_raw`).
                        if pivot.is_some_and(|p| p.side == side) {
                            let ball = base.support_point(model, side, Support::Toe).y;
                            self.roll_raw = Some(
                                input.support_height(side, Support::Toe) + input.height_bias - ball,
                            );
                        }
                    }
                }
            }
            let low = foot_low_point(base, model, side);
            if low < floor - 1e-5 {
                let target = model.positions[sj.ankle] + Vec3::Y * (floor - low);
                legs.move_ankle(base, model, side, target);
            }
            if let Some(toe) = sj.toe {
                lift_toe_tip(base.skeleton(), model, toe, floor, input.flexion_axis);
            }
        }
        // A foot the leg cannot reach is where its leg ends: solved now, so that every foot
        // is final on return.
        legs.solve_out_of_reach(base, model, input.flexion_axis);
        // Kept only where the next frame may need them: legs near rest (twice the landing's
        // threshold, the factor changing between frames) or a landing on the ball under way.
        // Walking, the four support points cost 590 instructions an agent-frame (5 %).
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            self.feet_at[i] = (input.leg_swing < 2.0 * TOE_FIRST_LEG_SWING
                || self.toe_first[i].is_some())
            .then(|| {
                let at = |s| self.to_world(base.support_point(model, side, s));
                [at(Support::Heel), at(Support::Toe)]
            });
        }
        legs
    }
}

/// Pitches a planted foot about its support point (the leg solved for the moved ankle by
/// `legs`) so that its other point — the ball while the heel holds, the heel while the ball
/// does — is not under `floor` (model space). Returns the turn (rad about `axis`; 0 if none).
fn pitch_onto_floor(
    base: &GaitCycle,
    model: &mut ModelPose,
    legs: &mut LegSolves,
    side: Side,
    support: Support,
    floor: f32,
    axis: Vec3,
) -> f32 {
    let other = match support {
        Support::Heel => Support::Toe,
        Support::Toe => Support::Heel,
    };
    let centre = base.support_point(model, side, support);
    let q = base.support_point(model, side, other);
    if q.y >= floor - 1e-5 {
        return 0.0;
    }
    let Some(theta) = turn_to_height(q - centre, axis, floor - centre.y) else {
        return 0.0;
    };
    if theta.abs() < 1e-7 || theta.abs() > 0.5 {
        return 0.0;
    }
    let r = Quat::from_axis_angle(axis.normalize_or(Vec3::X), theta);
    turn_foot_about(base, model, legs, side, centre, r);
    theta
}

/// Turns `side`'s foot by `r` about the point `centre` (model space): the ankle moves by the
/// turn, the leg follows (by `legs`' solve), and the foot's end turns with it.
fn turn_foot_about(
    base: &GaitCycle,
    model: &mut ModelPose,
    legs: &mut LegSolves,
    side: Side,
    centre: Vec3,
    r: Quat,
) {
    let chain = base.leg_chain(side);
    let ankle = model.positions[chain.joints[2]];
    legs.move_ankle(base, model, side, centre + r * (ankle - centre));
    turn_end(model, chain, r);
}

/// Pitches each planted foot about its support point, by [`LockInput::stand`] of the way, so
/// that its heel and ball stand level (flat on the floor), the leg following by IK.
fn flatten_planted_feet(input: &LockInput, model: &mut ModelPose, legs: &mut LegSolves) {
    let base = input.base;
    let axis = input.flexion_axis.normalize_or(Vec3::X);
    for (i, side) in Side::BOTH.into_iter().enumerate() {
        let Some(support) = input.support[i] else {
            continue;
        };
        let heel = base.support_point(model, side, Support::Heel);
        let ball = base.support_point(model, side, Support::Toe);
        let flat_rise =
            base.flat_height(side, Support::Toe) - base.flat_height(side, Support::Heel);
        let v = ball - heel;
        let along = (v - axis * axis.dot(v)).length();
        if along < 1e-4 {
            continue;
        }
        // The foot's pitch now and when flat (its ball is that much above its heel then).
        let now = (v.y / along).clamp(-1.0, 1.0).asin();
        let flat = (flat_rise / along).clamp(-1.0, 1.0).asin();
        // A positive turn about the flexion axis (`up × forward`) lowers the ball of a foot
        // pointing forward.
        let forward = axis.cross(Vec3::Y);
        let sign = if v.dot(forward) >= 0.0 { 1.0 } else { -1.0 };
        let turn = (now - flat) * input.stand * sign;
        if turn.abs() < 1e-6 || !turn.is_finite() {
            continue;
        }
        let centre = base.support_point(model, side, support);
        turn_foot_about(
            base,
            model,
            legs,
            side,
            centre,
            Quat::from_axis_angle(axis, turn),
        );
    }
}

/// `x` clamped to 0–1, or `fallback` if it is not finite.
fn unit_or(x: f32, fallback: f32) -> f32 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        fallback
    }
}

/// How far a swing at `progress` (0 to 1, `None` when not swinging) is into its landing begun
/// at `from`: 0 until then, 1 at touch-down, along a smoothstep.
fn landing_ramp(progress: Option<f32>, from: f32) -> f32 {
    smoothstep(progress.map_or(0.0, |p| (p - from) / (1.0 - from)))
}

/// The support a swinging foot lands on: the one its stance begins with in the base cycle
/// (the heel if the cycle does not say).
fn landing_support(base: &GaitCycle, side: Side) -> Support {
    match base.stance(side) {
        [stance] => base.support_at(side, stance.start),
        _ => None,
    }
    .unwrap_or(Support::Heel)
}

/// The lower of a foot's heel and ball (toe joint) points, model space.
fn foot_low_point(base: &GaitCycle, model: &ModelPose, side: Side) -> f32 {
    base.support_point(model, side, Support::Heel)
        .y
        .min(base.support_point(model, side, Support::Toe).y)
}

/// Turns the toe joint `toe` about `axis` (model space, through the joint) so that its tip (end
/// site) is not under `floor`; its child joints turn with it. A toe without an end site has no
/// tip to lift.
fn lift_toe_tip(
    skel: &crate::motion::Skeleton,
    model: &mut ModelPose,
    toe: usize,
    floor: f32,
    axis: Vec3,
) {
    let Some(end) = skel.joint(toe).end_site else {
        return;
    };
    let p = model.positions[toe];
    let v = model.rotations[toe] * end;
    if p.y + v.y >= floor || !v.is_finite() {
        return;
    }
    let Some((theta, _)) = crate::motion::ik::turn_to_nearest_height(v, axis, floor - p.y) else {
        return;
    };
    let a = axis.normalize_or(Vec3::X);
    let turn = Quat::from_axis_angle(a, theta);
    model.rotations[toe] = turn * model.rotations[toe];
    for j in toe + 1..skel.len() {
        if skel.is_ancestor(toe, j) {
            model.positions[j] = p + turn * (model.positions[j] - p);
            model.rotations[j] = turn * model.rotations[j];
        }
    }
}

/// One walk deformed and foot-locked frame by frame, without the ECS: what [`generate_walk`]
/// records, stepped by a caller's clock (for tests of the lock under odd time steps). Walks
/// along +Z from the model origin.
#[derive(Debug)]
pub struct LockedWalk<'a> {
    base: &'a GaitCycle,
    deformer: &'a Deformer,
    prepared: PreparedDeform,
    scratch: ModelScratch,
    /// The frame's joints (model space of the lock; world = [`FootLock::to_world`]).
    pub model: ModelPose,
    /// The stance lock.
    pub lock: FootLock,
}

impl<'a> LockedWalk<'a> {
    /// The walk `params` describes, before its first frame.
    pub fn new(base: &'a GaitCycle, deformer: &'a Deformer, params: &AgeParams) -> LockedWalk<'a> {
        let mut prepared = PreparedDeform::default();
        deformer.prepare(params, &mut prepared);
        LockedWalk {
            base,
            deformer,
            prepared,
            scratch: ModelScratch::default(),
            model: ModelPose::for_skeleton(base.skeleton()),
            lock: FootLock::new(Vec3::ZERO, Quat::IDENTITY),
        }
    }

    /// The parameters walked (as prepared: clamped).
    pub fn params(&self) -> &AgeParams {
        self.prepared.params()
    }

    /// How long one gait cycle of this walk takes (s).
    pub fn cycle_time(&self) -> f32 {
        self.base.duration() / self.params().tempo
    }

    /// The frame at clock phase `clock` (0..1 of [`LockedWalk::cycle_time`], re-timed for the
    /// double support), `dt` after the last: deformed, then locked.
    pub fn frame(&mut self, clock: f32, dt: f32) {
        let (base, deformer) = (self.base, self.deformer);
        let p = *self.prepared.params();
        let phase = deformer.base_phase(&self.prepared, clock);
        deformer.deform_model(
            base,
            phase,
            &self.prepared,
            JointSet::All,
            &mut self.scratch,
            &mut self.model,
        );
        let input = LockInput::at_phase(
            base,
            deformer.flexion_axis(),
            phase,
            dt,
            base.stride() * (1.0 - p.stride_reduction) / self.cycle_time(),
            0.0,
        )
        .with_clearance(p.foot_clearance);
        self.lock.apply(&input, &mut self.model);
    }
}

/// `cycles` gait cycles of the walk `params` describes, at the base clip's frame rate, starting
/// at the base cycle's left plant, travelling along +Z, with the planted feet locked.
pub fn generate_walk(
    base: &GaitCycle,
    deformer: &Deformer,
    params: &AgeParams,
    cycles: usize,
) -> Clip {
    let mut walk = LockedWalk::new(base, deformer, params);
    let skel = base.skeleton();
    let nj = skel.len();
    let dt = base.frame_time();
    let cycle_time = walk.cycle_time();
    let frames = (cycles.max(1) as f32 * cycle_time / dt).round() as usize + 1;

    let mut pose = Pose::rest(skel);
    // The travel goes into the joint that carried it in the source (one with position channels),
    // so the walk keeps the input's channel layout.
    let carrier = travel_carrier(skel, base.joints().pelvis);
    let mut rotations = Vec::with_capacity(frames * nj);
    let mut translations = Vec::with_capacity(frames * nj);
    for f in 0..frames {
        walk.frame((f as f32 * dt / cycle_time).fract(), dt);
        local_pose_from_model(skel, &walk.model, &mut pose);
        add_travel(skel, &mut pose, carrier, walk.lock.offset());
        rotations.extend_from_slice(&pose.rotations);
        translations.extend_from_slice(&pose.translations);
    }
    Clip::new(skel.clone(), dt, rotations, translations)
        .expect("the deformation keeps every value finite")
}
