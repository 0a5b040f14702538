//! The crowd demo: hundreds of people of mixed ages walk across a plaza, each walking like their
//! age (posture, stride, arm swing) with feet that stay planted, each drawn as a skinned body in
//! their own clothes, skin tone and (greying) hair; the panel can colour the clothes by decade
//! instead (teal 20s → magenta 90s). The overlay edits the age mix live.
//!
//! ```sh
//! cargo run --release --features demo --example crowd -- [--agents N] [--seed S] [--clip FILE.bvh]
//!     [--screenshot OUT.png --frames K] [--no-overlay] [--markers] [--close | --eye-level]
//!     [--offscreen] [--size WxH] [--colour-by-age] [--boxes] [--scenario NAME] [--record DIR]
//!     [--full-rate] [--step-s S]
//! ```
//!
//! `--scenario` loads one of the standard pedestrian scenarios (rimea1, ring, rimea6, rimea7,
//! counterflow, bottleneck, plaza; see `agewalk scenario`) instead of the plaza; `--record DIR`
//! steps a fixed 1/60 s per frame and, on exit, writes `DIR/trajectories.txt` (PedPy's format)
//! and `DIR/agent_ID.bvh` for the first `--record-agents` agents.
//!
//! Camera: the free camera (WASD/arrows to move, hold the left mouse button and drag to look,
//! scroll to change speed); left click picks an agent (its window shows and edits its walk); F
//! follows the picked agent (or the one nearest the centre), F again lets go.

use std::path::PathBuf;

use agewalk::crowd::{CrowdConfig, CrowdPlugin};
use agewalk::ecs::{AgeWalkPlugin, BaseClip};
use agewalk::overlay::{OverlayMessage, OverlayPlugin, Selected};
use agewalk::render::{
    BodyPlugin, BoxMannequinPlugin, DebugDraw, RateDistances, ScreenshotAndExit, ScreenshotPlugin,
};
use bevy::asset::RenderAssetUsages;
use bevy::camera_controller::free_camera::{FreeCamera, FreeCameraPlugin};
use bevy::image::{ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
use bevy::light::CascadeShadowConfigBuilder;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use clap::Parser;

#[derive(Parser, Debug, Clone, Resource)]
#[command(about = "A plaza of mixed-age walkers")]
struct Args {
    /// Number of agents (the plaza's default: 400; a scenario's: its own).
    #[arg(long)]
    agents: Option<usize>,
    /// A standard scenario instead of the plaza: rimea1, ring, rimea6, rimea7, counterflow,
    /// bottleneck or plaza.
    #[arg(long)]
    scenario: Option<agewalk::crowd::scenario::ScenarioKind>,
    /// The ring scenario's density (persons/m²).
    #[arg(long)]
    density: Option<f32>,
    /// Record the walk into this folder (`trajectories.txt` and `agent_ID.bvh`), written on exit.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// How many agents get a BVH when recording.
    #[arg(long, default_value_t = 10)]
    record_agents: usize,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A walk BVH to use instead of the shipped CMU clip (a bad file is shown on screen and the
    /// shipped clip is used).
    #[arg(long)]
    clip: Option<PathBuf>,
    /// Save a screenshot to this PNG after `--frames` frames, then exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 240)]
    frames: u32,
    /// No overlay panel.
    #[arg(long)]
    no_overlay: bool,
    /// Start with the stance-foot markers on.
    #[arg(long)]
    markers: bool,
    /// Start with the camera close to the plaza's centre.
    #[arg(long)]
    close: bool,
    /// Render without a window into an image of `--size` (no display needed): with
    /// `--screenshot` save it, else time `--frames` frames and print the frame time.
    #[arg(long)]
    offscreen: bool,
    /// The window's (or the offscreen image's) size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1280x720", value_parser = agewalk::render::parse_size)]
    size: UVec2,
    /// Clothes in the colours of the agents' decades.
    #[arg(long)]
    colour_by_age: bool,
    /// Draw the old box mannequins (one entity per bone) instead of the bodies: a debug view.
    #[arg(long)]
    boxes: bool,
    /// Start with the camera at eye level (1.6 m) near the plaza's centre.
    #[arg(long)]
    eye_level: bool,
    /// Start with this agent (by index) picked, its window open.
    #[arg(long)]
    select: Option<u32>,
    /// Advance time by this many seconds a frame, whatever the frame took (a fixed step: under
    /// software rendering a frame takes about a second, so by default the walk steps at its
    /// longest step, 1/15 s, and far walks are computed every frame).
    #[arg(long, value_name = "S")]
    step_s: Option<f64>,
    /// Compute every agent's walk every frame (by default those beyond 20 m from the camera
    /// are computed every 2nd frame, beyond 40 m every 4th, and shown interpolated between).
    #[arg(long)]
    full_rate: bool,
}

fn main() -> AppExit {
    let args = Args::parse();
    // The clip first, so that a bad `--clip` can be shown on screen and a missing shipped clip
    // ends with a message instead of a panic.
    let (clip, message) = match choose_clip(&args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("crowd: {e}");
            return AppExit::from_code(2);
        }
    };
    let scenario = match args.scenario {
        Some(kind) => {
            let options = agewalk::crowd::scenario::ScenarioOptions {
                agents: args.agents,
                density: args.density,
                seed: args.seed,
                ..default()
            };
            match agewalk::crowd::scenario::build(kind, &options) {
                Ok(s) => Some(s),
                Err(e) => {
                    eprintln!("crowd: {e}");
                    return AppExit::from_code(2);
                }
            }
        }
        None => None,
    };
    let mut app = App::new();
    agewalk::render::add_window_or_offscreen(
        &mut app,
        "agewalk crowd",
        args.size,
        args.offscreen,
        args.frames,
    );
    app.insert_resource(ClearColor(Color::srgb(0.62, 0.75, 0.88)))
        .add_plugins((AgeWalkPlugin::default(), CrowdPlugin, FreeCameraPlugin))
        .insert_resource(CrowdConfig {
            agents: args.agents.unwrap_or(400),
            seed: args.seed,
            ..default()
        })
        .insert_resource(args.clone())
        .add_systems(Startup, scene)
        .add_systems(Update, (follow_toggle, follow, preselect))
        .add_plugins(ScreenshotPlugin);
    agewalk::ecs::share_clip(&mut app, clip);
    if let Some(scenario) = &scenario {
        agewalk::crowd::run::spawn_scene(app.world_mut(), scenario);
    }
    if let Some(dir) = &args.record {
        app.add_plugins(agewalk::crowd::record::RecordPlugin {
            dir: dir.clone(),
            keep: args.record_agents,
            fps: 60.0,
        });
    }
    if let Some(step) = args.step_s {
        if !(step > 0.0 && step <= 1.0) {
            eprintln!("crowd: --step-s must be in (0, 1] s, got {step}");
            return AppExit::from_code(2);
        }
        if args.record.is_some() {
            eprintln!("crowd: --record steps 1/60 s a frame itself; leave out --step-s");
            return AppExit::from_code(2);
        }
        app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
            std::time::Duration::from_secs_f64(step),
        ));
    }
    if let Some(m) = message {
        app.insert_resource(OverlayMessage(m));
    }
    if let Some(path) = &args.screenshot {
        app.insert_resource(ScreenshotAndExit {
            path: path.clone(),
            frames: args.frames,
        });
    }
    if !args.no_overlay {
        app.add_plugins(OverlayPlugin);
    }
    if args.boxes {
        app.add_plugins(BoxMannequinPlugin);
    } else {
        app.add_plugins(BodyPlugin);
        // Far walks computed less often; every frame when recording (the recorded walk is the
        // scenario runner's) or when asked.
        if args.record.is_none() && !args.full_rate {
            app.insert_resource(RateDistances::DEMO);
        }
    }
    app.insert_resource(DebugDraw {
        stance_markers: args.markers,
        colour_by_age: args.colour_by_age,
        ..default()
    });
    app.run()
}

/// The shared clip: `--clip` if it loads, else the shipped walk with a message for the screen.
/// Fails only if the shipped walk itself cannot be read.
fn choose_clip(args: &Args) -> Result<(BaseClip, Option<String>), agewalk::ecs::BaseClipError> {
    let shipped = || BaseClip::from_file(agewalk::asset_path(agewalk::SHIPPED_CLIP));
    match &args.clip {
        Some(path) => match BaseClip::from_file(path) {
            Ok(c) => Ok((c, None)),
            Err(e) => {
                eprintln!("crowd: {e}; using the shipped clip");
                Ok((
                    shipped()?,
                    Some(format!("{e}\nusing the shipped clip instead")),
                ))
            }
        },
        None => Ok((shipped()?, None)),
    }
}

/// `--select`: pick that agent once it exists.
fn preselect(
    args: Res<Args>,
    selected: Option<ResMut<Selected>>,
    agents: Query<(Entity, &agewalk::crowd::CrowdAgent)>,
    mut done: Local<bool>,
) {
    let (Some(index), Some(mut selected), false) = (args.select, selected, *done) else {
        return;
    };
    if let Some((e, _)) = agents.iter().find(|(_, a)| a.index == index) {
        selected.0 = Some(e);
        *done = true;
    }
}

/// A checker texture so motion over the ground reads.
fn checker() -> Image {
    let n = 64u32;
    let mut data = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let light = ((x / 8) + (y / 8)) % 2 == 0;
            let v = if light { 200 } else { 170 };
            data.extend_from_slice(&[v, v, (v as f32 * 0.95) as u8, 255]);
        }
    }
    let mut image = Image::new(
        Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        ..ImageSamplerDescriptor::nearest()
    });
    image
}

fn scene(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut images: ResMut<Assets<Image>>,
    (config, dynamics, args): (
        Res<CrowdConfig>,
        Res<agewalk::crowd::CrowdDynamics>,
        Res<Args>,
    ),
    goals: Query<(&Transform, &agewalk::crowd::Goal)>,
) {
    // The ground covers the plaza and every wall, with a margin.
    let reach = dynamics
        .walls
        .segments()
        .iter()
        .flat_map(|s| [s.a.abs().max_element(), s.b.abs().max_element()])
        .fold(config.half_size, f32::max);
    let size = reach * 2.0 + 10.0;
    // A scenario's camera frames its walls.
    let scenario_view = args
        .scenario
        .filter(|k| *k != agewalk::crowd::scenario::ScenarioKind::Plaza)
        .and_then(|_| {
            let segs = dynamics.walls.segments();
            let lo = segs.iter().map(|s| s.a.min(s.b)).reduce(Vec2::min)?;
            let hi = segs.iter().map(|s| s.a.max(s.b)).reduce(Vec2::max)?;
            Some(((lo + hi) * 0.5, (hi - lo).max_element()))
        });
    let tiles = size / 4.0; // the texture (8 × 8 squares) repeats every 4 m: 0.5 m squares
    let mut plane = Plane3d::default().mesh().size(size, size).build();
    if let Some(bevy::mesh::VertexAttributeValues::Float32x2(uvs)) =
        plane.attribute_mut(Mesh::ATTRIBUTE_UV_0)
    {
        for uv in uvs.iter_mut() {
            uv[0] *= tiles;
            uv[1] *= tiles;
        }
    }
    commands.spawn((
        Mesh3d(meshes.add(plane)),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color_texture: Some(images.add(checker())),
            perceptual_roughness: 0.95,
            ..default()
        })),
    ));
    // Benches (the plaza) or walls (a scenario), from the obstacles the crowd avoids.
    let wood = materials.add(StandardMaterial {
        base_color: Color::srgb(0.45, 0.3, 0.18),
        ..default()
    });
    if args
        .scenario
        .is_none_or(|k| k == agewalk::crowd::scenario::ScenarioKind::Plaza)
    {
        let bench = meshes.add(Cuboid::new(3.0, 0.45, 0.6));
        for (c, _, angle) in agewalk::crowd::plaza_benches(config.half_size) {
            commands.spawn((
                Mesh3d(bench.clone()),
                MeshMaterial3d(wood.clone()),
                // The footprint's angle is counter-clockwise in ground (x, y) = Bevy (X, Z):
                // a turn about +Y by minus that angle.
                Transform::from_xyz(c.x, 0.225, c.y).with_rotation(Quat::from_rotation_y(-angle)),
            ));
        }
    } else {
        let wall = materials.add(StandardMaterial {
            base_color: Color::srgb(0.55, 0.55, 0.6),
            ..default()
        });
        for seg in dynamics.walls.segments() {
            let d = seg.b - seg.a;
            let mid = (seg.a + seg.b) * 0.5;
            commands.spawn((
                Mesh3d(meshes.add(Cuboid::new(d.length() + 0.1, 1.2, 0.1))),
                MeshMaterial3d(wall.clone()),
                // The box's length along X turned onto the segment (ground y is Bevy Z).
                Transform::from_xyz(mid.x, 0.6, mid.y)
                    .with_rotation(Quat::from_rotation_y(-d.y.atan2(d.x))),
            ));
        }
    }
    commands.spawn((
        DirectionalLight {
            illuminance: 9000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(12.0, 25.0, 8.0).looking_at(Vec3::ZERO, Vec3::Y),
        CascadeShadowConfigBuilder {
            maximum_distance: 80.0,
            first_cascade_far_bound: 15.0,
            ..default()
        }
        .build(),
    ));
    commands.insert_resource(GlobalAmbientLight {
        color: Color::WHITE,
        brightness: 300.0,
        ..default()
    });
    commands.spawn((
        Camera3d::default(),
        {
            // About the plaza's centre, or the scenario's (whose own view, from above and in
            // front, is the default there; --eye-level and --close still apply).
            let c = scenario_view.map_or(Vec3::ZERO, |(c, _)| Vec3::new(c.x, 0.0, c.y));
            // From in front, or the first way round with no wall between (the bottleneck's
            // eye-level view from in front looked at the back of its side wall).
            let from = |distance: f32| {
                let o = clear_offset(&dynamics.walls, Vec2::new(c.x, c.z), distance);
                Vec3::new(o.x, 0.0, o.y)
            };
            if args.eye_level {
                // Beside the agents' ways, not on one (in the bottleneck the first clear way
                // round put the camera in the stream beyond the door: a walker filled the
                // frame, its feet out of view).
                let paths: Vec<AgentPath> = goals
                    .iter()
                    .map(|(t, g)| AgentPath::of(Vec2::new(t.translation.x, t.translation.z), &g.0))
                    .collect();
                let spot = eye_level_spot(&dynamics.walls, Vec2::new(c.x, c.z), &paths);
                Transform::from_translation(Vec3::new(spot.x, 1.6, spot.y))
                    .looking_at(c + Vec3::new(0.0, 0.8, 0.0), Vec3::Y)
            } else if args.close {
                Transform::from_translation(c + from(9.0) + Vec3::Y * 4.0)
                    .looking_at(c + Vec3::new(0.0, 0.5, 0.0), Vec3::Y)
            } else if let Some((_, extent)) = scenario_view {
                Transform::from_translation(
                    c + Vec3::new(0.0, extent * 0.7 + 4.0, extent * 0.8 + 4.0),
                )
                .looking_at(c, Vec3::Y)
            } else {
                Transform::from_xyz(0.0, 16.0, 30.0).looking_at(Vec3::new(0.0, 0.0, 2.0), Vec3::Y)
            }
        },
        FreeCamera {
            walk_speed: 8.0,
            run_speed: 25.0,
            ..default()
        },
        FollowCam::default(),
    ));
}

/// A ground offset `distance` from `c` from which the line to `c` crosses no wall: the first of
/// eight ways round, starting in front (+Z); in front if none is clear.
fn clear_offset(walls: &agewalk::crowd::Walls, c: Vec2, distance: f32) -> Vec2 {
    (0..8)
        .map(|k| {
            let a = k as f32 * std::f32::consts::FRAC_PI_4;
            Vec2::new(a.sin(), a.cos()) * distance
        })
        .find(|&o| !walls.crossed(c + o, c))
        .unwrap_or(Vec2::new(0.0, distance))
}

/// An agent's way at the start: its position and its route's waypoints in order, or the
/// circle it walks round.
enum AgentPath {
    Line(Vec<Vec2>),
    Circle { centre: Vec2, radius: f32 },
}

impl AgentPath {
    fn of(at: Vec2, destination: &agewalk::crowd::route::Destination) -> AgentPath {
        use agewalk::crowd::route::Destination;
        match destination {
            Destination::Route(r) => AgentPath::Line(
                std::iter::once(at)
                    .chain(r.waypoints().iter().map(|s| (s.a + s.b) * 0.5))
                    .collect(),
            ),
            Destination::Around { centre } => AgentPath::Circle {
                centre: *centre,
                radius: (at - *centre).length(),
            },
            _ => AgentPath::Line(vec![at]),
        }
    }

    /// How far `p` is from this way (m).
    fn distance(&self, p: Vec2) -> f32 {
        match self {
            AgentPath::Line(points) if points.len() == 1 => (p - points[0]).length(),
            AgentPath::Line(points) => points
                .windows(2)
                .map(|w| agewalk::crowd::Segment { a: w[0], b: w[1] }.distance(p))
                .fold(f32::INFINITY, f32::min),
            AgentPath::Circle { centre, radius } => ((p - *centre).length() - radius).abs(),
        }
    }
}

/// Where an eye-level camera looking at `c` stands: the first of 16 ways round (from in
/// front), at 7 m, then 5, then 9, whose line of sight to `c` crosses no wall and which is at
/// least 3 m from every agent's way; failing that, the clear one farthest from them (7 m in
/// front if none is clear).
fn eye_level_spot(walls: &agewalk::crowd::Walls, c: Vec2, paths: &[AgentPath]) -> Vec2 {
    let clearance = |p: Vec2| {
        paths
            .iter()
            .map(|a| a.distance(p))
            .fold(f32::INFINITY, f32::min)
    };
    let mut best: Option<(f32, Vec2)> = None;
    for distance in [7.0f32, 5.0, 9.0] {
        for k in 0..16 {
            let a = k as f32 * std::f32::consts::TAU / 16.0;
            let p = c + Vec2::new(a.sin(), a.cos()) * distance;
            if walls.crossed(p, c) {
                continue;
            }
            let free = clearance(p);
            if free >= 3.0 {
                return p;
            }
            if best.is_none_or(|(f, _)| free > f) {
                best = Some((free, p));
            }
        }
    }
    best.map_or(c + Vec2::new(0.0, 7.0), |(_, p)| p)
}

/// Following one agent with the camera.
#[derive(Component, Default)]
struct FollowCam {
    target: Option<Entity>,
}

fn follow_toggle(
    keys: Res<ButtonInput<KeyCode>>,
    selected: Option<Res<Selected>>,
    mut cams: Query<&mut FollowCam>,
    agents: Query<(Entity, &Transform), With<agewalk::crowd::CrowdAgent>>,
) {
    if !keys.just_pressed(KeyCode::KeyF) {
        return;
    }
    let picked = selected.and_then(|s| s.0);
    for mut f in &mut cams {
        f.target = match f.target {
            Some(_) => None,
            None => picked.or_else(|| {
                agents
                    .iter()
                    .min_by(|a, b| {
                        a.1.translation
                            .length()
                            .total_cmp(&b.1.translation.length())
                    })
                    .map(|(e, _)| e)
            }),
        };
    }
}

fn follow(
    mut cams: Query<(&FollowCam, &mut Transform)>,
    agents: Query<&Transform, Without<FollowCam>>,
) {
    for (f, mut cam) in &mut cams {
        let Some(t) = f.target.and_then(|e| agents.get(e).ok()) else {
            continue;
        };
        let behind = t.rotation * Vec3::new(0.0, 0.0, -4.0);
        let eye = t.translation + behind + Vec3::Y * 1.2;
        cam.translation = cam.translation.lerp(eye, 0.1);
        cam.look_at(t.translation, Vec3::Y);
    }
}
