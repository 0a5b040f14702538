//! Trajectories on record, in formats outside tools read:
//!
//! - `trajectories.txt` in PedPy's text format (`pedpy.load_trajectory_from_txt`): a
//!   `# framerate: F` comment, then one line `id frame x y z` per agent and frame, metres; x, y
//!   are the ground coordinates (Bevy's X and Z) of the point under the pelvis, z its height
//!   (the ground's, 0 on flat ground).
//! - `agents.txt`: one line `id group age free_speed radius` per agent (years, m/s, m): who
//!   walked each track, so its speed can be set against the age norms without our code (the
//!   age is `NaN` for an agent of the demo that walks by parameters, not by age).
//! - `agent_ID.bvh` per kept agent: its walk in world space in the clip's skeleton at the
//!   agent's size (metres): the root's translation and every joint's local rotation from its
//!   world joints, so a BVH tool replays exactly what the ECS drew.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};

use super::run::Outcome;
use crate::motion::bvh;
use crate::motion::clip::{Clip, ClipError};
use crate::motion::pose::{ModelPose, Pose, local_pose_from_model};
use crate::motion::skeleton::Skeleton;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file or folder could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// An agent's joints do not make a clip (non-finite values).
    #[error("agent {id}: its joints do not make a clip: {source}")]
    Clip {
        /// The agent.
        id: u32,
        /// The cause.
        source: ClipError,
    },
}

/// The trajectories as PedPy text.
pub fn trajectories_text(out: &Outcome) -> String {
    let frames = out.frames();
    let mut s = String::with_capacity(64 + out.ids.len() * frames * 32);
    let _ = writeln!(s, "# framerate: {:.2}", out.fps);
    let _ = writeln!(
        s,
        "# id frame x/m y/m z/m: agewalk trajectories, in m; x, y = Bevy X, Z (the ground \
         under the pelvis); z = Bevy Y"
    );
    for f in 0..frames {
        for (k, id) in out.ids.iter().enumerate() {
            let p = out.tracks[k][f];
            if p.is_finite() {
                let _ = writeln!(s, "{id} {f} {:.4} {:.4} {:.4}", p.x, p.y, p.z);
            }
        }
    }
    s
}

/// The agents' table: one line per agent, its id, group, age (years), free speed (m/s, as its
/// walk reports it at the end: the age norm at its stature) and body radius (m).
pub fn agents_text(out: &Outcome) -> String {
    let mut s = String::with_capacity(128 + out.ids.len() * 32);
    let _ = writeln!(
        s,
        "# id group age/years free_speed/(m/s) radius/m: agewalk agents, the ids of \
         trajectories.txt"
    );
    for (k, id) in out.ids.iter().enumerate() {
        let at = |v: &[f32]| v.get(k).copied().unwrap_or(f32::NAN);
        let _ = writeln!(
            s,
            "{id} {} {:.2} {:.4} {:.4}",
            out.groups.get(k).copied().unwrap_or(0),
            at(&out.ages),
            at(&out.free_speeds),
            at(&out.radii)
        );
    }
    s
}

/// Joints whose local translation strays further than this from their offset (m) get position
/// channels in the recording.
const STRETCH_M: f32 = 1e-4;

/// A clip of `skeleton` whose frames are the world joints `poses` (each joint's local
/// rotation and translation recovered from its parent's world transform). A joint whose bone
/// does not keep its rest length in every frame (the stance lock's leg IK reaches a little, the
/// step width rolls the hips about the walking direction) gets position channels ahead of its
/// rotation channels, which BVH allows on any joint, so that nothing of the pose is lost.
pub fn world_clip(skeleton: &Skeleton, fps: f32, poses: &[ModelPose]) -> Result<Clip, ClipError> {
    use crate::motion::skeleton::{Channel, Channels};
    let n = skeleton.len();
    let mut rotations: Vec<Quat> = Vec::with_capacity(n * poses.len());
    let mut translations: Vec<Vec3> = Vec::with_capacity(n * poses.len());
    let mut local = Pose::rest(skeleton);
    let mut stretched = vec![false; n];
    for pose in poses {
        local_pose_from_model(skeleton, pose, &mut local);
        for (j, t) in local.translations.iter().enumerate() {
            stretched[j] |= t.distance(skeleton.joint(j).offset) > STRETCH_M;
        }
        rotations.extend_from_slice(&local.rotations);
        translations.extend_from_slice(&local.translations);
    }
    let mut joints = skeleton.joints().to_vec();
    for (joint, stretched) in joints.iter_mut().zip(stretched) {
        if stretched && !joint.channels.has_position() {
            let mut list = vec![Channel::Xposition, Channel::Yposition, Channel::Zposition];
            list.extend(joint.channels.as_slice().iter().copied());
            if let Some(c) = Channels::new(list) {
                joint.channels = c;
            }
        }
    }
    let skeleton = Skeleton::new(joints).unwrap_or_else(|| skeleton.clone());
    Clip::new(skeleton, 1.0 / fps, rotations, translations)
}

/// Writes `DIR/trajectories.txt`, `DIR/agents.txt` and `DIR/agent_ID.bvh` for every kept
/// agent; returns the files written.
pub fn write(dir: &Path, out: &Outcome) -> Result<Vec<PathBuf>, RecordError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RecordError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut written = Vec::new();
    let path = dir.join("trajectories.txt");
    let mut file = std::fs::File::create(&path).map_err(io(&path))?;
    file.write_all(trajectories_text(out).as_bytes())
        .map_err(io(&path))?;
    written.push(path);
    let path = dir.join("agents.txt");
    std::fs::write(&path, agents_text(out)).map_err(io(&path))?;
    written.push(path);
    for (id, skeleton, poses) in &out.joints {
        let clip = world_clip(skeleton, out.fps, poses)
            .map_err(|source| RecordError::Clip { id: *id, source })?;
        let path = dir.join(format!("agent_{id}.bvh"));
        std::fs::write(&path, bvh::write(&clip)).map_err(io(&path))?;
        written.push(path);
    }
    Ok(written)
}

/// Records a running app (the demo) like a scenario run: every crowd agent's ground point each
/// frame and the first `keep` agents' joints, written to `dir` when the app exits. The frames
/// must be of equal length for the framerate to mean anything: the demo steps a fixed time per
/// frame while it records.
#[derive(Clone, Debug)]
pub struct RecordPlugin {
    /// Where the files go.
    pub dir: PathBuf,
    /// How many agents (the lowest ids) get a BVH.
    pub keep: usize,
    /// Frames per second of the fixed step.
    pub fps: f32,
}

/// What [`RecordPlugin`] has gathered so far.
#[derive(bevy::prelude::Resource, Debug)]
pub struct Recording {
    plugin: RecordPlugin,
    /// Per agent id: its track from the frame it was first seen (earlier frames NaN).
    tracks: std::collections::BTreeMap<u32, Vec<Vec3>>,
    /// Per agent id: its group, age, free speed and body radius as last seen.
    who: std::collections::BTreeMap<u32, (u8, f32, f32, f32)>,
    joints: std::collections::BTreeMap<u32, (Skeleton, Vec<ModelPose>)>,
    frames: usize,
    written: bool,
}

impl bevy::prelude::Plugin for RecordPlugin {
    fn build(&self, app: &mut bevy::prelude::App) {
        use bevy::prelude::*;
        app.insert_resource(Recording {
            plugin: self.clone(),
            tracks: Default::default(),
            who: Default::default(),
            joints: Default::default(),
            frames: 0,
            written: false,
        })
        .insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
            std::time::Duration::from_secs_f32(1.0 / self.fps.clamp(10.0, 240.0)),
        ))
        .add_systems(
            PostUpdate,
            gather.after(bevy::transform::TransformSystems::Propagate),
        )
        .add_systems(Last, write_on_exit);
    }
}

type RecordedAgent<'a> = (
    &'a bevy::prelude::Transform,
    &'a crate::ecs::Walker,
    &'a crate::ecs::WalkerPose,
    Option<&'a super::run::ScenarioAgent>,
    Option<&'a super::CrowdAgent>,
    Option<&'a crate::ecs::AgeWalk>,
);

fn gather(
    mut rec: bevy::prelude::ResMut<Recording>,
    agents: bevy::prelude::Query<RecordedAgent>,
    clips: bevy::prelude::Res<bevy::prelude::Assets<crate::ecs::BaseClip>>,
    dynamics: Option<bevy::prelude::Res<super::CrowdDynamics>>,
) {
    let frame = rec.frames;
    let keep = rec.plugin.keep;
    let radius = dynamics.map_or(super::BODY_RADIUS_M, |d| d.radius);
    for (t, w, pose, scenario, crowd, age) in &agents {
        let Some(id) = scenario.map(|s| s.id).or(crowd.map(|c| c.index)) else {
            continue;
        };
        let years = crowd
            .map(|c| c.age)
            .or(age.and_then(|a| a.age()).map(|a| a.years))
            .unwrap_or(f32::NAN);
        let group = scenario.map_or(0, |s| s.group);
        rec.who
            .insert(id, (group, years, w.free_speed(), radius * w.scale()));
        let p = t.translation;
        let track = rec
            .tracks
            .entry(id)
            .or_insert_with(|| vec![Vec3::NAN; frame]);
        track.resize(frame, Vec3::NAN);
        track.push(Vec3::new(p.x, p.z, p.y));
        if (id as usize) < keep && w.is_started() {
            use std::collections::btree_map::Entry;
            let entry = match rec.joints.entry(id) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(e) => {
                    let Some(clip) = w.clip_id().and_then(|c| clips.get(c)) else {
                        continue;
                    };
                    let mut skel = clip.cycle().skeleton().clone();
                    skel.scale(w.scale());
                    e.insert((skel, Vec::new()))
                }
            };
            entry.1.push(pose.world.clone());
        }
    }
    rec.frames += 1;
}

fn write_on_exit(
    mut rec: bevy::prelude::ResMut<Recording>,
    mut exit: bevy::prelude::MessageReader<bevy::prelude::AppExit>,
) {
    if exit.read().next().is_none() || rec.written {
        return;
    }
    rec.written = true;
    match rec.write() {
        Ok(files) => eprintln!(
            "recorded {} frames: {} files in {}",
            rec.frames,
            files.len(),
            rec.plugin.dir.display()
        ),
        Err(e) => eprintln!("agewalk: {e}"),
    }
}

impl Recording {
    /// One figure of [`Recording::who`] per recorded agent, in id order.
    fn who_column<T: Default>(&self, f: impl Fn(&(u8, f32, f32, f32)) -> T) -> Vec<T> {
        self.tracks
            .keys()
            .map(|id| self.who.get(id).map_or_else(T::default, &f))
            .collect()
    }

    /// Frames gathered.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Writes what has been gathered (as [`write()`] does for a run).
    pub fn write(&self) -> Result<Vec<PathBuf>, RecordError> {
        let frames = self.frames;
        let out = Outcome {
            fps: self.plugin.fps,
            ids: self.tracks.keys().copied().collect(),
            groups: self.who_column(|w| w.0),
            ages: self.who_column(|w| w.1),
            free_speeds: self.who_column(|w| w.2),
            tracks: self
                .tracks
                .values()
                .map(|t| {
                    let mut t = t.clone();
                    t.resize(frames, Vec3::NAN);
                    t
                })
                .collect(),
            radii: self.who_column(|w| w.3),
            joints: self
                .joints
                .iter()
                .filter(|(_, (s, p))| !s.is_empty() && !p.is_empty())
                .map(|(id, (s, p))| (*id, s.clone(), p.clone()))
                .collect(),
            feet: Default::default(),
            floor_depth: Default::default(),
            walls: Default::default(),
        };
        write(&self.plugin.dir, &out)
    }
}
