//! A way round people standing in the way (ours): the plaza's wanderers route round a standing
//! cluster instead of walking into it.
//!
//! The collision-free speed model is local: an agent walks along its wanted direction at the
//! speed the gap ahead allows, and someone standing in that direction stops it. With random
//! goals crossing every way on a crowded plaza, agents that stop for each other are stopped for
//! in turn, and a cluster grows at the centre for good (`docs/CROWD.md`, "Why the demo stayed
//! on the rule"). People do not walk into a standing crowd: they see it from afar and go round,
//! and those inside it leave by the nearest free side. This module gives the model's wanted
//! direction that knowledge, as a route on a coarse grid:
//!
//! - [`JamMap`] counts the agents standing or near it (under [`STANDING_SPEED`]) per square cell
//!   of [`CELL_M`]; a cell with [`JAMMED_COUNT`] or more is *jammed* (2 per square metre: a
//!   dense standing crowd, not two walkers passing).
//! - [`JamMap::blocks`]: does the straight way towards a point cross a jammed cell within
//!   [`LOOK_AHEAD_M`] (beyond the agent's own cell)?
//! - [`JamMap::way_round`]: the cheapest way on the grid (A*, eight neighbours, a cell costing
//!   its length times `1 + JAM_COST · standing`) towards the goal, or towards a point
//!   [`SEARCH_M`] along the way to it (past any jam there) when the goal is farther, of which
//!   the agent heads for the farthest point it sees along a clear line, within
//!   [`LOOK_AHEAD_M`]. From inside a cluster that is the
//!   nearest way out; outside it, the way round its edge.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::Vec2;

/// The grid's cell size (m).
pub const CELL_M: f32 = 1.0;
/// Agents walking slower than this (m/s) count as standing in the way.
pub const STANDING_SPEED: f32 = 0.2;
/// Standing agents in a cell that make it jammed.
pub const JAMMED_COUNT: u16 = 2;
/// How far ahead (m) an agent looks for a jam on its way, and the farthest point of a way round
/// it heads for.
pub const LOOK_AHEAD_M: f32 = 8.0;
/// The extra cost of crossing a cell per standing agent in it, in cell lengths.
pub const JAM_COST: f32 = 3.0;
/// A way is sought towards a point at most this far (m) along the way to the goal (moved on
/// past jammed cells), so the search stays local however far the goal.
pub const SEARCH_M: f32 = 2.0 * LOOK_AHEAD_M;
/// A search gives up (the agent walks straight on) after this many cells.
pub const MAX_EXPANDED: usize = 4000;

/// Standing agents counted on a grid over a rectangle of the ground, and the scratch of the
/// way-finding on it.
#[derive(Clone, Debug, Default)]
pub struct JamMap {
    origin: Vec2,
    /// Cells along each side (the map is square).
    width: usize,
    standing: Vec<u16>,
    cost: Vec<f32>,
    from: Vec<u32>,
    stamp: Vec<u32>,
    search: u32,
    open: BinaryHeap<(Reverse<u32>, u32)>,
    path: Vec<u32>,
}

impl JamMap {
    /// An empty map over the square `±half` (m) round the origin, with a cell's margin.
    pub fn reset(&mut self, half: f32) {
        let half = if half.is_finite() {
            half.clamp(1.0, 500.0)
        } else {
            1.0
        };
        let n = ((2.0 * half) / CELL_M).ceil() as usize + 2;
        self.origin = Vec2::splat(-half - CELL_M);
        self.width = n;
        self.standing.clear();
        self.standing.resize(n * n, 0);
    }

    /// The index of the cell `p` is in (row by row), if on the map.
    fn cell_of(&self, p: Vec2) -> Option<usize> {
        let c = (p - self.origin) / CELL_M;
        if !(c.x >= 0.0 && c.y >= 0.0) {
            return None;
        }
        let (x, y) = (c.x as usize, c.y as usize);
        (x < self.width && y < self.width).then_some(y * self.width + x)
    }

    fn centre(&self, k: usize) -> Vec2 {
        let (x, y) = (k % self.width, k / self.width);
        self.origin + (Vec2::new(x as f32, y as f32) + 0.5) * CELL_M
    }

    /// Counts an agent at `p` moving at `speed` (m/s), if it is standing.
    pub fn add(&mut self, p: Vec2, speed: f32) {
        if speed < STANDING_SPEED
            && let Some(k) = self.cell_of(p)
        {
            self.standing[k] = self.standing[k].saturating_add(1);
        }
    }

    /// Standing agents counted in the cell of `p` (0 outside the map).
    pub fn standing_at(&self, p: Vec2) -> u16 {
        self.cell_of(p).map_or(0, |k| self.standing[k])
    }

    /// Whether the straight way from `from` towards `to` crosses a jammed cell within
    /// [`LOOK_AHEAD_M`], not counting the cell `from` is in.
    pub fn blocks(&self, from: Vec2, to: Vec2) -> bool {
        let d = to - from;
        let len = d.length().min(LOOK_AHEAD_M);
        if len.is_nan() || len <= 0.0 {
            return false;
        }
        let dir = d / d.length();
        let own = self.cell_of(from);
        let steps = (len / (0.25 * CELL_M)).ceil() as usize;
        (1..=steps).any(|s| {
            let p = from + dir * (len * s as f32 / steps as f32);
            let c = self.cell_of(p);
            c != own && c.is_some_and(|k| self.standing[k] >= JAMMED_COUNT)
        })
    }

    /// The point to head for on the cheapest way from `from` to `to` round the jammed cells, or
    /// `None` when either is off the map. See the module's description.
    pub fn way_round(&mut self, from: Vec2, to: Vec2) -> Option<Vec2> {
        // The search stays local: towards a point at most `SEARCH_M` along the way to the goal
        // (moved on past jammed cells), not the goal across the plaza.
        let d = to - from;
        let mut target = to;
        if d.length() > SEARCH_M {
            let dir = d / d.length();
            let mut along = SEARCH_M;
            target = from + dir * along;
            while along < d.length() && self.standing_at(target) >= JAMMED_COUNT {
                along += CELL_M;
                target = from + dir * along.min(d.length());
            }
        }
        let (start, goal) = (self.cell_of(from)?, self.cell_of(target)?);
        let w = self.width;
        let n = self.standing.len();
        // Costs and links are valid where stamped with this search's number: no clearing of
        // the whole grid per search.
        if self.stamp.len() != n || self.search == u32::MAX {
            self.stamp.clear();
            self.stamp.resize(n, 0);
            self.cost.resize(n, f32::INFINITY);
            self.from.resize(n, u32::MAX);
            self.search = 0;
        }
        self.search += 1;
        let search = self.search;
        self.open.clear();
        let (gx, gy) = ((goal % w) as f32, (goal / w) as f32);
        // Octile distance in cells: no way is cheaper (every cell costs at least its length).
        let heuristic = |k: usize| {
            let (dx, dy) = (((k % w) as f32 - gx).abs(), ((k / w) as f32 - gy).abs());
            dx.max(dy) + (std::f32::consts::SQRT_2 - 1.0) * dx.min(dy)
        };
        // Costs are kept in millicells in the heap, so it orders integers (f32 is not Ord).
        let key = |c: f32| Reverse((c * 1000.0) as u32);
        self.stamp[start] = search;
        self.cost[start] = 0.0;
        self.from[start] = u32::MAX;
        self.open.push((key(heuristic(start)), start as u32));
        let mut expanded = 0;
        let mut reached = start == goal;
        while let Some((_, k)) = self.open.pop() {
            let k = k as usize;
            if k == goal {
                reached = true;
                break;
            }
            expanded += 1;
            if expanded > MAX_EXPANDED {
                break;
            }
            let (x, y) = ((k % w) as isize, (k / w) as isize);
            for (dx, dy) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= w {
                    continue;
                }
                let m = ny as usize * w + nx as usize;
                let length = if dx != 0 && dy != 0 {
                    std::f32::consts::SQRT_2
                } else {
                    1.0
                };
                let c = self.cost[k] + length * (1.0 + JAM_COST * self.standing[m] as f32);
                if self.stamp[m] != search || c < self.cost[m] {
                    self.stamp[m] = search;
                    self.cost[m] = c;
                    self.from[m] = k as u32;
                    self.open.push((key(c + heuristic(m)), m as u32));
                }
            }
        }
        if !reached {
            return None;
        }
        self.path.clear();
        let mut k = goal;
        while k != start {
            self.path.push(k as u32);
            k = self.from[k] as usize;
        }
        self.path.reverse();
        // The farthest cell along the way, within sight and reach, seen along a clear line; from
        // inside a jam (no clear line), the way's cell a little ahead.
        let mut aim = None;
        for &k in &self.path {
            let c = self.centre(k as usize);
            let d = c.distance(from);
            if d > LOOK_AHEAD_M {
                break;
            }
            if aim.is_none() && d >= 1.5 * CELL_M {
                aim = Some(c);
            }
            if !self.blocks(from, c) {
                aim = Some(c);
            }
        }
        Some(aim.unwrap_or(target))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A disc of `r` metres of standing agents, four per square metre, centred at `c`.
    fn cluster(map: &mut JamMap, c: Vec2, r: f32) {
        let mut y = -r;
        while y <= r {
            let mut x = -r;
            while x <= r {
                if x * x + y * y <= r * r {
                    map.add(c + Vec2::new(x, y), 0.0);
                }
                x += 0.5;
            }
            y += 0.5;
        }
    }

    #[test]
    fn walkers_do_not_jam_a_cell_and_standing_people_do() {
        let mut map = JamMap::default();
        map.reset(10.0);
        map.add(Vec2::new(0.2, 0.2), 1.2);
        map.add(Vec2::new(0.3, 0.3), 0.9);
        assert_eq!(map.standing_at(Vec2::new(0.25, 0.25)), 0);
        assert!(!map.blocks(Vec2::new(-3.0, 0.5), Vec2::new(3.0, 0.5)));
        map.add(Vec2::new(0.2, 0.2), 0.0);
        map.add(Vec2::new(0.3, 0.3), 0.1);
        assert_eq!(map.standing_at(Vec2::new(0.25, 0.25)), 2);
        assert!(map.blocks(Vec2::new(-3.0, 0.5), Vec2::new(3.0, 0.5)));
        // Beyond the look-ahead, or off the line, it does not block.
        assert!(!map.blocks(Vec2::new(-9.5, 0.5), Vec2::new(9.0, 0.5)));
        assert!(!map.blocks(Vec2::new(-3.0, 3.5), Vec2::new(3.0, 3.5)));
        // Nor does the agent's own cell: one standing in a jam still sees the way ahead.
        assert!(!map.blocks(Vec2::new(0.5, 0.5), Vec2::new(0.5, -5.0)));
    }

    #[test]
    fn the_way_round_a_cluster_passes_beside_it_not_through() {
        let mut map = JamMap::default();
        map.reset(25.0);
        cluster(&mut map, Vec2::ZERO, 4.0);
        let (from, to) = (Vec2::new(-10.0, 0.3), Vec2::new(10.0, 0.3));
        assert!(map.blocks(from, to) || map.blocks(from + Vec2::X * 4.0, to));
        let from = Vec2::new(-6.0, 0.3);
        assert!(map.blocks(from, to));
        let aim = map.way_round(from, to).unwrap();
        // Ahead, beside the cluster (over 4 m off its centre line), and seen along a clear line.
        assert!(aim.x > from.x, "{aim}");
        assert!(aim.y.abs() > 3.5, "{aim}");
        assert!(!map.blocks(from, aim), "{aim}");
        // Walking towards it the agent gets round: re-planned from each point reached, the
        // points go round the cluster and reach the far side without entering it.
        let mut p = from;
        for _ in 0..40 {
            if !map.blocks(p, to) {
                break;
            }
            let aim = map.way_round(p, to).unwrap();
            p += (aim - p).clamp_length_max(1.0);
            assert!(p.length() > 4.0, "entered the cluster at {p}");
        }
        assert!(!map.blocks(p, to), "still blocked at {p}");
        assert!(p.x > -6.0, "made no progress: {p}");
    }

    #[test]
    fn from_inside_a_cluster_the_way_leads_out_by_the_nearest_side() {
        let mut map = JamMap::default();
        map.reset(25.0);
        cluster(&mut map, Vec2::ZERO, 4.0);
        // Near the cluster's north edge, with the goal far south: out to the north first.
        let from = Vec2::new(0.2, 3.2);
        let aim = map.way_round(from, Vec2::new(0.2, -15.0)).unwrap();
        assert!(aim.y > from.y, "{aim}");
    }

    #[test]
    fn a_far_goal_is_sought_locally_and_searches_do_not_leak_into_each_other() {
        let mut map = JamMap::default();
        map.reset(60.0);
        cluster(&mut map, Vec2::ZERO, 4.0);
        // The goal 50 m beyond the cluster: the same way round as towards one just past it.
        let from = Vec2::new(-6.0, 0.3);
        let near = map.way_round(from, Vec2::new(10.0, 0.3)).unwrap();
        let far = map.way_round(from, Vec2::new(55.0, 0.3)).unwrap();
        assert!(far.y.abs() > 3.5 && far.x > from.x, "{far}");
        assert!(!map.blocks(from, far), "{far}");
        assert_eq!(near.y.signum(), far.y.signum(), "{near} {far}");
        // Searched again after others, the same answer.
        for _ in 0..3 {
            map.way_round(Vec2::new(6.0, -0.3), Vec2::new(-55.0, -0.3));
        }
        assert_eq!(map.way_round(from, Vec2::new(55.0, 0.3)), Some(far));
        // With no jam at all the way is straight on.
        let mut open = JamMap::default();
        open.reset(60.0);
        let aim = open.way_round(from, Vec2::new(55.0, 0.3)).unwrap();
        assert!((aim.y - 0.3).abs() < 1.0 && aim.x > from.x + 6.0, "{aim}");
    }

    #[test]
    fn off_the_map_there_is_no_way_and_bad_input_is_harmless() {
        let mut map = JamMap::default();
        map.reset(5.0);
        assert_eq!(map.way_round(Vec2::new(50.0, 0.0), Vec2::ZERO), None);
        map.add(Vec2::NAN, 0.0);
        assert!(!map.blocks(Vec2::NAN, Vec2::ZERO));
        assert!(!map.blocks(Vec2::ZERO, Vec2::ZERO));
        map.reset(f32::NAN);
        assert_eq!(map.standing_at(Vec2::ZERO), 0);
    }
}
