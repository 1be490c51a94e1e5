//! The editor's panels, each drawing one part of the window from the
//! editor's state and sending its edits back through it.

mod bottom;
mod graph_view;
mod menu;
mod parameters;
mod preview;
mod prompts;
mod weather;
