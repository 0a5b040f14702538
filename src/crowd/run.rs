//! Walking a [`Scene`] headless and measuring it from its output only: where each agent's
//! ground point went (the trajectories a researcher would load), its joints (the feet checked
//! by [`crate::ecs::feet::CrowdPlantCheck`], never the lock's anchors), and the scenario's
//! criterion.

use bevy::prelude::*;
use glam::Vec2;

use super::avoidance::{Avoidance, Pedestrian, SpeedModel};
use super::geometry::Walls;
use super::route::Destination;
use super::scenario::{RING_RADII_M, ScenarioKind, Scene};
use super::{CrowdAgent, CrowdConfig, CrowdDynamics, CrowdPlugin, Goal};
use crate::age::model::norm_speed;
use crate::ecs::feet::{CrowdPlantCheck, FloorDepth};
use crate::ecs::{AgeSpec, AgeWalk, BaseClip, WalkSteering, Walker, WalkerPose};
use crate::gait::PlantReport;
use crate::motion::pose::ModelPose;
use crate::motion::skeleton::Skeleton;

/// Which agent of a scene: its id (its index in the scene, or the plaza's agent index).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScenarioAgent {
    /// The id written to the trajectories.
    pub id: u32,
    /// Its group (see [`super::scenario::Spawn::group`]).
    pub group: u8,
}

/// How to walk a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Frames per second of the simulation (and of the recording).
    pub fps: f32,
    /// Keep the joints of the agents with the lowest ids, this many (for their BVH).
    pub keep_joints: usize,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
}

impl Default for RunOptions {
    fn default() -> RunOptions {
        RunOptions {
            fps: 60.0,
            keep_joints: 0,
            threads: None,
        }
    }
}

/// What a run left: every agent's ground point per frame, the kept agents' joints, and the
/// planted-foot check.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Frames per second.
    pub fps: f32,
    /// Agent ids, ascending; the index into the other per-agent vectors.
    pub ids: Vec<u32>,
    /// Groups per agent.
    pub groups: Vec<u8>,
    /// Ages per agent.
    pub ages: Vec<f32>,
    /// Each agent's free speed (m/s), as its walk reports it at the end.
    pub free_speeds: Vec<f32>,
    /// Per agent, per frame: the ground point under the pelvis (ground x, ground y = Bevy X,
    /// Z; z = Bevy Y, the ground height).
    pub tracks: Vec<Vec<Vec3>>,
    /// Body radii (m).
    pub radii: Vec<f32>,
    /// For the kept agents (the first `keep_joints` ids): the skeleton at the agent's size and
    /// its joints per frame.
    pub joints: Vec<(u32, Skeleton, Vec<ModelPose>)>,
    /// The independent planted-foot check over every agent.
    pub feet: PlantReport,
    /// How far the feet went under the floor, over every agent.
    pub floor_depth: FloorDepth,
    /// The walls.
    pub walls: Walls,
}

impl Outcome {
    /// Frames recorded.
    pub fn frames(&self) -> usize {
        self.tracks.first().map_or(0, Vec::len)
    }
}

/// Sets a world up for `scene`: its walls in [`CrowdDynamics`], the plaza's agent count in
/// [`CrowdConfig`] (0 for the other scenarios) and its agents, each with a [`ScenarioAgent`]
/// and a [`Goal`]. The world needs the [`CrowdPlugin`] and the walk plugin.
pub fn spawn_scene(world: &mut World, scene: &Scene) {
    let mut dynamics = CrowdDynamics::with_walls(scene.walls.clone());
    // The plaza's model is the demo's; the standard scenarios use the model's defaults.
    if scene.kind == ScenarioKind::Plaza {
        dynamics.model = SpeedModel::plaza();
    }
    dynamics.model.repulsion = scene.repulsion;
    dynamics.steering = scene.steering;
    dynamics.detour = scene.detour;
    world.insert_resource(dynamics);
    world.insert_resource(CrowdConfig {
        agents: scene.plaza_agents,
        half_size: scene.plaza_half_size,
        seed: scene.seed,
        ..CrowdConfig::default()
    });
    for (i, s) in scene.spawns.iter().enumerate() {
        world.spawn((
            ScenarioAgent {
                id: i as u32,
                group: s.group,
            },
            AgeWalk::from_age_spec(AgeSpec {
                years: s.age,
                sex: s.sex,
                seed: Some(scene.seed.wrapping_mul(7919).wrapping_add(i as u64)),
            }),
            Walker::at_phase(s.phase),
            WalkSteering::towards(s.heading),
            Goal(s.destination.clone()),
            Transform::from_xyz(s.position.x, 0.0, s.position.y)
                .with_rotation(Quat::from_rotation_y(s.heading)),
        ));
    }
}

/// Walks `scene` on `clip` and records it.
pub fn run(scene: &Scene, clip: BaseClip, options: &RunOptions) -> Outcome {
    let fps = options.fps.clamp(10.0, 240.0);
    let mut app =
        crate::ecs::headless_app_with_threads(clip, 1.0 / f64::from(fps), options.threads);
    app.add_plugins(CrowdPlugin);
    spawn_scene(app.world_mut(), scene);
    let dynamics = app.world().resource::<CrowdDynamics>();
    let (walls, radius) = (dynamics.walls.clone(), dynamics.radius);
    let frames = (scene.seconds * fps).round() as usize;
    let mut feet = CrowdPlantCheck::default();
    let mut order: Vec<(u32, u8, f32, Entity)> = Vec::new();
    let mut tracks: Vec<Vec<Vec3>> = Vec::new();
    let mut joints: Vec<(u32, Skeleton, Vec<ModelPose>)> = Vec::new();
    for f in 0..frames {
        app.update();
        if f == 0 {
            let world = app.world_mut();
            let mut q = world.query::<(Entity, Option<&ScenarioAgent>, Option<&CrowdAgent>)>();
            order = q
                .iter(world)
                .filter_map(|(e, s, c)| match (s, c) {
                    (Some(s), _) => Some((s.id, s.group, scene.spawns[s.id as usize].age, e)),
                    (None, Some(c)) => Some((c.index, 0, c.age, e)),
                    _ => None,
                })
                .collect();
            order.sort_by_key(|o| o.0);
            tracks = vec![Vec::with_capacity(frames); order.len()];
        }
        feet.observe(app.world_mut());
        let world = app.world();
        for (k, &(id, _, _, e)) in order.iter().enumerate() {
            let t = world
                .get::<Transform>(e)
                .map_or(Vec3::NAN, |t| t.translation);
            tracks[k].push(Vec3::new(t.x, t.z, t.y));
            if k < options.keep_joints {
                let (Some(pose), Some(w)) = (world.get::<WalkerPose>(e), world.get::<Walker>(e))
                else {
                    continue;
                };
                if joints.len() <= k {
                    let clips = world.resource::<Assets<BaseClip>>();
                    let Some(clip) = w.clip_id().and_then(|id| clips.get(id)) else {
                        continue;
                    };
                    let mut skel = clip.cycle().skeleton().clone();
                    skel.scale(w.scale());
                    joints.push((id, skel, Vec::with_capacity(frames)));
                }
                joints[k].2.push(pose.world.clone());
            }
        }
    }
    let world = app.world();
    let free_speeds = order
        .iter()
        .map(|o| world.get::<Walker>(o.3).map_or(0.0, Walker::free_speed))
        .collect();
    let radii = order
        .iter()
        .map(|o| radius * world.get::<Walker>(o.3).map_or(1.0, |w| w.scale()))
        .collect();
    Outcome {
        fps,
        ids: order.iter().map(|o| o.0).collect(),
        groups: order.iter().map(|o| o.1).collect(),
        ages: order.iter().map(|o| o.2).collect(),
        free_speeds,
        tracks,
        radii,
        joints,
        floor_depth: feet.floor_depth(),
        feet: feet.finish(),
        walls,
    }
}

/// One figure of a report.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// What it is, e.g. `free speed`.
    pub name: String,
    /// Its value, as printed.
    pub value: String,
}

/// A scenario's figures and whether its criterion held.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Report {
    /// The figures, in order.
    pub figures: Vec<Figure>,
    /// The criteria checked: what, and whether it held.
    pub checks: Vec<(String, bool)>,
}

impl Report {
    fn figure(&mut self, name: &str, value: impl std::fmt::Display) {
        self.figures.push(Figure {
            name: name.to_string(),
            value: value.to_string(),
        });
    }

    fn check(&mut self, what: impl Into<String>, ok: bool) {
        self.checks.push((what.into(), ok));
    }

    /// Whether every criterion held.
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.1)
    }

    /// The figure named `name`, if there is one.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.figures
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.value.as_str())
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for fig in &self.figures {
            writeln!(f, "{}: {}", fig.name, fig.value)?;
        }
        for (what, ok) in &self.checks {
            writeln!(f, "{} {what}", if *ok { "ok  " } else { "FAIL" })?;
        }
        write!(
            f,
            "criterion: {}",
            if self.passed() { "holds" } else { "fails" }
        )
    }
}

/// Body overlaps, from the tracks: in how many agent-frames the agent's centre is closer to
/// another's than the sum of their radii, and by how much.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlaps {
    /// Agent-frames overlapping any other body, as a share of all agent-frames.
    pub share: f32,
    /// Agent-frames overlapping another body by more than 50 mm, as a share of all.
    pub over_50mm_share: f32,
    /// Agent-frames overlapping another body by more than 100 mm, as a share of all.
    pub over_100mm_share: f32,
    /// The deepest overlap (m).
    pub deepest_m: f32,
}

/// The [`Overlaps`] of an outcome's tracks (each agent-frame counted once, by its deepest
/// overlap).
pub fn overlaps(out: &Outcome) -> Overlaps {
    let mut index = Avoidance::default();
    let mut peds = Vec::with_capacity(out.ids.len());
    let (mut hit, mut over_50, mut over_100, mut total, mut deepest) =
        (0usize, 0usize, 0usize, 0usize, 0.0f32);
    for f in 0..out.frames() {
        peds.clear();
        peds.extend(out.tracks.iter().zip(&out.radii).map(|(t, &r)| Pedestrian {
            position: t[f].truncate(),
            radius: r,
            free_speed: 0.0,
            desired: Vec2::ZERO,
            velocity: Vec2::ZERO,
            facing: Vec2::ZERO,
            stop_at: None,
        }));
        index.index(&peds, 1.0);
        for i in 0..peds.len() {
            // The deepest overlap with another body (0 for none).
            let mut depth = 0.0f32;
            index.for_each_near(peds[i].position, |j| {
                if j != i {
                    let gap = peds[i].position.distance(peds[j].position)
                        - (peds[i].radius + peds[j].radius);
                    depth = depth.max(-gap);
                }
            });
            if depth > 0.0 {
                hit += 1;
                over_50 += usize::from(depth > 0.05);
                over_100 += usize::from(depth > 0.1);
                deepest = deepest.max(depth);
            }
            total += 1;
        }
    }
    let share = |n: usize| n as f32 / total.max(1) as f32;
    Overlaps {
        share: share(hit),
        over_50mm_share: share(over_50),
        over_100mm_share: share(over_100),
        deepest_m: deepest,
    }
}

/// How smoothly the agents' ground points move, from the tracks: the second difference of each
/// track over three frames in a row, `|(p₂ − p₁) − (p₁ − p₀)|` along the ground (the change of
/// a frame's step; at 60 frames a second a walk's own sway makes about 1 mm, a visible pop or
/// shimmy 5 mm and more).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jolts {
    /// Agent-frames whose second difference is over 5 mm, as a share of those measured.
    pub over_5mm_share: f32,
    /// The largest second difference (m).
    pub worst_m: f32,
}

/// The ground points' second differences ([`Jolts`]); frames with a non-finite point are left
/// out.
pub fn jolts(out: &Outcome) -> Jolts {
    let (mut measured, mut over, mut worst) = (0usize, 0usize, 0.0f32);
    for track in &out.tracks {
        for w in track.windows(3) {
            let d = (w[2] - w[1]) - (w[1] - w[0]);
            let j = Vec2::new(d.x, d.y).length();
            if !j.is_finite() {
                continue;
            }
            measured += 1;
            over += usize::from(j > 5e-3);
            worst = worst.max(j);
        }
    }
    Jolts {
        over_5mm_share: over as f32 / measured.max(1) as f32,
        worst_m: worst,
    }
}

/// How the bodies met the walls, from the tracks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContacts {
    /// Steps of a centre that cross a wall.
    pub crossings: usize,
    /// The closest a centre came to a wall (m; infinite without walls).
    pub closest_m: f32,
    /// Agent-frames in which the body (a disc of the agent's radius about its centre) reaches
    /// into a wall, as a share of all agent-frames.
    pub into_wall_share: f32,
    /// The deepest a body reached into a wall (m): its radius less its centre's distance.
    pub deepest_into_m: f32,
}

/// Wall crossings, the closest a centre came to a wall and how often and how deep bodies
/// reached into walls.
pub fn wall_contacts(out: &Outcome) -> WallContacts {
    let mut c = WallContacts {
        crossings: 0,
        closest_m: f32::INFINITY,
        into_wall_share: 0.0,
        deepest_into_m: 0.0,
    };
    let (mut into, mut total) = (0usize, 0usize);
    for (track, &radius) in out.tracks.iter().zip(&out.radii) {
        for w in track.windows(2) {
            let (p, q) = (w[0].truncate(), w[1].truncate());
            if out
                .walls
                .near(p)
                .iter()
                .any(|&k| out.walls.segment(k).intersects(p, q))
            {
                c.crossings += 1;
            }
            total += 1;
            if let Some((_, d)) = out.walls.nearest(q) {
                c.closest_m = c.closest_m.min(d);
                if d < radius {
                    into += 1;
                    c.deepest_into_m = c.deepest_into_m.max(radius - d);
                }
            }
        }
    }
    c.into_wall_share = into as f32 / total.max(1) as f32;
    c
}

/// Where the agents end against where they were going: each agent's last tracked ground point
/// against the end of its route, for the agents whose route ends at a point (where they mean to
/// stand), from the tracks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalEnds {
    /// How many agents end at a goal point.
    pub agents: usize,
    /// The median distance (m) from its goal at the end.
    pub median_m: f32,
    /// Nine in ten end within this (m).
    pub p90_m: f32,
    /// How many end more than 0.5 m from it (short, past or stuck on the way).
    pub over_half_m: usize,
}

/// The [`GoalEnds`] of a run, or `None` where no agent's route ends at a point.
pub fn goal_ends(scene: &Scene, out: &Outcome) -> Option<GoalEnds> {
    let mut misses: Vec<f32> = out
        .ids
        .iter()
        .zip(&out.tracks)
        .filter_map(|(&id, track)| {
            let spawn = scene.spawns.get(id as usize)?;
            let Destination::Route(route) = &spawn.destination else {
                return None;
            };
            let end = route.end_point()?;
            let last = track.last()?.truncate();
            last.is_finite().then(|| last.distance(end))
        })
        .collect();
    if misses.is_empty() {
        return None;
    }
    misses.sort_by(f32::total_cmp);
    let at = |q: f32| misses[((misses.len() - 1) as f32 * q).round() as usize];
    Some(GoalEnds {
        agents: misses.len(),
        median_m: at(0.5),
        p90_m: at(0.9),
        over_half_m: misses.iter().filter(|&&m| m > 0.5).count(),
    })
}

/// When a track first crosses `x = at` going the way of `sign` (seconds, interpolated).
fn crossing_time(track: &[Vec3], fps: f32, at: f32, sign: f32) -> Option<f32> {
    track.windows(2).enumerate().find_map(|(f, w)| {
        let (a, b) = ((w[0].x - at) * sign, (w[1].x - at) * sign);
        (a < 0.0 && b >= 0.0).then(|| (f as f32 + a / (a - b)) / fps)
    })
}

/// Measures `out` by its scenario's criteria.
pub fn evaluate(scene: &Scene, out: &Outcome) -> Report {
    let mut r = Report::default();
    let n = out.ids.len().max(1) as f32;
    let mean_free = out.free_speeds.iter().sum::<f32>() / n;
    r.figure("agents", out.ids.len());
    r.figure("seconds", format!("{:.1}", out.frames() as f32 / out.fps));
    r.figure("free speed", format!("{mean_free:.3} m/s"));
    let fps = out.fps;
    match scene.kind {
        ScenarioKind::Rimea1 => {
            let t = &out.tracks[0];
            let times = (
                crossing_time(t, fps, 0.0, 1.0),
                crossing_time(t, fps, 40.0, 1.0),
            );
            let expected = 40.0 / out.free_speeds[0];
            r.figure("expected time", format!("{expected:.2} s"));
            match times {
                (Some(a), Some(b)) => {
                    let took = b - a;
                    r.figure("corridor time", format!("{took:.2} s"));
                    r.figure("time ratio", format!("{:.3}", took / expected));
                    r.check(
                        format!("walked 40 m in {took:.2} s, within 5 % of {expected:.2} s"),
                        (took / expected - 1.0).abs() <= 0.05,
                    );
                }
                _ => r.check("walked the corridor", false),
            }
        }
        ScenarioKind::Ring => {
            let fd = ring_speed(out, (scene.seconds - 30.0).max(scene.seconds * 0.4));
            let rho = scene.density.unwrap_or(0.0);
            let weidmann = super::weidmann_ratio(rho);
            r.figure("density", format!("{rho:.2} /m2"));
            r.figure("sector density", format!("{:.2} /m2", fd.sector_density));
            r.figure("mean speed", format!("{:.3} m/s", fd.mean_speed));
            let ratio = fd.mean_speed / mean_free;
            r.figure("speed ratio", format!("{ratio:.3}"));
            r.figure("weidmann ratio", format!("{weidmann:.3}"));
            if (0.5..=3.0).contains(&rho) {
                r.check(
                    format!("speed ratio {ratio:.3} within 15 % of Weidmann's {weidmann:.3}"),
                    (ratio / weidmann - 1.0).abs() <= 0.15,
                );
            }
        }
        ScenarioKind::Rimea6 => {
            // Past y = 10 is round the corner (the walls allow no other way there). Not also
            // x > 10: beyond the leg's open end (y 12) agents crowd round the goal point, and
            // one pushed to x 9.4 there was counted as not round (rimea6 showed 19 of 20 on
            // seeds 1-3 for it, until 2026-12-22).
            let round = out
                .tracks
                .iter()
                .filter(|t| t.last().is_some_and(|p| p.y > 10.0))
                .count();
            r.figure("round the corner", round);
            r.check(
                format!("{round} of {} round the corner", out.ids.len()),
                round == out.ids.len(),
            );
        }
        ScenarioKind::Rimea7 => {
            // The age model gives each age the clip's own speed times the norm's ratio for that
            // age (Bohannon & Andrews 2011): the free speed. Each agent must walk at it, and
            // the free speeds must keep the norm's ratios between ages.
            let mut worst: f32 = 0.0;
            let mut missing = 0;
            let realised: Vec<Option<f32>> = out
                .tracks
                .iter()
                .map(|t| {
                    match (
                        crossing_time(t, fps, 0.0, 1.0),
                        crossing_time(t, fps, 40.0, 1.0),
                    ) {
                        (Some(a), Some(b)) if b > a => Some(40.0 / (b - a)),
                        _ => None,
                    }
                })
                .collect();
            for (k, v) in realised.iter().enumerate() {
                match v {
                    Some(v) => worst = worst.max((v / out.free_speeds[k] - 1.0).abs()),
                    None => missing += 1,
                }
            }
            // The realised speeds' ratios to the youngest agent's, against the norm's.
            let mut ratio_err: f32 = 0.0;
            let young = (0..out.ages.len()).min_by(|&a, &b| out.ages[a].total_cmp(&out.ages[b]));
            if let Some(y) = young
                && let Some(vy) = realised[y]
            {
                for (k, v) in realised.iter().enumerate() {
                    if let Some(v) = v {
                        let want = norm_speed(out.ages[k], None) / norm_speed(out.ages[y], None);
                        ratio_err = ratio_err.max((v / vy / want - 1.0).abs());
                    }
                }
            }
            let scale = out
                .ages
                .iter()
                .zip(&out.free_speeds)
                .map(|(a, v)| v / norm_speed(*a, None))
                .sum::<f32>()
                / n;
            r.figure(
                "worst speed error vs free speed",
                format!("{:.1} %", worst * 100.0),
            );
            r.figure(
                "worst ratio error vs the norm",
                format!("{:.1} %", ratio_err * 100.0),
            );
            r.figure("free speed / norm", format!("{scale:.3}"));
            r.check(
                format!(
                    "each walks at its age's free speed within 5 % (worst {:.1} %)",
                    worst * 100.0
                ),
                worst <= 0.05 && missing == 0,
            );
            r.check(
                format!(
                    "the speeds walked keep the norm's ratios by age within 8 % (worst {:.1} %)",
                    ratio_err * 100.0
                ),
                ratio_err <= 0.08,
            );
            if missing > 0 {
                r.check(format!("{missing} did not walk the 40 m"), false);
            }
        }
        ScenarioKind::Counterflow => {
            let through = out
                .tracks
                .iter()
                .zip(&out.groups)
                .filter(|(t, g)| {
                    t.last()
                        .is_some_and(|p| if **g == 0 { p.x > 11.0 } else { p.x < -1.0 })
                })
                .count();
            let last = out
                .tracks
                .iter()
                .zip(&out.groups)
                .filter_map(|(t, g)| {
                    let (at, sign) = if *g == 0 { (10.0, 1.0) } else { (0.0, -1.0) };
                    crossing_time(t, fps, at, sign)
                })
                .fold(0.0f32, f32::max);
            r.figure("through", through);
            r.figure("last through after", format!("{last:.1} s"));
            r.check(
                format!("{through} of {} through the corridor", out.ids.len()),
                through == out.ids.len(),
            );
        }
        ScenarioKind::Bottleneck => {
            let mut times: Vec<f32> = out
                .tracks
                .iter()
                .filter_map(|t| crossing_time(t, fps, 0.0, 1.0))
                .collect();
            times.sort_by(f32::total_cmp);
            r.figure("through", times.len());
            if times.len() >= 10 {
                let (a, b) = (times.len() / 5, times.len() - 1 - times.len() / 5);
                let flow = (b - a) as f32 / (times[b] - times[a]).max(1e-3);
                r.figure("flow", format!("{flow:.2} /s"));
            }
            r.check(
                format!("{} of {} through the door", times.len(), out.ids.len()),
                times.len() == out.ids.len(),
            );
        }
        ScenarioKind::Plaza => {
            // Wanderers never arrive for good: one held in place for long is held by a jam.
            r.figure(
                "held for the last 10 s (within 0.5 m)",
                held_at_end(out, 10.0, 0.5),
            );
        }
    }
    let bodies = overlaps(out);
    for (name, share) in [
        ("overlapping agent-frames", bodies.share),
        ("overlapping by over 50 mm", bodies.over_50mm_share),
        ("overlapping by over 100 mm", bodies.over_100mm_share),
    ] {
        r.figure(name, format!("{:.2} %", share * 100.0));
    }
    r.figure(
        "deepest overlap",
        format!("{:.0} mm", bodies.deepest_m * 1000.0),
    );
    let walls = wall_contacts(out);
    r.figure("wall crossings", walls.crossings);
    if walls.closest_m.is_finite() {
        r.figure(
            "closest to a wall",
            format!("{:.0} mm", walls.closest_m * 1000.0),
        );
        r.figure(
            "agent-frames reaching into a wall",
            format!("{:.2} %", walls.into_wall_share * 100.0),
        );
        r.figure(
            "deepest into a wall",
            format!("{:.0} mm", walls.deepest_into_m * 1000.0),
        );
    }
    r.check("nobody crosses a wall", walls.crossings == 0);
    r.figure(
        "standing at the end (under 0.1 m in the last second)",
        standing_at_end(out, 0.1),
    );
    if let Some(ends) = goal_ends(scene, out) {
        r.figure(
            "distance from the goal at the end",
            format!(
                "{:.2} m (median; 90 % within {:.2} m)",
                ends.median_m, ends.p90_m
            ),
        );
        r.figure("ending over 0.5 m from their goal", ends.over_half_m);
    }
    let smooth = jolts(out);
    r.figure(
        "ground-point jolts over 5 mm",
        format!("{:.2} %", smooth.over_5mm_share * 100.0),
    );
    r.figure(
        "worst ground-point jolt",
        format!("{:.1} mm", smooth.worst_m * 1000.0),
    );
    let depth = &out.floor_depth;
    r.figure(
        "foot points over 5 mm under their flat height",
        format!(
            "{:.2} % (balls {:.2} %)",
            depth.under_5mm_share() * 100.0,
            depth.balls_under_5mm as f64 * 100.0 / depth.point_frames.max(1) as f64
        ),
    );
    r.figure(
        "deepest foot point under its flat height",
        format!("{:.1} mm", depth.deepest_m * 1000.0),
    );
    let slide_mm = out.feet.worst_slide_m * 1000.0;
    r.figure(
        "worst planted-foot slide",
        format!("{slide_mm:.3} mm/frame"),
    );
    r.figure(
        "worst planted-foot drift",
        format!("{:.2} mm", out.feet.worst_drift_m * 1000.0),
    );
    r.check(
        format!("planted feet slide at most 0.5 mm a frame ({slide_mm:.3})"),
        out.feet.planted_frames > 0 && slide_mm <= 0.5,
    );
    r
}

/// The ring's figures over the measured window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RingSpeed {
    /// Mean speed of the agents in the sector (m/s).
    pub mean_speed: f32,
    /// Mean density in the sector (persons/m²).
    pub sector_density: f32,
}

/// Mean speed and density in the 30° sector `0 ≤ θ < 30°` over the run after `from_s`
/// seconds; speed from each agent's displacement over half a second either side (so the
/// gait's own sway averages out).
pub fn ring_speed(out: &Outcome, from_s: f32) -> RingSpeed {
    let (r0, r1) = RING_RADII_M;
    let sector = std::f32::consts::PI / 6.0;
    let area = sector / 2.0 * (r1 * r1 - r0 * r0);
    let k = (0.5 * out.fps).round() as usize;
    let first = ((from_s * out.fps) as usize).max(k);
    let frames = out.frames();
    let (mut speed, mut count, mut samples) = (0.0f64, 0usize, 0usize);
    for f in first..frames.saturating_sub(k) {
        samples += 1;
        for t in &out.tracks {
            let p = t[f].truncate();
            let a = p.y.atan2(p.x);
            // The sector ahead of +x, the way the agents walk (towards −y).
            if !(-sector..0.0).contains(&a) {
                continue;
            }
            let v = t[f + k].truncate().distance(t[f - k].truncate()) / (2 * k) as f32 * out.fps;
            speed += f64::from(v);
            count += 1;
        }
    }
    RingSpeed {
        mean_speed: (speed / count.max(1) as f64) as f32,
        sector_density: count as f32 / samples.max(1) as f32 / area,
    }
}

/// How many agents moved less than `within` metres over the ground in the run's last second
/// (from the tracks): those who stand at the end, at their goal or blocked. A jam shows as a
/// count that grows with the run's length.
pub fn standing_at_end(out: &Outcome, within: f32) -> usize {
    let back = (out.fps.round() as usize).max(1);
    out.tracks
        .iter()
        .filter(|t| {
            t.len() > back && {
                let (a, b) = (t[t.len() - 1 - back], t[t.len() - 1]);
                let moved = Vec2::new(b.x - a.x, b.y - a.y).length();
                moved.is_finite() && moved < within
            }
        })
        .count()
}

/// Agents whose ground point stayed within `within` metres of where it was `seconds` before the
/// end, all the way since (0 for a run shorter than that): those a jam holds.
pub fn held_at_end(out: &Outcome, seconds: f32, within: f32) -> usize {
    let back = (out.fps * seconds).round().max(1.0) as usize;
    out.tracks
        .iter()
        .filter(|t| {
            t.len() > back && {
                let from = t[t.len() - 1 - back];
                t[t.len() - 1 - back..].iter().all(|p| {
                    let moved = Vec2::new(p.x - from.x, p.y - from.y).length();
                    moved.is_finite() && moved < within
                })
            }
        })
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_at_the_end_counts_who_never_left_the_spot_over_the_time() {
        // 3 s at 60 /s: the first stands; the others go 0.4, 0.3 and 0.6 m away and back.
        let there_and_back = |d: f32| -> Vec<Vec3> {
            (0..=180)
                .map(|k| {
                    let s = 1.0 - (k as f32 / 90.0 - 1.0).abs();
                    Vec3::new(d * s, 0.0, 0.0)
                })
                .collect()
        };
        let mut out = two_apart(&[0.5; 181]);
        out.tracks[1] = there_and_back(0.4);
        out.tracks.push(there_and_back(0.3));
        out.tracks.push(there_and_back(0.6));
        assert_eq!(held_at_end(&out, 3.0, 0.5), 3);
        assert_eq!(held_at_end(&out, 3.0, 0.35), 2);
        // Over the last second alone the fourth moved at most 0.4 m from where it was then.
        assert_eq!(held_at_end(&out, 1.0, 0.5), 4);
        // Too short a run to tell: nobody.
        assert_eq!(held_at_end(&out, 4.0, 0.5), 0);
    }

    #[test]
    fn standing_at_the_end_counts_who_moved_under_the_distance_in_the_last_second() {
        // 61 frames at 60 /s: the first stands, the second walks 5 mm a frame (0.3 m in the
        // last second), a third steps 2 mm a frame (0.12 m) and only counts at 0.15 m.
        let mut out = two_apart(&[0.5; 61]);
        out.tracks[1] = (0..61)
            .map(|k| Vec3::new(0.005 * k as f32, 0.5, 0.0))
            .collect();
        out.tracks.push(
            (0..61)
                .map(|k| Vec3::new(0.0, 0.002 * k as f32, 0.0))
                .collect(),
        );
        assert_eq!(standing_at_end(&out, 0.1), 1);
        assert_eq!(standing_at_end(&out, 0.15), 2);
        // Too short a run to tell: nobody.
        let short = two_apart(&[0.5; 30]);
        assert_eq!(standing_at_end(&short, 0.1), 0);
    }

    /// Two agents side by side, their centres `gaps` (m) apart frame by frame.
    fn two_apart(gaps: &[f32]) -> Outcome {
        Outcome {
            fps: 60.0,
            ids: vec![0, 1],
            groups: vec![0, 0],
            ages: vec![25.0; 2],
            free_speeds: vec![1.3; 2],
            tracks: vec![
                vec![Vec3::ZERO; gaps.len()],
                gaps.iter().map(|&g| Vec3::new(0.0, g, 0.0)).collect(),
            ],
            radii: vec![0.17, 0.2],
            joints: Vec::new(),
            feet: PlantReport::default(),
            floor_depth: FloorDepth::default(),
            walls: Walls::default(),
        }
    }

    #[test]
    fn overlaps_count_each_agent_frame_by_its_depth() {
        // Sum of radii 0.37: apart, touching, 30 mm, 60 mm and 150 mm in.
        let o = overlaps(&two_apart(&[0.5, 0.37, 0.34, 0.31, 0.22]));
        // Both agents overlap in the last three frames: 6 of 10 agent-frames.
        assert!((o.share - 0.6).abs() < 1e-6, "{o:?}");
        assert!((o.over_50mm_share - 0.4).abs() < 1e-6, "{o:?}");
        assert!((o.over_100mm_share - 0.2).abs() < 1e-6, "{o:?}");
        assert!((o.deepest_m - 0.15).abs() < 1e-5, "{o:?}");
    }

    #[test]
    fn jolts_find_a_pop_in_a_steady_walk() {
        // One agent standing, the other walking 20 mm a frame along y with one point 8 mm out
        // of line: the three second differences about it are 8, 16 and 8 mm; the height (z)
        // does not count.
        let mut out = two_apart(&[0.5; 10]);
        out.tracks[1] = (0..10)
            .map(|k| Vec3::new(0.0, 0.02 * k as f32, 0.3 * k as f32))
            .collect();
        out.tracks[1][5].x = 0.008;
        out.tracks[0][3] = Vec3::NAN;
        let j = jolts(&out);
        // Measured: the standing agent's 8 windows less the 3 holding its NaN frame, and the
        // walker's 8: 13, of which 3 are over 5 mm.
        assert!((j.worst_m - 0.016).abs() < 1e-6, "{j:?}");
        assert!((j.over_5mm_share - 3.0 / 13.0).abs() < 1e-6, "{j:?}");
    }
}
