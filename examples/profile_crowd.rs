//! A fixed crowd workload for profilers: N mixed-age agents (default 2000) on the shipped clip,
//! W warm-up frames, then F measured frames (default 30) of the walkers' systems, headless.
//!
//! ```sh
//! cargo build --release --no-default-features --example profile_crowd
//! valgrind --tool=callgrind target/release/examples/profile_crowd 2000 30
//! ```
//!
//! It prints the wall time per measured frame (for a quick look; the benchmarks are the figures).
//! `AGEWALK_THREADS=n` sets the compute pool's worker threads; `AGEWALK_LANES=0` deforms each
//! agent alone instead of four at a time (`AgeWalkSettings::lanes`); `AGEWALK_EVERY=n` computes
//! every agent's walk every `n`th frame only (`AnimateEvery`, the update-rate level of detail).

use agewalk::ecs::BaseClip;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<usize>());
    let agents = args.next().transpose()?.unwrap_or(2000);
    let frames = args.next().transpose()?.unwrap_or(30);
    let warm = args.next().transpose()?.unwrap_or(10);
    let clip = BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP))?;
    let threads = std::env::var("AGEWALK_THREADS")
        .ok()
        .and_then(|t| t.parse().ok());
    let mut app = agewalk::ecs::headless_app_with_threads(clip, 1.0 / 60.0, threads);
    if std::env::var("AGEWALK_LANES").is_ok_and(|v| v == "0") {
        app.world_mut()
            .resource_mut::<agewalk::ecs::AgeWalkSettings>()
            .lanes = false;
    }
    let spawned = agewalk::ecs::spawn_age_grid(app.world_mut(), agents);
    if let Some(every) = std::env::var("AGEWALK_EVERY")
        .ok()
        .and_then(|n| n.parse().ok())
    {
        for agent in spawned {
            app.world_mut()
                .entity_mut(agent)
                .insert(agewalk::ecs::AnimateEvery(every));
        }
    }
    app.finish();
    app.cleanup();
    for _ in 0..warm {
        app.update();
    }
    let start = std::time::Instant::now();
    for _ in 0..frames {
        app.update();
    }
    let ms = start.elapsed().as_secs_f64() * 1000.0 / frames.max(1) as f64;
    println!("{agents} agents: {ms:.3} ms per frame (mean of {frames})");
    Ok(())
}
