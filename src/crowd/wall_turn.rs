//! Turns beside walls. The walk turns about its planted foot ([`crate::ecs::Walker`]'s heading
//! changes only in single support), so a turn moves the body: the pelvis swings round the pivot
//! foot (8 cm over a turn of 50° on the spot, bottleneck seed 37), and a walker's travel
//! follows its facing through the turn. The avoidance model ([`super::avoidance`]) chooses
//! where to go and how fast, not how the walk turns to get there, and at a door post that was
//! how bodies got through walls: every wall crossing of the bottleneck's seeds 1–40 (eleven, on
//! nine seeds) was a centre carried a few millimetres over the wall's line beside a post by a
//! turn, on the spot or while slowing, towards the post.
//!
//! Two rules, applied to the heading the steering gives the walk ([`heading_off_walls`]):
//!
//! - **A turn does not sweep the facing across a wall.** Where the short way round passes
//!   through the direction into a wall within [`TURN_WALL_REACH_M`] of the body (farther by
//!   [`TURN_WALL_LOOKAHEAD_S`] of the walker's speed), the walk turns the long way, away from
//!   the wall, unless that way crosses a wall too.
//! - **Stepping on the spot, a body already reaching into a wall turns on the foot that swings
//!   it off the wall.** The pivot foot alternates; a turn that would move the pelvis further
//!   in waits for the other foot. (Applied to every wall within reach, it jammed the
//!   bottleneck: stragglers on 17 and 19 of 40 seeds, without and with the first rule, against 8.)
//!
//! Both judge the turn the walk will take: stepping on the spot, it keeps turning its way for
//! a heading nearly behind it (`ecs::systems::KEEP_TURNING_ABOVE_RAD`), though the other way's
//! arc has become the shorter.

use std::f32::consts::{PI, TAU};

use glam::Vec2;

use super::geometry::Walls;
use crate::ecs::systems::KEEP_TURNING_ABOVE_RAD;

/// How near a wall (m, from the body's edge) a turn heeds it, standing: about the pelvis's
/// swing over a half turn on one foot.
pub const TURN_WALL_REACH_M: f32 = 0.1;

/// Walking, a turn heeds walls farther by the speed times this (s): the walk goes on along its
/// facing while it turns and slows. 0.25; with 0 the bottleneck's bodies still crossed a post
/// on 6 of 80 seeds (walkers turning past a post they were 0.1–0.2 m from), with 0.5 its
/// crowd jammed more (stragglers on 15 of 40 seeds).
pub const TURN_WALL_LOOKAHEAD_S: f32 = 0.25;

/// At most this much of a long way round (radians) is asked of the walk at once, so it turns
/// on in that sense; the rest follows frame by frame as the turn goes on.
const LONG_WAY_STEP_RAD: f32 = PI / 2.0;

/// The heading (radians, Bevy's yaw: facing `(sin h, cos h)` on the ground) to give the walk of
/// an agent whose ground point is at `centre` (ground x, y = Bevy X, Z), with a body of
/// `radius`, walking at `speed` (m/s), facing `heading` and wanting to face `desired`. `pivot`
/// is the ground point of its planted pivot foot when it is stepping on the spot (`None`
/// walking, standing, or without a planted foot), `turning` the way that turn on the spot goes
/// (+1, −1; 0 none): the walk keeps it for a wanted heading nearly behind (over about 140°),
/// and so do the rules here. Returns `desired` unless a near wall says otherwise (see the
/// [module](self)): a heading on the long way round, or `heading` (no turn this frame).
#[allow(clippy::too_many_arguments)]
pub fn heading_off_walls(
    walls: &Walls,
    centre: Vec2,
    radius: f32,
    speed: f32,
    heading: f32,
    desired: f32,
    pivot: Option<Vec2>,
    turning: f32,
) -> f32 {
    let mut turn = wrap(desired - heading);
    if turn == 0.0 || !turn.is_finite() || !centre.is_finite() {
        return desired;
    }
    // The walk turns on its way for a heading nearly behind it, though the other is now the
    // shorter: the rules judge the turn it will take. Judged by the shorter way, a turn about
    // the pivot that swung the body into a wall was let through (the walk then turned the
    // other way) and one that swung it off was held; wanting to face straight away from a
    // wall, a walker stepped back and forth between the two, each step on the spot 2 cm
    // further into the wall, and through it (bottleneck seed 38, 2026-12-25).
    let kept = turning != 0.0 && turn.abs() > KEEP_TURNING_ABOVE_RAD && turn * turning < 0.0;
    if kept {
        turn += TAU * turning.signum();
    }
    let reach = radius + TURN_WALL_REACH_M + speed.max(0.0) * TURN_WALL_LOOKAHEAD_S;
    let mut into = [Vec2::ZERO; 4];
    let mut touching = [false; 4];
    let mut n = 0;
    for &k in walls.near(centre) {
        let to = walls.segment(k).closest_point(centre) - centre;
        let dist = to.length();
        if dist > 1e-6 && dist < reach && n < into.len() {
            into[n] = to / dist;
            touching[n] = dist < radius;
            n += 1;
        }
    }
    let into = &into[..n];
    if into.is_empty() {
        return desired;
    }
    // Whether turning by `t` from `heading` sweeps the facing across a direction into a wall.
    // (A turn may be longer than half round: a direction behind on the other side is reached
    // the long way.)
    let sweeps = |t: f32| {
        into.iter().any(|&d| {
            let mut at = wrap(d.x.atan2(d.y) - heading);
            if at * t < 0.0 {
                at += TAU * t.signum();
            }
            at * t > 0.0 && at.abs() < t.abs()
        })
    };
    if sweeps(turn) {
        let long = turn - TAU * turn.signum();
        if !sweeps(long) {
            turn = long.signum() * long.abs().min(LONG_WAY_STEP_RAD);
        }
    }
    if let Some(f) = pivot.filter(|f| f.is_finite()) {
        // Turning by dθ about the pivot moves the centre by dθ · (o.y, −o.x), o = centre − f.
        let o = centre - f;
        let swing = Vec2::new(o.y, -o.x) * turn.signum();
        if into
            .iter()
            .zip(&touching)
            .any(|(&d, &t)| t && swing.dot(d) > 0.0)
        {
            return heading;
        }
    }
    // A turn longer than half round (the way kept) is asked a part at a time, so the walk
    // takes it that way.
    if turn.abs() > PI {
        turn = turn.signum() * LONG_WAY_STEP_RAD;
    }
    wrap(heading + turn)
}

/// An angle wrapped into [−π, π).
fn wrap(a: f32) -> f32 {
    (a + PI).rem_euclid(TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::geometry::Segment;

    /// A wall along x = 0 from y = 0.5 up (a door post's end at (0, 0.5)).
    fn post() -> Walls {
        Walls::new(
            vec![Segment::new(Vec2::new(0.0, 0.5), Vec2::new(0.0, 4.0))],
            2.0,
        )
    }

    fn facing(h: f32) -> Vec2 {
        Vec2::new(h.sin(), h.cos())
    }

    #[test]
    fn away_from_walls_the_wish_stands() {
        let walls = post();
        for (h, d) in [(0.3, 2.9), (-1.0, 1.0), (3.0, -3.0)] {
            let got = heading_off_walls(&walls, Vec2::new(-2.0, 0.0), 0.17, 0.0, h, d, None, 0.0);
            assert_eq!(got, d);
        }
        // Near the wall, a turn that stays on the open side stands too.
        let got = heading_off_walls(
            &walls,
            Vec2::new(-0.2, 1.0),
            0.17,
            0.0,
            0.0,
            -0.5,
            None,
            0.0,
        );
        assert_eq!(got, -0.5);
    }

    #[test]
    fn a_turn_that_would_sweep_the_facing_across_a_wall_goes_the_long_way() {
        let walls = post();
        // Beside the wall (into it: +x), facing up the wall (0.2 rad towards it), wanting to
        // face down it (π): the short way passes +x (π/2), so it turns the other way, at most a
        // quarter turn asked at once.
        let centre = Vec2::new(-0.2, 1.0);
        let got = heading_off_walls(&walls, centre, 0.17, 0.0, 0.2, PI - 0.1, None, 0.0);
        assert!((got - (0.2 - LONG_WAY_STEP_RAD)).abs() < 1e-5, "{got}");
        // Followed, the facing never points into the wall.
        let mut h = 0.2;
        for _ in 0..100 {
            let d = heading_off_walls(&walls, centre, 0.17, 0.0, h, PI - 0.1, None, 0.0);
            h = wrap(h + wrap(d - h).clamp(-0.05, 0.05));
            assert!(facing(h).x < facing(0.2).x + 1e-4, "{h}");
        }
        assert!(wrap(h - (PI - 0.1)).abs() < 1e-4, "{h}");
    }

    #[test]
    fn between_walls_on_both_ways_round_it_turns_the_short_way() {
        // In a corridor 0.5 m wide, both ways round sweep a wall.
        let walls = Walls::new(
            vec![
                Segment::new(Vec2::new(0.25, -5.0), Vec2::new(0.25, 5.0)),
                Segment::new(Vec2::new(-0.25, -5.0), Vec2::new(-0.25, 5.0)),
            ],
            2.0,
        );
        let got = heading_off_walls(&walls, Vec2::ZERO, 0.17, 0.0, 0.2, PI - 0.1, None, 0.0);
        assert_eq!(got, PI - 0.1);
    }

    #[test]
    fn facing_a_wall_and_wanting_to_face_away_no_turn_swings_the_body_into_it() {
        // Bottleneck seed 38: facing the wall, touching it, wanting to face nearly straight
        // away, stepping on the spot with the walk turning one way (it keeps that way for a
        // heading nearly behind, the other way's arc now shorter). The rules judged the shorter
        // way, the walk turned the other: it stepped back and forth, 2 cm into the wall a step,
        // and through it. Whatever the facing, wish, way and pivot, the turn the walk takes
        // from the heading returned does not swing the body about its pivot into the wall.
        let walls = post();
        let centre = Vec2::new(-0.15, 2.0);
        let into_wall = Vec2::X;
        // The walk's own choice of way (`ecs::systems`): the way kept above the threshold.
        let walk_turn = |heading: f32, desired: f32, turning: f32| {
            let t = wrap(desired - heading);
            if t.abs() > KEEP_TURNING_ABOVE_RAD && t * turning < 0.0 {
                t + TAU * turning
            } else {
                t
            }
        };
        let mut checked = 0;
        for k in 0..21 {
            let h = PI / 2.0 - 0.2 + 0.02 * k as f32;
            for want in [-PI / 2.0 - 0.1, -PI / 2.0, -PI / 2.0 + 0.1] {
                for turning in [-1.0f32, 1.0] {
                    for side in [-1.0f32, 1.0] {
                        let pivot = centre + facing(h).perp() * 0.1 * side;
                        let got = heading_off_walls(
                            &walls,
                            centre,
                            0.17,
                            0.0,
                            h,
                            want,
                            Some(pivot),
                            turning,
                        );
                        let t = walk_turn(h, got, turning);
                        if t == 0.0 {
                            continue;
                        }
                        let o = centre - pivot;
                        let swing = Vec2::new(o.y, -o.x) * t.signum();
                        assert!(
                            swing.dot(into_wall) <= 0.0,
                            "facing {h:.2}, wanting {want:.2}, turning {turning}, pivot {side}: \
                             asked {got:.2}, the walk turns {t:.2} into the wall"
                        );
                        checked += 1;
                    }
                }
            }
        }
        // Some turns go ahead (on the foot that swings the body off).
        assert!(checked > 40, "{checked}");
    }

    #[test]
    fn on_the_spot_the_turn_waits_for_the_foot_that_swings_the_body_off_the_wall() {
        let walls = post();
        // Back to the wall (facing −x), its centre 0.15 m from it (the body reaches 20 mm
        // in), turning to face −y (the heading falls): the feet are beside each other along y.
        let centre = Vec2::new(-0.15, 1.0);
        let (h, want) = (-PI / 2.0, -PI + 0.2);
        let feet = |c: Vec2| (c + facing(h).perp() * 0.1, c - facing(h).perp() * 0.1);
        let (left, right) = feet(centre);
        // Which pivot swings the centre towards +x, measured by turning the body about it.
        let moved = |f: Vec2| {
            let t = -0.1f32;
            let o = centre - f;
            let (s, c) = t.sin_cos();
            // A turn by t of the yaw: (sin h, cos h) -> (sin(h+t), cos(h+t)).
            let o2 = Vec2::new(o.x * c + o.y * s, o.y * c - o.x * s);
            f + o2 - centre
        };
        let (toward, away) = if moved(left).x > 0.0 {
            (left, right)
        } else {
            (right, left)
        };
        assert!(moved(toward).x > 1e-3 && moved(away).x < -1e-3);
        let turned =
            |c: Vec2, f: Vec2| heading_off_walls(&walls, c, 0.17, 0.0, h, want, Some(f), 0.0);
        assert_eq!(turned(centre, toward), h);
        assert_eq!(turned(centre, away), want);
        // Clear of the wall (by 80 mm, still within reach of the first rule), or away from
        // it, either foot turns.
        for c in [Vec2::new(-0.25, 1.0), Vec2::new(-2.0, 0.0)] {
            let shift = c - centre;
            assert_eq!(turned(c, toward + shift), want);
            assert_eq!(turned(c, away + shift), want);
        }
    }
}
