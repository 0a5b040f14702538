//! A crowd in a plaza: agents of ages drawn from an [`AgeMix`], walking to random goals, steering
//! smoothly around each other. Headless (no rendering): the demo draws it, tests check it.
//!
//! | item | what it is |
//! |---|---|
//! | [`CrowdPlugin`] | spawning, re-ageing, goals and steering, in [`CrowdSystems`] |
//! | [`CrowdConfig`] | resource: agent count, seed, plaza size, age mix, sex ratio |
//! | [`AgeMix`] | weights per decade, 20s to 90s, with presets |
//! | [`CrowdAgent`] | component: the agent's age, goal and random stream |
//!
//! | [`CrowdDynamics`] | resource: the avoidance model's parameters, walls, turn rate |
//! | [`Goal`] | component: a route or circuit instead of the plaza's random goals |
//!
//! Agents avoid each other and the walls by the collision-free speed model of Tordeux et al.
//! (2016) ([`avoidance`]): it gives each agent a direction and a wanted speed at most its free
//! (age) speed, and the walk meets the speed by shortening its steps and slowing its cadence
//! together ([`WalkSteering::speed_factor`]), stopping on both feet in a jam. Walls are
//! segments ([`geometry`]); routes are waypoints ([`route`]). The stance lock makes the travel,
//! so the feet stay planted whatever the model asks; since the walk turns about its planted
//! foot, the heading it is given beside a wall turns it the way that keeps the body off the
//! wall ([`wall_turn`]).

pub mod avoidance;
pub mod detour;
pub mod geometry;
pub mod record;
pub mod route;
pub mod run;
pub mod scenario;
pub mod separation;
pub mod soak;
pub mod wall_turn;

use bevy::prelude::*;
use glam::Vec2;

pub use avoidance::{
    Avoidance, BODY_RADIUS_M, PLAZA_KEEP_CLEAR_GAP_M, Pedestrian, Repulsion, SpeedModel, Wish,
    weidmann_ratio,
};
pub use geometry::{Segment, Walls};
pub use route::{Destination, Route};
pub use separation::SEPARATION_RADIUS_M;

use crate::age::Sex;
use crate::ecs::{AgeSpec, AgeWalk, AgeWalkSystems, WalkSteering, Walker, WalkerPose};

/// Decades of the age mix: 20s, 30s, … 90s.
pub const DECADES: [u32; 8] = [20, 30, 40, 50, 60, 70, 80, 90];

/// Relative weights of the decades 20s–90s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgeMix {
    /// Weight per decade (any non-negative scale).
    pub weights: [f32; 8],
}

impl AgeMix {
    /// Mostly 20–40.
    pub const YOUNG_CITY: AgeMix = AgeMix {
        weights: [0.3, 0.28, 0.18, 0.1, 0.07, 0.04, 0.02, 0.01],
    };
    /// Every decade alike.
    pub const BALANCED: AgeMix = AgeMix { weights: [1.0; 8] };
    /// Weighted towards 50–80.
    pub const AGEING_TOWN: AgeMix = AgeMix {
        weights: [0.06, 0.07, 0.1, 0.15, 0.2, 0.2, 0.15, 0.07],
    };
    /// Mostly over 70.
    pub const RETIREMENT_VILLAGE: AgeMix = AgeMix {
        weights: [0.02, 0.02, 0.03, 0.05, 0.1, 0.3, 0.33, 0.15],
    };

    /// The presets with their names.
    pub const PRESETS: [(&'static str, AgeMix); 4] = [
        ("young city", AgeMix::YOUNG_CITY),
        ("balanced", AgeMix::BALANCED),
        ("ageing town", AgeMix::AGEING_TOWN),
        ("retirement village", AgeMix::RETIREMENT_VILLAGE),
    ];

    /// An age for the uniform numbers `u` (picks the decade) and `v` (the year within it).
    pub fn sample(&self, u: f32, v: f32) -> f32 {
        let w: Vec<f32> = self
            .weights
            .iter()
            .map(|w| if w.is_finite() { w.max(0.0) } else { 0.0 })
            .collect();
        let total: f32 = w.iter().sum();
        let mut k = 0;
        if total > 0.0 {
            let mut acc = 0.0;
            let target = u.clamp(0.0, 0.999_999) * total;
            for (i, wi) in w.iter().enumerate() {
                acc += wi;
                k = i;
                if target < acc {
                    break;
                }
            }
        } else {
            k = (u.clamp(0.0, 0.999_999) * 8.0) as usize;
        }
        DECADES[k] as f32 + 9.99 * v.clamp(0.0, 1.0)
    }

    /// Mean age of the mix (decade midpoints).
    pub fn mean_age(&self) -> f32 {
        let total: f32 = self.weights.iter().map(|w| w.max(0.0)).sum();
        if total <= 0.0 {
            return 60.0;
        }
        self.weights
            .iter()
            .zip(DECADES)
            .map(|(w, d)| w.max(0.0) * (d as f32 + 5.0))
            .sum::<f32>()
            / total
    }
}

/// What the crowd is made of. Changing the mix or the sex ratio re-ages the agents in place (their
/// walks blend to the new ages); changing the count spawns or removes agents.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct CrowdConfig {
    /// Number of agents.
    pub agents: usize,
    /// Seed of every random choice (ages, goals, start places, posture draws).
    pub seed: u64,
    /// The plaza is the square ±`half_size` metres around the origin.
    pub half_size: f32,
    /// Ages by decade.
    pub mix: AgeMix,
    /// Share of women, 0–1 (speed norms by sex).
    pub female_share: f32,
    /// The posture mix of agents aged 60 and over, as weights of none, extended, S-shaped,
    /// flexed, hand-on-knee; `None` leaves it to the age model's mix by age.
    pub posture_mix: Option<[f32; 5]>,
}

impl Default for CrowdConfig {
    fn default() -> CrowdConfig {
        CrowdConfig {
            agents: 300,
            seed: 1,
            half_size: 25.0,
            mix: AgeMix::BALANCED,
            female_share: 0.5,
            posture_mix: None,
        }
    }
}

/// Above this density (persons/m²) the plaza's centre jams on the speed model, even routing
/// round people standing: with uniformly random goals the centre is about five times as dense
/// as the mean. On the 50 m plaza (seed 1), agents held in place over the last 10 s: 1,000
/// (0.4 /m²) 8–13 after 120–300 s; 1,500 (0.6) 24, 2,000 (0.8) 127 and 3,000 (1.2) 513 after
/// 90 s (`agewalk scenario plaza --agents N --seconds T`). The overlay warns above it.
pub const CROWDED_PLAZA_DENSITY: f32 = 0.6;

/// One member of the crowd.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct CrowdAgent {
    /// Index in the crowd (its random stream derives from it and the seed).
    pub index: u32,
    /// Age in years.
    pub age: f32,
    /// Sex for the speed norms.
    pub sex: Sex,
    /// Where it is walking to (plaza coordinates x, z).
    pub goal: Vec2,
    /// Where it heads for on its way round people standing between it and its goal
    /// ([`detour`]), if they do.
    pub via: Option<Vec2>,
    rng: u64,
}

/// The crowd's systems, in [`Update`] before the walkers advance.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CrowdSystems {
    /// Spawn, despawn and re-age to match [`CrowdConfig`].
    Populate,
    /// Pick new goals and set desired headings.
    Steer,
}

/// Adds [`CrowdConfig`] (if absent) and the crowd's systems; needs [`crate::ecs::AgeWalkPlugin`].
#[derive(Clone, Debug, Default)]
pub struct CrowdPlugin;

impl Plugin for CrowdPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<CrowdConfig>()
            .init_resource::<CrowdDynamics>()
            .configure_sets(
                Update,
                (CrowdSystems::Populate, CrowdSystems::Steer)
                    .chain()
                    .before(AgeWalkSystems::Resolve),
            )
            .add_systems(
                Update,
                (
                    populate.in_set(CrowdSystems::Populate),
                    steer.in_set(CrowdSystems::Steer),
                ),
            );
    }
}

fn splitmix(state: &mut u64) -> f32 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

fn random_point(rng: &mut u64, half: f32) -> Vec2 {
    Vec2::new(
        (2.0 * splitmix(rng) - 1.0) * half,
        (2.0 * splitmix(rng) - 1.0) * half,
    )
}

fn person(config: &CrowdConfig, index: u32) -> (f32, Sex, u64) {
    let mut rng = config.seed ^ (index as u64).wrapping_mul(0x2545_f491_4f6c_dd1d);
    let age = config.mix.sample(splitmix(&mut rng), splitmix(&mut rng));
    let sex = if splitmix(&mut rng) < config.female_share {
        Sex::Female
    } else {
        Sex::Male
    };
    (age, sex, rng)
}

/// Age from which [`CrowdConfig::posture_mix`] applies.
pub const POSTURE_MIX_FROM: f32 = 60.0;

fn walk_for(
    config: &CrowdConfig,
    index: u32,
    age: f32,
    sex: Sex,
    model: Option<&crate::age::AgeModel>,
) -> AgeWalk {
    let seed = config.seed.wrapping_add(index as u64);
    if let (Some(weights), Some(model), true) = (config.posture_mix, model, age >= POSTURE_MIX_FROM)
    {
        let mut rng = seed ^ 0x5151_7a7a;
        let total: f32 = weights.iter().map(|w| w.max(0.0)).sum();
        let u = splitmix(&mut rng) * total;
        let mut acc = 0.0;
        let mut k = 0;
        for (i, w) in weights.iter().enumerate() {
            acc += w.max(0.0);
            k = i;
            if u < acc {
                break;
            }
        }
        let posture = crate::ecs::systems::POSTURES[k];
        let curvature = (crate::age::model::mean_curvature(age)
            * (0.75 + 0.5 * splitmix(&mut rng)))
        .clamp(0.0, 1.0);
        return AgeWalk::from_params(model.params_with_posture(age, Some(sex), posture, curvature));
    }
    AgeWalk::from_age_spec(AgeSpec {
        years: age,
        sex: Some(sex),
        seed: Some(seed),
    })
}

/// Spawns the missing agents, despawns the extra ones (highest index first) and re-ages everyone
/// when the mix or sex ratio changes.
pub fn populate(
    mut commands: Commands,
    config: Res<CrowdConfig>,
    clip: crate::ecs::SharedClip,
    mut agents: Query<(Entity, &mut CrowdAgent, &mut AgeWalk)>,
    dynamics: Option<Res<CrowdDynamics>>,
    mut last: Local<Option<CrowdConfig>>,
) {
    let model = clip.get().map(|b| &b.age_model);
    if config.posture_mix.is_some() && model.is_none() {
        return; // the posture override needs the clip's age model: wait for it
    }
    let reage = last.as_ref().is_some_and(|l| {
        l.mix != config.mix
            || l.female_share != config.female_share
            || l.seed != config.seed
            || l.posture_mix != config.posture_mix
    });
    if last.as_ref() == Some(&*config) {
        return;
    }
    *last = Some(config.clone());
    let mut present: Vec<(u32, Entity)> = Vec::new();
    for (e, mut agent, mut walk) in &mut agents {
        if agent.index as usize >= config.agents {
            commands.entity(e).despawn();
            continue;
        }
        present.push((agent.index, e));
        if reage {
            let (age, sex, _) = person(&config, agent.index);
            agent.age = age;
            agent.sex = sex;
            *walk = walk_for(&config, agent.index, age, sex, model);
        }
    }
    let have: std::collections::HashSet<u32> = present.iter().map(|(i, _)| *i).collect();
    for index in 0..config.agents as u32 {
        if have.contains(&index) {
            continue;
        }
        let (age, sex, mut rng) = person(&config, index);
        // A start clear of the walls (benches), redrawn a few times if need be.
        let mut start = random_point(&mut rng, config.half_size * 0.9);
        for _ in 0..16 {
            let clear = dynamics
                .as_ref()
                .and_then(|d| d.walls.nearest(start))
                .is_none_or(|(_, d)| d > 0.6);
            if clear {
                break;
            }
            start = random_point(&mut rng, config.half_size * 0.9);
        }
        let goal = random_point(&mut rng, config.half_size * 0.9);
        let to = goal - start;
        let heading = to.x.atan2(to.y);
        let phase = splitmix(&mut rng);
        commands.spawn((
            CrowdAgent {
                index,
                age,
                sex,
                goal,
                via: None,
                rng,
            },
            walk_for(&config, index, age, sex, model),
            Walker::at_phase(phase),
            WalkSteering::towards(heading),
            Transform::from_xyz(start.x, 0.0, start.y)
                .with_rotation(Quat::from_rotation_y(heading)),
        ));
    }
}

/// Which steering the crowd uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Steering {
    /// The former rule ([`separation`]): headings only (separation and look-ahead) and a
    /// cadence cut when someone is close ahead; no walls, never stops. Kept to compare with
    /// (the overlay's switch, `agewalk scenario plaza --steering separation`): its bodies walk
    /// through each other where the crowd is dense (3,000 agents on the 50 m plaza: 24 % of
    /// agent-frames overlapping, against the speed model's 8.9 %).
    Separation,
    /// The collision-free speed model ([`avoidance`]) with walls: a heading and a wanted
    /// speed, which the walk meets by shorter, slower steps and by stopping. The default: the
    /// plaza (the demo, the soak, the `plaza` scenario) with [`SpeedModel::keep_clear_gap`] at
    /// [`PLAZA_KEEP_CLEAR_GAP_M`] and its wanderers routing round people standing in their way
    /// ([`CrowdDynamics::detour`]); the standard scenarios with the model's defaults.
    #[default]
    SpeedModel,
}

/// How the crowd avoids: the steering, the speed model's parameters, the walls, and how fast
/// agents may turn. A resource; change it at any time (scenarios set their walls here).
#[derive(Resource, Clone, Debug)]
pub struct CrowdDynamics {
    /// Which steering.
    pub steering: Steering,
    /// The collision-free speed model's parameters.
    pub model: SpeedModel,
    /// Walls and obstacles (the plaza's benches by default).
    pub walls: Walls,
    /// Body radius of an agent of the clip's height (m); a [`crate::ecs::Stature`] scales it.
    pub radius: f32,
    /// The agents' fastest turn (radians per second), written into their [`WalkSteering`].
    pub turn_rate: f32,
    /// Whether the plaza's wanderers route round people standing in their way ([`detour`]),
    /// under the speed model (the separation rule never stops, so nobody stands in its way).
    pub detour: bool,
}

impl Default for CrowdDynamics {
    /// The plaza's: the speed model keeping clear of neighbours closing in beside, the benches,
    /// and the way round people standing in the way.
    fn default() -> CrowdDynamics {
        let model = SpeedModel::plaza();
        CrowdDynamics {
            steering: Steering::default(),
            walls: Walls::new(
                plaza_obstacles(CrowdConfig::default().half_size),
                model.cutoff,
            ),
            model,
            radius: BODY_RADIUS_M,
            turn_rate: CROWD_TURN_RATE,
            detour: true,
        }
    }
}

impl CrowdDynamics {
    /// The speed model with its defaults and `walls`.
    pub fn with_walls(walls: Vec<Segment>) -> CrowdDynamics {
        let model = SpeedModel::default();
        CrowdDynamics {
            steering: Steering::SpeedModel,
            walls: Walls::new(walls, model.cutoff),
            model,
            ..CrowdDynamics::default()
        }
    }
}

/// How fast crowd agents may turn (rad/s, about 115°/s): a person sidesteps an oncoming walker
/// within a step. Still about the planted foot, so the feet stay locked.
pub const CROWD_TURN_RATE: f32 = 2.0;

/// The plaza's benches, 3 × 0.6 m, just outside the walking area at its edges (ground
/// coordinates; centre, size, angle counter-clockwise): the demo draws them, the speed model
/// (`Steering::SpeedModel`) avoids them. Outside, so that the former separation rule, which
/// has no walls, walks the same plaza.
pub fn plaza_benches(half_size: f32) -> Vec<(Vec2, Vec2, f32)> {
    let h = half_size + 2.0;
    let size = Vec2::new(3.0, 0.6);
    let across = std::f32::consts::FRAC_PI_2;
    vec![
        (Vec2::new(0.0, h), size, 0.0),
        (Vec2::new(0.0, -h), size, 0.0),
        (Vec2::new(h, 0.0), size, across),
        (Vec2::new(-h, 0.0), size, across),
        (Vec2::new(8.0, h), size, 0.0),
        (Vec2::new(-8.0, -h), size, 0.0),
    ]
}

/// The benches' footprints as wall segments.
pub fn plaza_obstacles(half_size: f32) -> Vec<Segment> {
    plaza_benches(half_size)
        .into_iter()
        .flat_map(|(c, size, angle)| geometry::rectangle(c, size, angle))
        .collect()
}

/// An agent with somewhere to go other than the plaza's random goals (a scenario's route or
/// circuit). Agents with a [`CrowdAgent`] wander; agents with a `Goal` follow it; both avoid
/// each other and the walls.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct Goal(pub Destination);

/// Reused buffers of [`steer`], so steering allocates nothing per frame once warm.
#[derive(Default)]
pub struct SteerScratch {
    agents: Vec<Pedestrian>,
    wishes: Vec<Wish>,
    avoidance: Avoidance,
    rule: separation::SeparationRule,
    positions: Vec<Vec2>,
    facings: Vec<Vec2>,
    goals: Vec<Vec2>,
    rule_out: Vec<(Vec2, f32)>,
    jam: detour::JamMap,
    frame: u64,
}

/// A plaza wanderer looks again for people standing in its way every this many frames (half a
/// second at 60 frames a second), the agents' turns staggered by their index.
const REPLAN_FRAMES: u64 = 30;
/// At most this many ways round are sought in a frame (the rest wait for their next turn).
const REPLANS_PER_FRAME: usize = 64;

/// What [`steer`] reads and writes of an agent.
type SteeredAgent<'a> = (
    &'a Walker,
    &'a mut WalkSteering,
    &'a Transform,
    Option<&'a mut CrowdAgent>,
    Option<&'a mut Goal>,
    Option<&'a WalkerPose>,
);

/// The unit direction an agent at `p` wants: along its [`Goal`], or to its plaza goal (a new
/// one on arrival, within 1.5 m); zero to stand. With a `jam` map (the speed model's steering),
/// a plaza wanderer heads round people standing in its way: `replan` says whether it is its turn
/// to look again, and the `budget` of looks left this frame is counted down.
fn wanted_direction(
    p: Vec2,
    goal: Option<&mut Goal>,
    crowd: Option<Mut<CrowdAgent>>,
    config: &CrowdConfig,
    jam: Option<(&mut detour::JamMap, bool, &mut usize)>,
) -> Vec2 {
    if let Some(goal) = goal {
        goal.0.direction(p)
    } else if let Some(mut agent) = crowd {
        let mut replan = false;
        if p.distance(agent.goal) < 1.5 {
            let mut rng = agent.rng;
            agent.goal = random_point(&mut rng, config.half_size * 0.9);
            agent.rng = rng;
            replan = agent.via.is_some();
        }
        if agent.via.is_some_and(|v| p.distance(v) < detour::CELL_M) {
            replan = true;
        }
        match jam {
            Some((jam, due, budget)) if (due || replan) && *budget > 0 => {
                *budget -= 1;
                let goal = agent.goal;
                let via = if jam.blocks(p, goal) {
                    jam.way_round(p, goal)
                } else {
                    None
                };
                if agent.via != via {
                    agent.via = via;
                }
            }
            Some(_) => {}
            None => {
                if agent.via.is_some() {
                    agent.via = None;
                }
            }
        }
        (agent.via.unwrap_or(agent.goal) - p).normalize_or(Vec2::Y)
    } else {
        Vec2::ZERO
    }
}

/// How fast a walker moves, as the jam map counts it (m/s): 0 standing or stepping on the spot
/// to turn, whatever its speed factor.
fn walking_speed(walker: &Walker) -> f32 {
    if walker.gait_state().on_the_spot() {
        0.0
    } else {
        walker.speed_factor() * walker.free_speed().max(0.0)
    }
}

/// `out[i] = f(i)` for every `i`, split over the compute threads in chunks of at least 256.
fn in_parallel<T: Send>(out: &mut [T], f: impl Fn(usize) -> T + Sync) {
    let chunk = out.len().div_ceil(8).max(256);
    let f = &f;
    bevy::tasks::ComputeTaskPool::get_or_init(bevy::tasks::TaskPool::default).scope(|scope| {
        for (c, part) in out.chunks_mut(chunk).enumerate() {
            scope.spawn(async move {
                for (k, x) in part.iter_mut().enumerate() {
                    *x = f(c * chunk + k);
                }
            });
        }
    });
}

/// The agents [`steer`] steers: the plaza's and those with a [`Goal`].
type Steered = Or<(With<CrowdAgent>, With<Goal>)>;

/// Each agent's wanted direction (its goal, or its route) and the collision-free speed model's
/// answer to it, as its [`WalkSteering`]: the heading to turn to and the speed factor (the
/// wanted speed over its free speed). Plaza agents pick a new goal on arrival.
pub fn steer(
    config: Res<CrowdConfig>,
    dynamics: Res<CrowdDynamics>,
    mut agents: Query<SteeredAgent, Steered>,
    mut scratch: Local<SteerScratch>,
) {
    let SteerScratch {
        agents: peds,
        wishes,
        avoidance,
        rule,
        positions,
        facings,
        goals,
        rule_out,
        jam,
        frame,
    } = &mut *scratch;
    *frame = frame.wrapping_add(1);
    if dynamics.steering == Steering::Separation {
        positions.clear();
        facings.clear();
        goals.clear();
        for (walker, _, transform, crowd, mut goal, _) in &mut agents {
            let p = Vec2::new(transform.translation.x, transform.translation.z);
            let target = p + wanted_direction(p, goal.as_deref_mut(), crowd, &config, None);
            positions.push(p);
            facings.push(Vec2::new(walker.heading().sin(), walker.heading().cos()));
            goals.push(target);
        }
        rule.index(positions);
        rule_out.clear();
        rule_out.resize(positions.len(), (Vec2::ZERO, 1.0));
        let (rule, positions, facings, goals) = (&*rule, &*positions, &*facings, &*goals);
        in_parallel(rule_out, |i| {
            rule.steer_agent(positions, facings, goals[i], i)
        });
        for ((_, mut steering, ..), (dir, tempo)) in agents.iter_mut().zip(rule_out.iter()) {
            steering.desired_heading = Some(dir.x.atan2(dir.y));
            steering.tempo_scale = *tempo;
            // The rule never slows by the speed factor and turns at the component's default
            // rate, also for agents the speed model steered before a switch at run time.
            steering.speed_factor = 1.0;
            steering.turn_rate = WalkSteering::default().turn_rate;
        }
        return;
    }
    peds.clear();
    // People standing in the way, for the plaza's wanderers' ways round them (none in a
    // scenario without wanderers).
    let detour = dynamics.detour && config.agents > 0;
    if detour {
        jam.reset(config.half_size);
        for (walker, _, transform, ..) in &agents {
            jam.add(
                Vec2::new(transform.translation.x, transform.translation.z),
                walking_speed(walker),
            );
        }
    }
    let mut budget = REPLANS_PER_FRAME;
    for (walker, _, transform, crowd, mut goal, _) in &mut agents {
        let p = Vec2::new(transform.translation.x, transform.translation.z);
        let due = crowd
            .as_ref()
            .is_some_and(|a| (*frame + a.index as u64).is_multiple_of(REPLAN_FRAMES));
        let plan = detour.then_some((&mut *jam, due, &mut budget));
        let desired = wanted_direction(p, goal.as_deref_mut(), crowd, &config, plan);
        let stop_at = goal.and_then(|g| g.0.stop_distance(p));
        // Before its first frame an agent's free speed is unknown: a typical one stands in.
        let free = walker.free_speed();
        let facing = if walker.is_started() {
            Vec2::new(walker.heading().sin(), walker.heading().cos())
        } else {
            Vec2::ZERO
        };
        peds.push(Pedestrian {
            position: if p.is_finite() { p } else { Vec2::ZERO },
            radius: dynamics.radius * walker.scale().max(0.1),
            free_speed: if free > 0.0 { free } else { 1.3 },
            desired,
            // A standing walker (or one stepping on the spot to turn) does not move, whatever
            // its speed factor (which stays where the wish left it, below the start
            // threshold): the model must see it as standing, or it keeps the gap along its
            // facing line as a walker would and never starts.
            velocity: if walker.gait_state().on_the_spot() {
                Vec2::ZERO
            } else {
                facing * walker.speed_factor() * free.max(0.0)
            },
            facing,
            stop_at,
        });
    }
    avoidance.index(peds, dynamics.model.cutoff);
    wishes.clear();
    wishes.resize(
        peds.len(),
        Wish {
            direction: Vec2::ZERO,
            speed: 0.0,
        },
    );
    let (model, walls, avoid, all) = (&dynamics.model, &dynamics.walls, &*avoidance, &*peds);
    in_parallel(wishes, |i| avoid.wish(model, all, walls, i));
    for ((walker, mut steering, .., pose), (wish, ped)) in
        agents.iter_mut().zip(wishes.iter().zip(peds.iter()))
    {
        steering.turn_rate = dynamics.turn_rate;
        steering.tempo_scale = 1.0;
        if ped.desired == Vec2::ZERO || wish.direction == Vec2::ZERO {
            steering.speed_factor = 0.0;
            steering.desired_heading = None;
            continue;
        }
        let heading = wish.direction.x.atan2(wish.direction.y);
        // The walk turns about its planted foot: beside a wall, the way it turns matters.
        let pivot = pose
            .filter(|_| walker.gait_state() == crate::ecs::GaitState::Turning)
            .and_then(|p| p.planted[p.pivot? as usize])
            .map(|(_, at)| Vec2::new(at.x, at.z));
        steering.desired_heading = Some(if walker.is_started() {
            wall_turn::heading_off_walls(
                walls,
                ped.position,
                ped.radius,
                walker.speed(),
                walker.heading(),
                heading,
                pivot,
                if walker.gait_state() == crate::ecs::GaitState::Turning {
                    walker.turn_sign
                } else {
                    0.0
                },
            )
        } else {
            heading
        });
        let free = walker.free_speed();
        steering.speed_factor = if free > 0.0 {
            (wish.speed / free).clamp(0.0, 1.0)
        } else {
            1.0
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_order_by_mean_age() {
        let means: Vec<f32> = AgeMix::PRESETS.iter().map(|(_, m)| m.mean_age()).collect();
        assert!(means.windows(2).all(|w| w[0] < w[1]), "{means:?}");
    }

    #[test]
    fn sampling_follows_the_weights() {
        let only_70s = AgeMix {
            weights: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        };
        for k in 0..100 {
            let a = only_70s.sample(k as f32 / 100.0, (k * 7 % 100) as f32 / 100.0);
            assert!((70.0..80.0).contains(&a), "{a}");
        }
        let broken = AgeMix {
            weights: [f32::NAN, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        };
        assert!((20.0..100.0).contains(&broken.sample(0.5, 0.5)));
    }
}
