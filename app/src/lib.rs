//! The `rainforge` command as a library, so the end-to-end tests run the
//! exact code the binary runs.

pub mod cli;
mod fsutil;
mod presets_cli;
mod render_cli;

pub use fsutil::write_atomic;
pub mod editor;
mod gui;
