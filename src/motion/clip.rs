//! A motion clip: a [`Skeleton`] plus, per frame, every joint's local rotation and translation.

use glam::{Quat, Vec3};

use super::pose::Pose;
use super::skeleton::Skeleton;

/// Why a clip could not be built from parts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ClipError {
    /// The buffers do not hold `frames × joints` entries.
    #[error("expected {expected} samples ({frames} frames × {joints} joints), got {found}")]
    Size {
        /// Frames.
        frames: usize,
        /// Joints.
        joints: usize,
        /// Samples expected.
        expected: usize,
        /// Samples found.
        found: usize,
    },
    /// Frame time not positive and finite.
    #[error("frame time {0} s must be positive and finite")]
    FrameTime(f32),
    /// A NaN or infinite value.
    #[error("frame {frame}, joint {joint}: value is not finite")]
    NotFinite {
        /// Frame index.
        frame: usize,
        /// Joint index.
        joint: usize,
    },
}

/// A sampled animation of one skeleton at a fixed frame rate.
///
/// Storage is frame-major: sample `(f, j)` lives at `f * joints + j`. Every joint has a local
/// translation per frame (its `OFFSET` unless the file animates it), so forward kinematics treats
/// all joints alike. Rotations are unit quaternions; all values are finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    skeleton: Skeleton,
    frame_time: f32,
    frames: usize,
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
}

impl Clip {
    /// Builds a clip, checking sizes, frame time and that every value is finite. Rotations are
    /// normalised.
    pub fn new(
        skeleton: Skeleton,
        frame_time: f32,
        mut rotations: Vec<Quat>,
        translations: Vec<Vec3>,
    ) -> Result<Clip, ClipError> {
        let joints = skeleton.len();
        if !(frame_time.is_finite() && frame_time > 0.0) {
            return Err(ClipError::FrameTime(frame_time));
        }
        let frames = rotations.len() / joints;
        for found in [rotations.len(), translations.len()] {
            if found != frames * joints {
                return Err(ClipError::Size {
                    frames,
                    joints,
                    expected: frames * joints,
                    found,
                });
            }
        }
        for (k, (q, t)) in rotations.iter_mut().zip(&translations).enumerate() {
            if !(q.is_finite() && t.is_finite()) || q.length_squared() < 1e-12 {
                return Err(ClipError::NotFinite {
                    frame: k / joints,
                    joint: k % joints,
                });
            }
            *q = q.normalize();
        }
        Ok(Clip {
            skeleton,
            frame_time,
            frames,
            rotations,
            translations,
        })
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Seconds per frame.
    pub fn frame_time(&self) -> f32 {
        self.frame_time
    }

    /// Frames per second.
    pub fn fps(&self) -> f32 {
        1.0 / self.frame_time
    }

    /// Duration in seconds, `frames × frame_time` (the time the samples cover as BVH counts it).
    pub fn duration(&self) -> f32 {
        self.frames as f32 * self.frame_time
    }

    /// Local rotations of frame `f`, one per joint.
    pub fn rotations(&self, f: usize) -> &[Quat] {
        let n = self.skeleton.len();
        &self.rotations[f * n..(f + 1) * n]
    }

    /// Local translations of frame `f`, one per joint.
    pub fn translations(&self, f: usize) -> &[Vec3] {
        let n = self.skeleton.len();
        &self.translations[f * n..(f + 1) * n]
    }

    /// Copies frame `f` into a reusable pose buffer (no allocation once the pose has the size).
    pub fn pose_into(&self, f: usize, pose: &mut Pose) {
        pose.rotations.clear();
        pose.rotations.extend_from_slice(self.rotations(f));
        pose.translations.clear();
        pose.translations.extend_from_slice(self.translations(f));
    }

    /// Frame `f` as a new pose.
    pub fn pose(&self, f: usize) -> Pose {
        let mut p = Pose::default();
        self.pose_into(f, &mut p);
        p
    }

    /// Multiplies all lengths (offsets, end sites, animated translations) by `factor`.
    pub fn scale(&mut self, factor: f32) {
        self.skeleton.scale(factor);
        for t in &mut self.translations {
            *t *= factor;
        }
    }

    /// A clip of frames `range` of this one.
    pub fn sub_clip(&self, range: std::ops::Range<usize>) -> Clip {
        let n = self.skeleton.len();
        Clip {
            skeleton: self.skeleton.clone(),
            frame_time: self.frame_time,
            frames: range.len(),
            rotations: self.rotations[range.start * n..range.end * n].to_vec(),
            translations: self.translations[range.start * n..range.end * n].to_vec(),
        }
    }

    /// Largest joint rotation change (radians) from frame `f` to `f + 1`.
    pub fn rotation_jump(&self, f: usize) -> f32 {
        self.rotations(f)
            .iter()
            .zip(self.rotations(f + 1))
            .map(|(a, b)| super::pose::rotation_angle(*a, *b))
            .fold(0.0, f32::max)
    }

    /// 1 if frame 0 is a reference pose that is not part of the motion (the T-pose that CMU
    /// conversions put first), else 0. Frame 0 counts as one when the jump to frame 1 is over
    /// ten times the median frame-to-frame jump and over 5°.
    pub fn leading_reference_frames(&self) -> usize {
        if self.frames < 4 {
            return 0;
        }
        let mut jumps: Vec<f32> = (1..self.frames - 1)
            .map(|f| self.rotation_jump(f))
            .collect();
        jumps.sort_by(f32::total_cmp);
        let median = jumps[jumps.len() / 2];
        let first = self.rotation_jump(0);
        usize::from(first > 10.0 * median && first > 5f32.to_radians())
    }
}
