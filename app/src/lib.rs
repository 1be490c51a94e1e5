//! The `rainforge` command as a library, so the end-to-end tests run the
//! exact code the binary runs.

mod bake_cli;
pub mod cli;
mod fsutil;
mod presets_cli;
mod render_cli;

pub use fsutil::write_atomic;
pub mod editor;
mod gui;
