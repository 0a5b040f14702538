//! The Bevy layer: agents with an [`AgeWalk`] component walk the shared [`BaseClip`], each
//! deformed by its own age and foot-locked in the world.
//!
//! | item | what it is |
//! |---|---|
//! | [`AgeWalkPlugin`] | the asset and loader, the resources, the systems in [`AgeWalkSystems`] |
//! | [`BaseClip`] | the shared walk (asset; `.bvh` loader [`BaseClipLoader`]) |
//! | [`AgeWalkClip`] | resource: the handle every agent walks |
//! | [`AgeWalk`] | component: an age (or parameters) and the lock switch |
//! | [`Walker`] | component: phase, heading and desired heading, blend state |
//! | [`WalkerPose`] | component: pose buffers and the joints in the world |
//! | [`AgeWalkSettings`] | resource: global lock switch, blend time, longest step |
//!
//! Systems run in [`Update`], in order: resolve parameters → advance phase → sample → deform →
//! forward kinematics → stance lock → write transforms. Agents are processed in parallel and
//! nothing allocates per frame once an agent's buffers have their size. Joint output is a
//! per-agent pose buffer ([`WalkerPose::world`]), not joint entities: one component write per
//! agent instead of one per joint; a renderer reads it (the crowd demo's mannequins).

mod asset;
mod components;
mod plugin;
pub mod systems;

pub use asset::{BaseClip, BaseClipError, BaseClipLoader};
pub use components::{AgeSpec, AgeWalk, Walker, WalkerPose};
pub use plugin::{
    AgeWalkClip, AgeWalkPlugin, AgeWalkSettings, AgeWalkSystems, AgeWalkTiming, ClipLoadStatus,
};
