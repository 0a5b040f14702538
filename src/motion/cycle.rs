//! The base gait cycle: one seamless loop of a walk, in place, with its travel and foot contacts.
//!
//! [`GaitCycle::from_walk`] cuts one full cycle (two steps: from a left-foot plant to the next
//! left-foot plant, with one right plant between) out of a straight walk, turns it so the walk
//! goes along +Z, removes the root's steady travel (stored as the stride vector), blends the seam
//! so the loop does not pop, and keeps the contact phases of each foot. Sampling it at any phase
//! ([`GaitCycle::sample`]) slerps between frames and allocates nothing.

use glam::{Quat, Vec3};

use super::clip::Clip;
use super::contact::{self, ContactParams, Contacts, Support};
use super::ik::LegChain;
use super::pose::Pose;
use super::roles::{JointMap, Side};
use super::skeleton::Skeleton;

/// Why no cycle could be cut.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CycleError {
    /// The clip has no alternating plants: not a walk (or too short for a whole cycle).
    #[error("not a walk: {0}")]
    NotAWalk(String),
}

/// Options of cycle extraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleParams {
    /// Contact detection thresholds.
    pub contacts: ContactParams,
    /// The seam is blended over this time at the end of the cycle (s). Default 0.15.
    pub seam_blend_s: f32,
    /// The cycle's joint angles and root motion are low-pass filtered (a circular Gaussian,
    /// whose half-power frequency this is, Hz); 0 leaves them raw. Default 8: gait kinematics
    /// lie below 6 Hz (Winter 2009, *Biomechanics and Motor Control of Human Movement*, filters
    /// them at 6 Hz), while marker noise in a capture at 120 fps turns into millimetres of
    /// jitter at the pelvis once a foot is pinned and the body hangs from it.
    pub smoothing_hz: f32,
}

impl Default for CycleParams {
    fn default() -> CycleParams {
        CycleParams {
            contacts: ContactParams::default(),
            seam_blend_s: 0.15,
            smoothing_hz: 8.0,
        }
    }
}

/// The joints from the root down to (and with) `pelvis` whose translation moves over frames
/// `start..=end`: the ones that carry the walk's travel.
fn travel_joints(
    clip: &Clip,
    skel: &Skeleton,
    pelvis: usize,
    start: usize,
    end: usize,
) -> Vec<usize> {
    let mut path = skel.path_between(0, pelvis).unwrap_or_default();
    if pelvis != 0 {
        path.insert(0, 0);
    }
    path.push(pelvis);
    path.dedup();
    path.into_iter()
        .filter(|&j| (start..=end).any(|f| clip.translations(f)[j] != clip.translations(start)[j]))
        .collect()
}

/// The joint that takes the walk's travel when it is put back (a BVH of the cycle walking
/// forward, an aged walk): the first joint from the root down to the pelvis that has position
/// channels (the root when none has).
pub fn travel_carrier(skel: &Skeleton, pelvis: usize) -> usize {
    let mut path = skel.path_between(0, pelvis).unwrap_or_default();
    path.insert(0, 0);
    path.push(pelvis);
    path.into_iter()
        .find(|&j| skel.joint(j).channels.has_position())
        .unwrap_or(0)
}

/// Adds `offset` (world space) to the world position of `carrier` and everything below it in a
/// local pose (the joints above it stay where they are).
pub fn add_travel(skel: &Skeleton, pose: &mut Pose, carrier: usize, offset: Vec3) {
    let mut path = skel.path_between(0, carrier).unwrap_or_default();
    if carrier != 0 {
        path.insert(0, 0);
    }
    // The world rotation of the carrier's parent: the product down the path above it.
    let parent = path
        .iter()
        .filter(|&&j| j != carrier)
        .fold(Quat::IDENTITY, |acc, &j| acc * pose.rotations[j]);
    pose.translations[carrier] += parent.inverse() * offset;
}

/// Low-pass filters `n` cyclic frames of `nj` joints in place: rotations as rotation vectors
/// about each joint's mean (fine for the tens of degrees a walk turns a joint), translations as
/// they are, each with a circular Gaussian kernel of `sigma` frames.
fn smooth_cyclic(
    rotations: &mut [Quat],
    translations: &mut [Vec3],
    n: usize,
    nj: usize,
    sigma: f32,
) {
    if sigma.is_nan() || sigma <= 0.05 || n < 3 {
        return;
    }
    let reach = ((3.0 * sigma).ceil() as usize).min(n / 2);
    let kernel: Vec<f32> = (0..=reach)
        .map(|k| (-0.5 * (k as f32 / sigma).powi(2)).exp())
        .collect();
    let norm: f32 = kernel[0] + 2.0 * kernel[1..].iter().sum::<f32>();
    let mut logs = vec![Vec3::ZERO; n];
    let mut values = vec![Vec3::ZERO; n];
    for j in 0..nj {
        let mean = super::pose::mean_rotation((0..n).map(|f| rotations[f * nj + j]));
        let inv = mean.inverse();
        for (f, l) in logs.iter_mut().enumerate() {
            let mut d = inv * rotations[f * nj + j];
            if d.w < 0.0 {
                d = -d;
            }
            *l = d.to_scaled_axis();
        }
        let filter = |src: &[Vec3], out: &mut [Vec3]| {
            for (f, o) in out.iter_mut().enumerate() {
                let mut acc = src[f] * kernel[0];
                for (k, w) in kernel.iter().enumerate().skip(1) {
                    acc += (src[(f + k) % n] + src[(f + n - k) % n]) * *w;
                }
                *o = acc / norm;
            }
        };
        filter(&logs, &mut values);
        for (f, v) in values.iter().enumerate() {
            rotations[f * nj + j] = (mean * Quat::from_scaled_axis(*v)).normalize();
        }
        let animated = (1..n).any(|f| translations[f * nj + j] != translations[j]);
        if animated {
            for (f, l) in logs.iter_mut().enumerate() {
                *l = translations[f * nj + j];
            }
            filter(&logs, &mut values);
            for (f, v) in values.iter().enumerate() {
                translations[f * nj + j] = *v;
            }
        }
    }
}

/// A phase interval `[start, end)` of the cycle; `end < start` means it wraps past 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseInterval {
    /// Phase where it begins, in [0, 1).
    pub start: f32,
    /// Phase where it ends, in [0, 1).
    pub end: f32,
}

impl PhaseInterval {
    /// True if `phase` (in [0, 1)) lies inside.
    pub fn contains(&self, phase: f32) -> bool {
        if self.start <= self.end {
            phase >= self.start && phase < self.end
        } else {
            phase >= self.start || phase < self.end
        }
    }

    /// Length as a fraction of the cycle.
    pub fn length(&self) -> f32 {
        rem_unit(self.end - self.start)
    }
}

/// The old name of [`GaitCycle`] (it clashed with the ECS asset [`crate::ecs::BaseClip`]).
#[deprecated(note = "renamed `GaitCycle`; `BaseClip` is the ECS asset (`agewalk::ecs::BaseClip`)")]
pub type BaseClip = GaitCycle;

/// One seamless, in-place gait cycle shared by every agent.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitCycle {
    skeleton: Skeleton,
    joints: JointMap,
    frame_time: f32,
    frames: usize,
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
    stride: Vec3,
    root_travel: Vec<Vec3>,
    support: [Vec<Option<Support>>; 2],
    support_speed: [Vec<f32>; 2],
    stance: [Vec<PhaseInterval>; 2],
    heel_local: [Vec3; 2],
    ground_y: f32,
    base_heights: Vec<BaseHeights>,
    /// Per foot, per support point (heel, toe): its lowest height over the cycle, the height it
    /// has with the foot flat on the ground.
    flat_heights: [[f32; 2]; 2],
    legs: [LegChain; 2],
    foot_reach: [f32; 2],
    source_start: usize,
    travel_joints: Vec<usize>,
}

/// Heights (model space, m) of the base pose's foot points at one phase: what the stance lock
/// holds a deformed foot to. Tabulated per cycle frame so that an agent needs no forward
/// kinematics of the undeformed pose ([`GaitCycle::base_heights_at`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BaseHeights {
    /// Per foot (left, right): the height of its heel and toe support points.
    pub support: [[f32; 2]; 2],
    /// The lowest point of either foot (heel, toe, tip).
    pub lowest: f32,
    /// Per foot (left, right): the lowest of its heel, toe and tip.
    pub foot_lowest: [f32; 2],
}

impl BaseHeights {
    /// The height of one foot's support point.
    pub fn support(&self, side: Side, support: Support) -> f32 {
        self.support[side_index(side)][usize::from(support == Support::Toe)]
    }

    /// The height of one foot's lowest point (heel, toe or tip).
    pub fn foot_lowest(&self, side: Side) -> f32 {
        self.foot_lowest[side_index(side)]
    }

    /// The heights of a model pose of `base`'s skeleton.
    pub fn of(base: &GaitCycle, model: &super::pose::ModelPose) -> BaseHeights {
        let s = |side, sup| base.support_point(model, side, sup).y;
        BaseHeights {
            support: [
                [s(Side::Left, Support::Heel), s(Side::Left, Support::Toe)],
                [s(Side::Right, Support::Heel), s(Side::Right, Support::Toe)],
            ],
            lowest: base.lowest_foot_point(model),
            foot_lowest: [Side::Left, Side::Right].map(|side| base.foot_lowest_point(model, side)),
        }
    }

    fn lerp(&self, other: &BaseHeights, w: f32) -> BaseHeights {
        let l = |a: f32, b: f32| a + (b - a) * w;
        let mut out = *self;
        for (o, (a, b)) in out
            .support
            .iter_mut()
            .zip(self.support.iter().zip(&other.support))
        {
            *o = [l(a[0], b[0]), l(a[1], b[1])];
        }
        out.lowest = l(self.lowest, other.lowest);
        out.foot_lowest = [
            l(self.foot_lowest[0], other.foot_lowest[0]),
            l(self.foot_lowest[1], other.foot_lowest[1]),
        ];
        out
    }
}

impl GaitCycle {
    /// Cuts the base cycle out of a walk (a clip in metres, Y up).
    pub fn from_walk(
        clip: &Clip,
        joints: &JointMap,
        params: &CycleParams,
    ) -> Result<GaitCycle, CycleError> {
        let skip = clip.leading_reference_frames();
        let body = clip.sub_clip(skip..clip.frame_count());
        let contacts = contact::detect(&body, joints, &params.contacts);
        let (start, end) = choose_cycle(&contacts)?;
        Ok(GaitCycle::from_frames(
            &body, joints, &contacts, start, end, params, skip,
        ))
    }

    fn from_frames(
        clip: &Clip,
        joints: &JointMap,
        contacts: &Contacts,
        start: usize,
        end: usize,
        params: &CycleParams,
        skip: usize,
    ) -> GaitCycle {
        let n = end - start;
        let skel = clip.skeleton();
        let nj = skel.len();
        // The walk's travel is the pelvis's, wherever it sits in the tree (under a static root,
        // say): the world positions and rotations of the cycle's frames, by forward kinematics.
        let mut pose = Pose::default();
        let world: Vec<super::pose::ModelPose> = (start..=end)
            .map(|f| {
                clip.pose_into(f, &mut pose);
                let mut m = super::pose::ModelPose::for_skeleton(skel);
                super::pose::forward_kinematics(skel, &pose, &mut m);
                m
            })
            .collect();
        let pelvis_at = |k: usize| world[k].positions[joints.pelvis];
        let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
        let travel_h = flat(pelvis_at(n) - pelvis_at(0));
        // Turn the walk so that it heads along +Z.
        let yaw = travel_h.x.atan2(travel_h.z);
        let turn = Quat::from_rotation_y(-yaw);
        let origin = flat(pelvis_at(0));
        let stride = turn * travel_h;
        // The joints that carry it: those from the root down to the pelvis whose translation
        // moves. Each one's own steady travel (its translation's world change over the cycle)
        // is taken out of it, so each is left in place on its own (the travel may be split
        // between a root and the pelvis below it).
        let carriers = travel_joints(clip, skel, joints.pelvis, start, end);
        let parent_rot = |k: usize, j: usize| {
            skel.parent(j)
                .map_or(Quat::IDENTITY, |p| world[k].rotations[p])
        };
        let own_travel: Vec<(usize, Vec3)> = carriers
            .iter()
            .map(|&j| {
                let w = |k: usize, f: usize| parent_rot(k, j) * clip.translations(f)[j];
                (j, flat(w(n, end) - w(0, start)))
            })
            .collect();

        let mut rotations = Vec::with_capacity((n + 1) * nj);
        let mut translations = Vec::with_capacity((n + 1) * nj);
        let mut root_travel = Vec::with_capacity(n + 1);
        for f in start..=end {
            let k = f - start;
            let share = k as f32 / n as f32;
            for j in 0..nj {
                let (mut q, mut t) = (clip.rotations(f)[j], clip.translations(f)[j]);
                if let Some(&(_, d)) = own_travel.iter().find(|(c, _)| *c == j) {
                    t -= parent_rot(k, j).inverse() * (d * share);
                }
                if j == 0 {
                    q = turn * q;
                    t = turn * (t - origin);
                }
                rotations.push(q);
                translations.push(t);
            }
            root_travel.push(flat(turn * (pelvis_at(k) - origin)));
        }
        // Seam: ramp a correction in over the last frames so frame n equals frame 0.
        let k = ((params.seam_blend_s / clip.frame_time()).round() as usize).clamp(2, n / 2);
        for j in 0..nj {
            let (q0, qn) = (rotations[j], rotations[n * nj + j]);
            let fix_q = (q0 * qn.inverse()).normalize();
            let fix_t = translations[j] - translations[n * nj + j];
            for i in (n - k)..=n {
                let x = (i - (n - k)) as f32 / k as f32;
                let w = x * x * (3.0 - 2.0 * x);
                let idx = i * nj + j;
                rotations[idx] = Quat::IDENTITY.slerp(fix_q, w) * rotations[idx];
                translations[idx] += fix_t * w;
            }
        }
        rotations.truncate(n * nj);
        translations.truncate(n * nj);
        // A Gaussian's half-power frequency is about 0.1325 / sigma.
        if params.smoothing_hz > 0.0 {
            let sigma = 0.1325 / params.smoothing_hz / clip.frame_time();
            smooth_cyclic(&mut rotations, &mut translations, n, nj, sigma);
        }

        let mut support = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut stance = [Vec::new(), Vec::new()];
        let mut support_speed = [Vec::with_capacity(n), Vec::with_capacity(n)];
        let half =
            ((params.contacts.speed_window_s / clip.frame_time() / 2.0).round() as usize).max(1);
        for (si, side) in Side::BOTH.into_iter().enumerate() {
            let foot = contacts.foot(side);
            support[si] = (start..end).map(|f| foot.support[f]).collect();
            stance[si] = phase_intervals(&support[si]);
            let heel = contact::horizontal_speeds(&foot.heel, clip.frame_time(), half);
            let toe = contact::horizontal_speeds(&foot.toe, clip.frame_time(), half);
            support_speed[si] = (start..end)
                .map(|f| match foot.support[f] {
                    Some(Support::Toe) => toe[f],
                    _ => heel[f],
                })
                .collect();
        }
        let mut base = GaitCycle {
            skeleton: clip.skeleton().clone(),
            joints: joints.clone(),
            frame_time: clip.frame_time(),
            frames: n,
            rotations,
            translations,
            stride,
            root_travel,
            support,
            support_speed,
            stance,
            heel_local: [contacts.left.heel_local, contacts.right.heel_local],
            ground_y: 0.0,
            base_heights: Vec::with_capacity(n),
            flat_heights: [[0.0; 2]; 2],
            legs: Side::BOTH.map(|side| {
                let s = joints.side(side);
                LegChain::new(clip.skeleton(), [s.hip, s.knee, s.ankle])
            }),
            foot_reach: [0.0; 2],
            source_start: start + skip,
            travel_joints: carriers,
        };
        let mut pose = Pose::default();
        let mut model = super::pose::ModelPose::for_skeleton(&base.skeleton);
        let heights: Vec<BaseHeights> = (0..n)
            .map(|f| {
                base.sample(f as f32 / n as f32, &mut pose);
                super::pose::forward_kinematics(&base.skeleton, &pose, &mut model);
                BaseHeights::of(&base, &model)
            })
            .collect();
        base.ground_y = heights
            .iter()
            .map(|h| h.lowest)
            .fold(f32::INFINITY, f32::min);
        base.flat_heights = [0, 1].map(|i| {
            [0, 1].map(|k| {
                heights
                    .iter()
                    .map(|h| h.support[i][k])
                    .fold(f32::INFINITY, f32::min)
            })
        });
        base.base_heights = heights;
        base.foot_reach = Side::BOTH.map(|side| base.compute_foot_reach(side));
        base
    }

    /// The height of one foot's support point with the foot flat on the ground: its lowest over
    /// the cycle (model space, m).
    pub fn flat_height(&self, side: Side, support: Support) -> f32 {
        self.flat_heights[side_index(side)][usize::from(support == Support::Toe)]
    }

    /// The same above the floor ([`Self::ground_y`]): how high the point stands when the foot
    /// is flat on the ground (m).
    #[inline]
    pub fn flat_above_floor(&self, side: Side, support: Support) -> f32 {
        self.flat_height(side, support) - self.ground_y
    }

    /// The skeleton (metres).
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The joint roles.
    pub fn joints(&self) -> &JointMap {
        &self.joints
    }

    /// Frames in one cycle (the frame after the last is frame 0 again).
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Seconds per frame.
    pub fn frame_time(&self) -> f32 {
        self.frame_time
    }

    /// Duration of one cycle (s).
    pub fn duration(&self) -> f32 {
        self.frames as f32 * self.frame_time
    }

    /// The walk's horizontal travel over one cycle (the pelvis's), along +Z (m).
    pub fn stride(&self) -> Vec3 {
        self.stride
    }

    /// Walking speed of the source walk over this cycle (m/s).
    pub fn speed(&self) -> f32 {
        self.stride.length() / self.duration()
    }

    /// The joints whose translation carried the walk's travel in the source (from the root down
    /// to the pelvis; usually the root alone), each left in place on its own in the cycle.
    pub fn travel_joints(&self) -> &[usize] {
        &self.travel_joints
    }

    /// The frame of the source clip where the cycle begins.
    pub fn source_start(&self) -> usize {
        self.source_start
    }

    /// The pelvis's actual horizontal travel from the cycle start at each frame `0..=n`
    /// (per-frame root motion; frame n is the stride).
    pub fn root_travel(&self) -> &[Vec3] {
        &self.root_travel
    }

    /// Height of the ground in the cycle's model space: the lowest foot point over the cycle (m).
    pub fn ground_y(&self) -> f32 {
        self.ground_y
    }

    /// How far any point of a foot (heel point, toe joint, toe tip) can be from its ankle (m).
    #[inline]
    pub fn foot_reach(&self, side: Side) -> f32 {
        self.foot_reach[side_index(side)]
    }

    fn compute_foot_reach(&self, side: Side) -> f32 {
        let sj = self.joints.side(side);
        let heel = self.heel_local(side).length();
        let toe = sj.toe.map_or(0.0, |t| {
            let j = self.skeleton.joint(t);
            j.offset.length() + j.end_site.map_or(0.0, |e| e.length())
        });
        let tip = self
            .skeleton
            .joint(sj.ankle)
            .end_site
            .map_or(0.0, |e| e.length());
        heel.max(toe).max(tip)
    }

    /// The hip–knee–ankle chain of one leg (for [`super::ik::two_bone_ik`]).
    pub fn leg_chain(&self, side: Side) -> &LegChain {
        &self.legs[side_index(side)]
    }

    /// The base pose's foot heights at `phase` (wrapped into [0, 1)), interpolated between the
    /// tabulated frames like [`GaitCycle::sample`].
    pub fn base_heights_at(&self, phase: f32) -> BaseHeights {
        let (f0, f1, w) = self.frame_pair(phase);
        self.base_heights[f0].lerp(&self.base_heights[f1], w)
    }

    /// The two frames around `phase` and the weight of the second.
    pub fn frame_pair(&self, phase: f32) -> (usize, usize, f32) {
        let x = wrap_phase(phase) * self.frames as f32;
        let f0 = (x as usize).min(self.frames - 1);
        let f1 = (f0 + 1) % self.frames;
        (f0, f1, (x - f0 as f32).clamp(0.0, 1.0))
    }

    /// The heel point of one foot in its ankle joint's frame (see
    /// [`contact::heel_offset`]).
    pub fn heel_local(&self, side: Side) -> Vec3 {
        self.heel_local[side_index(side)]
    }

    /// Contact parameters for measuring walks generated from this cycle: the defaults with this
    /// cycle's heel points, so the measure looks at the points the foot lock holds.
    pub fn contact_params(&self) -> ContactParams {
        ContactParams {
            heel_offsets: Some(self.heel_local),
            ..ContactParams::default()
        }
    }

    /// The support point of a foot (`Heel` or `Toe`) in a model pose of this clip's skeleton.
    pub fn support_point(
        &self,
        model: &super::pose::ModelPose,
        side: Side,
        support: Support,
    ) -> Vec3 {
        let sj = self.joints.side(side);
        match support {
            Support::Heel => {
                model.positions[sj.ankle] + model.rotations[sj.ankle] * self.heel_local(side)
            }
            Support::Toe => contact::toe_point(&self.skeleton, model, sj),
        }
    }

    /// The lowest point of either foot (heel, toe, tip) in a model pose (m).
    pub fn lowest_foot_point(&self, model: &super::pose::ModelPose) -> f32 {
        Side::BOTH
            .iter()
            .map(|&side| self.foot_lowest_point(model, side))
            .fold(f32::INFINITY, f32::min)
    }

    /// The lowest point of one foot (heel, toe, tip) in a model pose (m).
    pub fn foot_lowest_point(&self, model: &super::pose::ModelPose, side: Side) -> f32 {
        let sj = self.joints.side(side);
        let heel = self.support_point(model, side, Support::Heel).y;
        let toe = contact::toe_point(&self.skeleton, model, sj).y;
        let tip = contact::tip_point(&self.skeleton, model, sj).y;
        heel.min(toe).min(tip)
    }

    /// The stance phases of one foot.
    pub fn stance(&self, side: Side) -> &[PhaseInterval] {
        &self.stance[side_index(side)]
    }

    /// How far through its swing one foot is at `phase`: 0 at lift-off, 1 at touch-down; `None`
    /// while it is planted (or when its stance is not one interval).
    pub fn swing_progress(&self, side: Side, phase: f32) -> Option<f32> {
        let [stance] = self.stance(side) else {
            return None;
        };
        let phase = wrap_phase(phase);
        if stance.contains(phase) {
            return None;
        }
        let swing = PhaseInterval {
            start: stance.end,
            end: stance.start,
        };
        let len = swing.length();
        (len > 0.0).then(|| (rem_unit(phase - swing.start) / len).clamp(0.0, 1.0))
    }

    /// The support of one foot at `phase` (wrapped into [0, 1)), `None` in swing.
    #[inline]
    pub fn support_at(&self, side: Side, phase: f32) -> Option<Support> {
        let f = ((wrap_phase(phase) * self.frames as f32) as usize).min(self.frames - 1);
        self.support[side_index(side)][f]
    }

    /// How fast a foot's support point moves over the ground in the source capture at `phase`
    /// (m/s): near 0 for a well-planted foot, higher while a heel still skids after touch-down or
    /// a toe slips before lift-off. The lock lets the stiller foot carry the body.
    #[inline]
    pub fn support_speed_at(&self, side: Side, phase: f32) -> f32 {
        let f = ((wrap_phase(phase) * self.frames as f32) as usize).min(self.frames - 1);
        self.support_speed[side_index(side)][f]
    }

    /// Fraction of the cycle that each foot is planted.
    pub fn stance_fraction(&self, side: Side) -> f32 {
        let s = &self.support[side_index(side)];
        s.iter().filter(|x| x.is_some()).count() as f32 / s.len() as f32
    }

    /// Local rotations of cycle frame `f`.
    pub fn rotations(&self, f: usize) -> &[Quat] {
        let nj = self.skeleton.len();
        &self.rotations[f * nj..(f + 1) * nj]
    }

    /// Local translations of cycle frame `f` (the root's is in place).
    pub fn translations(&self, f: usize) -> &[Vec3] {
        let nj = self.skeleton.len();
        &self.translations[f * nj..(f + 1) * nj]
    }

    /// Samples the in-place pose at `phase` (wrapped into [0, 1)), interpolating between frames
    /// (slerp for rotations). `out` is resized only if it has the wrong size.
    pub fn sample(&self, phase: f32, out: &mut Pose) {
        let nj = self.skeleton.len();
        let (f0, f1, w) = self.frame_pair(phase);
        out.rotations.resize(nj, Quat::IDENTITY);
        out.translations.resize(nj, Vec3::ZERO);
        let (r0, r1) = (self.rotations(f0), self.rotations(f1));
        let (t0, t1) = (self.translations(f0), self.translations(f1));
        for j in 0..nj {
            out.rotations[j] = r0[j].slerp(r1[j], w);
            out.translations[j] = t0[j].lerp(t1[j], w);
        }
    }

    /// The cycle as a clip repeated `cycles` times, travelling forward along +Z with the
    /// steady stride (for export and for measuring).
    pub fn to_clip(&self, cycles: usize) -> Clip {
        let nj = self.skeleton.len();
        let total = self.frames * cycles.max(1);
        let mut rotations = Vec::with_capacity((total + 1) * nj);
        let mut translations = Vec::with_capacity((total + 1) * nj);
        let carrier = travel_carrier(&self.skeleton, self.joints.pelvis);
        let mut pose = Pose::rest(&self.skeleton);
        for f in 0..=total {
            let c = f % self.frames;
            rotations.extend_from_slice(self.rotations(c));
            pose.rotations.copy_from_slice(self.rotations(c));
            pose.translations.copy_from_slice(self.translations(c));
            let travel = self.stride * (f as f32 / self.frames as f32);
            add_travel(&self.skeleton, &mut pose, carrier, travel);
            translations.extend_from_slice(&pose.translations);
        }
        Clip::new(
            self.skeleton.clone(),
            self.frame_time,
            rotations,
            translations,
        )
        .expect("a base clip holds finite samples of its skeleton")
    }
}

/// `phase` wrapped into [0, 1) (0 for a non-finite phase); the common in-range case costs a
/// comparison, not a floating-point remainder.
#[inline]
pub fn wrap_phase(phase: f32) -> f32 {
    if (0.0..1.0).contains(&phase) {
        phase
    } else if phase.is_finite() {
        let w = rem_unit(phase);
        if w < 1.0 { w } else { 0.0 }
    } else {
        0.0
    }
}

/// `x.rem_euclid(period)`, bit for bit, without a floating-point remainder for `x` within one
/// period of [0, period) (a difference of two phases, a sum of two wrapped angles): there
/// `fmod` is exact, so the remainder is `x` itself, `x + period` or `x − period`.
#[inline]
pub(crate) fn rem_period(x: f32, period: f32) -> f32 {
    if (0.0..period).contains(&x) {
        x
    } else if x > -period && x < 0.0 {
        x + period
    } else if (period..2.0 * period).contains(&x) {
        x - period
    } else {
        x.rem_euclid(period)
    }
}

/// An angle (rad) wrapped into [−π, π): `(a + π).rem_euclid(2π) − π` bit for bit, without a
/// floating-point remainder where `a + π` is within one turn of [0, 2π) (the differences of
/// wrapped angles the walk takes): `fmod` is exact there, so the remainder is the sum or
/// difference itself. Non-finite in, non-finite out.
pub(crate) fn wrap_angle(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    crate::motion::cycle::rem_period(a + PI, TAU) - PI
}

/// `d.rem_euclid(1.0)` (see [`rem_period`]).
#[inline]
fn rem_unit(d: f32) -> f32 {
    rem_period(d, 1.0)
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// Intervals of the cycle where `support` is `Some`, merging a run that wraps past the end.
fn phase_intervals(support: &[Option<Support>]) -> Vec<PhaseInterval> {
    let n = support.len() as f32;
    let flags: Vec<bool> = support.iter().map(Option::is_some).collect();
    let mut runs = contact::spans(&flags);
    if runs.len() > 1 && runs[0].start == 0 && runs.last().unwrap().end == flags.len() {
        let last = runs.pop().unwrap();
        runs[0].start = last.start;
    }
    runs.iter()
        .map(|s| PhaseInterval {
            start: s.start as f32 / n,
            end: (s.end as f32 / n).rem_euclid(1.0),
        })
        .collect()
}

/// Picks the left-plant to left-plant cycle nearest the middle of the clip that has exactly one
/// right plant starting inside it.
fn choose_cycle(c: &Contacts) -> Result<(usize, usize), CycleError> {
    let left: Vec<usize> = c
        .left
        .plants
        .iter()
        .map(|s| s.start)
        .filter(|&s| s > 0)
        .collect();
    let right: Vec<usize> = c
        .right
        .plants
        .iter()
        .map(|s| s.start)
        .filter(|&s| s > 0)
        .collect();
    let n = c.left.support.len();
    let mut best: Option<(usize, usize)> = None;
    for w in left.windows(2) {
        let (a, b) = (w[0], w[1]);
        if right.iter().filter(|&&r| r > a && r < b).count() != 1 {
            continue;
        }
        let mid = |(a, b): (usize, usize)| (a + b).abs_diff(n);
        if best.is_none_or(|x| mid((a, b)) < mid(x)) {
            best = Some((a, b));
        }
    }
    best.ok_or_else(|| {
        CycleError::NotAWalk(format!(
            "found {} left and {} right foot plants, but no left-to-left cycle with one right plant \
             inside (a straight walk of at least one full gait cycle is needed)",
            left.len(),
            right.len()
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::rem_unit;

    #[test]
    fn rem_unit_is_rem_euclid_bit_for_bit() {
        let mut edges = vec![
            -1.0_f32, 1.0, 0.0, -0.0, 0.5, -0.5, 2.0, -2.0, 1e-9, -1e-9, 7.25,
        ];
        for e in edges.clone() {
            edges.extend([e.next_up(), e.next_down()]);
        }
        edges.extend((0..100_000).map(|i| -3.0 + i as f32 * 6e-5));
        for d in edges {
            let (fast, slow) = (rem_unit(d), d.rem_euclid(1.0));
            assert_eq!(
                fast.to_bits(),
                slow.to_bits(),
                "{d:e}: {fast:e} vs {slow:e}"
            );
        }
        assert!(rem_unit(f32::NAN).is_nan());
    }
}
