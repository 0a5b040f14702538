//! The independent planted-foot check ([`crate::gait::plants`]) run over every agent of an app:
//! each frame it reads the agents' output joints ([`WalkerPose::world`]), takes each foot's heel
//! point and ball, and finds and measures plants from those trajectories alone (the lock's own
//! anchors, [`WalkerPose::planted`], are never looked at). Tests, the soak and the scenarios
//! use it.

use bevy::ecs::query::QueryState;
use bevy::platform::collections::HashMap;
use bevy::prelude::*;

use super::asset::BaseClip;
use super::components::{Walker, WalkerPose};
use crate::gait::plants::{PlantCheck, PlantCheckParams, PlantReport};
use crate::motion::Side;
use crate::motion::contact::Support;

/// The four points watched per agent: left heel, left ball, right heel, right ball.
pub const FOOT_POINTS: usize = 4;

/// Which foot and point each of the [`FOOT_POINTS`] is, in order.
pub const FOOT_POINT_ROLES: [(Side, Support); FOOT_POINTS] = [
    (Side::Left, Support::Heel),
    (Side::Left, Support::Toe),
    (Side::Right, Support::Heel),
    (Side::Right, Support::Toe),
];

/// The foot points of a pose of `clip`'s skeleton, its body `scale` times the clip's size
/// ([`Walker::scale`]): left heel, left ball, right heel, right ball.
pub fn foot_points(clip: &BaseClip, pose: &WalkerPose, scale: f32) -> [Vec3; FOOT_POINTS] {
    let cycle = clip.cycle();
    let skel = cycle.skeleton();
    let w = &pose.world;
    let point = |side: Side, support: Support| {
        let sj = cycle.joints().side(side);
        match (support, sj.toe) {
            (Support::Heel, _) => {
                w.positions[sj.ankle] + w.rotations[sj.ankle] * (cycle.heel_local(side) * scale)
            }
            (Support::Toe, Some(t)) => w.positions[t],
            (Support::Toe, None) => {
                let tip = skel.joint(sj.ankle).end_site.unwrap_or(Vec3::ZERO);
                w.positions[sj.ankle] + w.rotations[sj.ankle] * (tip * scale)
            }
        }
    };
    FOOT_POINT_ROLES.map(|(side, support)| point(side, support))
}

/// How far the feet go into the floor, measured from the output joints: each foot point
/// (heel, ball) against its own height when the foot stands flat (the clip's
/// [`GaitCycle::flat_height`](crate::motion::cycle::GaitCycle::flat_height) above the floor,
/// at the agent's size). A point under it puts the sole under the floor: the ball joint of a
/// foot pointing down sinks its forefoot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FloorDepth {
    /// Foot points × frames seen (two points per foot, two feet per agent).
    pub point_frames: u64,
    /// Of those, points more than 5 mm under their flat height.
    pub under_5mm: u64,
    /// Of those, balls (toe joints) more than 5 mm under theirs.
    pub balls_under_5mm: u64,
    /// The deepest a point went under its flat height (m; 0 if none did).
    pub deepest_m: f32,
}

impl FloorDepth {
    /// The share of point-frames more than 5 mm under (0 with none seen).
    pub fn under_5mm_share(&self) -> f64 {
        if self.point_frames == 0 {
            0.0
        } else {
            self.under_5mm as f64 / self.point_frames as f64
        }
    }

    /// Adds one frame's foot points ([`foot_points`]) of an agent of `scale` standing on the
    /// floor at height `ground`.
    pub fn observe(
        &mut self,
        clip: &BaseClip,
        points: &[Vec3; FOOT_POINTS],
        ground: f32,
        scale: f32,
    ) {
        let cycle = clip.cycle();
        for (p, &(side, support)) in points.iter().zip(&FOOT_POINT_ROLES) {
            let flat = ground + cycle.flat_above_floor(side, support) * scale;
            let under = flat - p.y;
            self.point_frames += 1;
            if under > 5e-3 {
                self.under_5mm += 1;
                self.balls_under_5mm += u64::from(support == Support::Toe);
            }
            if under.is_finite() {
                self.deepest_m = self.deepest_m.max(under);
            }
        }
    }
}

/// One [`PlantCheck`] per agent, fed from the world each frame.
pub struct CrowdPlantCheck {
    params: PlantCheckParams,
    depth: FloorDepth,
    checks: HashMap<Entity, PlantCheck>,
    ignored: bevy::platform::collections::HashSet<Entity>,
    query: Option<QueryState<(Entity, &'static Walker, &'static WalkerPose)>>,
}

impl CrowdPlantCheck {
    /// A check with these thresholds.
    pub fn new(params: PlantCheckParams) -> CrowdPlantCheck {
        CrowdPlantCheck {
            params,
            depth: FloorDepth::default(),
            checks: HashMap::default(),
            ignored: Default::default(),
            query: None,
        }
    }

    /// Reads this frame's joints of every agent that has walked (call after each
    /// `app.update()`).
    pub fn observe(&mut self, world: &mut World) {
        let query = self.query.get_or_insert_with(|| world.query());
        let clips = world.resource::<Assets<BaseClip>>();
        for (e, w, pose) in query.iter(world) {
            if self.ignored.contains(&e) {
                continue;
            }
            let Some(clip) = w.clip.and_then(|k| clips.get(k.id)) else {
                continue;
            };
            if !w.is_started() || pose.world.positions.len() != clip.cycle().skeleton().len() {
                continue;
            }
            let points = foot_points(clip, pose, w.scale());
            self.depth
                .observe(clip, &points, pose.ground().unwrap_or(0.0), w.scale());
            self.checks
                .entry(e)
                .or_insert_with(|| PlantCheck::new(FOOT_POINTS, self.params))
                .push(w.time_step(), &points);
        }
    }

    /// Leaves an agent out (one walking on the spot, say).
    pub fn ignore(&mut self, agent: Entity) {
        self.ignored.insert(agent);
        self.checks.remove(&agent);
    }

    /// The report over every agent's plants that have ended so far.
    pub fn report_so_far(&self) -> PlantReport {
        let mut entities: Vec<Entity> = self.checks.keys().copied().collect();
        entities.sort();
        entities.iter().fold(PlantReport::default(), |acc, e| {
            acc.merge(
                &self
                    .checks
                    .get(e)
                    .map(PlantCheck::report)
                    .unwrap_or_default(),
            )
        })
    }

    /// Forgets the lowest heights of one agent's feet (after moving it to another ground).
    pub fn reset_ground(&mut self, agent: Entity) {
        if let Some(c) = self.checks.get_mut(&agent) {
            c.reset_ground();
        }
    }

    /// The report of one agent so far (plants still in progress are not counted yet).
    pub fn agent_report(&self, agent: Entity) -> Option<PlantReport> {
        self.checks.get(&agent).map(PlantCheck::report)
    }

    /// The agent with the fastest slide so far, and its report.
    pub fn worst_agent(&self) -> Option<(Entity, PlantReport)> {
        let mut entities: Vec<Entity> = self.checks.keys().copied().collect();
        entities.sort();
        entities
            .into_iter()
            .map(|e| (e, self.checks[&e].report()))
            .max_by(|a, b| a.1.worst_slide_mps.total_cmp(&b.1.worst_slide_mps))
    }

    /// Ends the plants in progress and returns the report over every agent.
    pub fn finish(&mut self) -> PlantReport {
        let mut entities: Vec<Entity> = self.checks.keys().copied().collect();
        entities.sort();
        entities.iter().fold(PlantReport::default(), |acc, e| {
            acc.merge(
                &self
                    .checks
                    .get_mut(e)
                    .map(PlantCheck::finish)
                    .unwrap_or_default(),
            )
        })
    }

    /// How far the feet went under the floor so far, over every agent and frame watched.
    pub fn floor_depth(&self) -> FloorDepth {
        self.depth
    }

    /// Agents watched.
    pub fn agents(&self) -> usize {
        self.checks.len()
    }
}

impl Default for CrowdPlantCheck {
    fn default() -> CrowdPlantCheck {
        CrowdPlantCheck::new(PlantCheckParams::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point at its flat height is not under; one 6 mm lower is, and only balls count as
    /// balls; a foot of twice the size stands twice as high.
    #[test]
    fn floor_depth_measures_each_point_against_its_own_flat_height() {
        let clip = BaseClip::from_file(crate::asset_path(crate::SHIPPED_CLIP)).unwrap();
        let cycle = clip.cycle();
        let flat = |k: usize, scale: f32| {
            let (side, support) = FOOT_POINT_ROLES[k];
            Vec3::Y * (cycle.flat_above_floor(side, support) * scale)
        };
        let mut d = FloorDepth::default();
        d.observe(&clip, &std::array::from_fn(|k| flat(k, 1.0)), 0.0, 1.0);
        assert_eq!((d.point_frames, d.under_5mm), (4, 0));
        assert!(d.deepest_m < 1e-6, "{d:?}");
        // On a floor 1 m up, the left ball 6 mm under, the right heel 4 mm under.
        let mut points: [Vec3; FOOT_POINTS] = std::array::from_fn(|k| flat(k, 1.0) + Vec3::Y);
        points[1].y -= 0.006;
        points[2].y -= 0.004;
        d.observe(&clip, &points, 1.0, 1.0);
        assert_eq!((d.point_frames, d.under_5mm, d.balls_under_5mm), (8, 1, 1));
        assert!((d.deepest_m - 0.006).abs() < 1e-4, "{d:?}");
        assert!((d.under_5mm_share() - 0.125).abs() < 1e-9);
        // At twice the size the points at once-size flat heights are under theirs.
        let mut big = FloorDepth::default();
        big.observe(&clip, &std::array::from_fn(|k| flat(k, 1.0)), 0.0, 2.0);
        let highest_flat = (0..FOOT_POINTS).map(|k| flat(k, 1.0).y).fold(0.0, f32::max);
        assert!(
            highest_flat > 0.01,
            "the clip's balls stand 16 and 24 mm up"
        );
        assert!((big.deepest_m - highest_flat).abs() < 1e-6, "{big:?}");
        assert!(big.under_5mm > 0, "{big:?}");
    }
}
