//! Graceful failure: a missing, empty, binary or non-walk clip gives a message that names the
//! file and the problem, through every door a clip comes in: the CLI (stderr, exit code 2, no
//! backtrace), `BaseClip::from_file` (what the demo shows on screen for `--clip`) and the asset
//! server (what `ClipLoadStatus` keeps for an app).

use std::path::{Path, PathBuf};
use std::time::Duration;

use agewalk::ecs::{AgeWalkPlugin, BaseClip, ClipLoadStatus};
use bevy::prelude::*;

/// The bad files, each with a word its message must contain.
fn bad_files(test: &str) -> (PathBuf, Vec<(&'static str, &'static str)>) {
    let dir = std::env::temp_dir().join(format!("agewalk-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("empty.bvh"), "").unwrap();
    let mut noise = 0x9e37_79b9_7f4a_7c15u64;
    let binary: Vec<u8> = (0..4096)
        .map(|_| {
            noise ^= noise << 13;
            noise ^= noise >> 7;
            noise ^= noise << 17;
            (noise >> 56) as u8 | 0x80
        })
        .collect();
    std::fs::write(dir.join("binary.bvh"), binary).unwrap();
    // The shipped walk's skeleton standing still: valid BVH, not a walk.
    let text = std::fs::read_to_string(agewalk::asset_path(agewalk::SHIPPED_CLIP)).unwrap();
    let (head, motion) = text.split_once("MOTION").unwrap();
    let lines: Vec<&str> = motion.trim().lines().collect();
    let still = format!(
        "{head}MOTION\nFrames: 240\n{}\n{}\n",
        lines[1],
        vec![lines[3]; 240].join("\n")
    );
    std::fs::write(dir.join("standing.bvh"), still).unwrap();
    (
        dir,
        vec![
            ("missing.bvh", "cannot read"),
            ("empty.bvh", "empty"),
            ("binary.bvh", "not text"),
            ("standing.bvh", "not a walk"),
        ],
    )
}

#[test]
fn the_cli_names_the_file_and_problem_and_exits_with_2() {
    let (dir, files) = bad_files("cli");
    for (name, problem) in files {
        let path = dir.join(name);
        for command in ["info", "analyze", "soak"] {
            if command == "info" && name == "standing.bvh" {
                continue; // a clip that stands still is fine to describe
            }
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_agewalk"))
                .args([command, path.to_str().unwrap()])
                .env("RUST_BACKTRACE", "1")
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{command} {name}: {err}");
            assert!(
                err.contains(name) && err.contains(problem),
                "{command} {name}: {err}"
            );
            assert!(
                !err.contains("panicked") && !err.contains("backtrace") && err.lines().count() <= 2,
                "{command} {name}: {err}"
            );
        }
    }
    // Bad parameters are bad input too.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_agewalk"))
        .args(["soak", "--minutes", "-1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // An unknown avoidance model is named, with the ones there are.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_agewalk"))
        .args(["scenario", "rimea1", "--model", "orca"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("orca") && err.contains("cfsm") && err.contains("avm"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn base_clip_from_file_names_the_file_and_problem() {
    // What the crowd demo calls for `--clip` and shows on screen.
    let (dir, files) = bad_files("from-file");
    for (name, problem) in files {
        let e = BaseClip::from_file(dir.join(name)).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(problem), "{name}: {e}");
    }
    std::fs::remove_dir_all(dir).ok();
}

fn load_status(folder: &Path, file: &str) -> ClipLoadStatus {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        AssetPlugin {
            file_path: folder.to_string_lossy().into_owned(),
            ..default()
        },
        AgeWalkPlugin::with_clip(file),
    ));
    app.finish();
    app.cleanup();
    for _ in 0..3000 {
        app.update();
        let status = app.world().resource::<ClipLoadStatus>();
        if status.loaded || status.error.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    app.world().resource::<ClipLoadStatus>().clone()
}

#[test]
fn the_asset_server_keeps_an_error_that_names_the_file() {
    let (dir, files) = bad_files("asset-server");
    for (name, problem) in files {
        let status = load_status(&dir, name);
        let e = status.error.unwrap_or_default();
        // A missing file is the asset server's own message ("Path not found").
        let problem = if name == "missing.bvh" {
            "not found"
        } else {
            problem
        };
        assert!(!status.loaded, "{name}");
        assert!(e.contains(name) && e.contains(problem), "{name}: {e}");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_shipped_clip_loads_and_a_malformed_one_is_reported_with_its_line() {
    let ok = load_status(&agewalk::asset_path("assets"), "mocap/35_01.bvh");
    assert!(ok.loaded && ok.error.is_none(), "{ok:?}");
    let bad = load_status(&agewalk::asset_path("tests/data"), "broken_walk.bvh");
    let err = bad.error.expect("the broken file fails");
    assert!(!bad.loaded && err.contains("broken_walk.bvh:9"), "{err}");
}
