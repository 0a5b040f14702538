//! Local avoidance by the collision-free speed model (Tordeux, Chraibi & Seyfried 2016,
//! "Collision-free speed model for pedestrian dynamics", in *Traffic and Granular Flow '15*,
//! pp. 225–232, arXiv:1512.05597), as JuPedSim implements it (`CollisionFreeSpeedModel`).
//!
//! The model is first order: each agent's velocity follows from the positions alone.
//!
//! - **Direction.** The wanted direction `e₀` (towards the goal), plus a repulsion from each
//!   neighbour `j`, `−a · exp((l − d)/D) · (xⱼ − xᵢ)/d` with `l = rᵢ + rⱼ`, `d = |xⱼ − xᵢ|`, and from
//!   each wall point within reach, `−a_w · exp((rᵢ − d_w)/D_w) · n`, all summed and normalised.
//! - **Speed.** `v = min(v₀, max(0, s / T))`, where the spacing `s` is the gap to the nearest
//!   neighbour ahead in the agent's corridor (`(xⱼ − xᵢ)·e ≥ 0` and `|(xⱼ − xᵢ)·e⊥| ≤ l`), minus
//!   `l`, and `T` the time gap. A crowd at density ρ (1D: spacing `1/ρ`) walks at
//!   `(1/ρ − l)/T`, which gives the fundamental diagram its shape.
//!
//! One addition of ours, because here the velocity is a wish the walk meets with a lag (a turn
//! takes a step, a change of speed [`crate::ecs::components::SPEED_RESPONSE_S`]): walls ahead count in the
//! spacing (how far the body's disc walks along the line before it touches the wall), so an
//! agent heading into a wall slows before it touches it rather than after; so does the end of
//! an agent's route, where it will stand ([`Pedestrian::stop_at`]). The others are listed at
//! [`SpeedModel`]'s fields and [`Avoidance::wish`].
//!
//! The neighbours' repulsion is the collision-free speed model's or the anticipation velocity
//! model's ([`Repulsion`]).
//!
//! The defaults are JuPedSim's except the body radius and time gap, calibrated so the ring
//! scenario's speed–density relation follows Weidmann (1993) within 15 % from 0.5 to 3 persons
//! per square metre (see `docs/CROWD.md`).

use glam::Vec2;

use super::geometry::Walls;

/// Parameters of the collision-free speed model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedModel {
    /// Time gap `T` (s): an agent keeps `T · v` metres of free space ahead. JuPedSim: 1.
    pub time_gap: f32,
    /// Neighbour repulsion strength `a` (dimensionless). JuPedSim: 8.
    pub neighbour_strength: f32,
    /// Neighbour repulsion range `D` (m). JuPedSim: 0.1.
    pub neighbour_range: f32,
    /// Wall repulsion strength `a_w`. JuPedSim: 5.
    pub wall_strength: f32,
    /// Wall repulsion range `D_w` (m). JuPedSim: 0.02; ours 0.1, since the walk follows the
    /// wish with a lag and needs the warning earlier.
    pub wall_range: f32,
    /// Anticipation time (s), ours: the gap ahead counts as shorter by the closing speed times
    /// this, so an agent brakes for someone coming towards it (or a wall it walks at) earlier
    /// than the gap alone says, by about the time the walk takes to slow. Agents walking one
    /// behind the other at the same speed close at 0, so the fundamental diagram is unchanged.
    /// The gap to a neighbour moving away counts as longer by the speed it opens at times
    /// [`SpeedModel::opening_anticipation_s`].
    pub anticipation_s: f32,
    /// Ours: the gap to a neighbour ahead moving away from the agent counts as longer by the
    /// speed at which it opens times this (s): the gap as it will be by the time the walk has
    /// caught up (its speed follows the wish with a time constant of 0.4 s, and is within a
    /// tenth of it after 1 s), so a follower starts and speeds up as the one ahead moves off,
    /// not only once the gap has opened; a queue that waits for the gap loses the lag on every
    /// start (docs/CROWD.md, "The door's flow"). Walls do not move: their gap only shortens.
    /// 1 s since 2026-12-25 (sixth session: the bottleneck's flow 1.02 -> 1.17 /s over seeds
    /// 1-40, overlapping agent-frames 5.2 -> 5.8 %; 0.5 s, the closing's time, gave 1.02, and
    /// 1.5 s 1.29 /s at 7.1 %); 0 is the model as before that day (closing only).
    pub opening_anticipation_s: f32,
    /// Within this distance (m) of a wall, beyond the body's radius, the direction loses any
    /// part into the wall (ours: walls are hard, as in JuPedSim, where a step into a wall is
    /// refused; here the walk is already under way, so the turn comes before the contact).
    pub wall_guard: f32,
    /// Time gap (s) kept along the way the agent faces now, while it turns towards its wished
    /// direction (ours, for a walk that turns at a limited rate): it must not walk into
    /// someone on its current line either. Shorter than `time_gap`, so an agent facing someone
    /// close can still step away while it turns.
    pub facing_time_gap: f32,
    /// While turning, the speed is scaled by the cosine of the angle still to turn, but never
    /// below this share (ours: people slow to turn, and keep walking to turn).
    pub turn_floor: f32,
    /// The turn (radians) a walk makes within about a step, for the alternative directions
    /// tried beside the model's (see [`Avoidance::wish`]).
    pub step_turn: f32,
    /// How neighbours turn the direction (the models differ here only).
    pub repulsion: Repulsion,
    /// Neighbours and walls farther than this (m) are ignored (their repulsion is below
    /// `a · exp(−(cutoff − l)/D)` and they are beyond any spacing that limits the speed).
    pub cutoff: f32,
    /// How far ahead (s, at the free speed) an agent looks for a way past people coming
    /// towards it (ours, after Moussaïd, Helbing & Theraulaz 2011; see
    /// [`Avoidance::path_past_oncoming`]); 0 turns it off (then opposing streams meet head-on
    /// and jam: the counterflow scenario got 0 of 40 through).
    pub oncoming_horizon_s: f32,
    /// Passing people coming towards it, how far to its right (radians) an agent aims: the
    /// side preference of people meeting head-on (Moussaïd et al. 2009), with which opposing
    /// streams form lanes. 30° (0.52 rad) keeps both streams of the counterflow in lanes on
    /// their right halves of the corridor; with 0 (ties alone go right) the lanes broke up
    /// and the fronts jammed on some seeds.
    pub keep_right: f32,
    /// How far ahead (s) an agent yields to a walker crossing its way (ours; 0 turns it off):
    /// one whose way is 30–150° from the agent's, that gets to where the two paths meet first,
    /// and whose body, both walking on as they do, would touch the agent's within this time,
    /// shortens the agent's gap ahead to how far it walks before they would touch. The
    /// model's spacing sees only those already in the corridor of its width ahead, so without
    /// it walkers crossing in the plaza brushed through each other (seed 1: 3.34 % of
    /// agent-frames overlapping, 1.04 % by over 100 mm; with it 1.22 and 0.19 %). Only
    /// neighbours within `cutoff` count. Followers and oncoming walkers are not crossing: the
    /// ring's speeds stayed within 3 % of Weidmann's at 2 and 3 /m² (docs/CROWD.md).
    pub crossing_horizon_s: f32,
    /// A neighbour the agent's body overlaps limits its spacing only if it is ahead by more
    /// than this cosine of the angle from the walking line (ours; the model's rule takes any
    /// neighbour in the corridor with `(xⱼ − xᵢ)·e ≥ 0`). Two bodies pressed together side by
    /// side each saw the other "ahead" (at 89.9°) with a spacing below zero, so neither could
    /// walk on, in any direction but back: at a door the crowd jammed behind such a pair
    /// (bottleneck seed 29: 18 of 50 through in 60 s). Walking on beside one it overlaps
    /// deepens the overlap no faster than this share of the speed. 0.2 (78°); 0.5 let the
    /// share of agent-frames overlapping by over 100 mm double in the bottleneck and
    /// counterflow.
    pub overlap_ahead: f32,
    /// Ours, 0 (off) here and [`PLAZA_KEEP_CLEAR_GAP_M`] in the plaza: a way of more progress
    /// than the model's direction (see [`Avoidance::wish`]) is not taken if it closes faster
    /// than the model's direction on a neighbour within this gap of touching (m). The model's
    /// repulsion (range 0.1 m) turns an agent almost square away from a neighbour closing in
    /// beside it; that way makes little progress, so the way straight to the goal was taken
    /// instead and the two walked on side by side into each other (in the plaza 60 % of the
    /// overlapping pair-frames were of walkers within 30° of one way). Off in the standard
    /// scenarios: at the bottleneck's door it held back those pressing in from the side
    /// (78 -> 73 of seeds 1-80 through in time, even with it only where few stood near and no
    /// wall was close). One it is pressed into (over [`PRESSED_M`] deep) counts whatever this
    /// is (2026-12-25, seventh session): a body pressed into another takes no way of more
    /// progress that presses on into it, so the repulsion's way out stands (docs/CROWD.md,
    /// "Overlaps").
    pub keep_clear_gap: f32,
    /// Ours: along the directions tried besides the model's (see [`Avoidance::wish`]: the
    /// goal's, the facing one, a step's turn either side of it) and along the way the agent
    /// faces while it turns, a neighbour blocks within a corridor wider by this much each side
    /// of the bodies' width (m); one beside, barely ahead, within the margin does not (as
    /// [`SpeedModel::overlap_ahead`] says for one overlapping). The model's own direction
    /// keeps the body-width corridor. In the bottleneck such a way was taken at 0.5-0.6 m/s
    /// past a neighbour its corridor just missed, where the model's direction allowed
    /// 0.1 m/s; the walk sways 2-3 cm each way and turns at a limited rate, so the body came
    /// to the neighbour's edge, the way closed and the wish fell to 0 within a frame or two,
    /// and the walk, which needs about half a second and a closing step to stop, walked on
    /// into them (half the overlaps by over 50 mm began with a walker closing in on a wish of
    /// 0: docs/CROWD.md, "Overlaps"). 0.05 m: bottleneck seeds 1-40, agent-frames overlapping
    /// 8.5 -> 5.2 %, by over 100 mm 0.77 -> 0.30 %, flow 1.13 -> 1.02 /s. 0 is the model as
    /// before 2026-12-25 (sixth session).
    pub alternative_margin: f32,
}

/// [`SpeedModel::keep_clear_gap`] in the plaza (m): twice the repulsion's range, where it is
/// as strong as the wish (8 · e⁻²). 0.1 m halved the plaza's overlaps, 0.2 m quartered them,
/// 0.3 m no better.
pub const PLAZA_KEEP_CLEAR_GAP_M: f32 = 0.2;

impl SpeedModel {
    /// The plaza's model: the defaults, keeping clear of neighbours closing in beside
    /// ([`SpeedModel::keep_clear_gap`] at [`PLAZA_KEEP_CLEAR_GAP_M`]).
    pub fn plaza() -> SpeedModel {
        SpeedModel {
            keep_clear_gap: PLAZA_KEEP_CLEAR_GAP_M,
            ..SpeedModel::default()
        }
    }
}

impl Default for SpeedModel {
    fn default() -> SpeedModel {
        SpeedModel {
            time_gap: 1.0,
            neighbour_strength: 8.0,
            neighbour_range: 0.1,
            wall_strength: 5.0,
            wall_range: 0.1,
            anticipation_s: 0.5,
            opening_anticipation_s: 1.0,
            wall_guard: 0.2,
            facing_time_gap: 0.5,
            turn_floor: 0.35,
            step_turn: 0.5,
            repulsion: Repulsion::Radial,
            cutoff: 2.0,
            oncoming_horizon_s: 4.0,
            keep_right: 30f32.to_radians(),
            crossing_horizon_s: 2.0,
            overlap_ahead: 0.2,
            keep_clear_gap: 0.0,
            alternative_margin: 0.05,
        }
    }
}

/// How neighbours turn an agent's direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Repulsion {
    /// The collision-free speed model's (Tordeux et al. 2016): each neighbour pushes along the
    /// line between the two, `−a · exp((l − d)/D) · (xⱼ − xᵢ)/d`, back as much as aside.
    Radial,
    /// The anticipation velocity model's (Xu, Chraibi & Seyfried 2021, "Anticipation in a
    /// velocity-based model for pedestrian dynamics", *Transportation Research C* 128, 103464,
    /// Eqs. 1–5, as JuPedSim's `AnticipationVelocityModel` implements them): only neighbours
    /// ahead (of the wanted or the facing direction) count; each pushes **sideways** to the
    /// wanted direction, away from where it will be `anticipation_s` from now, with strength
    /// `a · (1 + ½ (1 − e₀ · eⱼ)) · exp(−max(0, d − l − closing · anticipation_s)/D)`, twice as
    /// strong for someone walking against the agent as for someone walking with it. Where
    /// the neighbour will be straight ahead (within 1 mm of the line), the agent keeps right
    /// (JuPedSim picks a side at random; ours is deterministic, so runs repeat).
    Lateral {
        /// How far ahead (s) the neighbour's position and the closing speed are anticipated.
        /// The paper and JuPedSim: 1.
        anticipation_s: f32,
        /// Ours: someone coming the other way sends the agent to its left only if it will be
        /// more than this (m) to the agent's right; otherwise the agent keeps right. People
        /// meeting head-on have a side preference (Moussaïd et al. 2009, "Experimental study of
        /// the behavioural mechanisms underlying self-organization in human crowds", *Proc. R.
        /// Soc. B* 276, 2755–2762), and with it opposing streams form lanes. The paper: 0
        /// (a side at random when straight ahead).
        keep_right_m: f32,
    },
}

impl Repulsion {
    /// The anticipation velocity model's repulsion with its published anticipation time.
    pub const LATERAL: Repulsion = Repulsion::Lateral {
        anticipation_s: 1.0,
        keep_right_m: 0.0,
    };
}

/// Body radius of an agent (m): half the shoulder-width disc the model keeps apart. Calibrated
/// against Weidmann's fundamental diagram (`docs/CROWD.md`); JuPedSim's default is 0.2.
pub const BODY_RADIUS_M: f32 = 0.17;

/// A body this far (m) into another's counts as pressed into it: a way of more progress that
/// closes on it is not taken ([`SpeedModel::keep_clear_gap`]). Deeper than the pelvis's sway
/// of 2-3 cm a step, which brings bodies walking close into shallow touches that come and go
/// (counting every overlap, the bottleneck's flow fell 1.17 -> 1.11 /s over seeds 1-80 and the
/// deep overlaps stayed; 0.05 m left more deep ones: docs/CROWD.md, "Overlaps").
pub const PRESSED_M: f32 = 0.03;

/// Below this speed (m/s) an agent is slow enough (or standing) to turn away from a neighbour
/// on its line without keeping the gap to it (it still keeps the gap to a wall).
const WALKING_SPEED: f32 = 0.3;

/// One agent as the model sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pedestrian {
    /// Ground position (m).
    pub position: Vec2,
    /// Body radius (m).
    pub radius: f32,
    /// Free speed `v₀` (m/s): how fast it walks with nobody in the way.
    pub free_speed: f32,
    /// Where it wants to go: a unit direction (zero: it wants to stand).
    pub desired: Vec2,
    /// How it is moving now (m/s), for the anticipation; zero when it stands still (or if
    /// unknown).
    pub velocity: Vec2,
    /// The unit direction it faces now (its walk turns towards the wish at a limited rate);
    /// zero if unknown (then it counts as facing the wish).
    pub facing: Vec2,
    /// How far ahead (m) it means to stop and stand: the distance to the end of its route
    /// ([`super::route::Route::stop_distance`]); `None` when it has further to go. The end
    /// counts in its spacing as a wall across its way would, so the model slows it in time
    /// to stand there instead of walking through it at full speed: the walk needs about
    /// [`crate::ecs::components::SPEED_RESPONSE_S`] times its speed and a step to stop.
    pub stop_at: Option<f32>,
}

/// The model's answer for one agent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wish {
    /// Unit direction to walk in.
    pub direction: Vec2,
    /// Wanted speed (m/s), 0 to the agent's free speed.
    pub speed: f32,
}

/// A reusable spatial index of agents and the model's step over it. Holds only buffers: build
/// it once and call [`Avoidance::wishes`] each frame; it allocates nothing once warm.
#[derive(Clone, Debug, Default)]
pub struct Avoidance {
    cell: f32,
    origin: Vec2,
    dims: (usize, usize),
    /// Agent indices sorted by cell.
    order: Vec<u32>,
    /// Per cell, the start of its run in `order` (one more entry than cells).
    starts: Vec<u32>,
    cell_of: Vec<u32>,
    /// Per cell, the next free place in `order` while filling it.
    fill: Vec<u32>,
    /// The agents in `order` (copied by [`Avoidance::index`]): the neighbour searches read them
    /// in sequence, cell by cell, instead of gathering them from all over the caller's slice.
    sorted: Vec<Pedestrian>,
}

impl Avoidance {
    /// Indexes `agents` in a grid of cells `cell` metres wide (the model's cutoff).
    pub fn index(&mut self, agents: &[Pedestrian], cell: f32) {
        let cell = cell.max(0.1);
        let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
        for a in agents {
            if a.position.is_finite() {
                lo = lo.min(a.position);
                hi = hi.max(a.position);
            }
        }
        if lo.x > hi.x {
            lo = Vec2::ZERO;
            hi = Vec2::ZERO;
        }
        // Cells as wide as the cutoff, or wider when the crowd is spread thin (at most about
        // four cells per agent plus a floor, so a sparse crowd costs no big grid).
        let mut cell = cell;
        let budget = (4 * agents.len() + 1024) as f32;
        while ((hi.x - lo.x) / cell + 1.0) * ((hi.y - lo.y) / cell + 1.0) > budget {
            cell *= 1.5;
        }
        self.cell = cell;
        self.origin = lo;
        self.dims = (
            ((hi.x - lo.x) / cell) as usize + 1,
            ((hi.y - lo.y) / cell) as usize + 1,
        );
        let cells = self.dims.0 * self.dims.1;
        self.starts.clear();
        self.starts.resize(cells + 1, 0);
        self.cell_of.clear();
        for a in agents {
            let c = self.cell_index(a.position);
            self.cell_of.push(c as u32);
            self.starts[c + 1] += 1;
        }
        for c in 0..cells {
            self.starts[c + 1] += self.starts[c];
        }
        self.order.clear();
        self.order.resize(agents.len(), 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.starts[..cells]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.order[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
        self.sorted.clear();
        self.sorted
            .extend(self.order.iter().map(|&j| agents[j as usize]));
    }

    fn cell_xy(&self, p: Vec2) -> (usize, usize) {
        if !p.is_finite() {
            return (0, 0);
        }
        // No `floor`: for the clamped value truncation is the same (and `floorf` is a call in
        // the SSE2 build, 4 % of the steering's time).
        let c = (p - self.origin) / self.cell;
        (
            (c.x.max(0.0) as usize).min(self.dims.0 - 1),
            (c.y.max(0.0) as usize).min(self.dims.1 - 1),
        )
    }

    fn cell_index(&self, p: Vec2) -> usize {
        let (x, y) = self.cell_xy(p);
        y * self.dims.0 + x
    }

    /// Calls `f` with every agent in the 3 × 3 cells around `p`: a superset of those within
    /// one cell width of it (the cell is at least what [`Avoidance::index`] was given).
    pub fn for_each_near(&self, p: Vec2, mut f: impl FnMut(usize)) {
        self.for_each_near_with(p, |j, _| f(j));
    }

    /// [`Avoidance::for_each_near`], each agent given with its index and as it was indexed.
    fn for_each_near_with(&self, p: Vec2, mut f: impl FnMut(usize, &Pedestrian)) {
        if self.starts.is_empty() {
            return;
        }
        let (cx, cy) = self.cell_xy(p);
        for y in cy.saturating_sub(1)..=(cy + 1).min(self.dims.1 - 1) {
            let row = y * self.dims.0;
            let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(self.dims.0 - 1));
            let (s, e) = (
                self.starts[row + x0] as usize,
                self.starts[row + x1 + 1] as usize,
            );
            for (&j, o) in self.order[s..e].iter().zip(&self.sorted[s..e]) {
                f(j as usize, o);
            }
        }
    }

    /// The model's wish for agent `i`, from the index built by [`Avoidance::index`] over the
    /// same `agents`. Reads only, so agents can be evaluated in parallel.
    pub fn wish(&self, model: &SpeedModel, agents: &[Pedestrian], walls: &Walls, i: usize) -> Wish {
        let me = agents[i];
        if !me.position.is_finite() || me.desired == Vec2::ZERO || !me.desired.is_finite() {
            return Wish {
                direction: me.desired.normalize_or_zero(),
                speed: 0.0,
            };
        }
        let cutoff2 = model.cutoff * model.cutoff;
        let mut direction = me.desired.normalize_or(Vec2::X);
        if model.oncoming_horizon_s > 0.0 {
            direction = self.path_past_oncoming(model, agents, walls, i, direction);
        }
        let wanted = direction;
        let facing_now = me.facing.normalize_or(wanted);
        let mut push = Vec2::ZERO;
        // The neighbours it is pressed into or within `keep_clear_gap` of touching (unit
        // directions to them; the first four found).
        let mut touching = [Vec2::ZERO; 4];
        let mut touches = 0;
        // The neighbours within the cutoff, in the index's order, for the gap searches below
        // (each of up to six walked the grid's cells again).
        let mut near = NearBuffer::new();
        self.for_each_near_with(me.position, |j, &other| {
            if j == i {
                return;
            }
            let d = other.position - me.position;
            let dist2 = d.length_squared();
            // (A position that is not a number is kept too, as the gap search kept it.)
            if dist2 <= cutoff2 || dist2.is_nan() {
                near.push(other);
            }
            if !(1e-12..=cutoff2).contains(&dist2) {
                return;
            }
            let dist = dist2.sqrt();
            let l = me.radius + other.radius;
            let e = d / dist;
            if (dist < l - PRESSED_M
                || model.keep_clear_gap > 0.0 && dist < l + model.keep_clear_gap)
                && touches < touching.len()
            {
                touching[touches] = e;
                touches += 1;
            }
            match model.repulsion {
                Repulsion::Radial => {
                    let r = model.neighbour_strength * ((l - dist) / model.neighbour_range).exp();
                    push -= e * r;
                }
                Repulsion::Lateral {
                    anticipation_s,
                    keep_right_m,
                } => {
                    // Perceived only ahead of where it wants to go or where it faces.
                    if wanted.dot(e) < 0.0 && facing_now.dot(e) < 0.0 {
                        return;
                    }
                    let closing = (me.velocity - other.velocity).dot(e) * anticipation_s;
                    let gap = (dist - l - closing).max(0.0);
                    let other_faces = other.facing.normalize_or(other.desired.normalize_or_zero());
                    let against = 1.0 + 0.5 * (1.0 - wanted.dot(other_faces));
                    let r =
                        model.neighbour_strength * against * (-gap / model.neighbour_range).exp();
                    // Away from where the neighbour will be; to the agent's right (ground
                    // (x, y) = Bevy (X, Z), Y up: the right of a heading `h` is `h.perp()`)
                    // when it will be straight ahead.
                    let right = wanted.perp();
                    let side = right.dot(d + other.velocity * anticipation_s);
                    let threshold = if other_faces.dot(wanted) < 0.0 {
                        keep_right_m.max(1e-3)
                    } else {
                        1e-3
                    };
                    push += if side > threshold { -right } else { right } * r;
                }
            }
        });
        for &k in walls.near(me.position) {
            let c = walls.segment(k).closest_point(me.position);
            let d = c - me.position;
            let dist = d.length();
            if dist < 1e-6 || dist > model.cutoff {
                continue;
            }
            let r = model.wall_strength * ((me.radius - dist) / model.wall_range).exp();
            push -= d / dist * r;
        }
        direction = (direction + push).normalize_or(direction);
        // Hard walls: near one, nothing of a direction into it (the model's and every
        // alternative below).
        let off_walls = |mut d: Vec2| {
            for &k in walls.near(me.position) {
                let c = walls.segment(k).closest_point(me.position);
                let to = c - me.position;
                let dist = to.length();
                if dist > 1e-6 && dist < me.radius + model.wall_guard {
                    let n = to / dist;
                    let into = d.dot(n);
                    if into > 0.0 {
                        d = (d - n * into).normalize_or(n.perp());
                    }
                }
            }
            d
        };
        direction = off_walls(direction);
        let facing = me.facing.normalize_or(direction);
        let v0 = me.free_speed.max(0.0);
        // The speed along a direction: the model's, limited by the gap along the way the agent
        // faces while it turns, and slowed for the turn.
        // The gap along the way it faces, searched once and only if a turn needs it.
        let facing_gap = std::cell::OnceCell::new();
        // The gap to people along a direction, the corridor wider by `margin` each side.
        let people_along = |d: Vec2, margin: f32| match near.agents() {
            Some(near) => Avoidance::spacing_among(model, &me, near, d, margin),
            None => self.neighbour_spacing(model, agents, i, d, margin),
        };
        // The way left to where it will stand, along a direction (none along a way from it).
        let to_stop = me
            .stop_at
            .map(|at| (at.max(0.0), me.desired.normalize_or_zero()));
        let stop_spacing =
            |d: Vec2| to_stop.map_or(f32::INFINITY, |(at, towards)| at * d.dot(towards).max(0.0));
        let speed_along = |d: Vec2, margin: f32| {
            let people = people_along(d, margin);
            let spacing = people.min(Avoidance::wall_spacing(model, &me, walls, d));
            let spacing = spacing.min(stop_spacing(d));
            let mut v = (spacing / model.time_gap).min(v0);
            let turn = facing.dot(d);
            if turn < 0.999 {
                // A walk goes on the way it faces until it has turned (it turns only on one
                // foot, at a limited rate), also while it slows to a stop and in its first
                // steps from standing. So it must not walk into a wall on that line; walking,
                // or turning back (by more than a right angle), not into someone either. A
                // slow or standing one turning less may close on a neighbour as it turns away
                // (kept from it, crowds jam: held below the walking speed too, the bottleneck
                // passed all 50 in 60 s on 12 of seeds 1-20 instead of 18). Turning back it
                // stops and turns on the spot instead of stepping on into the neighbour it
                // faces at the turn's floor of its free speed: in the bottleneck's crowd
                // before the door, such steps had pairs of bodies pressed into each other
                // for seconds (seeds 1-80: agent-frames overlapping by over 100 mm 2.02 ->
                // 0.85 %; docs/CROWD.md).
                let (people, wall) = *facing_gap.get_or_init(|| {
                    (
                        people_along(facing, model.alternative_margin),
                        Avoidance::wall_spacing(model, &me, walls, facing),
                    )
                });
                let ahead = if me.velocity.length() >= WALKING_SPEED || turn < 0.0 {
                    people.min(wall)
                } else {
                    wall
                };
                v = v.min(ahead / model.facing_time_gap);
                v *= turn.max(model.turn_floor);
            }
            v.max(0.0)
        };
        let mut speed = speed_along(direction, 0.0);
        // The model's direction first; a walk that turns at a limited rate may do better by
        // another: straight to its goal, on as it faces, or a step's turn either side of that.
        // Another is taken only if it makes clearly more progress towards the goal, so in free
        // and in steady flow the model's answer stands (and with it the fundamental diagram).
        // (Progress is measured along the way past those coming towards it, where it has one.)
        let goal = wanted;
        let progress = |d: Vec2, v: f32| v * d.dot(goal).max(0.0);
        let mut best = progress(direction, speed);
        for d in [
            goal,
            facing,
            Vec2::from_angle(model.step_turn).rotate(facing),
            Vec2::from_angle(-model.step_turn).rotate(facing),
        ] {
            let d = off_walls(d);
            if d.dot(direction) > 0.999 {
                continue;
            }
            // Not a way that closes on a neighbour pressed into or within `keep_clear_gap`
            // faster than the model's direction does: the repulsion turns the agent from them,
            // and a way of more progress must not undo that.
            if touching[..touches]
                .iter()
                .any(|&e| d.dot(e) > direction.dot(e).max(0.0))
            {
                continue;
            }
            let v = speed_along(d, model.alternative_margin);
            let p = progress(d, v);
            if p > best * 1.25 + 0.05 {
                (best, speed, direction) = (p, v, d);
            }
        }
        let speed = speed.clamp(0.0, me.free_speed.max(0.0));
        Wish { direction, speed }
    }

    /// The way agent `i` takes past people coming towards it, instead of straight along `goal`
    /// (a unit direction), after Moussaïd, Helbing & Theraulaz (2011, "How simple rules
    /// determine pedestrian behavior and crowd disasters", *PNAS* 108, 6884–6888), heuristic 1:
    ///
    /// - only those walking against the agent count (moving, or standing and facing, within
    ///   60° of straight at it; the nearest 32 or so), and only ahead of it within the horizon
    ///   `H` (its free speed times `oncoming_horizon_s`); with none, or with none on the goal's
    ///   line before a wall is, the goal's direction stands;
    /// - for each direction `α` within ±60° of the goal's (every 15°), `f(α)` is how far the
    ///   agent walks at its free speed before its body meets one of them (each walking on at
    ///   its velocity) or a wall, at most `H`;
    /// - it takes the `α` that ends nearest the point `H` ahead of it, turned `keep_right` to
    ///   its right from the goal's line: `H² + f² − 2 H f cos(α − keep_right)` (the paper's
    ///   distance to the destination, with the side preference of Moussaïd et al. 2009); of
    ///   equals the one nearest the goal's line, then the one to its right;
    /// - unless that way ends within half a second: then the goal's direction stands.
    ///
    /// Those walking its own way do not count (the model's spacing keeps the gap to them), so
    /// an agent prefers the way behind one of its own stream: lanes form. The model's
    /// repulsion and speed then act on the direction returned.
    pub fn path_past_oncoming(
        &self,
        model: &SpeedModel,
        agents: &[Pedestrian],
        walls: &Walls,
        i: usize,
        goal: Vec2,
    ) -> Vec2 {
        const MAX: usize = 32;
        let me = agents[i];
        let v0 = me.free_speed.max(0.1);
        let horizon = v0 * model.oncoming_horizon_s;
        let mut near = [(Vec2::ZERO, Vec2::ZERO, 0.0f32); MAX];
        let mut n = 0;
        // Those within H, the nearest first (ring by ring of the grid's cells), at most 32.
        self.for_each_within(me.position, horizon, |j, o| {
            if n == MAX {
                return false;
            }
            let d = o.position - me.position;
            if j == i || d.dot(goal) <= 0.0 || d.length_squared() > horizon * horizon {
                return true;
            }
            let way = o.velocity.normalize_or(o.facing);
            if way.dot(goal) <= -0.5 {
                near[n] = (d, o.velocity, me.radius + o.radius);
                n += 1;
            }
            true
        });
        if n == 0 {
            return goal;
        }
        // How far it walks along `dir` before meeting one of them, and before a wall.
        let free_distance = |dir: Vec2| {
            let mut f = horizon;
            for &(d, v, l) in &near[..n] {
                // |d + w t| = l, w the relative velocity: the first t ≥ 0.
                let w = v - dir * v0;
                let a = w.length_squared();
                let b = d.dot(w);
                let c = d.length_squared() - l * l;
                let t = if c <= 0.0 {
                    if b < 0.0 { 0.0 } else { continue }
                } else {
                    let disc = b * b - a * c;
                    if a < 1e-9 || b >= 0.0 || disc < 0.0 {
                        continue;
                    }
                    (-b - disc.sqrt()) / a
                };
                f = f.min(t * v0);
            }
            (f, walls.disc_reach(me.position, dir, me.radius))
        };
        // Nobody coming in the way, or a wall before them: the goal's way stands (the model
        // keeps it off the wall).
        let (people, wall) = free_distance(goal);
        if people >= horizon.min(wall) {
            return goal;
        }
        // The paper's distance to the point H ahead, turned `keep_right` to the right, after
        // walking `f` along a direction `a` off the goal's.
        let cost = |a: f32, f: f32| {
            horizon * horizon + f * f - 2.0 * horizon * f * (a - model.keep_right).cos()
        };
        let free = people.min(wall);
        let (mut best, mut best_cost, mut best_free) = (goal, cost(0.0, free), free);
        // Then ±15°, … ±60° (right first: positive turns towards `goal.perp()`).
        let step = 15f32.to_radians();
        for k in [1i32, -1, 2, -2, 3, -3, 4, -4] {
            let a = k as f32 * step;
            let dir = Vec2::from_angle(a).rotate(goal);
            let (people, wall) = free_distance(dir);
            let f = people.min(wall);
            let c = cost(a, f);
            if c < best_cost - 1e-4 {
                (best, best_cost, best_free) = (dir, c, f);
            }
        }
        // A way aside that ends within half a second (at a wall, or at someone else coming)
        // is no way past: the goal's direction stands and the model copes (else a crowd at a
        // corridor's mouth is sent into the corner beside it).
        if best_free < v0 * 0.5 { goal } else { best }
    }

    /// Calls `f` with every agent in the cells within `radius` of `p` (a superset), ring by ring
    /// of cells outwards from `p`'s, until `f` returns `false` at the end of a ring.
    fn for_each_within(&self, p: Vec2, radius: f32, mut f: impl FnMut(usize, &Pedestrian) -> bool) {
        if self.starts.is_empty() {
            return;
        }
        let (cx, cy) = self.cell_xy(p);
        let rings = (radius / self.cell).ceil() as usize;
        let (w, h) = self.dims;
        let mut row = |y: usize, x0: usize, x1: usize, more: &mut bool| {
            let r = y * w;
            let (s, e) = (
                self.starts[r + x0] as usize,
                self.starts[r + x1 + 1] as usize,
            );
            for (&j, o) in self.order[s..e].iter().zip(&self.sorted[s..e]) {
                *more &= f(j as usize, o);
            }
        };
        for k in 0..=rings {
            let mut more = true;
            let (x0, x1) = (cx.saturating_sub(k), (cx + k).min(w - 1));
            let (y0, y1) = (cy.saturating_sub(k), (cy + k).min(h - 1));
            // The ring's rows at its top and bottom, whole; its sides, a cell each.
            for y in y0..=y1 {
                if y + k == cy || y == cy + k {
                    row(y, x0, x1, &mut more);
                } else {
                    if x0 + k == cx {
                        row(y, x0, x0, &mut more);
                    }
                    if x1 == cx + k && x1 != x0 {
                        row(y, x1, x1, &mut more);
                    }
                }
            }
            if !more {
                return;
            }
        }
    }

    /// The gap ahead of agent `i` along the unit `direction` (m) to its neighbours: to the
    /// nearest in the corridor of its width (wider by `margin` each side), less the closing
    /// speed times the anticipation time or plus the opening speed times the opening's (or the
    /// gap it keeps for one crossing its way). The wish takes the smaller of this and
    /// [`Avoidance::wall_spacing`].
    fn neighbour_spacing(
        &self,
        model: &SpeedModel,
        agents: &[Pedestrian],
        i: usize,
        direction: Vec2,
        margin: f32,
    ) -> f32 {
        let me = agents[i];
        let cutoff2 = model.cutoff * model.cutoff;
        let mut spacing = f32::INFINITY;
        let gap = Avoidance::gap_to(model, &me, direction, margin);
        self.for_each_near_with(me.position, |j, o| {
            if j == i {
                return;
            }
            if (o.position - me.position).length_squared() > cutoff2 {
                return;
            }
            if let Some(g) = gap(o) {
                spacing = spacing.min(g);
            }
        });
        spacing
    }

    /// [`Avoidance::neighbour_spacing`] among `near` (the neighbours within the cutoff, as the
    /// index gives them): the same gaps, taken in the same order.
    fn spacing_among(
        model: &SpeedModel,
        me: &Pedestrian,
        near: &[Pedestrian],
        direction: Vec2,
        margin: f32,
    ) -> f32 {
        let gap = Avoidance::gap_to(model, me, direction, margin);
        near.iter().filter_map(gap).fold(f32::INFINITY, f32::min)
    }

    /// The gap ahead of `me` along the unit `direction` to one neighbour within the cutoff
    /// (m), or `None` where it does not block (off the corridor of the bodies' width, wider by
    /// `margin` each side, and not crossing the way).
    fn gap_to<'a>(
        model: &'a SpeedModel,
        me: &'a Pedestrian,
        direction: Vec2,
        margin: f32,
    ) -> impl Fn(&Pedestrian) -> Option<f32> + 'a {
        let left = direction.perp();
        // The agent's speed along `direction` where it may yield to walkers crossing its way
        // (walking, and the rule on), found once for all its neighbours.
        let crossing_speed = (model.crossing_horizon_s > 0.0 && me.velocity.is_finite())
            .then(|| me.velocity.dot(direction))
            .filter(|&u| u >= WALKING_SPEED);
        move |o: &Pedestrian| {
            let d = o.position - me.position;
            if d.dot(direction) < 0.0 {
                return None;
            }
            let l = me.radius + o.radius;
            let crossing = crossing_speed
                .and_then(|u| crossing_gap(model.crossing_horizon_s, me, u, o, direction));
            if d.dot(left).abs() > l + margin {
                return crossing;
            }
            // Overlapping (or within the margin), one beside barely ahead does not block: see
            // `overlap_ahead`. With a margin, one just at its edge counts as within it, as the
            // corridor test above counts it in the corridor; without, as before the margin.
            let reach = l + margin;
            let within = if margin > 0.0 {
                d.length_squared() <= reach * reach
            } else {
                d.length_squared() < l * l
            };
            if within && d.dot(direction) < model.overlap_ahead * d.length() {
                return crossing;
            }
            let closing = (me.velocity - o.velocity).dot(direction);
            let anticipated = if closing >= 0.0 {
                closing * model.anticipation_s
            } else {
                // (One about to stand opens the gap no further than to where it stands.)
                (closing * model.opening_anticipation_s).max(-o.stop_at.unwrap_or(f32::INFINITY))
            };
            let ahead = d.length() - l - anticipated;
            Some(crossing.map_or(ahead, |c| c.min(ahead)))
        }
    }

    /// The gap ahead to walls: how far the body walks along the line before it touches one,
    /// less the closing speed times the anticipation time (needs no index).
    fn wall_spacing(model: &SpeedModel, me: &Pedestrian, walls: &Walls, direction: Vec2) -> f32 {
        // How far the body (a disc) walks along the line before it touches a wall.
        let closing = me.velocity.dot(direction).max(0.0);
        walls.disc_reach(me.position, direction, me.radius) - closing * model.anticipation_s
    }

    /// Every agent's wish, into `out` (cleared first). Indexes the agents itself.
    pub fn wishes(
        &mut self,
        model: &SpeedModel,
        agents: &[Pedestrian],
        walls: &Walls,
        out: &mut Vec<Wish>,
    ) {
        self.index(agents, model.cutoff);
        out.clear();
        out.extend((0..agents.len()).map(|i| self.wish(model, agents, walls, i)));
    }
}

/// Up to [`NearBuffer::CAP`] neighbours gathered once per wish (beyond that, the gap searches
/// walk the index as before).
struct NearBuffer {
    agents: [Pedestrian; NearBuffer::CAP],
    len: usize,
    overflow: bool,
}

impl NearBuffer {
    const CAP: usize = 48;

    fn new() -> NearBuffer {
        NearBuffer {
            agents: [Pedestrian::default(); NearBuffer::CAP],
            len: 0,
            overflow: false,
        }
    }

    fn push(&mut self, p: Pedestrian) {
        if self.len < NearBuffer::CAP {
            self.agents[self.len] = p;
            self.len += 1;
        } else {
            self.overflow = true;
        }
    }

    /// The neighbours gathered, unless there were more than fit.
    fn agents(&self) -> Option<&[Pedestrian]> {
        (!self.overflow).then(|| &self.agents[..self.len])
    }
}

/// The cosine of the smallest angle (30°) between two walkers' ways for one to count as
/// crossing the other's (see [`SpeedModel::crossing_horizon_s`]); those within 30° of the same
/// or of the opposite way are followers or oncoming.
const CROSSING_COS: f32 = 0.866;

/// The gap `me`, walking at `u` along the unit `direction`, keeps for `other` crossing its way
/// (m), or `None` when `other` does not make it yield (see [`SpeedModel::crossing_horizon_s`]):
/// `other` walking (at least [`WALKING_SPEED`]), their ways 30–150° apart, `other` at the point
/// where the two paths meet before `me`, and the bodies, each going on at its velocity,
/// touching within `horizon` (s). The gap is how far `me` walks until they would touch.
fn crossing_gap(
    horizon: f32,
    me: &Pedestrian,
    u: f32,
    other: &Pedestrian,
    direction: Vec2,
) -> Option<f32> {
    let uo = other.velocity.length();
    if !other.velocity.is_finite() || uo < WALKING_SPEED {
        return None;
    }
    let e = other.velocity / uo;
    let det = e.perp_dot(direction);
    if e.dot(direction).abs() >= CROSSING_COS || det.abs() < 1e-3 {
        return None;
    }
    // The paths me + s·direction and other + r·e meet where s·direction − r·e = d.
    let d = other.position - me.position;
    let l = me.radius + other.radius;
    let s = e.perp_dot(d) / det;
    let r = direction.perp_dot(d) / det;
    // Only for a meeting ahead of both (or just behind `other`), reached first by `other`.
    if s <= 0.0 || r <= -l || s / u > horizon || s / u <= r / uo {
        return None;
    }
    // Relative motion: the bodies touch where |d + w t| = l, if the closest approach within
    // the horizon is nearer than that.
    let w = other.velocity - direction * u;
    let ww = w.length_squared().max(1e-9);
    let t_closest = (-d.dot(w) / ww).clamp(0.0, horizon);
    if (d + w * t_closest).length() >= l {
        return None;
    }
    let b = d.dot(w);
    let disc = (b * b - ww * (d.length_squared() - l * l)).max(0.0);
    Some(u * ((-b - disc.sqrt()) / ww).max(0.0))
}

/// Weidmann's (1993) speed at density `rho` (persons/m²) as a fraction of the free speed:
/// `1 − exp(−γ (1/ρ − 1/ρ_max))`, γ = 1.913 m⁻², `ρ_max` = 5.4 m⁻², 0 at and above `ρ_max`.
pub fn weidmann_ratio(rho: f32) -> f32 {
    const GAMMA: f32 = 1.913;
    const RHO_MAX: f32 = 5.4;
    if rho <= 0.0 {
        return 1.0;
    }
    (1.0 - (-GAMMA * (1.0 / rho - 1.0 / RHO_MAX)).exp()).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::geometry::{Segment, Walls};
    use crate::ecs::START_SPEED_MPS;

    /// Deterministic pseudo-random numbers in [0, 1) from `seed`.
    fn lcg(mut rng: u64) -> impl FnMut() -> f32 {
        move || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn ped(x: f32, y: f32, dir: Vec2) -> Pedestrian {
        Pedestrian {
            position: Vec2::new(x, y),
            radius: BODY_RADIUS_M,
            free_speed: 1.3,
            desired: dir,
            velocity: Vec2::ZERO,
            facing: Vec2::ZERO,
            stop_at: None,
        }
    }

    #[test]
    fn the_end_of_the_way_counts_as_a_gap_it_stops_in() {
        // Alone, facing its way: its free speed with nowhere to stop; with the end 0.6 m
        // ahead, the speed that closes the gap in the time gap, as a wall there would; at the
        // end, none.
        let model = SpeedModel::default();
        let wish = |stop_at: Option<f32>| {
            let agents = [Pedestrian {
                facing: Vec2::X,
                stop_at,
                ..ped(0.0, 0.0, Vec2::X)
            }];
            let mut out = Vec::new();
            Avoidance::default().wishes(&model, &agents, &Walls::default(), &mut out);
            out[0]
        };
        assert!((wish(None).speed - 1.3).abs() < 1e-6, "{:?}", wish(None));
        let w = wish(Some(0.6));
        assert!((w.speed - 0.6 / model.time_gap).abs() < 1e-5, "{w:?}");
        assert!((w.direction - Vec2::X).length() < 1e-5, "{w:?}");
        assert_eq!(wish(Some(0.0)).speed, 0.0);
        // Beyond the free speed's gap it walks on at its free speed.
        assert!((wish(Some(5.0)).speed - 1.3).abs() < 1e-6);
    }

    #[test]
    fn one_about_to_stand_opens_the_gap_no_further_than_to_where_it_stands() {
        // Walking behind one walking away at 1.2 m/s: the gap as it will be in the opening's
        // anticipation time, unless the one ahead stands within less than that.
        let model = SpeedModel::default();
        let wish = |stop_at: Option<f32>| {
            let me = Pedestrian {
                velocity: Vec2::X * 0.6,
                facing: Vec2::X,
                ..ped(0.0, 0.0, Vec2::X)
            };
            let ahead = Pedestrian {
                velocity: Vec2::X * 1.2,
                facing: Vec2::X,
                stop_at,
                ..ped(0.8, 0.0, Vec2::X)
            };
            let mut out = Vec::new();
            Avoidance::default().wishes(&model, &[me, ahead], &Walls::default(), &mut out);
            out[0].speed
        };
        let gap = 0.8 - 2.0 * BODY_RADIUS_M;
        let open = (gap + 0.6 * model.opening_anticipation_s) / model.time_gap;
        assert!((wish(None) - open).abs() < 1e-5, "{} vs {open}", wish(None));
        let near = (gap + 0.1) / model.time_gap;
        assert!(
            (wish(Some(0.1)) - near).abs() < 1e-5,
            "{} vs {near}",
            wish(Some(0.1))
        );
    }

    #[test]
    fn a_walker_yields_to_one_crossing_its_way_that_gets_there_first() {
        // One walks +x from the origin, the other +y from (1.2, -1.0), both at 1.2 m/s: the
        // second reaches (1.2, 0) in 0.83 s, the first in 1 s, and their bodies would touch
        // (closest 0.14 m apart, under the 0.34 of two bodies). Neither is in the other's
        // corridor ahead, so only the crossing rule sees it.
        let model = SpeedModel {
            step_turn: 0.0,
            oncoming_horizon_s: 0.0,
            ..SpeedModel::default()
        };
        let mut agents = [ped(0.0, 0.0, Vec2::X), ped(1.2, -1.0, Vec2::Y)];
        agents[0].velocity = Vec2::X * 1.2;
        agents[1].velocity = Vec2::Y * 1.2;
        agents[0].facing = Vec2::X;
        agents[1].facing = Vec2::Y;
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&model, &agents, &Walls::default(), &mut out);
        assert!(out[0].speed < 1.0, "the later one yields: {:?}", out[0]);
        assert!(out[1].speed > 1.25, "the first one walks on: {:?}", out[1]);
        // Without the rule the later one walks on into it.
        let off = SpeedModel {
            crossing_horizon_s: 0.0,
            ..model
        };
        a.wishes(&off, &agents, &Walls::default(), &mut out);
        assert!(out[0].speed > 1.25, "{:?}", out[0]);
        // Far enough apart that the first is past when the second gets there: no yield.
        agents[1].position = Vec2::new(1.2, -0.5);
        a.wishes(&model, &agents, &Walls::default(), &mut out);
        assert!(out[0].speed > 1.25, "{:?}", out[0]);
    }

    #[test]
    fn one_pressed_against_it_side_by_side_does_not_block_it_but_one_ahead_does() {
        // The spacing alone: no repulsion turning the direction, no alternatives.
        let model = SpeedModel {
            neighbour_strength: 0.0,
            step_turn: 0.0,
            oncoming_horizon_s: 0.0,
            crossing_horizon_s: 0.0,
            ..SpeedModel::default()
        };
        // Bodies 0.26 apart (overlapping by 80 mm), the other a hair ahead of abeam (89°).
        let beside = [ped(0.0, 0.0, Vec2::X), ped(0.005, 0.26, Vec2::X)];
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&model, &beside, &Walls::default(), &mut out);
        assert_eq!(out[0].speed, 1.3, "{:?}", out[0]);
        assert_eq!(out[1].speed, 1.3, "{:?}", out[1]);
        // By the model's own rule (anyone in the corridor with (xj - xi)·e >= 0) the first
        // sees the other ahead, 80 mm too close, and stands: two such stood at a door for 40 s.
        let strict = SpeedModel {
            overlap_ahead: 0.0,
            ..model
        };
        a.wishes(&strict, &beside, &Walls::default(), &mut out);
        assert_eq!(out[0].speed, 0.0, "{:?}", out[0]);
        // Overlapping and ahead (30° off the line), it blocks as before.
        let ahead = [ped(0.0, 0.0, Vec2::X), ped(0.26, 0.15, Vec2::X)];
        a.wishes(&model, &ahead, &Walls::default(), &mut out);
        assert_eq!(out[0].speed, 0.0, "{:?}", out[0]);
    }

    #[test]
    fn a_body_pressed_into_another_takes_no_way_that_presses_on_into_it() {
        // Standing, facing 60° left of +x, its goal 16° left of +x; the other 0.19 m away to
        // its right front, its body 0.15 m into this one's (rimea6 seed 33, where such a pair
        // stood pressed together for 25 s). Straight on as it faces the other is barely ahead
        // and does not block, and that way makes the most progress; but it closes on the one
        // it is pressed into (before 2026-12-25 it was taken: 0.09 of its speed into the other).
        // The repulsion's way out, or a way aside that does not close on it, is taken instead.
        let me = Pedestrian {
            facing: Vec2::new(0.5, 0.866).normalize(),
            ..ped(0.0, 0.0, Vec2::new(0.96, 0.28).normalize())
        };
        let other = ped(0.17, -0.08, Vec2::ZERO);
        let e = other.position.normalize();
        let mut out = Vec::new();
        Avoidance::default().wishes(
            &SpeedModel::default(),
            &[me, other],
            &Walls::default(),
            &mut out,
        );
        assert!(
            out[0].direction.dot(e) <= 0.0,
            "{:?} closes on the other",
            out[0]
        );
        assert!(out[0].speed > START_SPEED_MPS, "{:?} stays", out[0]);
    }

    #[test]
    fn keeping_clear_it_does_not_walk_on_into_one_closing_in_beside_it() {
        // Both walk +x at 1.3 m/s side by side, 0.40 m apart (60 mm from touching); the first's
        // goal lies 17° to its left, towards the other. The model's repulsion turns it almost
        // square away (little progress), so without the rule the way straight to the goal is
        // taken and it walks on into the other.
        let walking = |x: f32, y: f32, desired: Vec2| Pedestrian {
            velocity: Vec2::X * 1.3,
            facing: Vec2::X,
            ..ped(x, y, desired)
        };
        let pair = [
            walking(0.0, 0.0, Vec2::new(1.0, 0.3).normalize()),
            walking(0.0, 0.40, Vec2::X),
        ];
        let towards_other = Vec2::Y;
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        let neither = SpeedModel {
            alternative_margin: 0.0,
            ..SpeedModel::default()
        };
        a.wishes(&neither, &pair, &Walls::default(), &mut out);
        assert!(
            out[0].direction.dot(towards_other) > 0.2 && out[0].speed > 1.0,
            "without the rule it closes in: {:?}",
            out[0]
        );
        // The margin kept along the goal's way (4 cm beyond the bodies' width from the other)
        // refuses it too, here.
        a.wishes(&SpeedModel::default(), &pair, &Walls::default(), &mut out);
        assert!(
            out[0].direction.dot(towards_other) <= 0.0,
            "with the margin: {:?}",
            out[0]
        );
        let clear = SpeedModel::plaza();
        a.wishes(&clear, &pair, &Walls::default(), &mut out);
        assert!(
            out[0].direction.dot(towards_other) <= 0.0 && out[0].speed > 1.0,
            "keeping clear it walks on without closing in: {:?}",
            out[0]
        );
        // Beyond the gap (0.6 m apart) the rule changes nothing.
        let apart = [pair[0], walking(0.0, 0.6, Vec2::X)];
        a.wishes(&clear, &apart, &Walls::default(), &mut out);
        let kept = out[0];
        a.wishes(&SpeedModel::default(), &apart, &Walls::default(), &mut out);
        assert_eq!(kept, out[0]);
    }

    #[test]
    fn alone_it_walks_at_its_free_speed_towards_its_goal() {
        let agents = [ped(0.0, 0.0, Vec2::X)];
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&SpeedModel::default(), &agents, &Walls::default(), &mut out);
        assert_eq!(out[0].speed, 1.3);
        assert!((out[0].direction - Vec2::X).length() < 1e-6);
    }

    #[test]
    fn someone_close_ahead_slows_it_and_someone_behind_does_not() {
        // The model alone (no alternative directions): it queues at the gap over the time gap.
        let model = SpeedModel {
            step_turn: 0.0,
            ..SpeedModel::default()
        };
        let agents = [ped(0.0, 0.0, Vec2::X), ped(0.8, 0.0, Vec2::X)];
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&model, &agents, &Walls::default(), &mut out);
        let expected = (0.8 - 2.0 * BODY_RADIUS_M) / model.time_gap;
        assert!((out[0].speed - expected).abs() < 0.02, "{:?}", out[0]);
        assert_eq!(out[1].speed, 1.3, "the one ahead is free");
        // With them, in the open it steps round instead, slowed for the turn, where the step's
        // way clears the one ahead: at 0.8 m it passes 4 cm beyond the bodies' width, so only
        // without the margin kept along ways besides the model's; at 1 m also with it. With
        // walls a body's width either side there is no way round and it queues again.
        let no_margin = SpeedModel {
            alternative_margin: 0.0,
            ..SpeedModel::default()
        };
        a.wishes(&no_margin, &agents, &Walls::default(), &mut out);
        assert!(out[0].direction.y.abs() > 0.3, "{:?}", out[0]);
        assert!(
            out[0].speed < 1.3 && out[0].speed > expected,
            "{:?}",
            out[0]
        );
        a.wishes(&SpeedModel::default(), &agents, &Walls::default(), &mut out);
        assert!((out[0].speed - expected).abs() < 0.02, "{:?}", out[0]);
        let further = [agents[0], ped(1.0, 0.0, Vec2::X)];
        a.wishes(
            &SpeedModel::default(),
            &further,
            &Walls::default(),
            &mut out,
        );
        let queued = (1.0 - 2.0 * BODY_RADIUS_M) / model.time_gap;
        assert!(out[0].direction.y.abs() > 0.3, "{:?}", out[0]);
        assert!(out[0].speed < 1.3 && out[0].speed > queued, "{:?}", out[0]);
        let corridor = Walls::new(
            vec![
                Segment::new(Vec2::new(-5.0, 0.2), Vec2::new(5.0, 0.2)),
                Segment::new(Vec2::new(-5.0, -0.2), Vec2::new(5.0, -0.2)),
            ],
            2.0,
        );
        a.wishes(&SpeedModel::default(), &agents, &corridor, &mut out);
        assert!(out[0].speed <= expected + 0.02, "{:?}", out[0]);
    }

    #[test]
    fn a_follower_counts_the_gap_as_it_opens_and_as_it_closes() {
        // Standing 0.8 m behind one (the model alone): the gap over the time gap, whatever the
        // one ahead does, if only the closing counts; with the opening anticipated, the gap as
        // it will be: longer behind one walking off at 0.8 m/s (after the opening's
        // anticipation time), shorter behind one coming back at 0.8 m/s (after the closing's),
        // the same behind one standing. (No way past those coming, which would step round the
        // one coming back.)
        let model = SpeedModel {
            step_turn: 0.0,
            oncoming_horizon_s: 0.0,
            ..SpeedModel::default()
        };
        let closing_only = SpeedModel {
            opening_anticipation_s: 0.0,
            ..model
        };
        let speed = |model: &SpeedModel, ahead_velocity: f32| {
            let mut ahead = ped(0.8, 0.0, Vec2::X);
            ahead.velocity = Vec2::X * ahead_velocity;
            ahead.facing = Vec2::X * ahead_velocity.signum();
            let agents = [ped(0.0, 0.0, Vec2::X), ahead];
            let mut out = Vec::new();
            Avoidance::default().wishes(model, &agents, &Walls::default(), &mut out);
            out[0].speed
        };
        let gap = 0.8 - 2.0 * BODY_RADIUS_M;
        let t = model.time_gap;
        for v in [0.0, 0.8] {
            let s = speed(&closing_only, v);
            assert!(
                (s - gap / t).abs() < 0.02,
                "closing only, ahead at {v}: {s}"
            );
        }
        let standing = speed(&model, 0.0);
        assert!((standing - gap / t).abs() < 0.02, "{standing}");
        let off = speed(&model, 0.8);
        let expected = (gap + 0.8 * model.opening_anticipation_s) / t;
        assert!(
            expected < 1.3,
            "the test wants the free speed out of the way"
        );
        assert!(
            (off - expected).abs() < 0.02,
            "walking off: {off} against {expected}"
        );
        let back = speed(&model, -0.8);
        let expected = (gap - 0.8 * model.anticipation_s).max(0.0) / t;
        assert!(
            (back - expected).abs() < 0.02,
            "coming back: {back} against {expected}"
        );
        assert_eq!(speed(&closing_only, -0.8), back);
    }

    #[test]
    fn head_on_agents_turn_apart() {
        let agents = [ped(0.0, 0.05, Vec2::X), ped(0.6, -0.05, -Vec2::X)];
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&SpeedModel::default(), &agents, &Walls::default(), &mut out);
        assert!(out[0].direction.y > 0.05, "{:?}", out[0]);
        assert!(out[1].direction.y < -0.05, "{:?}", out[1]);
    }

    #[test]
    fn a_walker_passes_one_coming_head_on_to_its_right_early_and_follows_one_going_its_way() {
        // Four metres apart on one line, closing at 2.6 m/s: beyond the model's cutoff (2 m),
        // so its repulsion and spacing see nobody yet.
        let walking = |x: f32, dir: Vec2| Pedestrian {
            velocity: dir * 1.3,
            facing: dir,
            ..ped(x, 0.0, dir)
        };
        let me = walking(0.0, Vec2::X);
        let wish = |model: &SpeedModel, other: Pedestrian| {
            let mut a = Avoidance::default();
            let mut out = Vec::new();
            a.wishes(model, &[me, other], &Walls::default(), &mut out);
            out[0]
        };
        let model = SpeedModel::default();
        // The right of a heading h is h.perp() (ground (x, y) = Bevy (X, Z), Y up): +y here.
        let w = wish(&model, walking(4.0, -Vec2::X));
        assert!(w.direction.y > 0.2 && w.direction.x > 0.5, "{w:?}");
        // At full speed but for the slowing to turn (the walk faces +x still).
        assert!(w.speed > 1.0, "{w:?}");
        // Someone standing there, facing it, counts too.
        let standing = Pedestrian {
            facing: -Vec2::X,
            ..ped(4.0, 0.0, -Vec2::X)
        };
        assert!(wish(&model, standing).direction.y > 0.2);
        // Without the look-ahead it walks on at them.
        let off = SpeedModel {
            oncoming_horizon_s: 0.0,
            ..model
        };
        assert!(wish(&off, walking(4.0, -Vec2::X)).direction.y.abs() < 1e-4);
        // One walking its way, or coming but well to the side, leaves its line as it is.
        for other in [
            walking(4.0, Vec2::X),
            Pedestrian {
                position: Vec2::new(4.0, 1.0),
                ..walking(4.0, -Vec2::X)
            },
        ] {
            let w = wish(&model, other);
            assert!((w.direction - Vec2::X).length() < 1e-5, "{other:?}: {w:?}");
        }
    }

    #[test]
    fn lateral_repulsion_sidesteps_a_walker_exactly_head_on_where_radial_cannot() {
        // Two walkers on one line towards each other: the radial push is straight back, so
        // neither turns; the anticipation model's sends each to its own right (opposite sides
        // of the line), and they pass.
        let mut agents = [ped(0.0, 0.0, Vec2::X), ped(1.2, 0.0, -Vec2::X)];
        agents[0].velocity = Vec2::X * 1.2;
        agents[1].velocity = -Vec2::X * 1.2;
        // The repulsions alone (no look-ahead for a way past, which also sends each right).
        let radial = SpeedModel {
            step_turn: 0.0,
            oncoming_horizon_s: 0.0,
            ..SpeedModel::default()
        };
        let lateral = SpeedModel {
            repulsion: Repulsion::LATERAL,
            ..radial
        };
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&radial, &agents, &Walls::default(), &mut out);
        assert!(out[0].direction.y.abs() < 1e-4, "{:?}", out[0]);
        a.wishes(&lateral, &agents, &Walls::default(), &mut out);
        // The right of +x is +y (ground (x, y) = Bevy (X, Z), Y up), of −x it is −y.
        assert!(out[0].direction.y > 0.3, "{:?}", out[0]);
        assert!(out[1].direction.y < -0.3, "{:?}", out[1]);
        // Offset a little, each goes away from where the other will be, not by a rule.
        agents[1].position.y = 0.05;
        a.wishes(&lateral, &agents, &Walls::default(), &mut out);
        assert!(out[0].direction.y < -0.3, "{:?}", out[0]);
        assert!(out[1].direction.y > 0.3, "{:?}", out[1]);
    }

    #[test]
    fn lateral_repulsion_ignores_those_behind_and_heeds_those_coming_more() {
        let lateral = SpeedModel {
            repulsion: Repulsion::LATERAL,
            step_turn: 0.0,
            ..SpeedModel::default()
        };
        let turn = |other: Pedestrian| {
            let mut me = ped(0.0, 0.0, Vec2::X);
            me.velocity = Vec2::X;
            let mut out = Vec::new();
            Avoidance::default().wishes(&lateral, &[me, other], &Walls::default(), &mut out);
            out[0].direction.y.atan2(out[0].direction.x).abs()
        };
        // Close behind (and facing the same way): no turn at all.
        let mut behind = ped(-0.5, 0.1, Vec2::X);
        behind.facing = Vec2::X;
        assert_eq!(turn(behind), 0.0);
        // Ahead, beside the line, at rest: once facing with it, once against it.
        let mut with = ped(1.6, 0.15, Vec2::X);
        with.facing = Vec2::X;
        let mut against = with;
        against.facing = -Vec2::X;
        against.desired = -Vec2::X;
        let (w, a) = (turn(with), turn(against));
        assert!(w > 0.05 && a > w * 1.2, "with {w}, against {a}");
    }

    #[test]
    fn a_wall_ahead_stops_it_and_a_wall_beside_pushes_it_off() {
        let walls = Walls::new(
            vec![
                Segment::new(Vec2::new(1.0, -5.0), Vec2::new(1.0, 5.0)),
                Segment::new(Vec2::new(-5.0, 0.25), Vec2::new(-1.0, 0.25)),
            ],
            2.0,
        );
        let agents = [ped(0.5, 0.0, Vec2::X), ped(-3.0, 0.0, Vec2::X)];
        let mut a = Avoidance::default();
        let mut out = Vec::new();
        a.wishes(&SpeedModel::default(), &agents, &walls, &mut out);
        assert!(out[0].speed < 0.35, "{:?}", out[0]);
        assert!(out[1].direction.y < -0.01, "{:?}", out[1]);
    }

    #[test]
    fn no_wish_points_into_a_near_wall() {
        // A corridor 2 m wide, crowded, everyone facing and wanting anywhere: whichever
        // direction wins (the model's or an alternative), nothing of it goes into a wall
        // within the guard distance.
        let model = SpeedModel::default();
        let walls = Walls::new(
            vec![
                Segment::new(Vec2::new(-10.0, 1.0), Vec2::new(10.0, 1.0)),
                Segment::new(Vec2::new(-10.0, -1.0), Vec2::new(10.0, -1.0)),
            ],
            model.cutoff,
        );
        let mut next = lcg(5);
        let (mut near, mut checked) = (0, 0);
        for _ in 0..80 {
            let agents: Vec<Pedestrian> = (0..40)
                .map(|_| {
                    let mut p = ped(
                        next() * 4.0 - 2.0,
                        next() * 1.9 - 0.95,
                        Vec2::from_angle(next() * std::f32::consts::TAU),
                    );
                    p.facing = Vec2::from_angle(next() * std::f32::consts::TAU);
                    p.velocity = p.facing * next();
                    p
                })
                .collect();
            let mut out = Vec::new();
            Avoidance::default().wishes(&model, &agents, &walls, &mut out);
            for (p, w) in agents.iter().zip(&out) {
                for wall_y in [1.0f32, -1.0] {
                    let gap = (wall_y - p.position.y).abs();
                    if gap < p.radius + model.wall_guard {
                        near += 1;
                        if w.speed <= 0.0 {
                            continue;
                        }
                        checked += 1;
                        let into = w.direction.y * wall_y.signum();
                        assert!(into <= 1e-4, "{p:?} wishes {w:?}: {into} into the wall");
                    }
                }
            }
        }
        assert!(
            near > 600 && checked > 100,
            "{near} near a wall, {checked} moving"
        );
    }

    #[test]
    fn a_wall_on_the_facing_line_holds_any_turning_agent_a_neighbour_only_a_walker() {
        // Facing +x with the wall (or a neighbour) 5 cm beyond its body, wanting +y: the walk
        // would go on along +x while it turns, so a wall there holds it at any speed, standing
        // included; a neighbour there holds a walker (0.5 m/s) but not a slow one (0.2 m/s),
        // unless that one wants to turn back (more than a right angle).
        let model = SpeedModel {
            step_turn: 0.0,
            ..SpeedModel::default()
        };
        let wall = Walls::new(
            vec![Segment::new(Vec2::new(0.22, -3.0), Vec2::new(0.22, 3.0))],
            model.cutoff,
        );
        let speed_towards = |wanted: Vec2, speed_now: f32, walls: &Walls, neighbour: bool| {
            let mut me = ped(0.0, 0.0, wanted);
            me.facing = Vec2::X;
            me.velocity = Vec2::X * speed_now;
            let mut agents = vec![me];
            if neighbour {
                let mut other = ped(0.39, 0.0, Vec2::ZERO);
                other.desired = Vec2::ZERO;
                agents.push(other);
            }
            let mut out = Vec::new();
            Avoidance::default().wishes(&model, &agents, walls, &mut out);
            out[0].speed
        };
        let speed = |speed_now: f32, walls: &Walls, neighbour: bool| {
            speed_towards(Vec2::Y, speed_now, walls, neighbour)
        };
        // Held: below any walking speed (standing, the 5 cm over the facing time gap and the
        // turn's floor leave 0.035 m/s; moving, the closing speed leaves nothing).
        for v in [0.0, 0.2, 0.5] {
            let held = speed(v, &wall, false);
            assert!(held < 0.05, "wall ahead, at {v} m/s: {held}");
        }
        assert!(speed(0.5, &Walls::default(), true) < 0.15);
        let slow = speed(0.2, &Walls::default(), true);
        assert!(slow > 0.3, "{slow}");
        // Wanting to go back (120° from its facing), slow or standing: held by the neighbour
        // it faces, where it would step into it at the turn's floor; not held with nobody
        // there.
        let back = Vec2::from_angle(120f32.to_radians());
        for v in [0.0, 0.2] {
            let held = speed_towards(back, v, &Walls::default(), true);
            assert!(held < 0.05, "turning back at {v} m/s: {held}");
            let free = speed_towards(back, v, &Walls::default(), false);
            assert!((free - 1.3 * model.turn_floor).abs() < 1e-4, "{free}");
        }
        // Nothing on the line: it turns away at the turn's floor of its free speed.
        let free = speed(0.2, &Walls::default(), false);
        assert!((free - 1.3 * model.turn_floor).abs() < 1e-4, "{free}");
    }

    #[test]
    fn a_way_besides_the_models_keeps_a_margin_to_one_it_would_graze() {
        // Walking +x at 0.5 m/s towards its goal (+x), one standing beside it at y = -0.45
        // turns the model's direction 69° to +y, and one standing ahead at (1.0, 0.36) is
        // 2 cm beyond the bodies' width from the goal's line. The goal's way makes more
        // progress and is taken: at the free speed with the body-width corridor, which the
        // one ahead just misses; with the margin at the gap to it, less the closing speed times
        // the anticipation time. Alone with the one ahead, the model's direction is the
        // goal's, and its corridor stays the bodies' width: the free speed.
        let model = SpeedModel {
            step_turn: 0.0,
            ..SpeedModel::default()
        };
        let no_margin = SpeedModel {
            alternative_margin: 0.0,
            ..model
        };
        let ahead = Vec2::new(1.0, 0.36);
        let wish = |model: &SpeedModel, beside: bool| {
            let mut me = ped(0.0, 0.0, Vec2::X);
            me.facing = Vec2::X;
            me.velocity = Vec2::X * 0.5;
            let mut agents = vec![me, ped(ahead.x, ahead.y, Vec2::ZERO)];
            if beside {
                agents.push(ped(0.0, -0.45, Vec2::ZERO));
            }
            let mut out = Vec::new();
            Avoidance::default().wishes(model, &agents, &Walls::default(), &mut out);
            out[0]
        };
        let grazing = wish(&no_margin, true);
        assert!(grazing.direction.dot(Vec2::X) > 0.999, "{grazing:?}");
        assert!((grazing.speed - 1.3).abs() < 1e-4, "{grazing:?}");
        let kept = wish(&model, true);
        assert!(kept.direction.dot(Vec2::X) > 0.999, "{kept:?}");
        let expected = ahead.length() - 2.0 * BODY_RADIUS_M - 0.5 * model.anticipation_s;
        assert!(
            (kept.speed - expected).abs() < 0.02,
            "{kept:?} against {expected}"
        );
        for m in [&model, &no_margin] {
            let alone = wish(m, false);
            assert!((alone.speed - 1.3).abs() < 1e-4, "{alone:?}");
        }
    }

    #[test]
    fn the_grid_sees_the_same_neighbours_as_brute_force() {
        // A thin crowd far apart (coarse grid) and a dense one: wishes equal a brute-force
        // evaluation with one cell for everyone.
        let model = SpeedModel::default();
        for spread in [3.0f32, 60.0] {
            let mut next = lcg(11);
            let agents: Vec<Pedestrian> = (0..300)
                .map(|_| {
                    let a = next() * std::f32::consts::TAU;
                    ped(next() * spread, next() * spread, Vec2::from_angle(a))
                })
                .collect();
            let mut grid = Avoidance::default();
            let mut out = Vec::new();
            grid.wishes(&model, &agents, &Walls::default(), &mut out);
            let mut one = Avoidance::default();
            one.index(&agents, 1.0e4);
            for (i, w) in out.iter().enumerate() {
                let b = one.wish(&model, &agents, &Walls::default(), i);
                assert!((w.speed - b.speed).abs() < 1e-5, "{i}: {w:?} {b:?}");
                assert!((w.direction - b.direction).length() < 1e-5, "{i}");
            }
        }
    }

    #[test]
    fn weidmann_falls_with_density() {
        assert!((weidmann_ratio(0.5) - 0.969).abs() < 0.005);
        assert!((weidmann_ratio(2.0) - 0.452).abs() < 0.01);
        assert_eq!(weidmann_ratio(6.0), 0.0);
    }
}
