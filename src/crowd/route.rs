//! Where an agent wants to go: a route of waypoints, a circuit round a centre, or a spot to
//! stand. Pure: a [`Destination`] turns the agent's position into the wanted direction the
//! avoidance model starts from.

use glam::Vec2;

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

    /// Whether the agent has arrived (a finished route, or standing by wish).
    pub fn is_done(&self) -> bool {
        match self {
            Destination::Route(r) => r.is_done(),
            Destination::Around { .. } => false,
            Destination::Stand => true,
        }
    }
}

/// Waypoints walked in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    waypoints: Vec<Vec2>,
    next: usize,
    /// A waypoint counts as reached within this distance (m), or once the agent has passed the
    /// line through it across the route's direction there.
    pub reach: f32,
}

impl Route {
    /// A route through `waypoints`, each reached within `reach` metres (at least 0.1).
    pub fn new(waypoints: Vec<Vec2>, reach: f32) -> Route {
        Route {
            waypoints: waypoints.into_iter().filter(|p| p.is_finite()).collect(),
            next: 0,
            reach: reach.max(0.1),
        }
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[Vec2] {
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

    /// The unit direction to the next waypoint from `p`, after advancing past reached ones;
    /// zero once done.
    pub fn direction(&mut self, p: Vec2) -> Vec2 {
        while let Some(&w) = self.waypoints.get(self.next) {
            let last = self.next + 1 == self.waypoints.len();
            let reached = p.distance(w) <= self.reach;
            // Passed: beyond the line through w across the leg that arrives at it (an
            // intermediate waypoint only; the last must be reached).
            let from = if self.next == 0 {
                None
            } else {
                Some(self.waypoints[self.next - 1])
            };
            let passed = !last
                && from.is_some_and(|a| {
                    let leg = (w - a).normalize_or_zero();
                    leg != Vec2::ZERO && (p - w).dot(leg) > 0.0
                });
            if reached || passed {
                self.next += 1;
            } else {
                return (w - p).normalize_or_zero();
            }
        }
        Vec2::ZERO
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
