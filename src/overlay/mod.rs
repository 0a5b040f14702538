//! The on-screen overlay (`bevy_egui`): the crowd's age mix by decade with presets, the sex ratio,
//! the agent count, the stance-lock switch, pause and time scale, live stats (fps, frame time,
//! agents, mean speed per decade against the norm) and the clip's load error, if any.
//!
//! Edits are staged and take effect with "apply" (re-ageing the crowd in place, no respawn); the
//! lock switch, pause and time scale act at once. A left click on an agent opens its own window:
//! age, measured speed, and its parameters to edit (the walk blends to them).

use bevy::diagnostic::{DiagnosticsStore, FrameTimeDiagnosticsPlugin};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPlugin, EguiPrimaryContextPass, egui};

use crate::age::model::speed_ratio;
use crate::crowd::{
    AgeMix, CROWDED_PLAZA_DENSITY, CrowdAgent, CrowdConfig, CrowdDynamics, DECADES, Steering,
};
use crate::ecs::{AgeWalkSettings, AgeWalkTiming, ClipLoadStatus};
use crate::render::{DECADE_COLOURS, DebugDraw};

/// The overlay's staged edits.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct OverlayState {
    /// The configuration being edited (applied with the button).
    pub pending: CrowdConfig,
    /// Show the panel.
    pub visible: bool,
}

/// The agent picked with a left click, shown and edited in its own window.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Selected(pub Option<Entity>);

/// Picks the agent under the cursor on a left click (the one whose body passes closest to the
/// ray, within 0.5 m); a click on nothing clears the pick. Clicks on the panel are left to egui.
fn pick(
    mouse: Res<ButtonInput<MouseButton>>,
    windows: Query<&Window>,
    cams: Query<(&Camera, &GlobalTransform)>,
    agents: Query<(Entity, &Transform), With<CrowdAgent>>,
    mut contexts: EguiContexts,
    mut selected: ResMut<Selected>,
) -> Result {
    if !mouse.just_pressed(MouseButton::Left) || contexts.ctx_mut()?.egui_wants_pointer_input() {
        return Ok(());
    }
    let (Ok(window), Ok((camera, cam_t))) = (windows.single(), cams.single()) else {
        return Ok(());
    };
    let Some(cursor) = window.cursor_position() else {
        return Ok(());
    };
    let Ok(ray) = camera.viewport_to_world(cam_t, cursor) else {
        return Ok(());
    };
    let mut best = None;
    for (e, t) in &agents {
        // The body: pelvis to 0.6 m above it; distance from the ray to its middle.
        let centre = t.translation + Vec3::Y * 0.2;
        let along = (centre - ray.origin).dot(*ray.direction);
        if along <= 0.0 {
            continue;
        }
        let d = (ray.origin + *ray.direction * along - centre).length();
        if d < 0.5 && best.is_none_or(|(_, bd, ba)| d < bd || (d == bd && along < ba)) {
            best = Some((e, d, along));
        }
    }
    selected.0 = best.map(|(e, _, _)| e);
    Ok(())
}

/// The picked agent's window: its age, measured speed and parameters, editable.
fn agent_window(
    mut contexts: EguiContexts,
    mut selected: ResMut<Selected>,
    mut agents: Query<(&CrowdAgent, &mut crate::ecs::AgeWalk, &crate::ecs::Walker)>,
    mut gizmos: Gizmos,
    transforms: Query<&Transform>,
) -> Result {
    let Some(e) = selected.0 else { return Ok(()) };
    let Ok((agent, mut walk, walker)) = agents.get_mut(e) else {
        selected.0 = None;
        return Ok(());
    };
    if let Ok(t) = transforms.get(e) {
        gizmos.circle(
            Isometry3d::new(
                Vec3::new(t.translation.x, 0.02, t.translation.z),
                Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
            ),
            0.45,
            Color::WHITE,
        );
    }
    let ctx = contexts.ctx_mut()?;
    let mut p = *walker.current();
    let mut open = true;
    egui::Window::new(format!("agent {}", agent.index))
        .open(&mut open)
        .default_pos([980.0, 10.0])
        .show(ctx, |ui| {
            ui.label(format!(
                "age {:.0}, {:?}, walking {:.2} m/s",
                agent.age,
                agent.sex,
                walker.speed()
            ));
            let mut changed = false;
            egui::ComboBox::from_label("posture")
                .selected_text(p.posture.map_or("upright".to_string(), |t| t.to_string()))
                .show_ui(ui, |ui| {
                    for t in crate::ecs::systems::POSTURES {
                        let name = t.map_or("upright".to_string(), |t| t.to_string());
                        changed |= ui.selectable_value(&mut p.posture, t, name).changed();
                    }
                });
            changed |= ui
                .add(egui::Slider::new(&mut p.curvature, 0.0..=1.0).text("curvature"))
                .changed();
            changed |= ui
                .add(
                    egui::Slider::new(&mut p.stride_reduction, -0.25..=1.0)
                        .text("stride reduction"),
                )
                .changed();
            let mut arm = p.arm();
            if ui
                .add(egui::Slider::new(&mut arm, -0.25..=1.0).text("arm-swing reduction"))
                .changed()
            {
                p.arm_reduction = Some(arm);
                changed = true;
            }
            changed |= ui
                .add(egui::Slider::new(&mut p.tempo, 0.5..=1.5).text("tempo"))
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut p.double_support, 0.5..=2.0).text("double support ×"))
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut p.step_width, -0.05..=0.15).text("step width + (m)"))
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut p.foot_clearance, 0.5..=1.5).text("foot clearance ×"))
                .changed();
            if changed {
                *walk = crate::ecs::AgeWalk::from_params(p);
            }
            if walk.age().is_none() && ui.button("back to its age").clicked() {
                *walk = crate::ecs::AgeWalk::from_age_spec(crate::ecs::AgeSpec {
                    years: agent.age,
                    sex: Some(agent.sex),
                    seed: None,
                });
            }
        });
    if !open {
        selected.0 = None;
    }
    Ok(())
}

/// A message to show at the top of the screen (for example: the clip given could not be read).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct OverlayMessage(pub String);

/// Adds egui and the overlay panel.
#[derive(Clone, Debug, Default)]
pub struct OverlayPlugin;

impl Plugin for OverlayPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<EguiPlugin>() {
            app.add_plugins(EguiPlugin::default());
        }
        if !app.is_plugin_added::<FrameTimeDiagnosticsPlugin>() {
            app.add_plugins(FrameTimeDiagnosticsPlugin::default());
        }
        app.init_resource::<Selected>()
            .add_systems(Startup, init_state)
            .add_systems(EguiPrimaryContextPass, (panel, pick, agent_window));
    }
}

fn init_state(mut commands: Commands, config: Res<CrowdConfig>, state: Option<Res<OverlayState>>) {
    if state.is_none() {
        commands.insert_resource(OverlayState {
            pending: config.clone(),
            visible: true,
        });
    }
}

#[allow(
    clippy::too_many_arguments,
    reason = "one panel over the whole app state"
)]
fn panel(
    mut contexts: EguiContexts,
    mut state: ResMut<OverlayState>,
    mut config: ResMut<CrowdConfig>,
    mut settings: ResMut<AgeWalkSettings>,
    mut time: ResMut<Time<Virtual>>,
    status: Res<ClipLoadStatus>,
    message: Option<Res<OverlayMessage>>,
    timing: Res<AgeWalkTiming>,
    mut draw: ResMut<DebugDraw>,
    diagnostics: Res<DiagnosticsStore>,
    agents: Query<(&CrowdAgent, &crate::ecs::Walker, &crate::ecs::WalkerPose)>,
    mut dynamics: ResMut<CrowdDynamics>,
    rates: Option<ResMut<crate::render::RateDistances>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    if let Some(err) = message
        .map(|m| m.0.clone())
        .or_else(|| status.error.clone())
    {
        egui::Window::new("clip error")
            .anchor(egui::Align2::CENTER_TOP, [0.0, 10.0])
            .show(ctx, |ui| {
                ui.colored_label(egui::Color32::from_rgb(230, 60, 60), err);
            });
    }
    if !state.visible {
        return Ok(());
    }
    egui::Window::new("agewalk crowd")
        .default_pos([10.0, 10.0])
        .show(ctx, |ui| {
            let fps = diagnostics
                .get(&FrameTimeDiagnosticsPlugin::FPS)
                .and_then(|d| d.smoothed())
                .unwrap_or(0.0);
            let ms = diagnostics
                .get(&FrameTimeDiagnosticsPlugin::FRAME_TIME)
                .and_then(|d| d.smoothed())
                .unwrap_or(0.0);
            ui.label(format!(
                "{fps:.0} fps, {ms:.1} ms per frame, {} agents",
                agents.iter().count()
            ));
            ui.label(format!(
                "walk simulation {:.2} ms, rendering and the rest {:.1} ms",
                timing.smoothed_ms,
                (ms as f32 - timing.smoothed_ms).max(0.0)
            ));
            ui.separator();
            ui.label("age mix (share per decade)");
            ui.horizontal(|ui| {
                for (name, mix) in AgeMix::PRESETS {
                    if ui.button(name).clicked() {
                        state.pending.mix = mix;
                    }
                }
            });
            for (k, decade) in DECADES.iter().enumerate() {
                let c = DECADE_COLOURS[k];
                ui.horizontal(|ui| {
                    ui.colored_label(
                        egui::Color32::from_rgb(c[0], c[1], c[2]),
                        format!("{decade}s"),
                    );
                    ui.add(
                        egui::Slider::new(&mut state.pending.mix.weights[k], 0.0..=1.0)
                            .show_value(false),
                    );
                });
            }
            ui.add(
                egui::Slider::new(&mut state.pending.female_share, 0.0..=1.0)
                    .text("share of women"),
            );
            let mut own_mix = state.pending.posture_mix.is_some();
            ui.checkbox(
                &mut own_mix,
                "own posture mix for ages 60+ (else the age model's)",
            );
            if own_mix {
                let mix = state
                    .pending
                    .posture_mix
                    .get_or_insert([0.2, 0.2, 0.2, 0.3, 0.1]);
                for (w, name) in mix.iter_mut().zip([
                    "upright",
                    "extended",
                    "s-shaped",
                    "flexed",
                    "hand-on-knee",
                ]) {
                    ui.add(egui::Slider::new(w, 0.0..=1.0).text(name));
                }
            } else {
                state.pending.posture_mix = None;
            }
            ui.add(egui::Slider::new(&mut state.pending.agents, 1..=3000).text("agents"));
            let side = 2.0 * state.pending.half_size;
            let density = state.pending.agents as f32 / (side * side).max(1.0);
            ui.label(format!("{density:.2} persons/m² on the {side:.0} m plaza"));
            if density > CROWDED_PLAZA_DENSITY {
                ui.colored_label(
                    egui::Color32::from_rgb(230, 170, 60),
                    if dynamics.steering == Steering::SpeedModel {
                        "crowded: with goals crossing every way, the centre jams"
                    } else {
                        "crowded: bodies pass through each other at the centre"
                    },
                );
            }
            ui.horizontal(|ui| {
                if ui.button("apply").clicked() {
                    *config = state.pending.clone();
                }
                ui.label(format!("mean age {:.0}", state.pending.mix.mean_age()));
            });
            ui.separator();
            ui.checkbox(
                &mut settings.lock,
                "stance-foot lock (off: root motion, feet skate)",
            );
            ui.checkbox(
                &mut draw.stance_markers,
                "stance-foot markers (green: pivot)",
            );
            ui.checkbox(&mut draw.skeleton, "skeleton lines");
            ui.checkbox(
                &mut draw.colour_by_age,
                "colour by age (clothes in decade colours)",
            );
            if let Some(mut rates) = rates {
                let mut on = rates.is_on();
                if ui
                    .checkbox(
                        &mut on,
                        "far walks computed less often (every 2nd frame beyond 20 m, 4th beyond 40 m)",
                    )
                    .changed()
                {
                    *rates = if on {
                        crate::render::RateDistances::DEMO
                    } else {
                        crate::render::RateDistances::OFF
                    };
                }
            }
            // The plaza only: the separation rule knows no walls, a scenario's would be walked
            // through.
            if config.agents > 0 {
                let mut model = dynamics.steering == Steering::SpeedModel;
                if ui
                    .checkbox(
                        &mut model,
                        "speed model steering (else the former separation rule)",
                    )
                    .changed()
                {
                    dynamics.steering = if model {
                        Steering::SpeedModel
                    } else {
                        Steering::Separation
                    };
                }
            }
            let mut paused = time.is_paused();
            if ui.checkbox(&mut paused, "pause").changed() {
                if paused { time.pause() } else { time.unpause() }
            }
            let mut speed = time.relative_speed();
            if ui
                .add(egui::Slider::new(&mut speed, 0.1..=3.0).text("time scale"))
                .changed()
            {
                time.set_relative_speed(speed);
            }
        });
    egui::Window::new("walking speed by decade")
        .anchor(egui::Align2::RIGHT_BOTTOM, [-10.0, -10.0])
        .show(ctx, |ui| {
            ui.label("measured over the ground, against the norm (ratios to the 20s)");
            let mut sums = [(0.0f32, 0usize); 8];
            for (a, w, _) in &agents {
                let k = crate::render::decade_index(a.age);
                sums[k].0 += w.speed();
                sums[k].1 += 1;
            }
            let base = sums[0].1.max(1) as f32;
            let young = if sums[0].1 > 0 { sums[0].0 / base } else { 1.0 };
            egui::Grid::new("speeds").show(ui, |ui| {
                for (k, decade) in DECADES.iter().enumerate() {
                    let (s, n) = sums[k];
                    if n == 0 {
                        continue;
                    }
                    ui.label(format!("{decade}s"));
                    ui.label(format!("{n} agents"));
                    ui.label(format!("{:.2} m/s", s / n as f32));
                    ui.label(format!("ratio {:.2}", s / n as f32 / young));
                    ui.label(format!(
                        "norm {:.2}",
                        speed_ratio(*decade as f32 + 5.0, None)
                    ));
                    ui.end_row();
                }
            });
            // The same as a plot: measured speed ratio per decade (points) against the norm
            // (line), both relative to the 20s.
            let measured: Vec<[f64; 2]> = DECADES
                .iter()
                .enumerate()
                .filter(|(k, _)| sums[*k].1 > 0)
                .map(|(k, d)| {
                    [
                        *d as f64 + 5.0,
                        (sums[k].0 / sums[k].1 as f32 / young) as f64,
                    ]
                })
                .collect();
            let norm: Vec<[f64; 2]> = (20..=95)
                .step_by(1)
                .map(|a| [a as f64, speed_ratio(a as f32, None) as f64])
                .collect();
            egui_plot::Plot::new("speed_plot")
                .height(150.0)
                .include_y(0.6)
                .include_y(1.1)
                .legend(egui_plot::Legend::default())
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .show(ui, |plot| {
                    plot.line(egui_plot::Line::new("norm (Bohannon & Andrews 2011)", norm));
                    plot.points(egui_plot::Points::new("measured", measured).radius(4.0));
                });
        });
    Ok(())
}
