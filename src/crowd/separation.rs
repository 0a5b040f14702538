//! The crowd's former steering rule, kept as the baseline the avoidance benchmark compares
//! with (`benches/crowd.rs`): head for the goal, pushed aside by neighbours within
//! [`SEPARATION_RADIUS_M`] and by those passed within 0.9 m over the next 1.5 s, and a cadence cut
//! by up to half when someone is close ahead. It has no walls, no speed model and no published
//! basis; [`super::avoidance`] replaced it.

use std::collections::HashMap;

use glam::Vec2;

/// Neighbours closer than this push an agent aside (m).
pub const SEPARATION_RADIUS_M: f32 = 1.5;

/// Walking speed assumed for the look-ahead (m/s).
const WALK_SPEED: f32 = 1.2;

/// Reused buffers of [`SeparationRule::steer`].
#[derive(Clone, Debug, Default)]
pub struct SeparationRule {
    grid: HashMap<(i32, i32), Vec<usize>>,
}

impl SeparationRule {
    /// For agents at `positions` facing `facings` (unit) towards `goals`, the wanted direction
    /// and tempo factor of each, into `out` (cleared first).
    pub fn steer(
        &mut self,
        positions: &[Vec2],
        facings: &[Vec2],
        goals: &[Vec2],
        out: &mut Vec<(Vec2, f32)>,
    ) {
        const CELL: f32 = SEPARATION_RADIUS_M;
        for list in self.grid.values_mut() {
            list.clear();
        }
        let cell = |p: Vec2| ((p.x / CELL).floor() as i32, (p.y / CELL).floor() as i32);
        for (i, p) in positions.iter().enumerate() {
            self.grid.entry(cell(*p)).or_default().push(i);
        }
        out.clear();
        for (i, (&p, &facing)) in positions.iter().zip(facings).enumerate() {
            let to_goal = (goals[i] - p).normalize_or(Vec2::Y);
            let mut push = Vec2::ZERO;
            let mut crowded = 0.0f32;
            let (cx, cz) = cell(p);
            for dx in -2..=2 {
                for dz in -2..=2 {
                    let Some(list) = self.grid.get(&(cx + dx, cz + dz)) else {
                        continue;
                    };
                    for &j in list {
                        if j == i {
                            continue;
                        }
                        let (q, their) = (positions[j], facings[j]);
                        let d = p - q;
                        let dist = d.length();
                        if !(1e-4..=2.0 * SEPARATION_RADIUS_M).contains(&dist) {
                            continue;
                        }
                        if dist < SEPARATION_RADIUS_M {
                            let w = (SEPARATION_RADIUS_M - dist) / SEPARATION_RADIUS_M;
                            push += d / dist * w * w * 4.0;
                            if (-d).dot(facing) > 0.5 * dist {
                                crowded = crowded.max(w);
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
                                push += side * (0.9 - m) / 0.9 * (1.5 - t) / 1.5 * 2.0;
                            }
                        }
                    }
                }
            }
            out.push(((to_goal + push).normalize_or(to_goal), 1.0 - 0.5 * crowded));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
