//! What passes share besides the frame's targets: buffers one pass writes
//! and another reads within a frame.
//!
//! - [`landings`]: the effects' drops landing on the ripple tile, written
//!   by the effects' steps and struck into the ripples by the water.

pub mod landings;
pub mod rain_map;
