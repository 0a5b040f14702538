//! Pure motion code (glam only, no Bevy): BVH in and out, skeletons, joint roles, units, clips,
//! poses and forward kinematics.
//!
//! | module | owns |
//! |---|---|
//! | [`bvh`] | reading and writing BioVision Hierarchy text, with typed, located errors |
//! | [`skeleton`] | the joint hierarchy: names, parents, offsets, channel layouts |
//! | [`clip`] | a skeleton animated at a fixed frame rate |
//! | [`pose`] | local and model-space poses, and the one forward-kinematics function |
//! | [`roles`] | [`JointMap`]: which joint is the pelvis, spine, knee, hand... |
//! | [`units`] | metres, centimetres, CMU units; detection from the leg length |
//!
//! [`load_file`] and [`load_str`] do it all: parse, find roles, detect units, convert to metres.

pub mod bvh;
pub mod clip;
pub mod contact;
pub mod cycle;
pub mod ik;
pub mod pose;
pub mod roles;
pub mod skeleton;
pub mod units;
pub(crate) mod x4;

pub use clip::Clip;
pub use pose::{ModelPose, Pose, forward_kinematics, local_pose_from_model, rotation_angle};
pub use roles::{JointMap, Role, RoleError, RoleOverrides, Side};
pub use skeleton::Skeleton;
pub use units::{Units, UnitsChoice};

use std::path::{Path, PathBuf};

/// A clip ready for everything else: in metres, Y up, with its joint roles.
#[derive(Clone, Debug)]
pub struct LoadedClip {
    /// The clip, in metres.
    pub clip: Clip,
    /// The semantic joints.
    pub joints: JointMap,
    /// The unit the file was in.
    pub units: Units,
    /// True if `units` was detected rather than named.
    pub units_detected: bool,
    /// Hip-to-ankle leg length, metres.
    pub leg_length_m: f32,
}

/// Options for [`load_file`] and [`load_str`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Which unit the file is in.
    pub units: UnitsChoice,
    /// Joint names for roles the names do not reveal.
    pub roles: RoleOverrides,
}

/// Why a clip could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The BVH text is malformed.
    #[error(transparent)]
    Bvh(#[from] bvh::BvhError),
    /// The joints could not be mapped to roles.
    #[error("{}: {source}", display_path(.path))]
    Roles {
        /// The file.
        path: Option<PathBuf>,
        /// What is missing.
        source: RoleError,
    },
    /// The units could not be detected.
    #[error(
        "{}: cannot tell the units from a leg length of {leg} file units (expected metres 0.4–1.3, \
         CMU units 7–23, centimetres 40–130 or millimetres 400–1300); name them (--units m|cm|mm|cmu|in)",
        display_path(.path)
    )]
    Units {
        /// The file.
        path: Option<PathBuf>,
        /// Leg length in file units.
        leg: f32,
    },
}

fn display_path(p: &Option<PathBuf>) -> String {
    p.as_ref()
        .map_or_else(|| "<bvh>".to_string(), |p| p.display().to_string())
}

/// Reads a BVH file, finds roles, detects or applies units and converts the clip to metres.
pub fn load_file(path: impl AsRef<Path>, options: &LoadOptions) -> Result<LoadedClip, LoadError> {
    let path = path.as_ref();
    let clip = bvh::read_file(path)?;
    prepare(clip, options, Some(path.to_path_buf()))
}

/// As [`load_file`], from text in memory.
pub fn load_str(text: &str, options: &LoadOptions) -> Result<LoadedClip, LoadError> {
    prepare(bvh::parse(text)?, options, None)
}

/// Finds roles, settles units and converts an already parsed clip (in file units) to metres.
pub fn prepare(
    mut clip: Clip,
    options: &LoadOptions,
    path: Option<PathBuf>,
) -> Result<LoadedClip, LoadError> {
    let joints = JointMap::find_with(clip.skeleton(), &options.roles).map_err(|source| {
        LoadError::Roles {
            path: path.clone(),
            source,
        }
    })?;
    let leg = units::leg_length(clip.skeleton(), &joints);
    let (units, units_detected) = match options.units {
        UnitsChoice::Fixed(u) => (u, false),
        UnitsChoice::Auto => match Units::guess_from_leg_length(leg) {
            Some(u) => (u, true),
            None => return Err(LoadError::Units { path, leg }),
        },
    };
    let m = units.metres_per_unit();
    clip.scale(m);
    Ok(LoadedClip {
        clip,
        joints,
        units,
        units_detected,
        leg_length_m: leg * m,
    })
}
