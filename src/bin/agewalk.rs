//! `agewalk`: the command-line tool. `agewalk info FILE.bvh` describes a clip: its joints, the
//! roles found for them, the units detected, frames, frame rate and duration.

use std::path::PathBuf;
use std::process::ExitCode;

use agewalk::motion::{self, LoadOptions, RoleOverrides, UnitsChoice};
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
    /// upper_arm, forearm, hand).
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(args) => info(&args),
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
