//! An independent check of planted feet: it finds plants from the foot points' own trajectories
//! (how low and how slow each point is), not from the stance lock's state, and measures how far
//! a point moves while it is planted. The ECS, crowd, scenario and soak tests run it on the
//! agents' output joints, so a lock whose anchors themselves slide fails it.
//!
//! Feed it, frame by frame, the positions of the points to watch (for a walker: each foot's heel
//! point and ball, [`crate::motion::cycle::GaitCycle::support_point`] of the world joints). A point
//! is **planted** in a frame when it is within [`PlantCheckParams::height_m`] of the lowest
//! height it has had so far and its horizontal speed since the last frame is under
//! [`PlantCheckParams::speed_mps`] (Guided Motion Diffusion's skating speed, 0.5 m/s, by
//! default: a foot that slides slower than that counts as planted, and its slide is measured).
//! A run of planted frames at least [`PlantCheckParams::min_plant_s`] long is a plant; its first
//! and last [`PlantCheckParams::trim_s`] (touch-down and lift-off) are left out, and over the
//! rest it reports the largest horizontal move between two frames and the largest distance from
//! where the point was at the start.
//!
//! The lowest height is only known from what the point has done so far. When a plant ends, the
//! frames at its ends that are no longer low by the lowest height known then (it can only have
//! come down) are left out before the trim: a foot first seen with its heel raised (an agent
//! spawned in mid-stride) would otherwise have the last frames of its first touch-down, still
//! coming down 2 mm above where it rests, counted as planted.
//!
//! A run over 512 frames (a foot standing, not walking) is measured as it goes, so a foot
//! that stands for an hour costs kilobytes: its core's start is fixed by the lowest height
//! known then, and all but its last 128 frames are measured and dropped (a test holds this to
//! the whole run's judgement, bit for bit but for the mean's rounding).

use glam::Vec3;

/// Thresholds of [`PlantCheck`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantCheckParams {
    /// A point is low within this height of its lowest height so far (m). Default 0.006: a
    /// point in contact with the floor (a heel rising about the ball is off it by then; its
    /// floor point swings back a couple of millimetres as it rises, which is not a slide).
    pub height_m: f32,
    /// A point is still under this horizontal speed (m/s). Default 0.5 (GMD's skating speed).
    pub speed_mps: f32,
    /// Runs shorter than this are not plants (s). Default 0.1.
    pub min_plant_s: f32,
    /// Left out at each end of a plant: touch-down and lift-off (s). Default 0.035.
    pub trim_s: f32,
    /// Plants that begin within this time of a point's first frame are not counted, while its
    /// lowest height is still being found (s). Default 1.2, a little over a gait cycle.
    pub warmup_s: f32,
    /// Plants that end within this time of a point's first frame are judged only once it has
    /// passed (or at [`PlantCheck::finish`]), by the lowest height known then (s). Default 4:
    /// a foot spawned in mid-swing into a jam creeps at a third of the cadence, so it may hover
    /// slowly just above the floor for a while before it first lands, lower; judged by the
    /// lowest height known at the time, that hover counted as a plant sliding 3 mm a frame.
    pub settle_s: f32,
}

impl Default for PlantCheckParams {
    fn default() -> PlantCheckParams {
        PlantCheckParams {
            height_m: 0.006,
            speed_mps: 0.5,
            min_plant_s: 0.1,
            trim_s: 0.035,
            warmup_s: 1.2,
            settle_s: 4.0,
        }
    }
}

/// What [`PlantCheck`] measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantReport {
    /// Plants found (over all points).
    pub plants: usize,
    /// Frames counted inside plant cores (over all points).
    pub planted_frames: usize,
    /// The largest horizontal move of a planted point between two frames (m).
    pub worst_slide_m: f32,
    /// The largest horizontal speed of a planted point between two frames (m/s): the slide
    /// measure that does not depend on the frame time.
    pub worst_slide_mps: f32,
    /// The largest horizontal distance of a planted point from where it was at the start of its
    /// plant's core (m).
    pub worst_drift_m: f32,
    /// Mean horizontal move per frame of planted points (m).
    pub mean_slide_m: f32,
    /// Frames with a non-finite point (they break runs and are otherwise ignored).
    pub non_finite_frames: usize,
    /// Where the fastest slide happened: the point's index and the frame (counted from the
    /// check's first [`PlantCheck::push`]).
    pub worst_slide_at: Option<(usize, u64)>,
}

impl PlantReport {
    /// Both reports together (the worst of each, the means weighted by frames).
    pub fn merge(&self, other: &PlantReport) -> PlantReport {
        let frames = self.planted_frames + other.planted_frames;
        PlantReport {
            plants: self.plants + other.plants,
            planted_frames: frames,
            worst_slide_at: if other.worst_slide_mps > self.worst_slide_mps {
                other.worst_slide_at
            } else {
                self.worst_slide_at
            },
            worst_slide_m: self.worst_slide_m.max(other.worst_slide_m),
            worst_slide_mps: self.worst_slide_mps.max(other.worst_slide_mps),
            worst_drift_m: self.worst_drift_m.max(other.worst_drift_m),
            mean_slide_m: if frames == 0 {
                0.0
            } else {
                (self.mean_slide_m * self.planted_frames as f32
                    + other.mean_slide_m * other.planted_frames as f32)
                    / frames as f32
            },
            non_finite_frames: self.non_finite_frames + other.non_finite_frames,
        }
    }
}

/// The planted frames whose room a point's run buffer keeps after a plant (about 2 s at 60
/// frames a second, a few plants' worth); a longer plant's room is given back when it ends.
/// Also the frames a folded run keeps at its end (see [`FOLD_AT_FRAMES`]).
const KEPT_RUN_FRAMES: usize = 128;

/// A run this long (frames; 8.5 s at 60 a second: a foot standing, not walking) is measured as
/// it goes: its core's first frame is fixed by the lowest height known then, the pairs of frames
/// before the last [`KEPT_RUN_FRAMES`] are measured and dropped, so a foot standing for an hour
/// costs a few kilobytes, not an hour of frames. Shorter runs are judged whole when they end.
const FOLD_AT_FRAMES: usize = 512;

/// What a plant's core measured: its slides and drift, frame pair by frame pair.
#[derive(Clone, Copy, Debug, Default)]
struct CoreMeasure {
    /// The core's first position (drift is measured from it).
    start: Vec3,
    worst_slide_m: f32,
    worst_slide_mps: f32,
    worst_slide_at: Option<u64>,
    worst_drift_m: f32,
    frames: usize,
}

impl CoreMeasure {
    /// The pair `a` → `b` (positions and time steps), `b` at frame `at`; its slide added to
    /// `slide_sum`.
    fn pair(&mut self, a: (Vec3, f32), b: (Vec3, f32), at: u64, slide_sum: &mut f64) {
        let flat = |a: Vec3, b: Vec3| glam::Vec2::new(a.x - b.x, a.z - b.z).length();
        let slide = flat(b.0, a.0);
        if b.1 > 0.0 && slide / b.1 > self.worst_slide_mps {
            self.worst_slide_mps = slide / b.1;
            self.worst_slide_at = Some(at);
        }
        self.worst_slide_m = self.worst_slide_m.max(slide);
        self.worst_drift_m = self.worst_drift_m.max(flat(b.0, self.start));
        *slide_sum += f64::from(slide);
        self.frames += 1;
    }
}

/// A long run being measured as it goes (see [`FOLD_AT_FRAMES`]): the run buffer's first entry
/// is the last frame measured.
#[derive(Clone, Copy, Debug, Default)]
struct Fold {
    /// Frames of the run dropped from the buffer's front (the run's index of the buffer's
    /// first entry).
    dropped: usize,
    /// Frames at the run's start left out as not low (by the lowest height at the fold).
    lead: usize,
    /// Time of the dropped frames after the lead (s).
    dropped_s: f32,
    measure: CoreMeasure,
    /// The measured slides' sum (m).
    slide_sum: f64,
}

/// A run of planted frames (positions and time steps), its first frame and whether it began
/// within the warm-up.
type PendingRun = (Vec<(Vec3, f32)>, u64, bool);

#[derive(Clone, Debug, Default)]
struct Track {
    lowest: f32,
    last: Option<Vec3>,
    /// The current run of planted frames: positions and time steps.
    run: Vec<(Vec3, f32)>,
    /// The frame of the run's first entry.
    run_start: u64,
    /// Time since the point was first seen (or since its ground was reset), s.
    seen_s: f32,
    /// The current run began within the warm-up.
    run_in_warmup: bool,
    /// Runs that ended within [`PlantCheckParams::settle_s`], waiting to be judged: each with
    /// its first frame and whether it began within the warm-up.
    pending: Vec<PendingRun>,
    /// The current run, if long enough to be measured as it goes.
    fold: Option<Fold>,
}

/// The plant check of one walker (or any set of points moving together): see the module docs.
#[derive(Clone, Debug)]
pub struct PlantCheck {
    params: PlantCheckParams,
    tracks: Vec<Track>,
    report: PlantReport,
    slide_sum: f64,
    frame: u64,
    /// Runs this long are measured as they go ([`FOLD_AT_FRAMES`]; tests turn it off to
    /// compare).
    fold_at: usize,
}

impl PlantCheck {
    /// A check of `points` points.
    pub fn new(points: usize, params: PlantCheckParams) -> PlantCheck {
        PlantCheck {
            params,
            tracks: vec![
                Track {
                    lowest: f32::INFINITY,
                    ..Track::default()
                };
                points
            ],
            report: PlantReport::default(),
            slide_sum: 0.0,
            frame: 0,
            fold_at: FOLD_AT_FRAMES,
        }
    }

    /// The next frame: `points` (as many as at [`PlantCheck::new`]) after `dt` seconds.
    pub fn push(&mut self, dt: f32, points: &[Vec3]) {
        for (i, &p) in points.iter().enumerate().take(self.tracks.len()) {
            if !p.is_finite() || dt.is_nan() || dt <= 0.0 {
                if !p.is_finite() {
                    self.report.non_finite_frames += 1;
                }
                self.close(i);
                self.tracks[i].last = p.is_finite().then_some(p);
                continue;
            }
            let t = &mut self.tracks[i];
            let settling = t.seen_s < self.params.settle_s;
            t.seen_s += dt;
            if settling && t.seen_s >= self.params.settle_s {
                self.judge_pending(i);
            }
            let t = &mut self.tracks[i];
            let speed = t.last.map_or(f32::INFINITY, |q| {
                glam::Vec2::new(p.x - q.x, p.z - q.z).length() / dt
            });
            t.lowest = t.lowest.min(p.y);
            t.last = Some(p);
            let planted = p.y <= t.lowest + self.params.height_m && speed <= self.params.speed_mps;
            if planted {
                if t.run.is_empty() {
                    t.run_start = self.frame;
                    t.run_in_warmup = t.seen_s < self.params.warmup_s;
                }
                t.run.push((p, dt));
                if t.run.len() >= self.fold_at
                    && !t.run_in_warmup
                    && t.seen_s >= self.params.settle_s
                {
                    self.fold(i);
                }
            } else {
                self.close(i);
            }
        }
        self.frame += 1;
    }

    /// Forgets the lowest heights (after a teleport to another ground height, say), ending any
    /// plant in progress.
    pub fn reset_ground(&mut self) {
        for i in 0..self.tracks.len() {
            self.close(i);
            self.judge_pending(i);
            self.tracks[i].lowest = f32::INFINITY;
            self.tracks[i].last = None;
            self.tracks[i].seen_s = 0.0;
        }
    }

    /// Ends the plants in progress and returns the report.
    pub fn finish(&mut self) -> PlantReport {
        for i in 0..self.tracks.len() {
            self.close(i);
            self.judge_pending(i);
        }
        self.report()
    }

    /// The report over the plants that have ended.
    pub fn report(&self) -> PlantReport {
        let mut r = self.report;
        r.mean_slide_m = if r.planted_frames == 0 {
            0.0
        } else {
            (self.slide_sum / r.planted_frames as f64) as f32
        };
        r
    }

    /// Ends point `i`'s run of planted frames: judged now, or kept to be judged once the
    /// point's lowest height has settled.
    fn close(&mut self, i: usize) {
        let t = &mut self.tracks[i];
        if let Some(fold) = t.fold.take() {
            let mut run = std::mem::take(&mut t.run);
            self.judge_folded(i, &mut run, fold);
            run.clear();
            run.shrink_to(KEPT_RUN_FRAMES);
            self.tracks[i].run = run;
            return;
        }
        if t.seen_s < self.params.settle_s && !t.run.is_empty() {
            t.pending
                .push((std::mem::take(&mut t.run), t.run_start, t.run_in_warmup));
            return;
        }
        let mut run = std::mem::take(&mut t.run);
        let (start, in_warmup) = (t.run_start, t.run_in_warmup);
        self.judge(i, &mut run, start, in_warmup);
        // Keep the buffer's allocation, up to a few steps' worth: a foot that stood for minutes
        // (an agent waiting in a crowd) would otherwise keep minutes of frames for good.
        run.clear();
        run.shrink_to(KEPT_RUN_FRAMES);
        self.tracks[i].run = run;
    }

    /// Measures the long run of point `i` so far, but for its last [`KEPT_RUN_FRAMES`], and
    /// drops the measured frames (see [`FOLD_AT_FRAMES`]).
    fn fold(&mut self, i: usize) {
        let params = self.params;
        let t = &mut self.tracks[i];
        if t.fold.is_none() {
            // The core's start, as `judge` would find it now.
            let low = t.lowest + params.height_m;
            let lead = t.run.iter().take_while(|r| r.0.y > low).count();
            let rest = &t.run[lead..];
            let mean_dt = rest.iter().map(|r| r.1).sum::<f32>() / rest.len().max(1) as f32;
            if mean_dt.is_nan() || mean_dt <= 0.0 {
                return;
            }
            let first = lead + (params.trim_s / mean_dt).ceil() as usize;
            if first + 2 + KEPT_RUN_FRAMES >= t.run.len() {
                return;
            }
            let dropped_s = t.run[lead..first].iter().map(|r| r.1).sum();
            t.run.drain(..first);
            t.fold = Some(Fold {
                dropped: first,
                lead,
                dropped_s,
                measure: CoreMeasure {
                    start: t.run[0].0,
                    ..CoreMeasure::default()
                },
                slide_sum: 0.0,
            });
        }
        let Some(fold) = t.fold.as_mut() else {
            return;
        };
        let end = t.run.len() - KEPT_RUN_FRAMES;
        let base = t.run_start + fold.dropped as u64;
        for k in 1..end {
            let (a, b) = (t.run[k - 1], t.run[k]);
            fold.measure
                .pair(a, b, base + k as u64, &mut fold.slide_sum);
        }
        // Keep the last frame measured: the next pair begins with it.
        let drained = end - 1;
        fold.dropped_s += t.run[..drained].iter().map(|r| r.1).sum::<f32>();
        fold.dropped += drained;
        t.run.drain(..drained);
    }

    /// Measures the rest of a long run of point `i` (see [`FOLD_AT_FRAMES`]) when it ends: its
    /// end judged by the lowest height known now, as [`PlantCheck::judge`] does.
    fn judge_folded(&mut self, i: usize, run: &mut Vec<(Vec3, f32)>, mut fold: Fold) {
        let low = self.tracks[i].lowest + self.params.height_m;
        let tail = run.iter().rev().take_while(|r| r.0.y > low).count();
        run.truncate(run.len() - tail);
        let frames = fold.dropped - fold.lead + run.len();
        let duration = fold.dropped_s + run.iter().map(|r| r.1).sum::<f32>();
        if frames < 2 || duration < self.params.min_plant_s {
            return;
        }
        let trim = (self.params.trim_s / (duration / frames as f32)).ceil() as usize;
        let end = run.len().saturating_sub(trim);
        let base = self.tracks[i].run_start + fold.dropped as u64;
        for k in 1..end {
            fold.measure
                .pair(run[k - 1], run[k], base + k as u64, &mut fold.slide_sum);
        }
        self.slide_sum += fold.slide_sum;
        self.count(i, &fold.measure);
    }

    /// Counts a measured plant core of point `i` in the report.
    fn count(&mut self, i: usize, m: &CoreMeasure) {
        self.report.plants += 1;
        if m.worst_slide_mps > self.report.worst_slide_mps {
            self.report.worst_slide_mps = m.worst_slide_mps;
            self.report.worst_slide_at = m.worst_slide_at.map(|f| (i, f));
        }
        self.report.worst_slide_m = self.report.worst_slide_m.max(m.worst_slide_m);
        self.report.worst_drift_m = self.report.worst_drift_m.max(m.worst_drift_m);
        self.report.planted_frames += m.frames;
    }

    /// Judges point `i`'s runs kept while its lowest height settled.
    fn judge_pending(&mut self, i: usize) {
        for (mut run, start, in_warmup) in std::mem::take(&mut self.tracks[i].pending) {
            self.judge(i, &mut run, start, in_warmup);
        }
    }

    /// Measures one ended run of point `i` (first frame `run_start`) if it is a plant.
    fn judge(&mut self, i: usize, run: &mut Vec<(Vec3, f32)>, run_start: u64, in_warmup: bool) {
        // The ends of the run judged again by the lowest height known now.
        let low = self.tracks[i].lowest + self.params.height_m;
        let lead = run.iter().take_while(|r| r.0.y > low).count();
        let tail = run[lead..].iter().rev().take_while(|r| r.0.y > low).count();
        run.truncate(run.len() - tail);
        run.drain(..lead);
        let run_start = run_start + lead as u64;
        let duration: f32 = run.iter().map(|r| r.1).sum();
        if run.len() >= 2 && duration >= self.params.min_plant_s && !in_warmup {
            let mean_dt = duration / run.len() as f32;
            let trim = (self.params.trim_s / mean_dt).ceil() as usize;
            if run.len() > 2 * trim + 1 {
                let core = &run[trim..run.len() - trim];
                let mut m = CoreMeasure {
                    start: core[0].0,
                    ..CoreMeasure::default()
                };
                let first = run_start + trim as u64;
                for (k, w) in core.windows(2).enumerate() {
                    m.pair(w[0], w[1], first + k as u64 + 1, &mut self.slide_sum);
                }
                self.count(i, &m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point that steps: planted for `plant` frames, then swings 0.6 m forward and up, again
    /// and again; while planted it creeps by `creep` per frame.
    fn stepping(frames: usize, creep: f32) -> Vec<Vec3> {
        let (plant, swing) = (40, 30);
        let mut x = 0.0f32;
        (0..frames)
            .map(|f| {
                let k = f % (plant + swing);
                if k < plant {
                    x += creep;
                    Vec3::new(0.0, 0.02, x)
                } else {
                    let s = (k - plant) as f32 / swing as f32;
                    x += 0.6 / swing as f32;
                    Vec3::new(0.0, 0.02 + 0.1 * (std::f32::consts::PI * s).sin(), x)
                }
            })
            .collect()
    }

    /// A foot that walks, stands for `stand` frames (creeping and wobbling a little, sinking
    /// 1 mm over the stand), then walks on; frame times vary a little.
    fn walk_stand_walk(stand: usize) -> (Vec<Vec3>, Vec<f32>) {
        let mut points = stepping(300, 0.0);
        let at = *points.last().unwrap();
        for k in 0..stand {
            let t = k as f32;
            points.push(Vec3::new(
                at.x + 2e-4 * (t * 0.37).sin(),
                at.y - 1e-3 * t / stand as f32,
                at.z + 1e-6 * t + 1e-4 * (t * 0.11).cos(),
            ));
        }
        let back = points.len();
        points.extend(
            stepping(300, 0.0)
                .into_iter()
                .map(|p| p + Vec3::Z * (at.z + 1.0)),
        );
        let dts = (0..points.len())
            .map(|k| (1.0 + 0.2 * ((k as f32) * 0.7).sin()) / 60.0)
            .collect();
        assert!(back > 300);
        (points, dts)
    }

    #[test]
    fn a_long_stand_measured_as_it_goes_reads_as_judged_whole() {
        for stand in [700, 511 + 300, 1500, 5000] {
            let (points, dts) = walk_stand_walk(stand);
            let run = |fold_at: usize| {
                let mut c = PlantCheck::new(1, PlantCheckParams::default());
                c.fold_at = fold_at;
                let mut room = 0;
                for (p, dt) in points.iter().zip(&dts) {
                    c.push(*dt, &[*p]);
                    room = room.max(c.tracks[0].run.len());
                }
                (c.finish(), room)
            };
            let (whole, whole_room) = run(usize::MAX);
            let (folded, folded_room) = run(FOLD_AT_FRAMES);
            assert!(
                whole.plants > 2 && whole.planted_frames > stand - 10,
                "{whole:?}"
            );
            assert_eq!(folded.plants, whole.plants);
            assert_eq!(folded.planted_frames, whole.planted_frames);
            assert_eq!(folded.worst_slide_m, whole.worst_slide_m);
            assert_eq!(folded.worst_slide_mps, whole.worst_slide_mps);
            assert_eq!(folded.worst_drift_m, whole.worst_drift_m);
            assert_eq!(folded.worst_slide_at, whole.worst_slide_at);
            assert!((folded.mean_slide_m - whole.mean_slide_m).abs() <= 1e-6 * whole.mean_slide_m);
            // And it held at most a fold's worth of frames, where the whole run held them all.
            assert!(folded_room <= FOLD_AT_FRAMES, "{folded_room}");
            assert!(whole_room >= stand - 10, "{whole_room}");
        }
    }

    fn check(points: &[Vec3]) -> PlantReport {
        let mut c = PlantCheck::new(1, PlantCheckParams::default());
        for &p in points {
            c.push(1.0 / 60.0, &[p]);
        }
        c.finish()
    }

    #[test]
    fn a_still_plant_passes_and_a_creeping_one_is_measured() {
        // 700 frames: ten plants, the first two (at 0 and 1.17 s) inside the warm-up.
        let still = check(&stepping(700, 0.0));
        assert_eq!(still.plants, 8, "{still:?}");
        assert_eq!(still.worst_slide_m, 0.0);
        let creeping = check(&stepping(700, 0.001));
        assert_eq!(creeping.plants, 8, "{creeping:?}");
        assert!(
            (creeping.worst_slide_m - 0.001).abs() < 1e-6,
            "{creeping:?}"
        );
        // 40 frames, less the trimmed ends, at 1 mm a frame.
        assert!(creeping.worst_drift_m > 0.03, "{creeping:?}");
    }

    #[test]
    fn a_first_touch_down_from_a_raised_start_is_judged_by_the_floor_it_finds() {
        // First seen 6 mm above its floor (a heel rising at spawn), it swings and comes down
        // moving 2.5 mm a frame over its last frames (from 12 to 6.5 mm above the floor, low
        // by what it has seen so far), then stands 1.5 s at 0.02 m, still; a later plant at the
        // floor creeps 1 mm a frame.
        let mut points: Vec<Vec3> = (0..10).map(|_| Vec3::new(0.0, 0.026, 0.0)).collect();
        let mut x = 0.0f32;
        // A swing from height `from`, then the descent, then `frames` at the floor creeping by
        // `creep` a frame.
        let mut step = |points: &mut Vec<Vec3>, from: f32, frames: usize, creep: f32| {
            for k in 0..30 {
                x += 0.02;
                let s = k as f32 / 30.0;
                points.push(Vec3::new(
                    0.0,
                    from + 0.1 * (std::f32::consts::PI * s).sin(),
                    x,
                ));
            }
            for y in [0.032, 0.029, 0.0275, 0.0265, 0.021] {
                x += 0.0025;
                points.push(Vec3::new(0.0, y, x));
            }
            for _ in 0..frames {
                x += creep;
                points.push(Vec3::new(0.0, 0.02, x));
            }
            x
        };
        step(&mut points, 0.026, 90, 0.0);
        // Past the warm-up: the same descent, then a plant that creeps.
        let x = step(&mut points, 0.02, 60, 0.001);
        points.push(Vec3::new(0.0, 0.2, x + 0.3));
        let mut c = PlantCheck::new(
            1,
            PlantCheckParams {
                warmup_s: 0.1,
                ..PlantCheckParams::default()
            },
        );
        for &p in &points {
            c.push(1.0 / 60.0, &[p]);
        }
        let r = c.finish();
        // The descents are not planted frames; the creep is measured.
        assert_eq!(r.plants, 2, "{r:?}");
        assert!((r.worst_slide_m - 0.001).abs() < 1e-5, "{r:?}");
    }

    #[test]
    fn a_first_swing_that_hovers_before_it_lands_is_no_plant() {
        // A foot spawned in mid-swing into a jam: it swings 28 mm up (0.6 m/s) until past the
        // warm-up, then creeps there for 0.4 s at 2.5 mm a frame (0.15 m/s, under the skate
        // speed), lifts, and first lands at 7 mm, where it stays. Judged by the lowest height
        // known when it ended, the hover would be a plant sliding 2.5 mm a frame; judged once
        // the point's height has settled, it is a swing.
        let dt = 1.0 / 60.0;
        let mut heel = Vec::new();
        let mut x = 0.0f32;
        for f in 0..(84 + 24) {
            x += if f < 84 { 0.01 } else { 0.0025 };
            heel.push(Vec3::new(0.0, 0.028, x));
        }
        heel.extend((0..20).map(|k| Vec3::new(0.0, 0.028 + 0.002 * k as f32, x)));
        heel.extend((0..20).map(|k| Vec3::new(0.0, 0.066 - 0.003 * k as f32, x + 0.01 * k as f32)));
        heel.extend((0..60).map(|_| Vec3::new(0.0, 0.007, x + 0.2)));
        let run = |settle_s: f32| {
            let mut c = PlantCheck::new(
                1,
                PlantCheckParams {
                    settle_s,
                    ..PlantCheckParams::default()
                },
            );
            for &h in &heel {
                c.push(dt, &[h]);
            }
            c.finish()
        };
        let r = run(PlantCheckParams::default().settle_s);
        assert!(
            r.worst_slide_m < 1e-6,
            "the hover counted as a plant: {r:?}"
        );
        assert_eq!(r.plants, 1, "the landing is a plant: {r:?}");
        // Judged at once, the hover is a plant that slides.
        let at_once = run(0.0);
        assert!((at_once.worst_slide_m - 0.0025).abs() < 1e-4, "{at_once:?}");
    }

    #[test]
    fn a_foot_sliding_faster_than_the_skate_speed_is_not_planted_and_nan_breaks_runs() {
        // 10 mm a frame = 0.6 m/s: over GMD's skating speed, so never counted as planted.
        assert_eq!(check(&stepping(700, 0.010)).plants, 0);
        let mut points = stepping(700, 0.0);
        points[160] = Vec3::NAN;
        let r = check(&points);
        assert_eq!(r.non_finite_frames, 1);
        assert_eq!(r.plants, 9, "the broken plant's halves count as two: {r:?}");
    }
}
