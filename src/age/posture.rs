//! The four posture types as bends of the body, and how a bend is spread over a spine chain.
//!
//! The paper names the types (Nakata 1987) and says the spine joints from the waist to the neck
//! bend by the type, scaled by the curvature rate, but gives no angles. These are ours, and they
//! are design choices resting on the norms in `LITERATURE.md`:
//!
//! | type | lumbar | thoracic | pelvis tilt (back) | knee (2 × tilt) | arms |
//! |---|---|---|---|---|---|
//! | extended | +3° | +5° | 1.6° | 3.2° | hang |
//! | S-shaped | −8° (more lordosis) | +40° | 6.4° | 12.8° | hang |
//! | flexed | +15° | +30° | 9° | 18° | hang |
//! | hand-on-knee | +35° (lordosis lost) | +40° | 15° | 30° | forward 35°, swing halved |
//!
//! (degrees at curvature 1; positive is flexion, forward.) Why these numbers: thoracic kyphosis
//! grows from 41 ± 9° in the 20s to 60 ± 10° over 70, and hyperkyphosis is a Cobb angle of 50° or
//! more, so +20° of thoracic flexion is an ordinary old back and +30–40° a severe one (curvature 1
//! is meant as the severe end); lumbar lordosis falls by about 6° with age (26.7° → 20.9°), so the
//! flexed type flexes the lumbar spine mildly while the S-shaped type extends it (its defining
//! large lordosis, Oi et al. 2004) and the hand-on-knee type loses the lordosis altogether. The
//! pelvis tilts back by 0.2 × the total spine flexion (the paper: the tilt follows the waist's
//! bend; Takai 2017: the flexed type compensates with posterior tilt and knee flexion), and each
//! knee flexes by twice that tilt (Fujita 1995, as the paper). The neck and head turn back so the
//! head keeps its original pitch: gaze stays level (cervical lordosis compensates, Takai 2017).
//!
//! Spreading over the chain: the spine joints are split into a lumbar region (the lower 40 % of
//! the pelvis-to-neck length) and a thoracic region; each region's angle is shared among its
//! joints in proportion to the length of the bone each joint turns, so a joint with no bone above
//! it (CMU's `Spine1` sits at the neck) takes nothing and a skeleton with more spine joints gets a
//! smoother curve. A region with no joint gives its angle to the nearest joint.

use super::params::PostureType;

/// The bend of one posture type at curvature 1, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostureProfile {
    /// Flexion spread over the lumbar spine (negative: extension, more lordosis).
    pub lumbar_deg: f32,
    /// Flexion spread over the thoracic spine.
    pub thoracic_deg: f32,
    /// Forward swing of the upper arms, relative to their original direction in the world.
    pub arm_forward_deg: f32,
    /// Extra reduction of the arm swing (0 = none): hands that rest on the legs barely swing.
    pub arm_swing_damping: f32,
}

/// Posterior pelvic tilt per degree of total spine flexion.
pub const PELVIS_TILT_PER_FLEXION: f32 = 0.2;

impl PostureProfile {
    /// The profile of a posture type (see the module table).
    pub fn of(posture: PostureType) -> PostureProfile {
        let (lumbar_deg, thoracic_deg, arm_forward_deg, arm_swing_damping) = match posture {
            PostureType::Extended => (3.0, 5.0, 0.0, 0.0),
            PostureType::SShaped => (-8.0, 40.0, 0.0, 0.0),
            PostureType::Flexed => (15.0, 30.0, 0.0, 0.0),
            PostureType::HandOnKnee => (35.0, 40.0, 35.0, 0.5),
        };
        PostureProfile {
            lumbar_deg,
            thoracic_deg,
            arm_forward_deg,
            arm_swing_damping,
        }
    }

    /// Posterior pelvic tilt at curvature 1 (deg): [`PELVIS_TILT_PER_FLEXION`] × the total
    /// spine flexion, never negative.
    pub fn pelvis_tilt_deg(&self) -> f32 {
        (PELVIS_TILT_PER_FLEXION * (self.lumbar_deg + self.thoracic_deg)).max(0.0)
    }
}

/// Share of a spine bend per joint: `(lumbar weight, thoracic weight)` for each joint of the
/// chain, each region's weights summing to 1.
///
/// `segments[i]` is the length of the bone joint `i` turns (to the next chain joint or the neck)
/// and `heights[i]` the position of that bone's midpoint along the chain, 0 at the pelvis and 1 at
/// the neck.
pub fn spread(segments: &[f32], heights: &[f32]) -> Vec<(f32, f32)> {
    const LUMBAR_TOP: f32 = 0.4;
    let n = segments.len();
    let mut w = vec![(0.0, 0.0); n];
    if n == 0 {
        return w;
    }
    let region = |lumbar: bool| -> Vec<f32> {
        let mut v: Vec<f32> = (0..n)
            .map(|i| {
                if (heights[i] < LUMBAR_TOP) == lumbar {
                    segments[i].max(0.0)
                } else {
                    0.0
                }
            })
            .collect();
        let sum: f32 = v.iter().sum();
        if sum > 1e-6 {
            v.iter_mut().for_each(|x| *x /= sum);
        } else {
            // No joint in the region: the nearest joint with a bone takes it all.
            let target = if lumbar { 0.0 } else { 1.0 };
            let k = (0..n)
                .filter(|&i| segments[i] > 1e-6)
                .min_by(|&a, &b| {
                    (heights[a] - target)
                        .abs()
                        .total_cmp(&(heights[b] - target).abs())
                })
                .unwrap_or(0);
            v.iter_mut().for_each(|x| *x = 0.0);
            v[k] = 1.0;
        }
        v
    };
    let (l, t) = (region(true), region(false));
    for i in 0..n {
        w[i] = (l[i], t[i]);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cmu_like_chain_puts_the_bend_on_joints_with_bones() {
        // LowerBack (0 → 0.5), Spine (0.5 → 1.0), Spine1 (no bone: at the neck).
        let w = spread(&[0.115, 0.115, 0.0], &[0.25, 0.75, 1.0]);
        assert_eq!(w, vec![(1.0, 0.0), (0.0, 1.0), (0.0, 0.0)]);
    }

    #[test]
    fn single_joint_takes_both_regions() {
        assert_eq!(spread(&[0.4], &[0.5]), vec![(1.0, 1.0)]);
    }

    #[test]
    fn tilt_follows_the_bend() {
        assert!((PostureProfile::of(PostureType::Flexed).pelvis_tilt_deg() - 9.0).abs() < 1e-5);
        let order: Vec<f32> = PostureType::ALL
            .iter()
            .map(|&p| PostureProfile::of(p).pelvis_tilt_deg())
            .collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
    }
}
