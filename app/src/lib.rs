//! The `rainforge` command as a library, so the end-to-end tests run the
//! exact code the binary runs.

pub mod cli;
pub mod editor;
mod fsutil;
pub mod watch;
mod window;

pub use fsutil::write_atomic;
