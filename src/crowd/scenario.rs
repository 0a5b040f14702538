//! The standard test scenarios of pedestrian dynamics, as scenes: walls, who starts where, of
//! what age, going where, and for how long. [`super::run`] walks a scene and measures it.
//!
//! | name | what | criterion |
//! |---|---|---|
//! | `rimea1` | one agent of 25 in a 40 × 2 m corridor (RiMEA test 1) | walks it in 40 m over its free speed, ±5 % |
//! | `ring` | an annulus 10–14 m filled to a density, walking counter-clockwise | speed over the last 30 of 50 s in a 30° sector within 15 % of Weidmann (0.5–3 /m²), falling with density |
//! | `rimea6` | 20 agents round a 2 m wide left corner (RiMEA test 6) | nobody crosses a wall, everybody round |
//! | `rimea7` | 50 agents aged 20–80 down a 40 m corridor, each in its lane (RiMEA test 7) | each one's speed within 5 % of its age norm |
//! | `counterflow` | two groups of 20 through a 10 × 2 m corridor from opposite ends | everybody through |
//! | `bottleneck` | 50 agents through a 1 m door | everybody through |
//! | `plaza` | the demo's crowd | feet and walls |
//!
//! Every scenario also holds the planted feet (≤ 0.5 mm per frame, measured from the joints)
//! and nobody crosses a wall. Coordinates are ground coordinates: x, y = Bevy's X, Z (m).

use glam::Vec2;

use super::Steering;
use super::avoidance::{Repulsion, SpeedModel};
use super::geometry::{self, Segment};
use super::route::{Destination, Route};
use crate::age::Sex;

/// The scenarios by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// RiMEA test 1: one agent down a corridor.
    Rimea1,
    /// The fundamental diagram on a ring.
    Ring,
    /// RiMEA test 6: a corner.
    Rimea6,
    /// RiMEA test 7: speeds by age.
    Rimea7,
    /// Two groups crossing a corridor.
    Counterflow,
    /// A door 1 m wide.
    Bottleneck,
    /// The demo's plaza.
    Plaza,
}

impl ScenarioKind {
    /// Every scenario, in the table's order.
    pub const ALL: [ScenarioKind; 7] = [
        ScenarioKind::Rimea1,
        ScenarioKind::Ring,
        ScenarioKind::Rimea6,
        ScenarioKind::Rimea7,
        ScenarioKind::Counterflow,
        ScenarioKind::Bottleneck,
        ScenarioKind::Plaza,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Rimea1 => "rimea1",
            ScenarioKind::Ring => "ring",
            ScenarioKind::Rimea6 => "rimea6",
            ScenarioKind::Rimea7 => "rimea7",
            ScenarioKind::Counterflow => "counterflow",
            ScenarioKind::Bottleneck => "bottleneck",
            ScenarioKind::Plaza => "plaza",
        }
    }
}

impl std::str::FromStr for ScenarioKind {
    type Err = String;
    fn from_str(s: &str) -> Result<ScenarioKind, String> {
        ScenarioKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                let names: Vec<&str> = ScenarioKind::ALL.iter().map(|k| k.name()).collect();
                format!(
                    "no scenario named {s:?}; the scenarios: {}",
                    names.join(", ")
                )
            })
    }
}

impl std::fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The ring's geometry: inner and outer radius (m).
pub const RING_RADII_M: (f32, f32) = (10.0, 14.0);

/// The densities of the fundamental diagram (persons/m²).
pub const RING_DENSITIES: [f32; 5] = [0.5, 1.0, 2.0, 3.0, 4.0];

/// The ring's walkable area (m²).
pub fn ring_area() -> f32 {
    let (a, b) = RING_RADII_M;
    std::f32::consts::PI * (b * b - a * a)
}

/// What can be changed about a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioOptions {
    /// Number of agents (the scenario's own by default; for the ring, this sets the density).
    pub agents: Option<usize>,
    /// Density for the ring (persons/m², default 1); for the plaza, the density its agents
    /// fill it to (its size follows; by default the demo's 50 m square).
    pub density: Option<f32>,
    /// Simulated seconds (the scenario's own by default).
    pub seconds: Option<f32>,
    /// Seed of every random choice.
    pub seed: u64,
    /// Ages drawn uniformly from this range instead of the scenario's own.
    pub ages: Option<(f32, f32)>,
    /// How neighbours turn the agents (the default's [`SpeedModel::default`]'s).
    pub repulsion: Option<Repulsion>,
    /// Which steering (default: the speed model). The former separation rule knows no
    /// walls, so only the plaza (whose benches stand outside its walking area) takes it.
    pub steering: Option<Steering>,
    /// Whether the plaza's wanderers route round people standing in their way (default on;
    /// off to compare, see [`super::detour`]).
    pub detour: bool,
}

impl Default for ScenarioOptions {
    fn default() -> ScenarioOptions {
        ScenarioOptions {
            agents: None,
            density: None,
            seconds: None,
            seed: 1,
            ages: None,
            repulsion: None,
            steering: None,
            detour: true,
        }
    }
}

/// Why a scene cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// A value out of its range.
    #[error("{what} must be {range}; got {value}")]
    OutOfRange {
        /// The option.
        what: &'static str,
        /// The range, in words.
        range: &'static str,
        /// What was given.
        value: f32,
    },
    /// The agents do not fit in the start area.
    #[error("{agents} agents do not fit in the start area of {scenario} (at most {fit})")]
    TooMany {
        /// The scenario.
        scenario: ScenarioKind,
        /// Asked for.
        agents: usize,
        /// What fits.
        fit: usize,
    },
    /// The separation rule asked for a scenario with walls.
    #[error(
        "{scenario} has walls and the separation rule knows none: only the plaza can use it \
         (--steering speed-model for the others)"
    )]
    SteeringWithoutWalls {
        /// The scenario.
        scenario: ScenarioKind,
    },
}

/// One agent at the start.
#[derive(Clone, Debug, PartialEq)]
pub struct Spawn {
    /// Ground position (m).
    pub position: Vec2,
    /// Heading (radians about +Y, 0 along +Z).
    pub heading: f32,
    /// Age in years.
    pub age: f32,
    /// Sex for the speed norms (`None`: their mean).
    pub sex: Option<Sex>,
    /// Where it goes.
    pub destination: Destination,
    /// Its gait phase at the start, 0–1.
    pub phase: f32,
    /// Its group (counterflow: 0 goes +x, 1 goes −x; otherwise 0).
    pub group: u8,
}

/// A scenario ready to walk.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Which.
    pub kind: ScenarioKind,
    /// Walls and obstacles.
    pub walls: Vec<Segment>,
    /// The agents (empty for the plaza, whose crowd spawns itself from `plaza_agents`).
    pub spawns: Vec<Spawn>,
    /// The plaza's agent count.
    pub plaza_agents: usize,
    /// The plaza is the square ±this (m) round the origin.
    pub plaza_half_size: f32,
    /// Simulated seconds.
    pub seconds: f32,
    /// The ring's density asked for (persons/m²).
    pub density: Option<f32>,
    /// The seed.
    pub seed: u64,
    /// How neighbours turn the agents.
    pub repulsion: Repulsion,
    /// Which steering.
    pub steering: Steering,
    /// Whether the plaza's wanderers route round people standing in their way.
    pub detour: bool,
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// How far a gate's ends stay from the walls beside it (m): a body's radius and a margin.
const GATE_INSET_M: f32 = 0.3;

/// A gate across an opening at `x` from `y = −half_width` to `half_width` (m), short of its
/// walls by [`GATE_INSET_M`].
fn across(x: f32, half_width: f32) -> Segment {
    let h = (half_width - GATE_INSET_M).max(0.0);
    Segment::new(Vec2::new(x, -h), Vec2::new(x, h))
}

fn heading_of(d: Vec2) -> f32 {
    d.x.atan2(d.y)
}

/// `n` points inside a region (`inside`, within the box `lo`–`hi`) on a jittered hexagonal
/// lattice as dense as needed, in random order; `None` if they do not fit at least `min_gap`
/// apart.
fn fill(
    lo: Vec2,
    hi: Vec2,
    inside: impl Fn(Vec2) -> bool,
    n: usize,
    min_gap: f32,
    rng: &mut Rng,
) -> Option<Vec<Vec2>> {
    if n == 0 {
        return Some(Vec::new());
    }
    // Start from the spacing that fills the box's area and shrink until enough points fit.
    let area = (hi - lo).x * (hi - lo).y;
    let mut a = (2.0 * area / (3f32.sqrt() * n as f32)).sqrt() * 1.2;
    while a >= min_gap {
        let mut pts = Vec::new();
        let dy = a * 3f32.sqrt() / 2.0;
        let mut row = 0;
        let mut y = lo.y + dy * 0.5;
        while y <= hi.y {
            let mut x = lo.x + if row % 2 == 0 { a * 0.5 } else { a };
            while x <= hi.x {
                let p = Vec2::new(x, y);
                if inside(p) {
                    pts.push(p);
                }
                x += a;
            }
            y += dy;
            row += 1;
        }
        if pts.len() >= n {
            // A random subset, jittered by a fraction of the free gap.
            for i in (1..pts.len()).rev() {
                let j = ((rng.next() * (i + 1) as f32) as usize).min(i);
                pts.swap(i, j);
            }
            pts.truncate(n);
            let jitter = (a - min_gap).max(0.0) * 0.4;
            for p in &mut pts {
                let q = *p + Vec2::new(rng.next() - 0.5, rng.next() - 0.5) * jitter;
                if inside(q) {
                    *p = q;
                }
            }
            return Some(pts);
        }
        a *= 0.97;
    }
    None
}

/// The smallest centre distance at the start (m): bodies of radius 0.17 with a hand's gap.
const START_GAP_M: f32 = 0.40;

/// The smallest distance between two agents' final goals (m): people who have walked out into
/// a room stand apart, a body and an arm's length (goals closer than two bodies kept the
/// arrived agents pressed into each other for the rest of the run: in the counterflow, 20
/// goals on a 5 m line made most of its overlapping agent-frames).
const GOAL_GAP_M: f32 = 0.8;

/// Within this distance (m) of its final goal an agent of a scenario whose route reaches wide
/// (for its gates and corners) counts as arrived: a quarter of [`GOAL_GAP_M`], the goals'
/// spacing, so no two agents count as arrived at one place.
const ARRIVE_WITHIN_M: f32 = 0.2;

/// `n` final goals in the box `lo`–`hi`, at least [`GOAL_GAP_M`] apart (or as far apart as
/// they fit), in random order, from their own random stream (so the agents' starts are the
/// same whatever the goals).
fn goals_in(lo: Vec2, hi: Vec2, n: usize, seed: u64) -> Vec<Vec2> {
    let mut rng = Rng(seed ^ 0x5bd1_e995_6c07_2f11);
    let mut gap = GOAL_GAP_M;
    loop {
        if let Some(pts) = fill(lo, hi, |_| true, n, gap, &mut rng) {
            return pts;
        }
        gap *= 0.8;
        if gap < 1e-3 {
            return vec![(lo + hi) * 0.5; n];
        }
    }
}

/// `goals` handed to the agents starting at `starts` so that the ones ahead (the largest
/// `ahead(start)`, first to arrive) get the farthest goals (the largest `depth(goal)`): people
/// walking out into a room go on into it to make room for those behind them, rather than
/// stopping at its entrance in their way. (Goals at random, those arriving later had to pass
/// people standing at theirs: agents stood jammed behind them, pressed into each other.)
fn far_goals_first(
    starts: &[Vec2],
    mut goals: Vec<Vec2>,
    ahead: impl Fn(Vec2) -> f32,
    depth: impl Fn(Vec2) -> f32,
) -> Vec<Vec2> {
    let mut order: Vec<usize> = (0..starts.len().min(goals.len())).collect();
    order.sort_by(|&a, &b| ahead(starts[b]).total_cmp(&ahead(starts[a])));
    goals.sort_by(|a, b| depth(*b).total_cmp(&depth(*a)));
    let mut out = goals.clone();
    for (k, &i) in order.iter().enumerate() {
        out[i] = goals[k];
    }
    out
}

fn check(
    what: &'static str,
    range: &'static str,
    value: f32,
    ok: bool,
) -> Result<(), ScenarioError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange { what, range, value })
    }
}

/// A density asked for (the ring's, the plaza's), persons/m².
fn check_density(density: f32) -> Result<(), ScenarioError> {
    check(
        "--density",
        "between 0.01 and 5 persons/m²",
        density,
        (0.01..=5.0).contains(&density),
    )
}

/// Builds the scene of `kind` with `options`.
pub fn build(kind: ScenarioKind, options: &ScenarioOptions) -> Result<Scene, ScenarioError> {
    if let Some(s) = options.seconds {
        check(
            "--seconds",
            "between 1 and 36000",
            s,
            (1.0..=36_000.0).contains(&s),
        )?;
    }
    if let Some((a, b)) = options.ages {
        check(
            "the youngest age",
            "between 18 and 100",
            a,
            (18.0..=100.0).contains(&a),
        )?;
        check(
            "the oldest age",
            "between the youngest and 100",
            b,
            (a..=100.0).contains(&b),
        )?;
    }
    let mut rng = Rng(options.seed ^ 0xa9e5_3c07_11d2_f00d);
    let ages = options.ages;
    let age_of = |default: f32, rng: &mut Rng| match ages {
        Some((a, b)) => a + (b - a) * rng.next(),
        None => default,
    };
    let too_many = |agents: usize, fit: usize| ScenarioError::TooMany {
        scenario: kind,
        agents,
        fit,
    };
    let mut scene = Scene {
        kind,
        walls: Vec::new(),
        spawns: Vec::new(),
        plaza_agents: 0,
        plaza_half_size: super::CrowdConfig::default().half_size,
        seconds: 0.0,
        density: None,
        seed: options.seed,
        repulsion: options.repulsion.unwrap_or(SpeedModel::default().repulsion),
        steering: options.steering.unwrap_or(Steering::SpeedModel),
        detour: options.detour,
    };
    if scene.steering == Steering::Separation && kind != ScenarioKind::Plaza {
        return Err(ScenarioError::SteeringWithoutWalls { scenario: kind });
    }
    match kind {
        ScenarioKind::Rimea1 => {
            // The corridor x 0–40, y ±1, with walls a little longer at both ends.
            scene.walls = vec![
                Segment::new(Vec2::new(-4.0, -1.0), Vec2::new(44.0, -1.0)),
                Segment::new(Vec2::new(-4.0, 1.0), Vec2::new(44.0, 1.0)),
            ];
            let n = options.agents.unwrap_or(1).max(1);
            let pts = fill(
                Vec2::new(-3.5, -0.7),
                Vec2::new(-1.0, 0.7),
                |_| true,
                n,
                START_GAP_M,
                &mut rng,
            )
            .ok_or_else(|| too_many(n, 6))?;
            for p in pts {
                let age = age_of(25.0, &mut rng);
                scene.spawns.push(Spawn {
                    position: p,
                    heading: heading_of(Vec2::X),
                    age,
                    sex: None,
                    destination: Destination::Route(Route::new(vec![p, Vec2::new(48.0, p.y)], 0.5)),
                    phase: rng.next(),
                    group: 0,
                });
            }
            scene.seconds = options.seconds.unwrap_or(45.0);
        }
        ScenarioKind::Ring => {
            let area = ring_area();
            let density = match options.agents {
                Some(n) => n as f32 / area,
                None => options.density.unwrap_or(1.0),
            };
            check_density(density)?;
            let n = ((density * area).round() as usize).max(1);
            let (r0, r1) = RING_RADII_M;
            let margin = 0.22;
            let pts = fill(
                Vec2::splat(-r1),
                Vec2::splat(r1),
                |p| (r0 + margin..=r1 - margin).contains(&p.length()),
                n,
                START_GAP_M.min((1.0 / density).sqrt() * 0.75),
                &mut rng,
            )
            .ok_or_else(|| too_many(n, (5.0 * area) as usize))?;
            scene.walls = geometry::circle(Vec2::ZERO, r0, 96);
            scene.walls.extend(geometry::circle(Vec2::ZERO, r1, 128));
            for p in pts {
                let mut dest = Destination::Around { centre: Vec2::ZERO };
                let d = dest.direction(p);
                scene.spawns.push(Spawn {
                    position: p,
                    heading: heading_of(d),
                    age: age_of(25.0, &mut rng),
                    sex: None,
                    destination: dest,
                    phase: rng.next(),
                    group: 0,
                });
            }
            scene.density = Some(density);
            scene.seconds = options.seconds.unwrap_or(50.0);
        }
        ScenarioKind::Rimea6 => {
            // Along +x from x 0 to 12 (y 0–2), then left along +y to y 12 (x 10–12).
            scene.walls = geometry::polyline(&[
                Vec2::new(0.0, 2.0),
                Vec2::new(0.0, 0.0),
                Vec2::new(12.0, 0.0),
                Vec2::new(12.0, 12.0),
            ]);
            scene.walls.extend(geometry::polyline(&[
                Vec2::new(0.0, 2.0),
                Vec2::new(10.0, 2.0),
                Vec2::new(10.0, 12.0),
            ]));
            let n = options.agents.unwrap_or(20);
            let pts = fill(
                Vec2::new(0.3, 0.3),
                Vec2::new(6.0, 1.7),
                |_| true,
                n,
                START_GAP_M,
                &mut rng,
            )
            .ok_or_else(|| too_many(n, 40))?;
            // Beyond the leg's open end (y 12), each agent walks on to a goal of its own,
            // spread over 6 × 5.5 m of the open ground there (one point for all kept the
            // arrived agents pressed round it: 6.6 of seed 1's 8.8 % overlapping agent-frames;
            // 2.8 m wide, in line with the leg, until 2026-12-25, those arriving later stood
            // stuck behind those standing at theirs: 23 of 800 agents over seeds 1-40 more
            // than 0.5 m from their goals at the end, 8 now; docs/CROWD.md, "Arriving").
            let goals = far_goals_first(
                &pts,
                goals_in(
                    Vec2::new(8.0, 13.5),
                    Vec2::new(14.0, 19.0),
                    pts.len(),
                    options.seed,
                ),
                |p| p.x,
                |g| g.y,
            );
            for (p, goal) in pts.into_iter().zip(goals) {
                scene.spawns.push(Spawn {
                    position: p,
                    heading: heading_of(Vec2::X),
                    age: age_of(35.0, &mut rng),
                    sex: None,
                    // Gates: the corner's diagonal and the far end's width, each short of
                    // the walls by a body and a margin; then a point beyond.
                    destination: Destination::Route(
                        Route::through(
                            vec![
                                Segment::point(p),
                                Segment::new(
                                    Vec2::new(10.0 + GATE_INSET_M, 2.0 - GATE_INSET_M),
                                    Vec2::new(12.0 - GATE_INSET_M, GATE_INSET_M),
                                ),
                                Segment::new(
                                    Vec2::new(10.0 + GATE_INSET_M, 11.0),
                                    Vec2::new(12.0 - GATE_INSET_M, 11.0),
                                ),
                                Segment::point(goal),
                            ],
                            0.8,
                        )
                        .arriving_within(ARRIVE_WITHIN_M),
                    ),
                    phase: rng.next(),
                    group: 0,
                });
            }
            scene.seconds = options.seconds.unwrap_or(40.0);
        }
        ScenarioKind::Rimea7 => {
            let n = options.agents.unwrap_or(50).clamp(1, 200);
            // One lane of its own per agent, 1 m apart: a free walk. At 0.6 m abreast the speed
            // model's repulsion (8 · e^(−2.6) = 0.59 of the wish from a neighbour beside) slowed
            // agents passing a slower neighbour by up to 5.4 % (seeds 1–7), which measured the
            // interaction, not the free speed; at 1 m the worst is 0.3–0.4 %.
            let lane = 1.0;
            let width = n as f32 * lane;
            scene.walls = vec![
                Segment::new(Vec2::new(-5.0, -lane), Vec2::new(45.0, -lane)),
                Segment::new(Vec2::new(-5.0, width), Vec2::new(45.0, width)),
            ];
            for k in 0..n {
                let y = k as f32 * lane;
                // Ages spread evenly over 20–80 (a shuffled ladder, so every age is there).
                let age = match ages {
                    Some((a, b)) => a + (b - a) * rng.next(),
                    None => 20.0 + 60.0 * ((k as f32 + rng.next()) / n as f32),
                };
                let p = Vec2::new(-4.0, y);
                scene.spawns.push(Spawn {
                    position: p,
                    heading: heading_of(Vec2::X),
                    age,
                    sex: None,
                    destination: Destination::Route(Route::new(vec![p, Vec2::new(50.0, y)], 0.5)),
                    phase: rng.next(),
                    group: 0,
                });
            }
            scene.seconds = options.seconds.unwrap_or(55.0);
        }
        ScenarioKind::Counterflow => {
            // Rooms x −6–0 and 10–16 (y ±4) joined by the corridor x 0–10, y ±1.
            scene.walls = geometry::polyline(&[
                Vec2::new(0.0, 1.0),
                Vec2::new(0.0, 4.0),
                Vec2::new(-6.0, 4.0),
                Vec2::new(-6.0, -4.0),
                Vec2::new(0.0, -4.0),
                Vec2::new(0.0, -1.0),
            ]);
            scene.walls.extend(geometry::polyline(&[
                Vec2::new(10.0, 1.0),
                Vec2::new(10.0, 4.0),
                Vec2::new(16.0, 4.0),
                Vec2::new(16.0, -4.0),
                Vec2::new(10.0, -4.0),
                Vec2::new(10.0, -1.0),
            ]));
            scene
                .walls
                .push(Segment::new(Vec2::new(0.0, 1.0), Vec2::new(10.0, 1.0)));
            scene
                .walls
                .push(Segment::new(Vec2::new(0.0, -1.0), Vec2::new(10.0, -1.0)));
            let per = options.agents.map(|n| n.div_ceil(2)).unwrap_or(20);
            for group in 0..2u8 {
                let (lo, hi, dir) = if group == 0 {
                    (Vec2::new(-5.6, -3.0), Vec2::new(-1.5, 3.0), 1.0)
                } else {
                    (Vec2::new(11.5, -3.0), Vec2::new(15.6, 3.0), -1.0)
                };
                let pts = fill(lo, hi, |_| true, per, START_GAP_M, &mut rng)
                    .ok_or_else(|| too_many(per * 2, 200))?;
                // Spread over the far room (x 11.5–15.5 or −5.5 to −1.5, |y| < 3.5).
                let far = if group == 0 { 13.5 } else { -3.5 };
                let goals = far_goals_first(
                    &pts,
                    goals_in(
                        Vec2::new(far - 2.0, -3.5),
                        Vec2::new(far + 2.0, 3.5),
                        pts.len(),
                        options.seed.wrapping_add(u64::from(group)),
                    ),
                    |p| p.x * dir,
                    |g| g.x * dir,
                );
                for (p, goal) in pts.into_iter().zip(goals) {
                    let (entry, exit) = if group == 0 { (0.0, 10.0) } else { (10.0, 0.0) };
                    // (The draw the goal's height once took, kept so the phases stay.)
                    rng.next();
                    scene.spawns.push(Spawn {
                        position: p,
                        heading: heading_of(Vec2::new(dir, 0.0)),
                        age: age_of(35.0, &mut rng),
                        sex: None,
                        // The corridor's mouths as gates across its width (short of the
                        // walls by a body and a margin): each agent keeps to its side of the
                        // corridor rather than aiming at the middle of it.
                        destination: Destination::Route(Route::through(
                            vec![
                                Segment::point(p),
                                across(entry - dir * 0.5, 1.0),
                                across(exit + dir * 0.5, 1.0),
                                Segment::point(goal),
                            ],
                            // A mouth counts as passed only with the body clear of its
                            // corners (within 0.1 m of the span, under the inset less a
                            // body's radius, 0.13 m): passed beside it (0.6 allowed 0.3 m
                            // beyond the wall's line, 0.3 the line itself) the agent heads
                            // for the far end along the wall, into the mouth's corner.
                            0.1,
                        )),
                        phase: rng.next(),
                        group,
                    });
                }
            }
            scene.seconds = options.seconds.unwrap_or(60.0);
        }
        ScenarioKind::Bottleneck => {
            // A room x −8–0, y ±4, with a door 1 m wide at x 0, y ±0.5; open ground beyond.
            scene.walls = geometry::polyline(&[
                Vec2::new(0.0, 0.5),
                Vec2::new(0.0, 4.0),
                Vec2::new(-8.0, 4.0),
                Vec2::new(-8.0, -4.0),
                Vec2::new(0.0, -4.0),
                Vec2::new(0.0, -0.5),
            ]);
            let n = options.agents.unwrap_or(50);
            let pts = fill(
                Vec2::new(-7.6, -3.6),
                Vec2::new(-2.0, 3.6),
                |_| true,
                n,
                START_GAP_M,
                &mut rng,
            )
            .ok_or_else(|| too_many(n, 200))?;
            // Goals drawn at random over 4 × 12 m: few meet there (of the overlapping
            // agent-frames at seed 4, 21 samples of standing agents at x > 10). Spread
            // `GOAL_GAP_M` apart as in the counterflow, they changed little (8.74 → 7.80 % over
            // seeds 4–23) and let bodies press over a door post's end on 3 of 23 seeds.
            for p in pts {
                let goal = Vec2::new(10.0 + 4.0 * rng.next(), (rng.next() - 0.5) * 12.0);
                scene.spawns.push(Spawn {
                    position: p,
                    heading: heading_of((Vec2::ZERO - p).normalize_or(Vec2::X)),
                    age: age_of(35.0, &mut rng),
                    sex: None,
                    // The door as a gate across its width, short of its posts by a body and
                    // a margin, and one as wide just beyond it.
                    destination: Destination::Route(Route::through(
                        vec![
                            Segment::point(p),
                            across(-0.4, 0.5),
                            across(1.0, 0.5),
                            Segment::point(goal),
                        ],
                        0.5,
                    )),
                    phase: rng.next(),
                    group: 0,
                });
            }
            scene.seconds = options.seconds.unwrap_or(60.0);
        }
        ScenarioKind::Plaza => {
            let agents = options.agents.unwrap_or(300);
            if let Some(density) = options.density {
                check_density(density)?;
                scene.plaza_half_size = 0.5 * (agents.max(1) as f32 / density).sqrt();
                scene.density = Some(density);
            }
            scene.walls = super::plaza_obstacles(scene.plaza_half_size);
            scene.plaza_agents = agents;
            scene.seconds = options.seconds.unwrap_or(30.0);
        }
    }
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_agents_ahead_get_the_farthest_goals() {
        let starts = [
            Vec2::new(1.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(2.0, 0.0),
        ];
        let goals = vec![
            Vec2::new(0.0, 12.0),
            Vec2::new(0.0, 18.0),
            Vec2::new(0.0, 15.0),
        ];
        let out = far_goals_first(&starts, goals.clone(), |p| p.x, |g| g.y);
        assert_eq!(
            out,
            vec![
                Vec2::new(0.0, 12.0),
                Vec2::new(0.0, 18.0),
                Vec2::new(0.0, 15.0)
            ]
        );
        // The same goals, only handed out differently.
        let out = far_goals_first(&starts, goals, |p| -p.x, |g| g.y);
        assert_eq!(out[0].y, 18.0);
        assert_eq!(out[1].y, 12.0);
        // The counterflow's and rimea6's scenes hand theirs out so.
        for kind in [ScenarioKind::Rimea6, ScenarioKind::Counterflow] {
            let scene = build(kind, &ScenarioOptions::default()).unwrap();
            let ends: Vec<(u8, f32, Vec2)> = scene
                .spawns
                .iter()
                .map(|s| match &s.destination {
                    Destination::Route(r) => {
                        (s.group, s.position.x, r.waypoints().last().unwrap().a)
                    }
                    _ => panic!("{kind}: not a route"),
                })
                .collect();
            for a in &ends {
                for b in &ends {
                    if a.0 != b.0 || a.1 <= b.1 {
                        continue;
                    }
                    // a starts further along +x than b.
                    let (depth_a, depth_b) = match (kind, a.0) {
                        (ScenarioKind::Rimea6, _) => (a.2.y, b.2.y),
                        (_, 0) => (a.2.x, b.2.x),
                        _ => (-b.2.x, -a.2.x),
                    };
                    assert!(depth_a >= depth_b, "{kind}: {a:?} ahead of {b:?}");
                }
            }
        }
    }

    #[test]
    fn every_scene_builds_apart_and_clear_of_walls() {
        for kind in ScenarioKind::ALL {
            let scene = build(kind, &ScenarioOptions::default()).unwrap();
            assert!(scene.seconds > 0.0);
            for (i, a) in scene.spawns.iter().enumerate() {
                for b in &scene.spawns[i + 1..] {
                    assert!(
                        a.position.distance(b.position) >= 0.34,
                        "{kind}: overlap at start"
                    );
                }
                for w in &scene.walls {
                    assert!(
                        w.distance(a.position) >= 0.17,
                        "{kind}: in a wall at {}",
                        a.position
                    );
                }
            }
        }
    }

    #[test]
    fn the_ring_fills_to_its_density() {
        for d in RING_DENSITIES {
            let scene = build(
                ScenarioKind::Ring,
                &ScenarioOptions {
                    density: Some(d),
                    ..ScenarioOptions::default()
                },
            )
            .unwrap();
            let n = scene.spawns.len() as f32;
            assert!((n / ring_area() - d).abs() < 0.01, "{d}: {n}");
        }
    }

    #[test]
    fn the_plaza_is_sized_for_its_density() {
        let plaza = |agents, density| {
            build(
                ScenarioKind::Plaza,
                &ScenarioOptions {
                    agents,
                    density,
                    ..ScenarioOptions::default()
                },
            )
            .unwrap()
        };
        // The demo's 50 m square unless a density is asked for.
        assert_eq!(plaza(Some(1000), None).plaza_half_size, 25.0);
        let scene = plaza(Some(500), Some(0.4));
        let side = 2.0 * scene.plaza_half_size;
        assert!((500.0 / (side * side) - 0.4).abs() < 1e-4, "{side} m");
        assert_eq!(scene.plaza_agents, 500);
        // The benches stand beside the smaller square.
        assert!(
            scene
                .walls
                .iter()
                .all(|w| w.distance(Vec2::ZERO) > scene.plaza_half_size)
        );
    }

    #[test]
    fn bad_options_are_refused() {
        let bad = ScenarioOptions {
            density: Some(9.0),
            ..ScenarioOptions::default()
        };
        assert!(matches!(
            build(ScenarioKind::Ring, &bad),
            Err(ScenarioError::OutOfRange { .. })
        ));
        assert!(matches!(
            build(ScenarioKind::Plaza, &bad),
            Err(ScenarioError::OutOfRange { .. })
        ));
        let crowded = ScenarioOptions {
            agents: Some(5000),
            ..ScenarioOptions::default()
        };
        assert!(matches!(
            build(ScenarioKind::Rimea6, &crowded),
            Err(ScenarioError::TooMany { .. })
        ));
        assert!(
            "nope"
                .parse::<ScenarioKind>()
                .unwrap_err()
                .contains("rimea1")
        );
    }
}
