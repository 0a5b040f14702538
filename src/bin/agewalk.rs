//! `agewalk`: the command-line tool.
//! - `agewalk info FILE.bvh`: joints, roles found, units detected, frames, fps, duration;
//! - `agewalk analyze FILE.bvh [--json]`: gait figures (speed, stride, cadence, angles, skate);
//! - `agewalk cycle FILE.bvh -o OUT.bvh [--cycles N]`: the extracted base cycle as BVH.

use std::path::PathBuf;
use std::process::ExitCode;

use agewalk::gait;
use agewalk::motion::contact::ContactParams;
use agewalk::motion::cycle::{BaseClip, CycleParams};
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info(&args),
        Command::Analyze { clip, json } => analyze(&clip, json),
        Command::Cycle {
            clip,
            output,
            cycles,
        } => cycle(&clip, &output, cycles as usize),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("agewalk: {e}");
            ExitCode::FAILURE
        }
    }
}

fn info(args: &ClipArgs) -> Result<(), String> {
    let path = args.path();
    let loaded = motion::load_file(&path, &args.options()?).map_err(|e| e.to_string())?;
    let clip = &loaded.clip;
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
    let mut role_of = vec![Vec::new(); skel.len()];
    for (role, j) in loaded.joints.entries() {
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
    Ok(())
}

fn analyze(args: &ClipArgs, json: bool) -> Result<(), String> {
    let path = args.path();
    let loaded = motion::load_file(&path, &args.options()?).map_err(|e| e.to_string())?;
    let r = gait::analyze(&loaded.clip, &loaded.joints, &ContactParams::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if json {
        let round = |x: f32, d: i32| {
            let p = 10f64.powi(d);
            (x as f64 * p).round() / p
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
    println!("arm swing:            {:.2} deg", r.arm_swing_deg);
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

fn cycle(args: &ClipArgs, output: &std::path::Path, cycles: usize) -> Result<(), String> {
    let path = args.path();
    let loaded = motion::load_file(&path, &args.options()?).map_err(|e| e.to_string())?;
    let base = BaseClip::from_walk(&loaded.clip, &loaded.joints, &CycleParams::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let clip = base.to_clip(cycles);
    std::fs::write(output, bvh::write(&clip)).map_err(|e| format!("{}: {e}", output.display()))?;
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
