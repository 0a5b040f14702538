//! Where an agent wants to go: a route of waypoints, a circuit round a centre, or a spot to
//! stand. Pure: a [`Destination`] turns the agent's position into the wanted direction the
//! avoidance model starts from.

use glam::Vec2;

use super::geometry::Segment;

/// Where an agent is going, in ground coordinates (x, y) = Bevy's (X, Z), metres.
#[derive(Clone, Debug, PartialEq)]
pub enum Destination {
    /// Through the waypoints in order; on reaching the last it stands.
    Route(Route),
    /// Round and round `centre`, counter-clockwise seen from above (+Y; in ground coordinates
    /// the tangent at `(x, y)` from the centre is `(y, −x)` normalised — clockwise in a plot
    /// whose y axis points up, since Bevy's Z points towards the viewer of a top view).
    Around {
        /// The centre of the circuit.
        centre: Vec2,
    },
    /// Nowhere: it stands.
    Stand,
}

impl Destination {
    /// The unit direction wanted at `p` (zero to stand), advancing a route past the waypoints
    /// it has reached.
    pub fn direction(&mut self, p: Vec2) -> Vec2 {
        match self {
            Destination::Route(route) => route.direction(p),
            Destination::Around { centre } => {
                let r = p - *centre;
                Vec2::new(r.y, -r.x).normalize_or_zero()
            }
            Destination::Stand => Vec2::ZERO,
        }
    }

    /// How far from `p` the agent means to stand (m): the distance to its route's final
    /// waypoint once that is the next and a point; `None` while it has further to go (or
    /// walks round a circuit, or stands already). See [`Route::stop_distance`].
    pub fn stop_distance(&self, p: Vec2) -> Option<f32> {
        match self {
            Destination::Route(r) => r.stop_distance(p),
            Destination::Around { .. } | Destination::Stand => None,
        }
    }

    /// Whether the agent has arrived (a finished route, or standing by wish).
    pub fn is_done(&self) -> bool {
        match self {
            Destination::Route(r) => r.is_done(),
            Destination::Around { .. } => false,
            Destination::Stand => true,
        }
    }
}

/// How far (m) behind a gate's line an agent must be pushed back before the gate counts as not
/// passed again (so one swaying on the line does not switch back and forth); and how near the
/// line, either side, an agent beside the gate's span counts as pushed back out beside it.
const UNPASS_M: f32 = 0.3;

/// Waypoints walked in order. A waypoint is a point or a **gate**: a segment across the way
/// (a door, a corridor's mouth, a corner's diagonal), any point of which will do. An agent heads
/// for the nearest point of a gate, as people make for the near side of an opening rather than
/// its centre, so a crowd keeps its spread through a corridor instead of every agent converging
/// on one point (which sets walkers against each other head-on in a counterflow).
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Each waypoint as a segment; a point is a segment of length zero.
    waypoints: Vec<Segment>,
    next: usize,
    /// A point counts as reached within this distance (m) of it or once the agent has passed
    /// the line through it across the leg that arrives at it; a gate once the agent has crossed
    /// its line within this distance of its span (the last waypoint, gate or point, within
    /// this distance of it, unless [`Route::arrive_within`] says otherwise).
    pub reach: f32,
    /// The last waypoint counts as reached within this distance (m) of it: by default
    /// `reach`; see [`Route::arriving_within`].
    pub arrive_within: f32,
}

impl Route {
    /// A route through the points `waypoints`, each reached within `reach` metres (at least 0.1).
    pub fn new(waypoints: Vec<Vec2>, reach: f32) -> Route {
        Route::through(waypoints.into_iter().map(Segment::point).collect(), reach)
    }

    /// A route through `waypoints`, points or gates (see [`Route`]), each reached within
    /// `reach` metres (at least 0.1). Waypoints with a non-finite end are left out.
    pub fn through(waypoints: Vec<Segment>, reach: f32) -> Route {
        Route {
            waypoints: waypoints
                .into_iter()
                .filter(|s| s.a.is_finite() && s.b.is_finite())
                .collect(),
            next: 0,
            reach: reach.max(0.1),
            arrive_within: reach.max(0.1),
        }
    }

    /// The route with its last waypoint reached within `within` metres (at least 0.05) instead
    /// of `reach`: a wide reach eases the way through gates and round corners, but where the
    /// goals of a crowd stand closer than twice it, two agents can both count as arrived at
    /// one place between their goals and stand pressed into each other there (the speed model
    /// walks an agent to the end of its route and stops it there, [`Route::stop_distance`]).
    pub fn arriving_within(mut self, within: f32) -> Route {
        self.arrive_within = within.max(0.05);
        self
    }

    /// The waypoints (a point is a segment of length zero).
    pub fn waypoints(&self) -> &[Segment] {
        &self.waypoints
    }

    /// The index of the waypoint being walked to (the length once done).
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// Whether every waypoint has been reached.
    pub fn is_done(&self) -> bool {
        self.next >= self.waypoints.len()
    }

    /// The distance from `p` to where the route ends (m), once its final waypoint is the next
    /// and a point: the agent will stand there, so the speed model slows it to a stop at it
    /// ([`super::Pedestrian::stop_at`]). `None` before that, once done, and for a final gate
    /// (walked through, as a corridor's end, at full speed).
    pub fn stop_distance(&self, p: Vec2) -> Option<f32> {
        (self.next + 1 == self.waypoints.len())
            .then(|| self.end_point())
            .flatten()
            .map(|end| p.distance(end))
    }

    /// Where the route ends, if its last waypoint is a point (where the agent will stand);
    /// `None` for a route ending in a gate (or with no waypoints).
    pub fn end_point(&self) -> Option<Vec2> {
        self.waypoints.last().filter(|w| w.a == w.b).map(|w| w.a)
    }

    /// The unit direction to the nearest point of the next waypoint from `p`, after advancing
    /// past reached ones; zero once done.
    pub fn direction(&mut self, p: Vec2) -> Vec2 {
        // Pushed back through a gate it had passed (by the crowd at a door or a corridor's
        // mouth): more than `UNPASS_M` behind its line, or within `UNPASS_M` of the line but
        // beside its span by more than `reach`. The gate is the next waypoint again, or the
        // agent would head for the one beyond through the wall beside the opening.
        while self.next >= 2 {
            let w = self.waypoints[self.next - 1];
            let behind = w.a != w.b
                && Route::crossing(self.waypoints[self.next - 2], w).is_some_and(|n| {
                    let back = -(p - w.a).dot(n);
                    let aside = (p - w.closest_point(p)).reject_from(n).length();
                    back > UNPASS_M || (back > -UNPASS_M && aside > self.reach)
                });
            if !behind {
                break;
            }
            self.next -= 1;
        }
        while let Some(&w) = self.waypoints.get(self.next) {
            let last = self.next + 1 == self.waypoints.len();
            let target = w.closest_point(p);
            // A point within reach; a gate on the way only by crossing it (turning for the
            // next waypoint short of a door's line would cut into the wall beside it).
            let gate = w.a != w.b;
            let within = if last { self.arrive_within } else { self.reach };
            let reached = (!gate || last) && p.distance(target) <= within;
            // Passed (an intermediate waypoint only; the last must be reached): beyond the
            // gate's line, or beyond the line through a point across the leg arriving at it.
            let passed = !last
                && self.next > 0
                && Route::crossing(self.waypoints[self.next - 1], w).is_some_and(|n| {
                    // Across a gate only within reach of its span: beside a door is not
                    // through it.
                    (p - w.a).dot(n) > 0.0
                        && (!gate || (p - target).reject_from(n).length() <= self.reach)
                });
            if reached || passed {
                self.next += 1;
            } else {
                return (target - p).normalize_or_zero();
            }
        }
        Vec2::ZERO
    }

    /// The way across waypoint `w` for a route arriving from `from` (a unit vector): a gate's
    /// normal turned along the leg, or the leg's direction at a point; `None` when degenerate.
    fn crossing(from: Segment, w: Segment) -> Option<Vec2> {
        let centre = |s: Segment| (s.a + s.b) * 0.5;
        let leg = (centre(w) - centre(from)).normalize_or_zero();
        if leg == Vec2::ZERO {
            return None;
        }
        let along = w.b - w.a;
        if along.length_squared() <= 1e-12 {
            return Some(leg);
        }
        let n = along.perp().normalize();
        let n = if n.dot(leg) < 0.0 { -n } else { n };
        (n.dot(leg) > 1e-3).then_some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_route_advances_and_ends() {
        let mut r = Route::new(vec![Vec2::new(5.0, 0.0), Vec2::new(5.0, 5.0)], 0.5);
        let d = r.direction(Vec2::ZERO);
        assert!((d - Vec2::X).length() < 1e-6);
        // Within reach of the first: heads for the second.
        let d = r.direction(Vec2::new(4.7, 0.1));
        assert_eq!(r.next_index(), 1);
        assert!(d.y > 0.9);
        assert!(!r.is_done());
        r.direction(Vec2::new(5.0, 4.8));
        assert!(r.is_done());
        assert_eq!(r.direction(Vec2::new(5.0, 4.8)), Vec2::ZERO);
    }

    #[test]
    fn the_distance_to_stand_is_known_on_the_last_leg_to_a_point_only() {
        let door = Segment::new(Vec2::new(5.0, -1.0), Vec2::new(5.0, 1.0));
        let goal = Segment::point(Vec2::new(10.0, 0.0));
        let mut r = Route::through(vec![Segment::point(Vec2::ZERO), door, goal], 0.5);
        assert_eq!(
            r.stop_distance(Vec2::ZERO),
            None,
            "the first waypoint is next"
        );
        r.direction(Vec2::new(0.1, 0.0));
        assert_eq!(
            r.stop_distance(Vec2::new(3.0, 0.0)),
            None,
            "the door is next"
        );
        r.direction(Vec2::new(5.1, 0.0));
        assert_eq!(r.stop_distance(Vec2::new(7.0, 0.0)), Some(3.0));
        let d = Destination::Route(r.clone());
        assert_eq!(d.stop_distance(Vec2::new(10.0, 4.0)), Some(4.0));
        r.direction(Vec2::new(9.8, 0.0));
        assert!(r.is_done());
        assert_eq!(r.stop_distance(Vec2::new(9.8, 0.0)), None, "arrived");
        // A route ending in a gate is walked through, not stopped at.
        let mut through = Route::through(vec![Segment::point(Vec2::ZERO), door], 0.5);
        through.direction(Vec2::new(0.1, 0.0));
        assert_eq!(through.stop_distance(Vec2::new(3.0, 0.0)), None);
        assert_eq!(
            Destination::Around { centre: Vec2::ZERO }.stop_distance(Vec2::X),
            None
        );
    }

    #[test]
    fn the_last_waypoint_may_be_reached_closer_than_the_rest() {
        let mut r =
            Route::new(vec![Vec2::new(5.0, 0.0), Vec2::new(10.0, 0.0)], 0.8).arriving_within(0.2);
        r.direction(Vec2::new(4.3, 0.0));
        assert_eq!(r.next_index(), 1, "the first within its reach of 0.8 m");
        r.direction(Vec2::new(9.5, 0.0));
        assert!(!r.is_done(), "0.5 m from the last is not there");
        r.direction(Vec2::new(9.85, 0.0));
        assert!(r.is_done());
    }

    #[test]
    fn passing_an_intermediate_waypoint_counts_but_not_the_last() {
        let mut r = Route::new(
            vec![Vec2::ZERO, Vec2::new(10.0, 0.0), Vec2::new(20.0, 0.0)],
            0.3,
        );
        r.direction(Vec2::new(0.0, 0.2));
        assert_eq!(r.next_index(), 1);
        // Passed x = 10 two metres to the side: on to the last.
        r.direction(Vec2::new(10.5, 2.0));
        assert_eq!(r.next_index(), 2);
        r.direction(Vec2::new(21.0, 2.0));
        assert_eq!(r.next_index(), 2, "the last waypoint must be reached");
    }

    #[test]
    fn a_gate_is_walked_to_its_nearest_point_and_passed_by_crossing_it() {
        // A door across x = 5 from y = -1 to 1, then a goal: from off to one side the agent
        // heads for the door's near end, not its centre; from in front of it, straight across.
        let door = Segment::new(Vec2::new(5.0, -1.0), Vec2::new(5.0, 1.0));
        let goal = Segment::point(Vec2::new(10.0, 0.0));
        let start = Segment::point(Vec2::new(0.0, 3.0));
        let mut r = Route::through(vec![start, door, goal], 0.2);
        let d = r.direction(Vec2::new(0.0, 3.0));
        let to_near_end = (Vec2::new(5.0, 1.0) - Vec2::new(0.0, 3.0)).normalize();
        assert!((d - to_near_end).length() < 1e-5, "{d}");
        let d = r.direction(Vec2::new(3.0, 0.6));
        assert!((d - Vec2::X).length() < 1e-5, "{d}");
        assert_eq!(r.next_index(), 1);
        // Crossing the door's line anywhere (here 0.9 m from its centre) passes it.
        r.direction(Vec2::new(5.05, 0.9));
        assert_eq!(r.next_index(), 2);
        // Beyond the door's line but a metre past its end is not through it.
        let mut beside = Route::through(vec![start, door, goal], 0.2);
        beside.direction(Vec2::new(0.0, 3.0));
        let d = beside.direction(Vec2::new(5.3, 2.0));
        assert_eq!(beside.next_index(), 1);
        assert!(d.y < -0.9, "{d}");
        // A route with the door the other way round walks the same.
        let flipped = Segment::new(door.b, door.a);
        let mut r = Route::through(vec![start, flipped, goal], 0.2);
        r.direction(Vec2::new(0.0, 3.0));
        r.direction(Vec2::new(4.9, -0.9));
        assert_eq!(r.next_index(), 1);
        r.direction(Vec2::new(5.1, -0.9));
        assert_eq!(r.next_index(), 2);
    }

    #[test]
    fn an_agent_pushed_back_through_a_gate_it_passed_heads_for_the_gate_again() {
        // A corridor's mouth across x = 0 (|y| <= 0.7), then the corridor's far end.
        let start = Segment::point(Vec2::new(-3.0, 0.0));
        let mouth = Segment::new(Vec2::new(0.0, -0.7), Vec2::new(0.0, 0.7));
        let end = Segment::point(Vec2::new(10.0, 0.0));
        let passed = || {
            let mut r = Route::through(vec![start, mouth, end], 0.3);
            r.direction(Vec2::new(-3.0, 0.0));
            r.direction(Vec2::new(0.1, 0.5));
            assert_eq!(r.next_index(), 2);
            r
        };
        // Pushed back out beside the mouth (where the way to the far end runs into the wall
        // beside it): the mouth again.
        let mut r = passed();
        let d = r.direction(Vec2::new(-0.1, 1.3));
        assert_eq!(r.next_index(), 1);
        assert!(d.y < -0.9, "{d}");
        // Pushed straight back out, further than UNPASS_M: the mouth again.
        let mut r = passed();
        let d = r.direction(Vec2::new(-0.4, 0.2));
        assert_eq!(r.next_index(), 1);
        assert!(d.x > 0.9, "{d}");
        // Swaying on the line in front of the mouth: still through it.
        let mut r = passed();
        let d = r.direction(Vec2::new(-0.1, 0.5));
        assert_eq!(r.next_index(), 2);
        assert!(d.x > 0.99, "{d}");
    }

    #[test]
    fn around_is_counter_clockwise_about_up() {
        let mut d = Destination::Around { centre: Vec2::ZERO };
        // At +X, counter-clockwise about +Y moves towards −Z (a rotation about +Y by a small
        // positive angle takes X to −Z).
        let t = d.direction(Vec2::new(12.0, 0.0));
        assert!((t - Vec2::new(0.0, -1.0)).length() < 1e-6);
        let q = glam::Quat::from_rotation_y(0.01) * glam::Vec3::X;
        assert!(q.z < 0.0);
    }
}
