//! The menus and panels: the menu and status bars, the parameters and
//! weather panels, the diagnostics and code tabs, the modal prompts. Each
//! draws one part of the window from the session and hands what the user
//! asked for to the editor's commands; [`Panels`] is their own state.

mod bottom;
mod menu;
mod parameters;
mod prompts;
pub mod storm;
mod weather;

use super::files::Recovery;
use rainforge_graph::NodeId;
use std::path::PathBuf;
use std::time::Instant;

/// A modal question.
#[derive(Debug, Clone, PartialEq)]
pub enum Prompt {
    /// Unsaved changes: save, discard or cancel before `then`.
    Unsaved(AfterPrompt),
    /// A recovery file was found.
    Recover(Box<Recovery>),
    /// A path to open, save to or export to.
    Path(PathAction, String),
    /// The document's file changed on disk while it has unsaved edits.
    FileChanged(PathBuf),
}

#[derive(Debug, Clone, PartialEq)]
pub enum AfterPrompt {
    Quit,
    New,
    Open(PathBuf),
    OpenBuiltin(String),
    NewEffect,
    OpenBuiltinEffect(String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathAction {
    Open,
    SaveAs,
    ExportBundle,
    /// The file of a function made of the selection, relative to the
    /// document's folder.
    MakeFunction,
    /// The image file of the texture binding `Panels::texture_target`.
    Texture,
}

/// Which tab of the bottom panel is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BottomTab {
    Diagnostics,
    Code,
}

/// The panels' own state.
pub struct Panels {
    /// A transient message: refused links, errors of commands.
    pub status: Option<(String, Instant)>,
    pub prompt: Option<Prompt>,
    pub bottom: BottomTab,
    /// The texture binding the path prompt picks a file for.
    pub texture_target: Option<String>,
    code_scroll_to: Option<usize>,
    code_focus: Option<NodeId>,
}

impl Panels {
    pub fn new(prompt: Option<Prompt>) -> Panels {
        Panels {
            status: None,
            prompt,
            bottom: BottomTab::Diagnostics,
            texture_target: None,
            code_scroll_to: None,
            code_focus: None,
        }
    }
}
