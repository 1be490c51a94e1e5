//! The editor in a window (eframe, wgpu back-end), and its screenshot
//! for tests.

use crate::editor::files::Doc;
use crate::editor::{Editor, Options};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

struct App {
    editor: Editor,
    screenshot: Option<PathBuf>,
    exit_after: bool,
    requested_at: Option<u64>,
    frames_since_preview: u32,
    started: Instant,
    timeout: Duration,
    result: Arc<std::sync::Mutex<Result<(), String>>>,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.editor.ui(ui);
        let title = format!(
            "rainforge - {}{}",
            self.editor.doc().title(),
            if self.editor.is_dirty() { " *" } else { "" }
        );
        ctx.send_viewport_cmd(egui::ViewportCommand::Title(title));
        if self.editor.quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        let Some(path) = self.screenshot.clone() else {
            return;
        };
        // a few UI frames after the first preview frame, so that the texture
        // is on screen (or after the preview said it cannot run here)
        if self.editor.live.frames >= 1 || self.editor.live.status.starts_with("no preview") {
            self.frames_since_preview += 1;
        }
        // with node previews on, once they are there too
        let previews_ready = !self.editor.previews.all || self.editor.previews.atlas.is_some();
        if self.requested_at.is_none() && self.frames_since_preview >= 3 && previews_ready {
            self.requested_at = Some(self.editor.live.frames);
            ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(egui::UserData::default()));
        }
        let shot = ctx.input(|i| {
            i.events.iter().find_map(|e| match e {
                egui::Event::Screenshot { image, .. } => Some(image.clone()),
                _ => None,
            })
        });
        if let Some(image) = shot {
            let r = save_screenshot(
                &path,
                &image,
                self.editor.live.rect,
                ctx.pixels_per_point(),
                &self.editor.live.status,
            );
            *self.result.lock().unwrap_or_else(|p| p.into_inner()) = r;
            self.screenshot = None;
            if self.exit_after {
                self.editor.quit = true;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        } else if self.started.elapsed() > self.timeout {
            *self.result.lock().unwrap_or_else(|p| p.into_inner()) = Err(format!(
                "no screenshot after {:.0} s (preview: {}, {} frames)",
                self.timeout.as_secs_f32(),
                self.editor.live.status,
                self.editor.live.frames
            ));
            self.screenshot = None;
            self.editor.quit = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint_after(Duration::from_millis(50));
    }
}

fn save_screenshot(
    path: &std::path::Path,
    image: &egui::ColorImage,
    preview: Option<egui::Rect>,
    ppp: f32,
    status: &str,
) -> Result<(), String> {
    let [w, h] = image.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for c in &image.pixels {
        rgba.extend_from_slice(&c.to_srgba_unmultiplied());
    }
    let img = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .ok_or_else(|| "the screenshot has a bad size".to_string())?;
    crate::fsutil::write_image_atomic(
        path,
        image::DynamicImage::ImageRgba8(img),
        image::ImageFormat::Png,
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    if let Some(r) = preview {
        let json = serde_json::json!({
            "preview_rect": [
                (r.min.x * ppp).round(),
                (r.min.y * ppp).round(),
                (r.width() * ppp).round(),
                (r.height() * ppp).round()
            ],
            "pixels_per_point": ppp,
            "preview_status": status,
        })
        .to_string()
            + "\n";
        crate::write_atomic(&path.with_extension("json"), json.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

/// How the window opens.
pub struct WindowOptions {
    /// Inner size in points.
    pub size: (f32, f32),
    /// Save a screenshot here once the preview shows a frame (or says it
    /// cannot run on this adapter); a JSON file beside it gives the
    /// preview's rectangle in pixels.
    pub screenshot: Option<PathBuf>,
    pub exit_after_screenshot: bool,
    /// Give up when no screenshot was taken after this long.
    pub screenshot_timeout: Duration,
    /// Let the event loop run on a thread other than the main one.
    pub any_thread: bool,
    /// Every node's preview on from the start.
    pub node_previews: bool,
    /// The scene file the live preview draws instead of the preset's (or
    /// the built-in street), read.
    pub scene: Option<(PathBuf, rainforge_runtime::scene::file::LoadedScene)>,
}

/// Opens the editor on `doc` in a window and returns when it closes.
pub fn open(doc: Doc, options: &WindowOptions) -> Result<(), String> {
    let (w, h) = options.size;
    let result = Arc::new(std::sync::Mutex::new(Ok(())));
    let result2 = result.clone();
    let any_thread = options.any_thread;
    let mut native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([w, h])
            .with_title("rainforge"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    if any_thread {
        native.event_loop_builder = Some(Box::new(|b| {
            use egui_winit::winit::platform::x11::EventLoopBuilderExtX11;
            b.with_any_thread(true);
        }));
    }
    let node_previews = options.node_previews;
    let scene = std::sync::Mutex::new(options.scene.clone());
    let screenshot = options.screenshot.clone();
    let exit_after = options.exit_after_screenshot;
    let timeout = options.screenshot_timeout;
    let run = eframe::run_native(
        "rainforge",
        native,
        Box::new(move |cc| {
            let ctx = cc.egui_ctx.clone();
            let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(move || ctx.request_repaint());
            let mut editor = Editor::new(doc, Options::default(), wake);
            editor.previews.all = node_previews;
            if let Some((path, s)) = scene.lock().ok().and_then(|mut s| s.take()) {
                editor.set_scene_file(path, s);
            }
            Ok(Box::new(App {
                editor,
                screenshot,
                exit_after,
                requested_at: None,
                frames_since_preview: 0,
                started: Instant::now(),
                timeout,
                result: result2,
            }))
        }),
    );
    if let Err(e) = run {
        return Err(format!("cannot open the editor window: {e}"));
    }
    result.lock().unwrap_or_else(|p| p.into_inner()).clone()
}
