//! The look of an agent, and the demos' window and screenshot helpers.
//!
//! | Plugin | What it draws |
//! | --- | --- |
//! | [`BodyPlugin`] | every agent as a smooth body ([`crate::body`]) skinned on the GPU from one buffer of all agents' joints: one entity per agent, three levels of detail, clothes, skin and hair coloured per agent (or by decade: [`DebugDraw::colour_by_age`]) |
//! | [`BoxMannequinPlugin`] | the old box mannequins, one entity per bone: a debug view |
//! | [`DebugDrawPlugin`] | skeleton lines and stance-foot markers ([`DebugDraw`]), added by both |
//!
//! An agent's age for colouring is the crowd's, or its [`AgeWalk::age`] (parameters without an
//! age count as the 20s); the decades run from teal (20s) through yellow to magenta (90s),
//! [`DECADE_COLOURS`].

mod bodies;
mod boxes;
mod material;

use bevy::prelude::*;

/// The update-rate level of detail's distances, kept with the headless components.
pub use crate::ecs::RateDistances;
pub use bodies::{AgentBones, Body, BodyAssets, BodyPlugin, BodySystems, ClipBody, LodDistances};
pub use boxes::{BoxMannequinPlugin, Mannequin, MannequinAssets, MannequinBone};
pub use material::{
    ATTRIBUTE_BODY_JOINTS, ATTRIBUTE_BODY_REGION, ATTRIBUTE_BODY_WEIGHTS, BodyExtension,
    BodyLayout, BodyMaterial, bevy_skinned_body_mesh, body_mesh,
};

use crate::crowd::CrowdAgent;
use crate::ecs::{AgeWalk, AgeWalkSystems, BaseClip, Walker, WalkerPose};
use crate::motion::roles::Side;

/// sRGB colours of the decades 20s–90s.
pub const DECADE_COLOURS: [[u8; 3]; 8] = [
    [31, 158, 137],
    [53, 183, 121],
    [110, 206, 88],
    [181, 222, 43],
    [253, 231, 37],
    [252, 166, 54],
    [225, 100, 98],
    [177, 42, 144],
];

/// The age an agent is drawn as: the crowd's, else its [`AgeWalk::age`], else 20.
pub fn drawn_age(walk: &AgeWalk, crowd: Option<&CrowdAgent>) -> f32 {
    crowd
        .map(|c| c.age)
        .or(walk.age().map(|a| a.years))
        .unwrap_or(20.0)
}

/// The decade bucket (0 = 20s … 7 = 90s) of an age.
pub fn decade_index(age: f32) -> usize {
    (((age.max(20.0) - 20.0) / 10.0) as usize).min(7)
}

/// Debug drawing (gizmos): planted-foot anchors and skeleton lines.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct DebugDraw {
    /// A ring at every planted foot's anchor (green at the pivot, white for a held foot).
    pub stance_markers: bool,
    /// Lines from each joint to its parent.
    pub skeleton: bool,
    /// Clothes in the colour of the agent's decade ([`DECADE_COLOURS`]) instead of its own.
    pub colour_by_age: bool,
}

/// The debug drawing ([`DebugDraw`]): skeleton lines and stance markers as gizmos. Added by
/// [`BodyPlugin`] and [`BoxMannequinPlugin`].
#[derive(Clone, Debug, Default)]
pub struct DebugDrawPlugin;

impl Plugin for DebugDrawPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<DebugDraw>()
            .add_systems(PostUpdate, debug_draw.after(AgeWalkSystems::Animate));
    }
}

fn debug_draw(
    draw: Res<DebugDraw>,
    clips: Res<Assets<BaseClip>>,
    agents: Query<(&Walker, &WalkerPose)>,
    mut gizmos: Gizmos,
) {
    if !draw.stance_markers && !draw.skeleton {
        return;
    }
    let flat = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    for (walker, pose) in &agents {
        let Some(base) = walker.clip_id().and_then(|id| clips.get(id)) else {
            continue;
        };
        let skel = base.cycle().skeleton();
        if draw.stance_markers {
            for (i, side) in Side::BOTH.into_iter().enumerate() {
                if let Some((_, a)) = pose.planted[i] {
                    let colour = if pose.pivot == Some(side) {
                        Color::srgb(0.1, 0.9, 0.2)
                    } else {
                        Color::WHITE
                    };
                    gizmos.circle(Isometry3d::new(a + Vec3::Y * 0.01, flat), 0.06, colour);
                }
            }
        }
        if draw.skeleton && pose.world.positions.len() == skel.len() {
            for (j, joint) in skel.joints().iter().enumerate() {
                if let Some(p) = joint.parent {
                    gizmos.line(
                        pose.world.positions[p],
                        pose.world.positions[j],
                        Color::BLACK,
                    );
                }
            }
        }
    }
}

/// Saves the primary window (or the [`OffscreenTarget`]) to `path` after `frames` frames and exits (with an error if the
/// capture never arrives): the demos' `--screenshot` mode. Add it with [`ScreenshotPlugin`].
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct ScreenshotAndExit {
    /// The PNG to write.
    pub path: std::path::PathBuf,
    /// Frames to render first.
    pub frames: u32,
}

/// Bevy's default plugins for a demo window of `size` (logical pixels, width × height) titled
/// `title`, with the compute pool on every core ([`crate::ecs::crowd_task_pools`]: Bevy's
/// default leaves one on 2 cores).
pub fn demo_plugins(title: &str, size: UVec2) -> impl PluginGroup {
    DefaultPlugins
        .set(crate::ecs::crowd_task_pools(None))
        .set(WindowPlugin {
            primary_window: Some(Window {
                title: title.into(),
                resolution: (size.x, size.y).into(),
                ..default()
            }),
            ..default()
        })
}

/// Bevy's default plugins with no window and no windowing system (no display needed): the
/// app loops as fast as it can; add [`OffscreenPlugin`] so the cameras draw into an image.
pub fn offscreen_plugins() -> impl PluginGroup {
    DefaultPlugins
        .set(crate::ecs::crowd_task_pools(None))
        .set(WindowPlugin {
            primary_window: None,
            exit_condition: bevy::window::ExitCondition::DontExit,
            ..default()
        })
        .disable::<bevy::winit::WinitPlugin>()
}

/// A window or image size from the command line, `WIDTHxHEIGHT` in pixels (`1600x600`), each
/// from 16 to 8192.
pub fn parse_size(s: &str) -> Result<UVec2, String> {
    let bad = || format!("size {s:?}: wants WIDTHxHEIGHT in pixels, e.g. 1600x600");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(format!(
            "size {s:?}: width and height must be 16 to 8192 pixels"
        ));
    }
    Ok(UVec2::new(w, h))
}

/// The demos' rendering: a window of `size` titled `title` (redrawn continuously), or with
/// `offscreen` no window and an image of that size ([`OffscreenPlugin`], `frames` to run when
/// no screenshot is asked for).
pub fn add_window_or_offscreen(
    app: &mut App,
    title: &str,
    size: UVec2,
    offscreen: bool,
    frames: u32,
) {
    if offscreen {
        app.add_plugins(offscreen_plugins())
            .add_plugins(OffscreenPlugin {
                width: size.x,
                height: size.y,
                frames,
            });
    } else {
        app.add_plugins(demo_plugins(title, size))
            .insert_resource(bevy::winit::WinitSettings::continuous());
    }
}

/// Rendering without a window (`--offscreen`): every 3D camera draws into one image of this
/// size ([`OffscreenTarget`]), [`ScreenshotAndExit`] saves that image, and without a screenshot
/// the app times its frames ([`FrameTimes`]) and exits after `frames`. Any size and aspect
/// works: the cameras' projections follow the image (the crowd demo at 1600 × 600 and the
/// line-up at 1600 × 480 checked by eye, 2026-12-22).
#[derive(Clone, Debug, PartialEq)]
pub struct OffscreenPlugin {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Frames to run before exiting when no screenshot is asked for.
    pub frames: u32,
}

/// The image the cameras draw into when rendering offscreen.
#[derive(Resource, Clone, Debug)]
pub struct OffscreenTarget(pub Handle<Image>);

/// Frame times measured offscreen (s), one per frame after the first.
#[derive(Resource, Clone, Debug, Default)]
pub struct FrameTimes(pub Vec<f64>);

impl Plugin for OffscreenPlugin {
    fn build(&self, app: &mut App) {
        use bevy::render::render_resource::{TextureFormat, TextureUsages};
        let mut image =
            Image::new_target_texture(self.width, self.height, TextureFormat::Rgba8UnormSrgb, None);
        image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        let handle = app.world_mut().resource_mut::<Assets<Image>>().add(image);
        let frames = self.frames;
        app.insert_resource(OffscreenTarget(handle))
            .init_resource::<FrameTimes>()
            .add_plugins(bevy::app::ScheduleRunnerPlugin::run_loop(
                std::time::Duration::ZERO,
            ))
            .add_systems(PostStartup, target_cameras)
            .add_systems(
                Last,
                move |time: Res<Time<Real>>,
                      mut times: ResMut<FrameTimes>,
                      shot: Option<Res<ScreenshotAndExit>>,
                      mut exit: MessageWriter<AppExit>| {
                    times.0.push(time.delta_secs_f64());
                    if shot.is_none() && times.0.len() as u32 >= frames {
                        let t = &times.0[times.0.len() / 2..];
                        let mut sorted = t.to_vec();
                        sorted.sort_by(f64::total_cmp);
                        println!(
                            "offscreen: {} frames, last {}: mean {:.2} ms, median {:.2} ms",
                            times.0.len(),
                            t.len(),
                            1e3 * t.iter().sum::<f64>() / t.len() as f64,
                            1e3 * sorted[sorted.len() / 2]
                        );
                        exit.write(AppExit::Success);
                    }
                },
            );
    }
}

fn target_cameras(
    mut commands: Commands,
    target: Res<OffscreenTarget>,
    cameras: Query<Entity, With<Camera3d>>,
) {
    for e in &cameras {
        commands
            .entity(e)
            .insert(bevy::camera::RenderTarget::Image(target.0.clone().into()));
    }
}

/// Runs [`ScreenshotAndExit`] when that resource is present.
#[derive(Clone, Debug, Default)]
pub struct ScreenshotPlugin;

impl Plugin for ScreenshotPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            Update,
            screenshot_and_exit.run_if(resource_exists::<ScreenshotAndExit>),
        );
    }
}

fn screenshot_and_exit(
    mut commands: Commands,
    shot: Res<ScreenshotAndExit>,
    offscreen: Option<Res<OffscreenTarget>>,
    frame: Res<bevy::diagnostic::FrameCount>,
    mut exit: MessageWriter<AppExit>,
) {
    use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
    if frame.0 == shot.frames {
        let screenshot = match offscreen {
            Some(t) => Screenshot::image(t.0.clone()),
            None => Screenshot::primary_window(),
        };
        commands
            .spawn(screenshot)
            .observe(save_to_disk(shot.path.clone()))
            .observe(
                |_: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                    exit.write(AppExit::Success);
                },
            );
    }
    if frame.0 > shot.frames + 300 {
        error!("the screenshot never arrived");
        exit.write(AppExit::error());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_as_width_by_height_or_say_what_is_wrong() {
        assert_eq!(parse_size("1600x600"), Ok(UVec2::new(1600, 600)));
        assert_eq!(parse_size("640X480"), Ok(UVec2::new(640, 480)));
        for bad in [
            "1600", "x600", "1600x", "16.5x9", "-1x5", "0x600", "9000x100", "",
        ] {
            let e = parse_size(bad).unwrap_err();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }
}
