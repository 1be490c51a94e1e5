//! `rainforge edit`: the editor in a window.

use super::common::*;
use crate::editor::files::Doc;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct EditArgs {
    /// A graph or preset file to open.
    pub file: Option<PathBuf>,
    /// Open a built-in preset instead (see `rainforge presets list`).
    #[arg(long, conflicts_with = "file")]
    pub preset: Option<String>,
    /// A scene for the live preview instead of the built-in street: a glTF
    /// file or a scene binding (.ron), as `render --scene` takes.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Start with every node's preview on.
    #[arg(long)]
    pub node_previews: bool,
    /// Window size in points, WxH.
    #[arg(long, default_value = "1400x860", value_parser = super::flags::window)]
    pub window: (f32, f32),
    /// Save a screenshot of the window (PNG) once the preview shows a frame
    /// (or says it cannot run on this adapter);
    /// a JSON file beside it gives the preview's rectangle in pixels.
    #[arg(long, hide = true)]
    pub screenshot: Option<PathBuf>,
    /// Close the window after the screenshot is saved.
    #[arg(long, hide = true, requires = "screenshot")]
    pub exit_after_screenshot: bool,
    /// Give up (exit 2) when no screenshot was taken after this many seconds.
    #[arg(long, hide = true, default_value_t = 120.0)]
    pub screenshot_timeout: f32,
    /// Let the window's event loop run on a thread other than the main one
    /// (headless test harnesses).
    #[arg(long, hide = true)]
    pub any_thread: bool,
}

pub fn edit(io: &mut Io, args: &EditArgs) -> Result<(), Failure> {
    let doc = match (&args.file, &args.preset) {
        (Some(f), _) => Doc::open(f).map_err(|e| {
            let io_problem = !f.exists();
            if io_problem {
                Failure::Usage(e)
            } else {
                let _ = writeln!(io.err, "error: {e}");
                Failure::Invalid
            }
        })?,
        (None, Some(name)) => Doc::builtin(name).ok_or_else(|| {
            Failure::Usage(format!(
                "no built-in preset {name:?} (known: {})",
                rainforge_presets::library::names().join(", ")
            ))
        })?,
        (None, None) => Doc::untitled(),
    };
    // --scene in place of the scene the preset names (the editor reads
    // that one, and again when it changes); either must read to start
    if let Some(named) = &doc.preset.scene
        && args.scene.is_none()
    {
        super::scene::load_scene(io, &doc.base_dir().join(named))?;
    }
    let scene = match &args.scene {
        Some(path) => Some((path.clone(), super::scene::load_scene(io, path)?)),
        None => None,
    };
    crate::window::open(
        doc,
        &crate::window::WindowOptions {
            size: args.window,
            screenshot: args.screenshot.clone(),
            exit_after_screenshot: args.exit_after_screenshot,
            screenshot_timeout: std::time::Duration::from_secs_f32(
                args.screenshot_timeout.max(1.0),
            ),
            any_thread: args.any_thread,
            node_previews: args.node_previews,
            scene,
        },
    )
    .map_err(Failure::Usage)
}
