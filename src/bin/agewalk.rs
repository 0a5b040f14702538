//! `agewalk`: the command-line tool.
//! - `agewalk info FILE.bvh`: joints, roles found, units detected, frames, fps, duration;
//! - `agewalk analyze FILE.bvh [--json]`: gait figures (speed, stride, cadence, angles, skate);
//! - `agewalk cycle FILE.bvh -o OUT.bvh [--cycles N]`: the extracted base cycle as BVH;
//! - `agewalk age FILE.bvh -o OUT.bvh [--age Y] [--posture ...]`: the walk of an older person;
//! - `agewalk soak [FILE.bvh] [--agents N] [--hours H | --minutes M]`: a long headless crowd run
//!   that checks planted feet, bounds, accumulators and memory;
//! - `agewalk scenario NAME [--agents N] [--density D] [--seconds T] [--seed S] [--model M]
//!   [--steering S] [--no-detour] [--record DIR]`:
//!   a standard pedestrian scenario (rimea1, ring, rimea6, rimea7, counterflow, bottleneck,
//!   plaza), its figures and whether its criterion holds.
//!
//! Exit codes: 0 success; 2 bad input (a missing, empty, binary, malformed or non-walk file,
//! bad parameters or arguments), with one line on stderr naming the file and the problem;
//! 1 anything else (an output that cannot be written, a soak whose checks fail). Never a
//! backtrace: an internal error prints one line too.

use std::path::PathBuf;
use std::process::ExitCode;

use agewalk::age::{AgeModel, AgeParams, PostureType, Sex};
use agewalk::gait;
use agewalk::locomotion::WalkGenerator;
use agewalk::motion::contact::ContactParams;
use agewalk::motion::cycle::{CycleParams, GaitCycle};
use agewalk::motion::{self, LoadOptions, RoleOverrides, UnitsChoice, bvh};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "agewalk",
    version,
    about = "Make one motion-capture walk look like many ages"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct ClipArgs {
    /// A BVH file (default: the shipped CMU walk).
    file: Option<PathBuf>,
    /// Length unit of the file: auto, m, cm, mm, cmu or in.
    #[arg(long, default_value = "auto")]
    units: UnitsChoice,
    /// Name a joint for a role the names do not reveal, e.g. `--role left_knee=LKnee`
    /// (repeatable; roles: pelvis, neck, head, left_/right_ + hip, knee, ankle, toe, clavicle,
    /// `upper_arm`, forearm, hand).
    #[arg(long = "role", value_name = "ROLE=JOINT")]
    roles: Vec<String>,
}

impl ClipArgs {
    fn path(&self) -> PathBuf {
        self.file
            .clone()
            .unwrap_or_else(|| agewalk::asset_path(agewalk::SHIPPED_CLIP))
    }

    fn options(&self) -> Result<LoadOptions, String> {
        let mut roles = RoleOverrides::new();
        for r in &self.roles {
            roles = roles.parse_entry(r).map_err(|e| e.to_string())?;
        }
        Ok(LoadOptions {
            units: self.units,
            roles,
        })
    }
}

#[derive(Subcommand)]
enum Command {
    /// Describe a clip: joints, roles, units, frames, fps, duration.
    Info(ClipArgs),
    /// Measure a walk: speed, stride, cadence, trunk and knee angles, arm swing, foot skate.
    Analyze {
        #[command(flatten)]
        clip: ClipArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write the walk of an older person: N cycles travelling forward, feet locked, in the input's
    /// skeleton, joint order, channel layout and units.
    Age(AgeArgs),
    /// Walk a headless crowd for a long simulated time and check that planted feet hold,
    /// positions stay finite and on the plaza, the phase does not drift and memory does not grow.
    Soak(SoakArgs),
    /// Walk a standard pedestrian scenario headless (rimea1, ring, rimea6, rimea7, counterflow,
    /// bottleneck, plaza), print its figures and whether its criterion holds (exit 0 or 1).
    Scenario(ScenarioArgs),
    /// Write the extracted base gait cycle as BVH (in metres).
    Cycle {
        #[command(flatten)]
        clip: ClipArgs,
        /// Output file.
        #[arg(short, long)]
        output: PathBuf,
        /// Repeat the cycle this many times, travelling forward.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
        cycles: u32,
    },
}

#[derive(clap::Args)]
struct SoakArgs {
    /// A BVH walk (default: the shipped CMU walk).
    file: Option<PathBuf>,
    /// Number of agents.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    agents: u32,
    /// Simulated hours.
    #[arg(long, conflicts_with = "minutes")]
    hours: Option<f64>,
    /// Simulated minutes (default 60).
    #[arg(long)]
    minutes: Option<f64>,
    /// Crowd seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Compute threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Largest planted-foot drift that passes, millimetres.
    #[arg(long, default_value_t = 0.5)]
    drift_mm: f32,
    /// The crowd's walkers walk straight into people standing in their way instead of routing
    /// round them (to see the jam the soak's waiting check catches).
    #[arg(long)]
    no_detour: bool,
}

#[derive(clap::Args)]
struct ScenarioArgs {
    /// rimea1, ring, rimea6, rimea7, counterflow, bottleneck or plaza.
    name: agewalk::crowd::scenario::ScenarioKind,
    /// A BVH walk (default: the shipped CMU walk).
    #[arg(long)]
    clip: Option<PathBuf>,
    /// Number of agents (the scenario's own by default; for the ring it sets the density).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    agents: Option<u32>,
    /// The ring's density, persons per square metre (default: all of 0.5, 1, 2, 3 and 4); the
    /// plaza's (its size then follows from the agents; default: the demo's 50 m square).
    #[arg(long)]
    density: Option<f32>,
    /// Simulated seconds (the scenario's own by default).
    #[arg(long)]
    seconds: Option<f32>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ages drawn uniformly from a range, e.g. `--ages 20-80`.
    #[arg(long, value_name = "FROM-TO")]
    ages: Option<String>,
    /// The avoidance model's neighbour repulsion: `cfsm` (the collision-free speed model's,
    /// along the line between two agents) or `avm` (the anticipation velocity model's, sideways
    /// to the wanted way, away from where the neighbour will be). Default: the crate's.
    #[arg(long, value_name = "cfsm|avm", value_parser = parse_model)]
    model: Option<agewalk::crowd::Repulsion>,
    /// The steering: `speed-model` (the collision-free speed model, the default) or
    /// `separation` (the former rule, headings only and no walls: the plaza only).
    #[arg(long, value_name = "speed-model|separation", value_parser = parse_steering)]
    steering: Option<agewalk::crowd::Steering>,
    /// The plaza's wanderers walk straight into people standing in their way instead of
    /// routing round them (to compare: on the speed model a crowded plaza then jams).
    #[arg(long)]
    no_detour: bool,
    /// Write `DIR/trajectories.txt` (PedPy's format) and `DIR/agent_ID.bvh`.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// How many agents (the lowest ids) get a BVH of their walk.
    #[arg(long, default_value_t = 10)]
    record_agents: usize,
    /// Simulation frames per second.
    #[arg(long, default_value_t = 60.0)]
    fps: f32,
    /// Compute threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(clap::Args)]
struct AgeArgs {
    #[command(flatten)]
    clip: ClipArgs,
    /// Output file.
    #[arg(short, long)]
    output: PathBuf,
    /// Age in years: sets posture, curvature and stride from the norms (calibrated on this clip).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=120))]
    age: Option<u32>,
    /// Sex for the speed norms: female or male (default: their mean).
    #[arg(long)]
    sex: Option<Sex>,
    /// Posture type: none, extended, s-shaped, flexed or hand-on-knee.
    #[arg(long)]
    posture: Option<String>,
    /// Curvature rate, 0..1.
    #[arg(long)]
    curvature: Option<f32>,
    /// Stride reduction, -0.25..1.
    #[arg(long)]
    stride_reduction: Option<f32>,
    /// Arm-swing reduction, -0.25..1 (default: the stride reduction).
    #[arg(long)]
    arm_reduction: Option<f32>,
    /// Cadence factor, 0.5..1.5.
    #[arg(long)]
    tempo: Option<f32>,
    /// Double-support factor, 0.5..2: the share of the cycle on both feet times this.
    #[arg(long)]
    double_support: Option<f32>,
    /// Added step width in metres, -0.05..0.15.
    #[arg(long, allow_negative_numbers = true)]
    step_width: Option<f32>,
    /// Foot-clearance factor, 0.5..1.5: the swinging foot's height above the floor times this.
    #[arg(long)]
    foot_clearance: Option<f32>,
    /// Number of gait cycles to write.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1000))]
    cycles: u32,
    /// Seed for the age model's posture draw (without it: the most likely posture for the age).
    #[arg(long)]
    seed: Option<u64>,
    /// The paper's example: flexed, curvature 0.5, stride reduction 0.5.
    #[arg(long)]
    paper: bool,
}

/// Why a command failed, and its exit code.
struct Failure {
    code: u8,
    message: String,
}

impl From<String> for Failure {
    /// Bad input (exit code 2): the file, its contents, or the parameters.
    fn from(message: String) -> Failure {
        Failure { code: 2, message }
    }
}

impl Failure {
    /// Anything but bad input (exit code 1).
    fn other(message: String) -> Failure {
        Failure { code: 1, message }
    }
}

fn main() -> ExitCode {
    // A bug must not dump a backtrace on a user either: one line, then exit code 101.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("agewalk: internal error (a bug; please report it with the input): {info}");
    }));
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info(&args).map_err(Failure::from),
        Command::Analyze { clip, json } => analyze(&clip, json).map_err(Failure::from),
        Command::Cycle {
            clip,
            output,
            cycles,
        } => cycle(&clip, &output, cycles as usize),
        Command::Age(args) => age(&args),
        Command::Soak(args) => soak(&args),
        Command::Scenario(args) => scenario(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agewalk: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// `--steering speed-model|separation`.
fn parse_steering(text: &str) -> Result<agewalk::crowd::Steering, String> {
    match text {
        "speed-model" => Ok(agewalk::crowd::Steering::SpeedModel),
        "separation" => Ok(agewalk::crowd::Steering::Separation),
        _ => Err(format!(
            "--steering wants speed-model (the collision-free speed model) or separation (the \
             former rule, plaza only); got {text:?}"
        )),
    }
}

/// `--model cfsm|avm` as the avoidance's neighbour repulsion.
fn parse_model(text: &str) -> Result<agewalk::crowd::Repulsion, String> {
    match text {
        "cfsm" => Ok(agewalk::crowd::Repulsion::Radial),
        "avm" => Ok(agewalk::crowd::Repulsion::LATERAL),
        _ => Err(format!(
            "--model wants cfsm (collision-free speed model) or avm (anticipation velocity \
             model); got {text:?}"
        )),
    }
}

/// `--ages 20-80` as a range.
fn parse_ages(text: &str) -> Result<(f32, f32), String> {
    let bad = || format!("--ages wants FROM-TO in years, e.g. 20-80; got {text:?}");
    let (a, b) = text.split_once('-').ok_or_else(bad)?;
    let a: f32 = a.trim().parse().map_err(|_| bad())?;
    let b: f32 = b.trim().parse().map_err(|_| bad())?;
    Ok((a, b))
}

fn scenario(args: &ScenarioArgs) -> Result<(), Failure> {
    use agewalk::crowd::scenario::{self, RING_DENSITIES, ScenarioKind, ScenarioOptions};
    use agewalk::crowd::{record, run};
    let path = args
        .clip
        .clone()
        .unwrap_or_else(|| agewalk::asset_path(agewalk::SHIPPED_CLIP));
    if !(args.fps.is_finite() && (10.0..=240.0).contains(&args.fps)) {
        return Err(format!("--fps must be between 10 and 240, not {}", args.fps).into());
    }
    let ages = args.ages.as_deref().map(parse_ages).transpose()?;
    let clip = agewalk::ecs::BaseClip::from_file(&path).map_err(|e| e.to_string())?;
    // The ring without a density or count walks the whole fundamental diagram.
    let densities: Vec<Option<f32>> =
        if args.name == ScenarioKind::Ring && args.density.is_none() && args.agents.is_none() {
            RING_DENSITIES.iter().map(|d| Some(*d)).collect()
        } else {
            vec![args.density]
        };
    let several = densities.len() > 1;
    let mut all_ok = true;
    let mut curve: Vec<(f32, f32, f32)> = Vec::new();
    let mut free = Vec::new();
    for density in densities {
        let options = ScenarioOptions {
            agents: args.agents.map(|n| n as usize),
            density,
            seconds: args.seconds,
            seed: args.seed,
            ages,
            repulsion: args.model,
            steering: args.steering,
            detour: !args.no_detour,
        };
        let scene = scenario::build(args.name, &options).map_err(|e| e.to_string())?;
        let run_options = run::RunOptions {
            fps: args.fps,
            keep_joints: if args.record.is_some() {
                args.record_agents
            } else {
                0
            },
            threads: args.threads,
        };
        eprintln!(
            "scenario {}: {} agents, {} s{}",
            args.name,
            if scene.spawns.is_empty() {
                scene.plaza_agents
            } else {
                scene.spawns.len()
            },
            scene.seconds,
            density.map_or(String::new(), |d| format!(", density {d} /m2"))
        );
        let outcome = run::run(&scene, clip.clone(), &run_options);
        let report = run::evaluate(&scene, &outcome);
        if several {
            println!("# density {:.1} /m2", density.unwrap_or(0.0));
        }
        println!("{report}");
        all_ok &= report.passed();
        free.push(outcome.free_speeds.iter().sum::<f32>() / outcome.ids.len().max(1) as f32);
        if let (Some(d), Some(v)) = (scene.density, report.get("speed ratio")) {
            curve.push((
                d,
                v.parse().unwrap_or(f32::NAN),
                agewalk::crowd::weidmann_ratio(d),
            ));
        }
        if let Some(dir) = &args.record {
            let dir = if several {
                dir.join(format!("density_{:.1}", density.unwrap_or(0.0)))
            } else {
                dir.clone()
            };
            let files = record::write(&dir, &outcome).map_err(|e| Failure::other(e.to_string()))?;
            eprintln!("recorded {} files in {}", files.len(), dir.display());
        }
    }
    if several {
        println!("# fundamental diagram: density /m2, speed / free speed, Weidmann");
        for (d, v, w) in &curve {
            println!("{d:.1} {v:.3} {w:.3}");
        }
        let falls = curve.windows(2).all(|w| w[1].1 < w[0].1);
        println!(
            "{} speed falls with density",
            if falls { "ok  " } else { "FAIL" }
        );
        all_ok &= falls;
        println!(
            "free speed: {:.3} m/s",
            free.iter().sum::<f32>() / free.len().max(1) as f32
        );
        println!("criterion: {}", if all_ok { "holds" } else { "fails" });
    }
    if all_ok {
        Ok(())
    } else {
        Err(Failure::other(format!(
            "scenario {}: the criterion fails",
            args.name
        )))
    }
}

fn soak(args: &SoakArgs) -> Result<(), Failure> {
    use agewalk::crowd::CrowdConfig;
    use agewalk::crowd::soak::{self, SoakConfig, SoakReport};
    let path = args
        .file
        .clone()
        .unwrap_or_else(|| agewalk::asset_path(agewalk::SHIPPED_CLIP));
    let minutes = args
        .hours
        .map_or(args.minutes.unwrap_or(60.0), |h| h * 60.0);
    if !(minutes.is_finite() && minutes > 0.0 && minutes <= 24.0 * 60.0 * 7.0) {
        return Err(format!(
            "the soak time must be more than 0 and at most a week, not {minutes} minutes"
        )
        .into());
    }
    let clip = agewalk::ecs::BaseClip::from_file(&path).map_err(|e| e.to_string())?;
    let config = SoakConfig {
        crowd: CrowdConfig {
            agents: args.agents as usize,
            seed: args.seed,
            ..CrowdConfig::default()
        },
        seconds: minutes * 60.0,
        threads: args.threads,
        detour: !args.no_detour,
        ..SoakConfig::default()
    };
    eprintln!(
        "soak: {} agents, {minutes} simulated minutes on {}",
        args.agents,
        path.display()
    );
    let every = if minutes > 20.0 { 5 } else { 1 };
    let report = soak::run(&clip, &config, |r| {
        let minute = (r.simulated_s / 60.0).round() as u64;
        if minute.is_multiple_of(every) {
            eprintln!(
                "  {minute:>4} min  wall {:>7.1} s  slide {:.4} mm/frame  phase error {:.1e}  rss {} kB",
                r.wall_s,
                r.worst_planted_slide_m * 1e3,
                r.worst_phase_error,
                r.rss_kb.1
            );
        }
    });
    println!(
        "agents {}, frames {}, simulated {:.0} s, wall {:.1} s",
        report.agents, report.frames, report.simulated_s, report.wall_s
    );
    println!(
        "planted feet (found from the output joints): {} plants, {} point-frames; worst slide {:.4} mm/frame, worst drift over a plant {:.4} mm",
        report.plants,
        report.planted_frames,
        report.worst_planted_slide_m * 1e3,
        report.worst_plant_drift_m * 1e3
    );
    println!(
        "bounds: furthest pelvis {:.2} m from the centre (plaza half-size {:.1} m), {} agent-frames outside, {} non-finite",
        report.max_extent_m,
        config.crowd.half_size,
        report.out_of_bounds_agent_frames,
        report.non_finite_agent_frames
    );
    println!(
        "phase: worst difference of the reference agents from the closed form {:.2e} cycles",
        report.worst_phase_error
    );
    println!(
        "waiting: the longest a crowd agent stayed within {:.1} m of one place {:.0} s; held over {:.0} s {} times",
        SoakReport::HELD_WITHIN_M,
        report.longest_held_s,
        SoakReport::HELD_BOUND_S,
        report.agents_held_long
    );
    println!(
        "memory: resident {} kB after 1 s, {} kB at the end",
        report.rss_kb.0, report.rss_kb.1
    );
    let problems = report.problems(args.drift_mm * 1e-3);
    if problems.is_empty() {
        println!("soak passed");
        Ok(())
    } else {
        Err(Failure::other(format!(
            "soak failed: {}",
            problems.join("; ")
        )))
    }
}

fn info(args: &ClipArgs) -> Result<(), String> {
    let path = args.path();
    let options = args.options()?;
    // Any valid BVH is described: a skeleton whose roles (or units) cannot be found is listed
    // with what was found and a note of what is missing.
    let raw = motion::bvh::read_file(&path).map_err(|e| e.in_file(&path).to_string())?;
    let prepared = motion::prepare(raw.clone(), &options, Some(path.clone()));
    let clip = match &prepared {
        Ok(l) => &l.clip,
        Err(_) => &raw,
    };
    let skel = clip.skeleton();
    println!("file:       {}", path.display());
    println!(
        "frames:     {} at {:.6} s per frame ({:.2} fps), {:.3} s",
        clip.frame_count(),
        clip.frame_time(),
        clip.fps(),
        clip.duration()
    );
    println!("channels:   {} per frame", skel.channel_count());
    let (entries, problems) = match &prepared {
        Ok(loaded) => {
            println!(
                "units:      {} ({}; leg length {:.3} m, rest-pose height {:.3} m)",
                loaded.units,
                if loaded.units_detected {
                    "detected"
                } else {
                    "given"
                },
                loaded.leg_length_m,
                skel.rest_height()
            );
            (loaded.joints.entries(), Vec::new())
        }
        Err(e) => {
            println!(
                "units:      unknown (file units; the rest pose is {:.3} high)",
                skel.rest_height()
            );
            match e {
                motion::LoadError::Units { .. } => (Vec::new(), vec![e.to_string()]),
                _ => motion::JointMap::survey(skel, &options.roles),
            }
        }
    };
    let mut role_of = vec![Vec::new(); skel.len()];
    for (role, j) in entries {
        role_of[j].push(role);
    }
    println!("joints:     {}", skel.len());
    for (i, j) in skel.joints().iter().enumerate() {
        let chans: Vec<&str> = j.channels.as_slice().iter().map(|c| c.name()).collect();
        let roles = if role_of[i].is_empty() {
            String::new()
        } else {
            format!("  <- {}", role_of[i].join(", "))
        };
        println!(
            "  {:indent$}{} [{}]{roles}",
            "",
            j.name,
            chans.join(" "),
            indent = 2 * skel.depth(i)
        );
    }
    match &prepared {
        Ok(loaded) => {
            let cycle = motion::cycle::GaitCycle::from_walk(
                &loaded.clip,
                &loaded.joints,
                &CycleParams::default(),
            );
            let carriers: Vec<&str> = match &cycle {
                Ok(c) => c
                    .travel_joints()
                    .iter()
                    .map(|&j| skel.joint(j).name.as_str())
                    .collect(),
                Err(_) => Vec::new(),
            };
            if !carriers.is_empty() {
                println!("travel:     carried by {}", carriers.join(" and "));
            }
            let missing = loaded.joints.missing();
            if !missing.is_empty() {
                println!(
                    "note:       no {} joint{}: ageing does without {} (no toe: the foot's tip \
                     is its ankle's end site; no arm: no arm swing to scale; no hand: the \
                     forearm ends the arm)",
                    missing.join(", "),
                    if missing.len() > 1 { "s" } else { "" },
                    if missing.len() > 1 { "them" } else { "it" },
                );
            }
            if let Err(e) = cycle {
                println!("note:       cannot age this clip: {e}");
            }
        }
        Err(_) => {
            for p in &problems {
                println!("note:       cannot age this clip: {p}");
            }
        }
    }
    Ok(())
}

fn analyze(args: &ClipArgs, json: bool) -> Result<(), String> {
    let path = args.path();
    let loaded = motion::load_file(&path, &args.options()?).map_err(|e| e.to_string())?;
    let r = gait::analyze(&loaded.clip, &loaded.joints, &ContactParams::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if json {
        // A measure that does not apply (no arms, say) is null.
        let round = |x: f32, d: i32| -> serde_json::Value {
            let p = 10f64.powi(d);
            if x.is_finite() {
                serde_json::json!((x as f64 * p).round() / p)
            } else {
                serde_json::Value::Null
            }
        };
        let v = serde_json::json!({
            "frames": r.frames,
            "fps": round(r.fps, 3),
            "duration_s": round(r.duration_s, 4),
            "units": loaded.units.short_name(),
            "height_m": round(r.height_m, 3),
            "speed_mps": round(r.speed_mps, 3),
            "stride_m": round(r.stride_m, 3),
            "cadence_spm": round(r.cadence_spm, 1),
            "cycle_s": round(r.cycle_s, 3),
            "trunk_flexion_deg": round(r.trunk_flexion_deg, 2),
            "knee_flexion_stance_deg": round(r.knee_flexion_stance_deg, 2),
            "arm_swing_deg": round(r.arm_swing_deg, 2),
            "double_support_pct": round(r.double_support_pct, 2),
            "step_width_m": round(r.step_width_m, 4),
            "foot_clearance_m": round(r.foot_clearance_m, 4),
            "foot_slide_mm_s": round(r.foot_slide_mm_s, 1),
            "skate_ratio": round(r.skate_ratio, 4),
            "reference_frames": r.reference_frames,
            "stance_fraction_left": round(r.stance_fraction.0, 3),
            "stance_fraction_right": round(r.stance_fraction.1, 3),
            "touchdowns_left": r.touchdowns.0,
            "touchdowns_right": r.touchdowns.1,
        });
        println!("{v}");
        return Ok(());
    }
    println!("file:                 {}", path.display());
    println!(
        "frames:               {} at {:.2} fps, {:.3} s ({} reference frame(s) left out)",
        r.frames, r.fps, r.duration_s, r.reference_frames
    );
    println!("units:                {}", loaded.units);
    println!("height (head tip):    {:.3} m", r.height_m);
    println!("speed:                {:.3} m/s", r.speed_mps);
    println!("stride:               {:.3} m", r.stride_m);
    println!("cadence:              {:.1} steps/min", r.cadence_spm);
    println!("cycle:                {:.3} s", r.cycle_s);
    println!(
        "trunk flexion:        {:.2} deg (positive forward)",
        r.trunk_flexion_deg
    );
    println!("knee flexion, stance: {:.2} deg", r.knee_flexion_stance_deg);
    if r.arm_swing_deg.is_finite() {
        println!("arm swing:            {:.2} deg", r.arm_swing_deg);
    } else {
        println!("arm swing:            n/a (no arms)");
    }
    println!(
        "double support:       {:.1} % of the cycle",
        r.double_support_pct
    );
    println!("step width:           {:.3} m", r.step_width_m);
    println!(
        "foot clearance:       {:.1} mm (minimum toe height in mid-swing)",
        1000.0 * r.foot_clearance_m
    );
    println!(
        "foot slide:           {:.1} mm/s while planted",
        r.foot_slide_mm_s
    );
    println!("skate ratio (GMD):    {:.4}", r.skate_ratio);
    println!(
        "stance:               left {:.0} %, right {:.0} % of the cycle; touchdowns {} left, {} right",
        100.0 * r.stance_fraction.0,
        100.0 * r.stance_fraction.1,
        r.touchdowns.0,
        r.touchdowns.1
    );
    Ok(())
}

fn cycle(args: &ClipArgs, output: &std::path::Path, cycles: usize) -> Result<(), Failure> {
    let path = args.path();
    let loaded = motion::load_file(&path, &args.options()?).map_err(|e| e.to_string())?;
    let base = GaitCycle::from_walk(&loaded.clip, &loaded.joints, &CycleParams::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let clip = base.to_clip(cycles);
    std::fs::write(output, bvh::write(&clip))
        .map_err(|e| Failure::other(format!("{}: cannot write: {e}", output.display())))?;
    eprintln!(
        "wrote {}: {} cycle(s) of {} frames ({:.3} s, stride {:.3} m, from source frame {}), in metres",
        output.display(),
        cycles,
        base.frame_count(),
        base.duration(),
        base.stride().length(),
        base.source_start()
    );
    Ok(())
}

fn age(args: &AgeArgs) -> Result<(), Failure> {
    let path = args.clip.path();
    let loaded = motion::load_file(&path, &args.clip.options()?).map_err(|e| e.to_string())?;
    let base = GaitCycle::from_walk(&loaded.clip, &loaded.joints, &CycleParams::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let generator = WalkGenerator::new(base);
    let mut params = if args.paper {
        AgeParams::paper_example()
    } else {
        AgeParams::default()
    };
    if let Some(age) = args.age {
        let model = AgeModel::calibrate(&generator);
        params = model.params(age as f32, args.sex, args.seed);
    }
    if let Some(p) = &args.posture {
        params.posture = if p.eq_ignore_ascii_case("none") {
            None
        } else {
            Some(p.parse::<PostureType>()?)
        };
        if params.posture.is_some() && params.curvature == 0.0 && args.curvature.is_none() {
            params.curvature = 0.5;
        }
    }
    if let Some(c) = args.curvature {
        params.curvature = c;
    }
    if let Some(r) = args.stride_reduction {
        params.stride_reduction = r;
    }
    if let Some(a) = args.arm_reduction {
        params.arm_reduction = Some(a);
    }
    if let Some(t) = args.tempo {
        params.tempo = t;
    }
    if let Some(d) = args.double_support {
        params.double_support = d;
    }
    if let Some(w) = args.step_width {
        params.step_width = w;
    }
    if let Some(c) = args.foot_clearance {
        params.foot_clearance = c;
    }
    params
        .validate()
        .map_err(|e| format!("bad parameters: {e}"))?;
    let mut clip = generator.generate(&params, args.cycles as usize);
    clip.scale(1.0 / loaded.units.metres_per_unit());
    std::fs::write(&args.output, bvh::write(&clip))
        .map_err(|e| Failure::other(format!("{}: cannot write: {e}", args.output.display())))?;
    eprintln!(
        "wrote {}: {} cycle(s), posture {}, curvature {:.2}, stride reduction {:.3}, arm reduction {:.3}, tempo {:.2}, double support ×{:.2}, step width {:+.3} m, foot clearance ×{:.2}, in {}",
        args.output.display(),
        args.cycles,
        params.posture.map_or("none".to_string(), |p| p.to_string()),
        params.effective_curvature(),
        params.stride_reduction,
        params.arm(),
        params.tempo,
        params.double_support,
        params.step_width,
        params.foot_clearance,
        loaded.units
    );
    Ok(())
}
