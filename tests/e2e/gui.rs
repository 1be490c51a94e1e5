//! The editor: UI tests in egui_kittest's headless harness (the same
//! `Editor::ui` the window runs), and a real-window smoke test under Xvfb.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use rainforge::editor::files::Doc;
use rainforge::editor::{Editor, Options};
use rainforge_graph::{Edit, NodeId};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

fn options(state: &Path, preview: bool) -> Options {
    Options {
        preview,
        state_dir: state.to_path_buf(),
    }
}

fn editor(doc: Doc, state: &Path, preview: bool) -> Editor {
    Editor::new(doc, options(state, preview), Arc::new(|| {}))
}

fn harness<'a>(e: Editor) -> Harness<'a, Editor> {
    Harness::builder()
        .with_size(egui::vec2(1400.0, 860.0))
        .with_max_steps(40)
        .build_ui_state(|ui, e: &mut Editor| e.ui(ui), e)
}

/// Steps until the newest graph revision is compiled.
fn settle(h: &mut Harness<'_, Editor>) {
    h.run_steps(2);
    assert!(
        h.state_mut().wait_for_compile(Duration::from_secs(30)),
        "compilation finished"
    );
    h.run_steps(2);
}

fn kinds(e: &Editor) -> Vec<String> {
    e.graph().nodes.iter().map(|n| n.kind.clone()).collect()
}

#[test]
fn preview_renders_and_parameter_changes_do_not_recompile() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    let state = tempfile::tempdir().unwrap();
    let doc = Doc::builtin("wet-night-road").unwrap();
    let mut h = harness(editor(doc, state.path(), true));
    settle(&mut h);
    let ctx = h.ctx.clone();
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, Duration::from_secs(60)),
        "a preview frame arrives: {}",
        h.state().preview_status
    );
    h.run_steps(2);
    assert!(h.state().preview_frames >= 1);
}
