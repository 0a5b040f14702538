//! A labelled line-up for judging the walks by eye, all walking on the spot in a true side view
//! (orthographic, in profile, a ground line and a height grid every 25 cm behind them): the same
//! walk at ages 20, 40, 60, 70, 80 and 90, then the four posture types at full curvature — the
//! trunk bend, knee flexion and stride read at a glance, as in the figures of the source paper.
//!
//! ```sh
//! cargo run --release --example side_by_side -- [--screenshot OUT.png --frames K] [--offscreen]
//!     [--size WxH]
//! ```
//!
//! `--offscreen` renders without a window (a machine with a GPU and no display, or software
//! Vulkan): into an image that `--screenshot` saves, else it times `--frames` frames. The labels
//! (egui) are drawn into that image too.

use std::path::PathBuf;

use agewalk::age::{AgeParams, PostureType};
use agewalk::ecs::{AgeWalk, AgeWalkPlugin, BaseClip, WalkMode};
use agewalk::render::{BodyPlugin, ScreenshotAndExit, ScreenshotPlugin};
use bevy::camera_controller::free_camera::{FreeCamera, FreeCameraPlugin};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};
use clap::Parser;

#[derive(Parser, Debug, Clone)]
#[command(about = "A line-up of ages and posture types")]
struct Args {
    /// Save a screenshot to this PNG after `--frames` frames, then exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 120)]
    frames: u32,
    /// Render without a window, into an image of `--size`.
    #[arg(long)]
    offscreen: bool,
    /// The window's (or the offscreen image's) size in pixels, `WIDTHxHEIGHT`: a wide strip, so
    /// the ten figures fill it.
    #[arg(long, default_value = "1600x480", value_parser = agewalk::render::parse_size)]
    size: UVec2,
}

/// The text shown over an agent.
#[derive(Component)]
struct Label(String);

fn main() -> AppExit {
    let args = Args::parse();
    let clip = match BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP)) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("side_by_side: {e}");
            return AppExit::from_code(2);
        }
    };
    let mut app = App::new();
    agewalk::render::add_window_or_offscreen(
        &mut app,
        "agewalk line-up",
        args.size,
        args.offscreen,
        args.frames,
    );
    // Offscreen too: egui's context goes with the first camera, whose target is the image.
    app.add_plugins(EguiPlugin::default())
        .add_systems(EguiPrimaryContextPass, labels);
    app.insert_resource(ClearColor(Color::srgb(0.9, 0.9, 0.88)))
        .add_plugins((AgeWalkPlugin::default(), BodyPlugin, FreeCameraPlugin))
        .add_plugins(ScreenshotPlugin)
        .add_systems(Startup, setup);
    agewalk::ecs::share_clip(&mut app, clip);
    if let Some(path) = args.screenshot {
        app.insert_resource(ScreenshotAndExit {
            path,
            frames: args.frames,
        });
    }
    app.run()
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    let side = std::f32::consts::FRAC_PI_2; // walking towards +X: seen in profile from +Z
    let mut figures: Vec<(AgeWalk, String)> = [20.0, 40.0, 60.0, 70.0, 80.0, 90.0]
        .into_iter()
        .map(|age| (AgeWalk::from_age(age), format!("age {age}")))
        .collect();
    for t in PostureType::ALL {
        let p = AgeParams {
            posture: Some(t),
            curvature: 1.0,
            ..default()
        };
        figures.push((AgeWalk::from_params(p), format!("{t}")));
    }
    for (i, (walk, label)) in figures.into_iter().enumerate() {
        commands.spawn((
            walk,
            WalkMode::InPlace,
            Transform::from_xyz(SPACING * i as f32, 0.0, 0.0)
                .with_rotation(Quat::from_rotation_y(side)),
            Label(label),
        ));
    }
    let width = SPACING * 10.0;
    let centre = SPACING * 4.5;
    // The floor, a ground line and a height grid behind the figures (every 0.25 m, darker
    // every 0.5 m, up to 2 m).
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(width + 6.0, 6.0))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.78, 0.78, 0.75),
            perceptual_roughness: 1.0,
            ..default()
        })),
        Transform::from_xyz(centre, 0.0, 0.0),
    ));
    let line = meshes.add(Cuboid::new(1.0, 1.0, 1.0));
    let dark = materials.add(StandardMaterial {
        base_color: Color::srgb(0.15, 0.15, 0.15),
        unlit: true,
        ..default()
    });
    let light = materials.add(StandardMaterial {
        base_color: Color::srgb(0.6, 0.62, 0.66),
        unlit: true,
        ..default()
    });
    commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(width + 6.0, 3.0, 0.02))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.93, 0.93, 0.9),
            unlit: true,
            ..default()
        })),
        Transform::from_xyz(centre, 1.5, -1.0),
    ));
    for k in 0..=8 {
        let y = 0.25 * k as f32;
        let major = k % 2 == 0;
        commands.spawn((
            Mesh3d(line.clone()),
            MeshMaterial3d(if k == 0 { dark.clone() } else { light.clone() }),
            Transform::from_xyz(centre, y.max(0.004), -0.98).with_scale(Vec3::new(
                width + 1.0,
                if major { 0.012 } else { 0.005 },
                0.01,
            )),
        ));
    }
    commands.spawn((
        Mesh3d(line),
        MeshMaterial3d(dark),
        Transform::from_xyz(centre, 0.0, 0.6).with_scale(Vec3::new(width + 1.0, 0.01, 0.01)),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(2.0, 8.0, 10.0).looking_at(Vec3::new(centre, 0.0, 0.0), Vec3::Y),
    ));
    commands.insert_resource(GlobalAmbientLight {
        color: Color::WHITE,
        brightness: 600.0,
        ..default()
    });
    // A true side view: orthographic, level, from +Z, the line-up's width across the image and
    // its height centred a little above the figures' middle (the labels sit at 2.05 m).
    commands.spawn((
        Camera3d::default(),
        Projection::Orthographic(OrthographicProjection {
            scaling_mode: bevy::camera::ScalingMode::FixedHorizontal {
                viewport_width: width + 0.6,
            },
            ..OrthographicProjection::default_3d()
        }),
        Transform::from_xyz(centre, 1.1, 10.0).looking_at(Vec3::new(centre, 1.1, 0.0), Vec3::Y),
        FreeCamera::default(),
    ));
}

/// Metres between the figures.
const SPACING: f32 = 1.0;

/// Draws each agent's label over its head.
fn labels(
    mut contexts: EguiContexts,
    cams: Query<(&Camera, &GlobalTransform)>,
    agents: Query<(&Transform, &Label)>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let Ok((camera, cam_t)) = cams.single() else {
        return Ok(());
    };
    for (i, (t, label)) in agents.iter().enumerate() {
        let Ok(p) = camera.world_to_viewport(cam_t, t.translation + Vec3::Y * 2.05) else {
            continue;
        };
        egui::Area::new(egui::Id::new(("label", i)))
            .fixed_pos(egui::pos2(p.x - 40.0, p.y))
            .show(ctx, |ui| {
                ui.label(
                    egui::RichText::new(&label.0)
                        .color(egui::Color32::BLACK)
                        .size(14.0),
                );
            });
    }
    Ok(())
}
