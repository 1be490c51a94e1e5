//! Presets, the weather model and bundles.
//!
//! One rain rate drives the look: [`weather::Weather`] holds the rate (mm/h)
//! and the time since the rain began; [`control`] turns that history into
//! wetness and water level; [`physics`] derives drop sizes, speeds, fluxes
//! and visibility. [`preset::Preset`] is the saved document (RON, with
//! schema migrations); [`bundle`] exports and loads what the runtime reads;
//! [`library`] holds the built-in presets; [`carla`] maps to and from
//! CARLA's weather parameters.

pub mod augment;
pub mod base;
pub mod bundle;
pub mod carla;
pub mod common;
pub mod control;
pub mod dataset;
pub mod document;
pub mod effects;
pub mod fields;
pub mod fsutil;
pub mod kept;
pub mod library;
pub mod physics;
pub mod preset;
pub mod scene_binding;
pub mod water;
pub mod weather;

pub use bundle::{Bundle, BundleError, Manifest};
pub use document::{Document, OpenError};
pub use preset::{Loaded, Preset, PresetError, PresetKind};
pub use weather::{Derived, Weather};
