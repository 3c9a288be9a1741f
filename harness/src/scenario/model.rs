//! The validated scenario the runner plays, under one path: the vocabulary (`vocab`: fingers,
//! joints, signals, conditions, the physical [`limits`]), the check parameters (`params`) and
//! the step model (`steps`). Validation, which builds all of it from the raw types, is in
//! `validate`.
//!
//! This module only re-exports, so that `scenario::model::X` names every model type.

pub use super::params::*;
pub use super::raw::CheckName;
pub use super::steps::*;
pub use super::vocab::*;
