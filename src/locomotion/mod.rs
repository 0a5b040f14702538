//! Keeping the stance foot planted: the pivot-foot rules shared by the offline correction (the
//! paper's §2.4) and the runtime world-space lock, and the generation of whole aged walks.
//!
//! The pivot is the foot that holds the body: the planted foot, and in double support the one that
//! planted first, until the other foot plants (the paper: "from one foot's plant until the other
//! foot plants"). The point that is pinned is the foot's support point: the heel while the heel
//! is down, the toe after heel-off. Each time the pivot or its support point changes, the new
//! point is anchored where it is; until the next change the body is moved so that point stays on
//! its anchor. The correction is horizontal only (the deformation already keeps the feet on the
//! ground) and continuous: it never jumps at a switch.

pub mod generate;

pub use generate::{FootLock, LockInput, WalkGenerator, generate_walk};

use crate::motion::contact::Support;
use crate::motion::roles::Side;

/// Which foot holds the body, and on what.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pivot {
    /// The foot.
    pub side: Side,
    /// Heel or toe.
    pub support: Support,
}

/// Picks the pivot foot frame by frame from each foot's support.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PivotSelector {
    current: Option<Pivot>,
    previous: [Option<Support>; 2],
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

    /// Advances by one frame with the support of each foot (`[left, right]`). Returns the pivot
    /// and whether it (or its support point) changed, in which case the caller re-anchors.
    pub fn update(&mut self, support: [Option<Support>; 2]) -> (Option<Pivot>, bool) {
        let idx = |s: Side| usize::from(s == Side::Right);
        let before = self.current;
        // A foot that has just planted takes over.
        let mut side = self.current.map(|p| p.side);
        for s in Side::BOTH {
            if support[idx(s)].is_some()
                && self.previous[idx(s)].is_none()
                && before.is_some_and(|p| p.side != s)
            {
                side = Some(s);
            }
        }
        // The pivot lifted, or there is none: take whichever foot is down.
        if side.is_none_or(|s| support[idx(s)].is_none()) {
            side = Side::BOTH.into_iter().find(|&s| support[idx(s)].is_some());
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
    fn switches_when_the_other_foot_plants_and_on_heel_off() {
        let (h, t) = (Some(Support::Heel), Some(Support::Toe));
        let mut p = PivotSelector::new();
        let steps = [
            ([h, None], Some((Side::Left, Support::Heel)), true),
            ([h, None], Some((Side::Left, Support::Heel)), false),
            ([t, None], Some((Side::Left, Support::Toe)), true),
            ([t, h], Some((Side::Right, Support::Heel)), true),
            ([None, h], Some((Side::Right, Support::Heel)), false),
            ([None, None], None, true),
            ([None, t], Some((Side::Right, Support::Toe)), true),
        ];
        for (i, (support, want, changed)) in steps.into_iter().enumerate() {
            let (got, ch) = p.update(support);
            assert_eq!(got.map(|p| (p.side, p.support)), want, "step {i}");
            assert_eq!(ch, changed, "step {i}");
        }
    }
}
