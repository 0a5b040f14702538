//! Keeping the stance foot planted: the pivot-foot rules shared by the offline correction (the
//! paper's §2.4) and the runtime world-space lock, and the generation of whole aged walks.
//!
//! The pivot is the foot that holds the body: the planted foot, and in double support the one that
//! is stiller in the source capture. (The paper switches when the other foot plants; but a
//! captured heel still moves forward some 3 cm in the 70 ms after touch-down, and a toe slips
//! before lift-off, so a body that follows either stutters at every step. Here the newly planted
//! foot is held on its touch-down spot by IK and takes the body over once it is the stiller of the
//! two — by [`SWITCH_RATIO`] — or the old pivot lifts, its IK hold fading out while the body takes
//! up the difference.) The point that is pinned is the foot's support
//! point: the heel while the heel is down, the toe after heel-off. Each time the pivot or its
//! support point changes, the new point is anchored where it is; until the next change the body
//! is moved so that point stays on its anchor. The correction is horizontal (the height follows
//! the base pose) and continuous: it never jumps at a switch.

pub mod generate;

pub use generate::{FootLock, LegSolves, LockInput, LockedWalk, WalkGenerator, generate_walk};

use crate::motion::contact::Support;
use crate::motion::roles::Side;

pub(crate) use crate::motion::cycle::wrap_angle;

/// A smoothstep of `t` clamped to 0–1: 0 and 1 at the ends, with zero slope there.
pub(crate) fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// In double support the other foot takes the body over when its support point moves slower
/// than this fraction of the pivot's (in the source capture).
pub const SWITCH_RATIO: f32 = 0.7;

/// A foot takes the body over only after it has been down this long (s): in the first frames
/// after touch-down its heel is still landing (its speed in the capture changes by a lot each
/// frame), and a body that switched onto it then would change speed abruptly.
pub const MIN_HOLD_BEFORE_SWITCH_S: f32 = 0.07;

/// Which foot holds the body, and on what.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pivot {
    /// The foot.
    pub side: Side,
    /// Heel or toe.
    pub support: Support,
}

/// Picks the pivot foot frame by frame from each foot's support.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PivotSelector {
    current: Option<Pivot>,
    previous: [Option<Support>; 2],
    switched: bool,
    /// How long each foot has been down (s).
    down_for: [f32; 2],
}

impl PivotSelector {
    /// A selector with no pivot yet.
    pub fn new() -> PivotSelector {
        PivotSelector::default()
    }

    /// The pivot now.
    pub fn current(&self) -> Option<Pivot> {
        self.current
    }

    /// Advances by one frame of `dt` seconds with the support of each foot (`[left, right]`)
    /// and how fast each foot's support point moves in the source capture (m/s). Returns the
    /// pivot and whether it (or its support point) changed, in which case the caller re-anchors.
    pub fn update(
        &mut self,
        support: [Option<Support>; 2],
        speed: [f32; 2],
        dt: f32,
    ) -> (Option<Pivot>, bool) {
        for (down, s) in self.down_for.iter_mut().zip(support) {
            *down = if s.is_some() {
                *down + dt.max(0.0)
            } else {
                0.0
            };
        }
        let idx = |s: Side| usize::from(s == Side::Right);
        let before = self.current;
        let mut side = self.current.map(|p| p.side);
        // The pivot lifted, or there is none: whichever foot is down takes over.
        if side.is_none_or(|s| support[idx(s)].is_none()) {
            side = Side::BOTH.into_iter().find(|&s| support[idx(s)].is_some());
        }
        // Both down: the other foot takes over once it is clearly the stiller (once per double
        // support, so the body never hands back and forth).
        let both = support[0].is_some() && support[1].is_some();
        if !both {
            self.switched = false;
        }
        if let Some(s) = side {
            let o = s.other();
            if both
                && !self.switched
                && self.down_for[idx(o)] >= MIN_HOLD_BEFORE_SWITCH_S
                && speed[idx(o)] < SWITCH_RATIO * speed[idx(s)]
            {
                side = Some(o);
                self.switched = true;
            }
        }
        self.current = side.and_then(|s| support[idx(s)].map(|support| Pivot { side: s, support }));
        self.previous = support;
        (self.current, self.current != before)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_is_the_remainder_formula_bit_for_bit() {
        use std::f32::consts::{PI, TAU};
        let formula = |a: f32| (a + PI).rem_euclid(TAU) - PI;
        let mut edges = vec![-PI, PI, -TAU - PI, TAU - PI, 3.0 * PI, -3.0 * PI, 0.0, -0.0];
        edges.extend([1e-8, -1e-8, 100.0, -1e5, 7.0 * PI, f32::MAX, f32::MIN]);
        for e in edges.clone() {
            edges.extend([e.next_up(), e.next_down()]);
        }
        edges.extend((0..200_000).map(|i| -5.0 * TAU + i as f32 * (10.0 * TAU / 200_000.0)));
        for a in edges {
            let (fast, slow) = (wrap_angle(a), formula(a));
            assert_eq!(
                fast.to_bits(),
                slow.to_bits(),
                "{a:e}: {fast:e} vs {slow:e}"
            );
        }
        assert!(wrap_angle(f32::NAN).is_nan() && wrap_angle(f32::INFINITY).is_nan());
    }

    #[test]
    fn switches_to_the_stiller_foot_when_the_pivot_lifts_and_on_heel_off() {
        let (h, t) = (Some(Support::Heel), Some(Support::Toe));
        let mut p = PivotSelector::new();
        let steps = [
            (
                [h, None],
                [0.1, 3.0],
                Some((Side::Left, Support::Heel)),
                true,
            ),
            (
                [h, None],
                [0.1, 3.0],
                Some((Side::Left, Support::Heel)),
                false,
            ),
            (
                [t, None],
                [0.1, 3.0],
                Some((Side::Left, Support::Toe)),
                true,
            ),
            // the right heel lands still skidding: the left toe keeps the body
            ([t, h], [0.1, 0.5], Some((Side::Left, Support::Toe)), false),
            ([t, h], [0.1, 0.08], Some((Side::Left, Support::Toe)), false),
            // the left toe starts to slip: the settled right heel takes over, and keeps it
            (
                [t, h],
                [0.3, 0.08],
                Some((Side::Right, Support::Heel)),
                true,
            ),
            (
                [t, h],
                [0.01, 0.08],
                Some((Side::Right, Support::Heel)),
                false,
            ),
            (
                [None, h],
                [2.0, 0.05],
                Some((Side::Right, Support::Heel)),
                false,
            ),
            ([None, None], [2.0, 2.0], None, true),
            (
                [None, t],
                [2.0, 0.1],
                Some((Side::Right, Support::Toe)),
                true,
            ),
        ];
        for (i, (support, speed, want, changed)) in steps.into_iter().enumerate() {
            let (got, ch) = p.update(support, speed, 0.1);
            assert_eq!(got.map(|p| (p.side, p.support)), want, "step {i}");
            assert_eq!(ch, changed, "step {i}");
        }
    }
}
