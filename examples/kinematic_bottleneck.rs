//! The speed model alone in the bottleneck scenario: the same geometry, spawns and model as
//! `agewalk scenario bottleneck`, but each agent moved kinematically (`x += v dt`, `dt` =
//! 10 ms, as JuPedSim integrates its collision-free speed model) instead of by the foot-locked
//! walk. It separates what the model does at the door from what the walk adds, and it is how
//! the door's flow was traced to the walk's speed lag (docs/CROWD.md, "The door's flow").
//!
//! ```sh
//! cargo run --release --no-default-features --features cli --example kinematic_bottleneck -- \
//!     [--jupedsim] [--time-gap S] [--radius M] [--gait lag,turn,stop] [--closing-only] [--seeds N]
//! ```
//!
//! - `--jupedsim`: the model with JuPedSim's rules only (none of ours: no anticipation, no wall
//!   guard, no look-ahead for people coming or crossing, no step turn, walls 20 mm).
//! - `--gait`: the walk's limits, emulated: `lag` follows the wanted speed with the walk's time
//!   constant (`SPEED_RESPONSE_S`, 0.4 s), `turn` turns the facing at most `CROWD_TURN_RATE`
//!   (2 rad/s), `stop` stands under `STOP_SPEED_MPS` (0.12 m/s) and starts again over
//!   `START_SPEED_MPS` (0.2 m/s).
//! - `--closing-only`: a neighbour moving away does not lengthen the gap
//!   (`SpeedModel::opening_anticipation_s` 0).
//!
//! It prints the mean, lowest and highest flow through the door over seeds 1 to N (default 20),
//! measured as the scenario does (people through, less one, over the time from the first to the
//! last), the mean time the last one went through and on how many seeds all did in 60 s.

use agewalk::crowd::scenario::{ScenarioKind, ScenarioOptions, build};
use agewalk::crowd::{Avoidance, BODY_RADIUS_M, CROWD_TURN_RATE, Pedestrian, SpeedModel, Walls};
use agewalk::ecs::components::SPEED_RESPONSE_S;
use agewalk::ecs::{START_SPEED_MPS, STOP_SPEED_MPS};
use glam::Vec2;

const DT_S: f32 = 0.01;
const SECONDS: f32 = 60.0;
const FREE_SPEED: f32 = 1.245;

struct Options {
    jupedsim: bool,
    time_gap: f32,
    radius: f32,
    lag: bool,
    turn: bool,
    stop: bool,
    closing_only: bool,
    seeds: u64,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        jupedsim: false,
        time_gap: SpeedModel::default().time_gap,
        radius: BODY_RADIUS_M,
        lag: false,
        turn: false,
        stop: false,
        closing_only: false,
        seeds: 20,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--jupedsim" => o.jupedsim = true,
            "--closing-only" => o.closing_only = true,
            "--time-gap" => o.time_gap = number(&value("--time-gap")?)?,
            "--radius" => o.radius = number(&value("--radius")?)?,
            "--seeds" => {
                let v = value("--seeds")?;
                o.seeds = v
                    .parse()
                    .map_err(|_| format!("--seeds: not a count: {v}"))?;
            }
            "--gait" => {
                for part in value("--gait")?.split(',') {
                    match part {
                        "lag" => o.lag = true,
                        "turn" => o.turn = true,
                        "stop" => o.stop = true,
                        other => return Err(format!("--gait: no such limit {other:?}")),
                    }
                }
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    Ok(o)
}

fn number(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("not a positive number: {s}")),
    }
}

/// The times (s) at which agents went through the door, in order, and how many agents there
/// were.
fn run(o: &Options, seed: u64) -> Result<(Vec<f32>, usize), String> {
    let scene = build(
        ScenarioKind::Bottleneck,
        &ScenarioOptions {
            seed,
            ..ScenarioOptions::default()
        },
    )
    .map_err(|e| e.to_string())?;
    let mut model = SpeedModel {
        time_gap: o.time_gap,
        opening_anticipation_s: if o.closing_only {
            0.0
        } else {
            SpeedModel::default().opening_anticipation_s
        },
        ..SpeedModel::default()
    };
    if o.jupedsim {
        model.anticipation_s = 0.0;
        model.wall_range = 0.02;
        model.wall_guard = 0.0;
        model.oncoming_horizon_s = 0.0;
        model.crossing_horizon_s = 0.0;
        model.step_turn = 0.0;
    }
    let walls = Walls::new(scene.walls.clone(), model.cutoff);
    let mut destinations: Vec<_> = scene.spawns.iter().map(|s| s.destination.clone()).collect();
    let mut agents: Vec<Pedestrian> = scene
        .spawns
        .iter()
        .map(|s| Pedestrian {
            position: s.position,
            radius: o.radius,
            free_speed: FREE_SPEED,
            desired: Vec2::ZERO,
            velocity: Vec2::ZERO,
            facing: Vec2::ZERO,
            stop_at: None,
        })
        .collect();
    let n = agents.len();
    let mut facing: Vec<Vec2> = scene
        .spawns
        .iter()
        .map(|s| Vec2::new(s.heading.sin(), s.heading.cos()))
        .collect();
    let mut speed = vec![0.0f32; n];
    let mut standing = vec![o.stop; n];
    let mut through = vec![None; n];
    let (mut avoidance, mut wishes) = (Avoidance::default(), Vec::new());
    let follow = 1.0 - (-DT_S / SPEED_RESPONSE_S).exp();
    for step in 0..(SECONDS / DT_S) as usize {
        for (a, d) in agents.iter_mut().zip(destinations.iter_mut()) {
            a.desired = d.direction(a.position);
            a.stop_at = d.stop_distance(a.position);
        }
        avoidance.wishes(&model, &agents, &walls, &mut wishes);
        for (i, (a, w)) in agents.iter_mut().zip(&wishes).enumerate() {
            let mut target = w.speed;
            if o.stop {
                if standing[i] && target > START_SPEED_MPS {
                    standing[i] = false;
                } else if !standing[i] && target < STOP_SPEED_MPS {
                    standing[i] = true;
                }
                if standing[i] {
                    target = 0.0;
                }
            }
            speed[i] = if o.lag {
                speed[i] + (target - speed[i]) * follow
            } else {
                target
            };
            if w.direction != Vec2::ZERO {
                facing[i] = if o.turn {
                    let step = facing[i]
                        .angle_to(w.direction)
                        .clamp(-CROWD_TURN_RATE * DT_S, CROWD_TURN_RATE * DT_S);
                    Vec2::from_angle(step).rotate(facing[i]).normalize()
                } else {
                    w.direction
                };
            }
            let before = a.position.x;
            a.velocity = facing[i] * speed[i];
            a.facing = facing[i];
            a.position += a.velocity * DT_S;
            // The door is the wall at x = 0, walked through towards +x.
            if before < 0.0 && a.position.x >= 0.0 && through[i].is_none() {
                through[i] = Some(step as f32 * DT_S);
            }
        }
    }
    let mut times: Vec<f32> = through.into_iter().flatten().collect();
    times.sort_by(f32::total_cmp);
    Ok((times, n))
}

fn main() {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("kinematic_bottleneck: {e}");
            std::process::exit(2);
        }
    };
    let (mut flows, mut lasts, mut all_through) = (Vec::new(), Vec::new(), 0);
    for seed in 1..=o.seeds {
        let (times, agents) = match run(&o, seed) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("kinematic_bottleneck: seed {seed}: {e}");
                std::process::exit(1);
            }
        };
        if let [first, .., last] = times[..] {
            flows.push((times.len() - 1) as f32 / (last - first));
            lasts.push(last);
        }
        all_through += usize::from(times.len() == agents);
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    println!(
        "{} time gap {} s, radius {} m, gait [{}{}{}]{}: flow {:.3} /s (lowest {:.3}, highest {:.3}), \
         last through after {:.1} s, all through on {} of {} seeds",
        if o.jupedsim {
            "JuPedSim's rules"
        } else {
            "ours"
        },
        o.time_gap,
        o.radius,
        if o.lag { "lag " } else { "" },
        if o.turn { "turn " } else { "" },
        if o.stop { "stop" } else { "" },
        if o.closing_only { ", closing only" } else { "" },
        mean(&flows),
        flows.iter().copied().fold(f32::INFINITY, f32::min),
        flows.iter().copied().fold(0.0, f32::max),
        mean(&lasts),
        all_through,
        o.seeds
    );
}
