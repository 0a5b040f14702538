#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

pub mod age;
pub mod body;
pub mod crowd;
pub mod ecs;
pub mod gait;
pub mod locomotion;
pub mod motion;
#[cfg(feature = "demo")]
pub mod overlay;
#[cfg(feature = "demo")]
pub mod render;

/// The types most users need.
pub mod prelude {
    #[doc(hidden)]
    pub use crate::age::{AgeModel, AgeParams, PostureType, Sex};
    #[doc(hidden)]
    pub use crate::ecs::{
        AgeSpec, AgeWalk, AgeWalkClip, AgeWalkPlugin, AgeWalkSettings, AgeWalkSystems, BaseClip,
        WalkClip, WalkMode, WalkSteering, Walker, WalkerPose,
    };
    #[doc(hidden)]
    pub use crate::motion::{
        Clip, JointMap, LoadOptions, LoadedClip, ModelPose, Pose, Skeleton, Units, UnitsChoice,
        forward_kinematics, load_file, load_str,
    };
}

/// Path of the shipped CMU walk (subject 35, trial 1), relative to the crate root.
pub const SHIPPED_CLIP: &str = "assets/mocap/35_01.bvh";

/// Absolute path of a file under the crate's `assets/` folder (for tests, examples and tools run
/// from anywhere).
pub fn asset_path(relative: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}
