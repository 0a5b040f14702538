//! The paper's method: turning one walk into the walk of an older person.
//!
//! | module | owns |
//! |---|---|
//! | [`params`] | [`AgeParams`] and [`PostureType`]: what an aged walk is made of, validated |
//! | [`posture`] | the bend of each posture type and how it spreads over a spine |
//! | [`deform`] | [`Deformer`]: stride and arm scaling, posture bend, root lowering, per pose |
//! | [`lanes`] | the same deformation for four agents at once, one SIMD lane each |
//! | [`model`] | [`AgeModel`]: age in years (and sex) to parameters, calibrated by measurement |
//! | [`timing`] | re-timing the cycle for a longer double support at the same cadence |
//! | [`stature`] | standing height by age and sex (NHANES), and how a body of another size walks |

pub mod deform;
pub mod lanes;
pub mod model;
pub mod params;
pub mod posture;
pub mod stature;
pub mod timing;

pub use deform::{DeformScratch, Deformer, JointSet, ModelScratch, PreparedDeform, fast_slerp};
pub use lanes::{LANES, LaneScratch};
pub use model::{AgeModel, Sex};
pub use params::{AgeParams, ParamError, PostureType};
