//! The crowd's first steering rule: head for the goal, pushed aside by neighbours within
//! [`SEPARATION_RADIUS_M`] and by those passed within 0.9 m over the next 1.5 s, and a cadence cut
//! by up to half when someone is close ahead. It has no walls, no speed model and no published
//! basis. The scenarios steer by [`super::avoidance`]; the plaza (the demo, the soak) still
//! defaults to this rule ([`super::Steering::Separation`]): the speed model now keeps as wide a
//! berth there, but its walkers, who stop for each other, jam for good once the plaza is
//! crowded (`docs/CROWD.md`, "Steering modes"). The avoidance benchmark compares with it
//! (`benches/crowd.rs`). The app steers its agents in parallel ([`SeparationRule::steer_agent`]).

use std::collections::HashMap;

use glam::Vec2;

/// Neighbours closer than this push an agent aside (m).
pub const SEPARATION_RADIUS_M: f32 = 1.5;

/// Walking speed assumed for the look-ahead (m/s).
const WALK_SPEED: f32 = 1.2;

/// The grid's cell width (m): neighbours within two cells count.
const CELL: f32 = SEPARATION_RADIUS_M;

/// Agents farther apart than this ignore each other (m).
const REACH: f32 = 2.0 * SEPARATION_RADIUS_M;

/// The rule's grid of agents, reused from frame to frame: cells [`SEPARATION_RADIUS_M`] wide on
/// the ground's own grid (cell `(i, j)` holds the points with `floor(x / 1.5) = i`,
/// `floor(y / 1.5) = j`), each cell's agents in index order.
#[derive(Clone, Debug, Default)]
pub struct SeparationRule {
    grid: HashMap<(i32, i32), Vec<usize>>,
}

/// What a neighbour at `q` facing `their` does to an agent at `p` facing `facing`: its push
/// apart (within [`SEPARATION_RADIUS_M`]), its push aside (from where the two would pass
/// within 0.9 m over the next 1.5 s) and how crowded it makes the way ahead (0 to 1). Nothing
/// beyond [`REACH`] or closer than 0.1 mm.
fn pair(p: Vec2, facing: Vec2, q: Vec2, their: Vec2) -> (Vec2, Vec2, f32) {
    let d = p - q;
    let dist = d.length();
    let (mut apart, mut aside, mut crowded) = (Vec2::ZERO, Vec2::ZERO, 0.0);
    if !(1e-4..=REACH).contains(&dist) {
        return (apart, aside, crowded);
    }
    if dist < SEPARATION_RADIUS_M {
        let w = (SEPARATION_RADIUS_M - dist) / SEPARATION_RADIUS_M;
        apart = d / dist * w * w * 4.0;
        if (-d).dot(facing) > 0.5 * dist {
            crowded = w;
        }
    }
    let rel_v = (facing - their) * WALK_SPEED;
    let vv = rel_v.length_squared();
    if vv > 1e-6 {
        let t = (-d.dot(rel_v) / vv).clamp(0.0, 1.5);
        let miss = d + rel_v * t;
        let m = miss.length();
        if m < 0.9 {
            let side = if m > 1e-3 {
                miss / m
            } else {
                Vec2::new(-facing.y, facing.x)
            };
            aside = side * (0.9 - m) / 0.9 * (1.5 - t) / 1.5 * 2.0;
        }
    }
    (apart, aside, crowded)
}

/// The ground cell of `p` (saturating far outside `i32`).
fn cell(p: Vec2) -> (i32, i32) {
    ((p.x / CELL).floor() as i32, (p.y / CELL).floor() as i32)
}

impl SeparationRule {
    /// For agents at `positions` facing `facings` (unit) towards `goals`, the wanted direction
    /// and tempo factor of each, into `out` (cleared first). [`SeparationRule::index`] then
    /// [`SeparationRule::steer_agent`] for each agent, in order.
    pub fn steer(
        &mut self,
        positions: &[Vec2],
        facings: &[Vec2],
        goals: &[Vec2],
        out: &mut Vec<(Vec2, f32)>,
    ) {
        self.index(positions);
        out.clear();
        out.extend((0..positions.len()).map(|i| self.steer_agent(positions, facings, goals[i], i)));
    }

    /// Indexes the agents at `positions` for [`SeparationRule::steer_agent`] (positions that
    /// are not finite are left out).
    pub fn index(&mut self, positions: &[Vec2]) {
        for list in self.grid.values_mut() {
            list.clear();
        }
        for (i, p) in positions.iter().enumerate().filter(|(_, p)| p.is_finite()) {
            self.grid.entry(cell(*p)).or_default().push(i);
        }
    }

    /// Agent `i`'s wanted direction and tempo factor, heading for `goal`, from the grid built
    /// by [`SeparationRule::index`] over the same `positions`. Reads only, so agents can be
    /// steered in parallel; the result does not depend on the order they are steered in.
    pub fn steer_agent(
        &self,
        positions: &[Vec2],
        facings: &[Vec2],
        goal: Vec2,
        i: usize,
    ) -> (Vec2, f32) {
        let (p, facing) = (positions[i], facings[i]);
        let to_goal = (goal - p).normalize_or(Vec2::Y);
        if !p.is_finite() {
            return (to_goal, 1.0);
        }
        let mut push = Vec2::ZERO;
        let mut crowded = 0.0f32;
        let (cx, cz) = cell(p);
        for dx in -2..=2 {
            for dz in -2..=2 {
                let c = (cx.saturating_add(dx), cz.saturating_add(dz));
                for &j in self.grid.get(&c).into_iter().flatten() {
                    if j != i {
                        // Added one by one, as the rule always did (the sums' rounding).
                        let (apart, aside, w) = pair(p, facing, positions[j], facings[j]);
                        push += apart;
                        push += aside;
                        crowded = crowded.max(w);
                    }
                }
            }
        }
        ((to_goal + push).normalize_or(to_goal), 1.0 - 0.5 * crowded)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every neighbour within reach, by brute force over all agents (another summing order).
    fn brute(positions: &[Vec2], facings: &[Vec2], goal: Vec2, i: usize) -> (Vec2, f32) {
        let p = positions[i];
        let to_goal = (goal - p).normalize_or(Vec2::Y);
        let (mut push, mut crowded) = (Vec2::ZERO, 0.0f32);
        for j in (0..positions.len()).filter(|&j| j != i && positions[j].is_finite()) {
            let (apart, aside, w) = pair(p, facings[i], positions[j], facings[j]);
            push += apart + aside;
            crowded = crowded.max(w);
        }
        ((to_goal + push).normalize_or(to_goal), 1.0 - 0.5 * crowded)
    }

    #[test]
    fn the_grid_finds_every_neighbour_within_reach() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        // 400 agents on 12 x 12 m, some on cell borders, one not finite.
        let mut positions: Vec<Vec2> = (0..400)
            .map(|_| Vec2::new(next() * 12.0 - 6.0, next() * 12.0 - 6.0))
            .collect();
        positions[10] = Vec2::new(1.5, -3.0);
        positions[11] = Vec2::new(1.5, -1.5);
        positions[12] = Vec2::new(f32::NAN, 0.0);
        let facings: Vec<Vec2> = (0..400)
            .map(|_| Vec2::from_angle(next() * std::f32::consts::TAU))
            .collect();
        let goals: Vec<Vec2> = positions.iter().map(|p| *p + Vec2::new(3.0, 1.0)).collect();
        let mut rule = SeparationRule::default();
        let mut out = Vec::new();
        // Twice: the grid reused from the frame before holds nothing stale.
        rule.steer(&positions[..200], &facings, &goals, &mut out);
        rule.steer(&positions, &facings, &goals, &mut out);
        let mut pushed = 0;
        for (i, &(dir, tempo)) in out.iter().enumerate() {
            let (want_dir, want_tempo) = brute(&positions, &facings, goals[i], i);
            assert!(
                dir.distance(want_dir) < 1e-5 && (tempo - want_tempo).abs() < 1e-6,
                "agent {i}: {dir} {tempo} against {want_dir} {want_tempo}"
            );
            pushed += usize::from(dir.distance((goals[i] - positions[i]).normalize()) > 1e-3);
        }
        assert!(
            pushed > 300,
            "most agents have neighbours: {pushed} of 400 pushed"
        );
        assert_eq!(out[12].0, Vec2::Y, "a position that is not finite heads +y");
    }

    #[test]
    fn a_close_neighbour_pushes_aside_and_slows_the_tempo() {
        let mut rule = SeparationRule::default();
        let mut out = Vec::new();
        rule.steer(
            &[Vec2::ZERO, Vec2::new(0.1, 0.6)],
            &[Vec2::Y, -Vec2::Y],
            &[Vec2::new(0.0, 10.0), Vec2::new(0.0, -10.0)],
            &mut out,
        );
        assert!(out[0].0.x < 0.0, "{out:?}");
        assert!(out[0].1 < 1.0, "{out:?}");
    }
}
