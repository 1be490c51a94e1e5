//! The editor: UI tests in egui_kittest's headless harness (the same
//! `Editor::ui` the window runs), and a real-window smoke test under Xvfb.

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use rainforge::editor::files::{Doc, Recovery};
use rainforge::editor::{Editor, Options};
use rainforge_graph::{Edit, NodeId, Value};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

fn options(state: &Path, preview: bool) -> Options {
    Options {
        preview,
        state_dir: state.to_path_buf(),
        play: false,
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
/// Sets an exposed parameter's value, as its panel does (one undo step).
fn set_parameter(h: &mut Harness<'_, Editor>, name: &str, value: Value) {
    let mut p = h.state().graph().parameter(name).unwrap().clone();
    p.default = value;
    h.state_mut()
        .apply(Edit::UpdateParameter {
            name: name.into(),
            parameter: p,
        })
        .unwrap();
}

fn settle(h: &mut Harness<'_, Editor>) {
    h.run_steps(2);
    assert!(
        h.state_mut().wait_for_compile(Duration::from_secs(30)),
        "compilation finished"
    );
    h.run_steps(2);
}

fn count(e: &Editor, kind: &str) -> usize {
    e.graph().nodes.iter().filter(|n| n.kind == kind).count()
}

fn node_of(e: &Editor, kind: &str) -> NodeId {
    e.graph()
        .nodes
        .iter()
        .find(|n| n.kind == kind)
        .map(|n| n.id)
        .unwrap_or_else(|| panic!("a {kind} node"))
}

fn open_example(name: &str, state: &Path) -> Editor {
    let doc = Doc::open(&crate::root().join(name)).unwrap();
    editor(doc, state, false)
}

/// An editor (no preview) on a repository file, compiled; the state folder
/// lives as long as the returned guard.
fn settled_example<'a>(name: &str) -> (tempfile::TempDir, Harness<'a, Editor>) {
    let state = tempfile::tempdir().unwrap();
    let mut h = harness(open_example(name, state.path()));
    settle(&mut h);
    (state, h)
}

#[test]
fn palette_adds_a_node_and_undo_redo_take_it_back() {
    let state = tempfile::tempdir().unwrap();
    let mut h = harness(editor(Doc::untitled(), state.path(), false));
    settle(&mut h);
    assert_eq!(h.state().graph().nodes.len(), 1);

    // Tab opens the palette; typing filters by name, category and doc
    h.hover_at(egui::pos2(600.0, 300.0));
    h.key_press(egui::Key::Tab);
    h.run_steps(3);
    h.get_by_label("Add node");
    h.event(egui::Event::Text("schlick".into()));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("Add   (").is_none(),
        "the list is filtered"
    );
    h.get_by_label_contains("Fresnel").click();
    h.run_steps(3);
    assert_eq!(
        count(h.state(), "wet.fresnel_schlick"),
        1,
        "{:?}",
        h.state().graph().nodes
    );
    assert!(h.query_by_label("Add node").is_none(), "the palette closed");

    // Ctrl+Z removes it, Ctrl+Shift+Z and Ctrl+Y bring it back
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(count(h.state(), "wet.fresnel_schlick"), 0);
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run_steps(2);
    assert_eq!(count(h.state(), "wet.fresnel_schlick"), 1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    h.run_steps(2);
    assert_eq!(count(h.state(), "wet.fresnel_schlick"), 1);
    // the new node shows in the editor
    let id = node_of(h.state(), "wet.fresnel_schlick");
    let name = rainforge_graph::library()
        .get("wet.fresnel_schlick")
        .unwrap()
        .name;
    h.get_by_label(&format!("#{} {name}", id.0));
}

#[test]
fn compatible_links_connect_and_incompatible_ones_are_refused_with_a_reason() {
    let state = tempfile::tempdir().unwrap();
    let mut e = editor(Doc::untitled(), state.path(), false);
    let out = node_of(&e, "output.material");
    let uv = e.add_node("input.uv", egui::pos2(0.0, 0.0)).unwrap();
    let split = e.add_node("vector.split", egui::pos2(150.0, 0.0)).unwrap();
    let mut h = harness(e);
    settle(&mut h);

    // uv (vec2) into split's input: accepted
    let split_in = input_index("vector.split", "v");
    assert!(h.state_mut().drop_wire(uv, 0, split, split_in));
    // split.x (f32) into roughness: accepted (f32 into f32)
    let x = output_index("vector.split", "x");
    let roughness = input_index("output.material", "roughness");
    assert!(h.state_mut().drop_wire(split, x, out, roughness));
    let links = h.state().graph().links.len();
    assert_eq!(links, 2);

    // uv (vec2) into base_color (vec3): nothing widens, refused
    let base = input_index("output.material", "base_color");
    assert!(!h.state_mut().drop_wire(uv, 0, out, base));
    assert_eq!(h.state().graph().links.len(), links, "nothing changed");
    h.run_steps(2);
    h.get_by_label_contains("link refused");
    let msg = h.state().panels.status.clone().unwrap().0;
    assert!(
        msg.contains("vec2") && msg.contains("vec3") && msg.contains("Combine"),
        "{msg}"
    );

    // and a cycle is refused too
    let add = h
        .state_mut()
        .add_node("math.add", egui::pos2(0.0, 200.0))
        .unwrap();
    let add_a = input_index("math.add", "a");
    assert!(h.state_mut().drop_wire(split, x, add, add_a));
    let split_in_again = h.state_mut().drop_wire(add, 0, split, split_in);
    assert!(!split_in_again);
    h.run_steps(2);
    h.get_by_label_contains("would make a cycle");
}

fn input_index(kind: &str, port: &str) -> usize {
    let d = rainforge_graph::library().get(kind).unwrap();
    d.inputs.iter().position(|i| i.name == port).unwrap()
}

fn output_index(kind: &str, port: &str) -> usize {
    let d = rainforge_graph::library().get(kind).unwrap();
    d.outputs.iter().position(|o| o.name == port).unwrap()
}

/// A click (press and release in separate frames, as a mouse gives) near
/// the bottom edge of a node, where it has no widgets. (The node editor draws
/// in a zoomed layer whose transform accessibility rectangles leave out, so
/// nodes are found through the editor's own rectangles.)
fn click_node(h: &mut Harness<'_, Editor>, id: NodeId) {
    click_node_with(h, id, egui::PointerButton::Primary);
}

fn click_node_with(h: &mut Harness<'_, Editor>, id: NodeId, button: egui::PointerButton) {
    // zoom onto the node first, as a user would before clicking a small one
    h.state_mut().frame_nodes(&[id]);
    h.run_steps(2);
    let r = h.state().node_screen_rect(id).expect("the node is drawn");
    let p = egui::pos2(r.center().x, r.bottom() - 3.0);
    h.hover_at(p);
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: p,
            button,
            pressed,
            modifiers: egui::Modifiers::default(),
        });
        h.run_steps(1);
    }
    h.run_steps(1);
}

#[test]
fn clicking_selects_and_copy_paste_goes_through_the_clipboard_as_ron() {
    let state = tempfile::tempdir().unwrap();
    let e = open_example("examples/wet_asphalt.ron", state.path());
    let before = e.graph().nodes.len();
    let mut h = harness(e);
    settle(&mut h);
    // select a node by clicking it
    let target = h.state().graph().nodes[0].id;
    click_node(&mut h, target);
    assert_eq!(h.state().view.selection, vec![target]);

    h.event(egui::Event::Copy);
    h.run_steps(1);
    let copied = h
        .output()
        .platform_output
        .commands
        .iter()
        .find_map(|c| match c {
            egui::OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        })
        .expect("copy puts text on the clipboard");
    let clip = rainforge_graph::Graph::from_ron(&copied).expect("the clipboard holds a graph");
    assert_eq!(clip.nodes.len(), 1);

    h.event(egui::Event::Paste(copied.clone()));
    h.run_steps(2);
    let g = h.state().graph();
    assert_eq!(g.nodes.len(), before + 1);
    let new = g.nodes.last().unwrap();
    assert_eq!(new.kind, clip.nodes[0].kind);
    assert_ne!(new.id, target, "pasted nodes get fresh ids");

    // Ctrl+D duplicates the selection; Delete removes it
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::D);
    h.run_steps(2);
    assert_eq!(h.state().graph().nodes.len(), before + 2);
    click_node(&mut h, target);
    let sel = h.state().view.selection.clone();
    assert_eq!(sel.len(), 1, "a click selects one node");
    h.key_press(egui::Key::Delete);
    h.run_steps(2);
    assert!(h.state().graph().node(sel[0]).is_none());
    assert_eq!(h.state().graph().nodes.len(), before + 1);

    // text that is not a graph is refused with a message
    h.event(egui::Event::Paste("hello".into()));
    h.run_steps(2);
    h.get_by_label_contains("not a rainforge graph");
}

#[test]
fn a_broken_node_is_marked_with_its_message() {
    let (_state, h) = settled_example("tests/data/type_mismatch.ron");
    // the consumer of the bad link carries the mark
    h.get_by_label_contains("⚠ #2");
    assert!(h.state().session.node_errors().contains_key(&NodeId(2)));
    // the diagnostics list names node and problem
    let diag = h
        .get_by_label_contains("#2 Material output:")
        .accesskit_node()
        .label()
        .unwrap_or_default();
    assert!(diag.contains("vec2") && diag.contains("vec3"), "{diag}");
    h.get_by_label_contains("1 error");
}

#[test]
fn the_last_good_shader_stays_while_the_graph_is_invalid() {
    let (_state, mut h) = settled_example("examples/wet_asphalt.ron");
    let good = h.state().session.good().unwrap().shader.wgsl.clone();
    // remove the output: the graph no longer compiles
    let out = node_of(h.state(), "output.material");
    h.state_mut().apply(Edit::RemoveNode(out)).unwrap();
    settle(&mut h);
    assert!(h.state().session.failed().is_some());
    assert_eq!(h.state().session.good().unwrap().shader.wgsl, good);
    h.get_by_label_contains("last good shader");
    h.state_mut().undo();
    settle(&mut h);
    assert!(h.state().session.failed().is_none());
}

#[test]
fn save_as_and_reopen_round_trips_the_document() {
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut e = editor(
        Doc::builtin("shallow-puddles").unwrap(),
        state.path(),
        false,
    );
    let id = e.add_node("math.add", egui::pos2(10.0, 20.0)).unwrap();
    assert!(e.is_dirty());
    let mut h = harness(e);
    settle(&mut h);
    let path = dir.path().join("street.ron");
    // File > Save As..., type the path, Enter
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Save As…").click();
    h.run_steps(2);
    answer_path_prompt(&mut h, &path.display().to_string());
    assert!(path.exists(), "saved");
    assert!(!h.state().is_dirty());
    let saved = h.state().session.doc().clone();
    let back = Doc::open(&path).unwrap();
    assert_eq!(back.preset.graph, saved.preset.graph);
    assert_eq!(back.preset.weather, saved.preset.weather);
    assert!(back.preset.graph.node(id).is_some());
    // the recent list has it, and opening it again gives the same graph
    assert!(
        h.state()
            .session
            .recent()
            .files
            .iter()
            .any(|p| p.ends_with("street.ron"))
    );
    h.state_mut().open(&path).unwrap();
    assert_eq!(h.state().graph(), &saved.preset.graph);
    // a failed save (a file where a folder should be) leaves no file
    std::fs::write(dir.path().join("not-a-folder"), "x").unwrap();
    let bad = dir.path().join("not-a-folder").join("x.ron");
    assert!(h.state_mut().save_as(&bad).is_err());
    assert!(!bad.exists());
}

#[test]
fn unsaved_work_is_recovered_after_a_crash() {
    let state = tempfile::tempdir().unwrap();
    let mut e = editor(Doc::builtin("wet-asphalt").unwrap(), state.path(), false);
    let id = e.add_node("noise.value", egui::pos2(-300.0, 0.0)).unwrap();
    assert!(e.autosave(), "unsaved work is written");
    assert!(!e.autosave(), "and not again while it has not changed");
    let edited = e.graph().clone();
    drop(e); // the process dies: no clean quit, the recovery file stays
    assert!(Recovery::find(state.path()).is_some());

    let mut h = harness(editor(Doc::untitled(), state.path(), false));
    h.run_steps(2);
    h.get_by_label("Recover unsaved work?");
    h.get_by_label("Recover").click();
    h.run_steps(3);
    assert_eq!(h.state().graph(), &edited);
    assert!(h.state().graph().node(id).is_some());
    assert!(h.state().is_dirty(), "recovered work still needs saving");

    // Discard removes the file
    let mut e2 = editor(Doc::untitled(), state.path(), false);
    e2.add_node("math.add", egui::pos2(0.0, 0.0)).unwrap();
    e2.autosave();
    drop(e2);
    let mut h2 = harness(editor(Doc::untitled(), state.path(), false));
    h2.run_steps(2);
    h2.get_by_label("Discard").click();
    h2.run_steps(2);
    assert!(Recovery::find(state.path()).is_none());
}

/// A new document with an exposed parameter `gloss` (0.2 in 0..1), compiled.
fn with_gloss<'a>(state: &Path) -> Harness<'a, Editor> {
    let mut e = editor(Doc::untitled(), state, false);
    e.apply(Edit::AddParameter(rainforge_graph::Parameter {
        name: "gloss".into(),
        ty: rainforge_graph::ValueType::F32,
        default: Value::F32(0.2),
        range: Some((0.0, 1.0)),
        doc: String::new(),
    }))
    .unwrap();
    let mut h = harness(e);
    settle(&mut h);
    h
}

#[test]
fn a_slider_drag_is_one_undo_step() {
    let state = tempfile::tempdir().unwrap();
    let mut h = with_gloss(state.path());
    let steps = h.state().session.history().undo_len();
    // drag the parameter's value slider (the topmost) across in several moves
    drag_slider(&mut h, 0, 90.0);
    let v = h.state().graph().parameter("gloss").unwrap().default;
    assert_ne!(v, Value::F32(0.2), "the drag changed the value");
    assert_eq!(
        h.state().session.history().undo_len(),
        steps + 1,
        "one step"
    );
    h.state_mut().undo();
    assert_eq!(
        h.state().graph().parameter("gloss").unwrap().default,
        Value::F32(0.2)
    );
}

/// Drags the slider that sits `index`-th from the top of the left panel
/// (0: the topmost) by `dx` pixels, in several moves: one pointer press.
fn drag_slider(h: &mut Harness<'_, Editor>, index: usize, dx: f32) {
    let mut sliders: Vec<egui::Rect> = h
        .get_all_by_role(egui::accesskit::Role::Slider)
        .map(|n| n.rect())
        .filter(|r| r.left() < 300.0)
        .collect();
    sliders.sort_by(|a, b| a.top().total_cmp(&b.top()));
    let slider = sliders[index];
    let (x, y) = (slider.left() + 5.0, slider.center().y);
    h.drag_at(egui::pos2(x, y));
    h.run_steps(1);
    for k in 1..=6 {
        h.hover_at(egui::pos2(x + dx * k as f32 / 6.0, y));
        h.run_steps(1);
    }
    h.drop_at(egui::pos2(x + dx, y));
    h.run_steps(2);
}

/// The weather panel's storm: a constant rate becomes a timeline, a double
/// click in the plot adds a key where it points, a drag moves it, a right
/// click removes it; each is one undo step.
#[test]
fn storm_keys_are_added_dragged_and_removed_in_the_plot_and_undone() {
    use rainforge::editor::panels::storm::screen_of;
    let state = tempfile::tempdir().unwrap();
    // frames of 1/60 s: a double click is two clicks within 0.3 s
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 860.0))
        .with_max_steps(40)
        .with_step_dt(1.0 / 60.0)
        .build_ui_state(
            |ui, e: &mut Editor| e.ui(ui),
            editor(Doc::untitled(), state.path(), false),
        );
    settle(&mut h);
    let keys = |h: &Harness<'_, Editor>| {
        h.state()
            .doc()
            .preset
            .weather
            .rain_timeline
            .as_ref()
            .map(|tl| tl.keys.clone())
    };
    let rate0 = h.state().doc().preset.weather.rain_rate;
    assert_eq!(keys(&h), None);
    h.get_by_label("storm timeline").click();
    h.run_steps(3);
    assert_eq!(keys(&h), Some(vec![(0.0, rate0)]));
    let ctx = h.ctx.clone();
    // a press and a release a frame each
    let click = |h: &mut Harness<'_, Editor>,
                 pos: egui::Pos2,
                 button: egui::PointerButton,
                 times: usize| {
        h.hover_at(pos);
        h.run_steps(1);
        for _ in 0..times {
            for pressed in [true, false] {
                h.event(egui::Event::PointerButton {
                    pos,
                    button,
                    pressed,
                    modifiers: egui::Modifiers::NONE,
                });
                h.run_steps(1);
            }
        }
    };
    // a double click at 10 min, 6 mm/h (the plot reaches a little above
    // the highest key's rate), a second after the button's click (else
    // egui counts a triple click)
    h.run_steps(60);
    let at = screen_of(&ctx, 600.0, 6.0).expect("the storm plot is shown");
    click(&mut h, at, egui::PointerButton::Primary, 2);
    h.run_steps(2);
    let added = keys(&h).unwrap();
    assert_eq!(added.len(), 2, "{added:?}");
    let (t, r) = added[1];
    assert!(
        (t - 600.0).abs() < 30.0 && (r - 6.0).abs() < 0.5,
        "added at {t} s, {r} mm/h"
    );
    // drag it up and right, in several moves
    let from = screen_of(&ctx, t, r).unwrap();
    let to = screen_of(&ctx, t + 300.0, r + 3.0).unwrap();
    h.drag_at(from);
    h.run_steps(1);
    for k in 1..=6 {
        h.hover_at(from + (to - from) * (k as f32 / 6.0));
        h.run_steps(1);
    }
    h.drop_at(to);
    h.run_steps(2);
    let moved = keys(&h).unwrap();
    assert_eq!(moved.len(), 2, "{moved:?}");
    let (t2, r2) = moved[1];
    assert!(
        (t2 - (t + 300.0)).abs() < 30.0 && (r2 - (r + 3.0)).abs() < 0.5,
        "dragged to {t2} s, {r2} mm/h"
    );
    // a right click removes it
    let on = screen_of(&ctx, t2, r2).unwrap();
    click(&mut h, on, egui::PointerButton::Secondary, 1);
    h.run_steps(2);
    assert_eq!(keys(&h).unwrap().len(), 1);
    // undo walks back one step each: the key, where it was dragged, where
    // it was added, the timeline
    let undo = |h: &mut Harness<'_, Editor>| {
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        h.run_steps(2);
    };
    undo(&mut h);
    assert_eq!(keys(&h), Some(moved));
    undo(&mut h);
    assert_eq!(keys(&h), Some(added));
    undo(&mut h);
    undo(&mut h);
    assert_eq!(keys(&h), None, "and back to the constant rate");
}

#[test]
fn weather_parameter_and_graph_edits_undo_in_one_history() {
    let state = tempfile::tempdir().unwrap();
    let mut h = with_gloss(state.path());
    let rain = |h: &Harness<'_, Editor>| h.state().doc().preset.weather.rain_rate;
    let gloss = |h: &Harness<'_, Editor>| h.state().graph().parameter("gloss").unwrap().default;
    let rain0 = rain(&h);
    // 1. a weather preset button, 2. a drag of the rain slider (the second
    // slider: the parameter's is first), 3. the parameter's slider, 4. a node
    h.get_by_label("cloudburst").click();
    h.run_steps(2);
    assert_eq!(rain(&h), 100.0);
    drag_slider(&mut h, 1, 60.0);
    let rain2 = rain(&h);
    assert!(rain2 < 100.0, "the drag lowered the rain rate: {rain2}");
    drag_slider(&mut h, 0, 90.0);
    let gloss3 = gloss(&h);
    assert_ne!(gloss3, Value::F32(0.2));
    h.state_mut()
        .add_node("math.add", egui::pos2(0.0, 0.0))
        .unwrap();
    assert_eq!(count(h.state(), "math.add"), 1);
    assert!(h.state().is_dirty());

    // Ctrl+Z walks back through all four, newest first
    let undo = |h: &mut Harness<'_, Editor>| {
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        h.run_steps(2);
    };
    undo(&mut h);
    assert_eq!(count(h.state(), "math.add"), 0);
    assert_eq!(gloss(&h), gloss3);
    undo(&mut h);
    assert_eq!(gloss(&h), Value::F32(0.2), "the parameter drag is one step");
    assert_eq!(rain(&h), rain2);
    undo(&mut h);
    assert_eq!(rain(&h), 100.0, "the rain slider's drag is one step");
    undo(&mut h);
    assert_eq!(rain(&h), rain0, "the preset button's click is one step");
    // and redo brings them back in order
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    h.run_steps(2);
    assert_eq!(rain(&h), 100.0);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    h.run_steps(2);
    assert_eq!(rain(&h), rain2);
    assert_eq!(gloss(&h), Value::F32(0.2));
    // a new edit after an undo drops the redo steps
    h.get_by_label("moderate").click();
    h.run_steps(2);
    assert!(!h.state_mut().session.can_redo());
    assert_eq!(rain(&h), 5.0);
}

#[test]
fn preview_renders_and_parameter_changes_do_not_recompile() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    let state = tempfile::tempdir().unwrap();
    let mut doc = Doc::builtin("wet-asphalt").unwrap();
    // expose the albedo through a parameter node
    let g = &mut doc.preset.graph;
    g.parameters.push(rainforge_graph::Parameter {
        name: "tint".into(),
        ty: rainforge_graph::ValueType::Vec3,
        default: Value::Vec3([0.1, 0.1, 0.1]),
        range: Some((0.0, 1.0)),
        doc: String::new(),
    });
    let pid = g.next_id();
    g.nodes.push(
        rainforge_graph::Node::new(pid, "input.parameter")
            .with_setting("name", rainforge_graph::Setting::Text("tint".into())),
    );
    let out = g
        .nodes
        .iter()
        .find(|n| n.kind == "output.material")
        .unwrap()
        .id;
    g.links
        .retain(|l| !(l.to.node == out && l.to.port == "emission"));
    g.links.push(rainforge_graph::Link::new(
        rainforge_graph::PortRef::new(pid, "value"),
        rainforge_graph::PortRef::new(out, "emission"),
    ));
    let mut h = harness(editor(doc, state.path(), true));
    settle(&mut h);
    assert!(
        h.state().session.failed().is_none(),
        "{:?}",
        h.state().session.failed()
    );
    let ctx = first_preview(&mut h, 60);
    let frames = h.state().live.frames;
    assert!(frames >= 1);
    let compiled = h.state().session.good().unwrap().revision;

    // a parameter change: new uniforms, a new frame, no recompilation
    set_parameter(&mut h, "tint", Value::Vec3([1.0, 0.2, 0.1]));
    assert!(!h.state().compile_pending(), "no recompilation");
    // the weather changes too: only the frame state changes
    let mut scene = h.state().session.scene();
    scene.weather.rain_rate = 40.0;
    assert!(h.state_mut().session.set_conditions(scene));
    h.run_steps(2);
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, frames, Duration::from_secs(60))
    );
    assert_eq!(h.state().session.good().unwrap().revision, compiled);
    assert!(h.state().live.frames > frames);

    // a structural edit: recompiled, and the preview swaps the material's
    // pipeline into the renderer it has instead of building a new one
    let before = h.state().live.frames;
    let first = h.state().preview_frames_image_hash();
    h.state_mut()
        .apply(Edit::Disconnect(rainforge_graph::PortRef::new(
            out, "emission",
        )))
        .unwrap();
    assert!(h.state_mut().wait_for_compile(Duration::from_secs(60)));
    h.run_steps(2);
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    while h.state().live.swaps == 0 && std::time::Instant::now() < deadline {
        let seen = h.state().live.frames;
        h.state_mut()
            .wait_for_preview(&ctx, seen, Duration::from_secs(5));
        h.run_steps(1);
    }
    assert!(h.state().live.frames > before);
    assert_eq!(h.state().live.builds, 1, "the renderer was built once");
    assert!(h.state().live.swaps >= 1, "the material was swapped");
    let e = h
        .state()
        .live
        .structural_edit
        .expect("the edit's time to pixels is known");
    assert!(e.total() >= e.frame && e.pipeline > Duration::ZERO);
    assert_ne!(
        h.state().preview_frames_image_hash(),
        first,
        "the new material shows"
    );
}

/// An X server of our own for the window test.
struct Xvfb {
    child: std::process::Child,
    display: String,
}

impl Xvfb {
    /// Starts Xvfb on a display it picks itself (`-displayfd`): it writes the
    /// number once it accepts connections. Guessing a free number and
    /// waiting for its socket file raced with other X servers on a busy
    /// machine (a display taken between the check and the start, or a
    /// socket that exists before the server answers), which made the window
    /// test fail now and then.
    fn start() -> Xvfb {
        use std::io::BufRead;
        let mut child = std::process::Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1600x1000x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb runs (apt-get install xvfb)");
        let stdout = child.stdout.take().expect("piped");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = std::io::BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(line) if !line.trim().is_empty() => Xvfb {
                child,
                display: format!(":{}", line.trim()),
            },
            _ => {
                let _ = child.kill();
                panic!("Xvfb did not report a display within 60 s");
            }
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs in a child process of `the_editor_window_shows_a_live_preview`,
/// with the display and paths in the environment.
#[test]
#[ignore = "run by the_editor_window_shows_a_live_preview in a child process"]
fn window_child() {
    let shot = std::env::var("RAINFORGE_WINDOW_SHOT").expect("run by the window test");
    let args = [
        "edit",
        "--preset",
        "wet-night-road",
        "--screenshot",
        &shot,
        "--exit-after-screenshot",
        "--screenshot-timeout",
        "150",
        "--any-thread",
    ];
    let r = crate::cli::run(&args);
    assert_eq!(r.code, 0, "the editor exits cleanly: {}", r.err);
}

/// Runs the editor in a real window (its own Xvfb) in a child process with
/// extra environment variables, until it saved its screenshot and closed.
fn window_run(shot: &Path, state: &Path, env: &[(&str, &str)]) {
    let x = Xvfb::start();
    let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
    cmd.args(["gui::window_child", "--exact", "--ignored", "--nocapture"])
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("RAINFORGE_WINDOW_SHOT", shot)
        .env("RAINFORGE_STATE_DIR", state)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(240) {
            let _ = child.kill();
            panic!("the editor did not exit within 240 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    // a process that died of a signal failed, whatever it printed before
    // (the editor waits for its preview thread to drop its device, so the
    // software driver is not torn down under it at exit)
    assert!(
        status.success(),
        "the window run failed ({status}):\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(x);
}

#[test]
fn without_a_usable_adapter_the_editor_works_and_says_why() {
    // no Vulkan driver: wgpu would find only its GL backend
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("editor.png");
    window_run(
        &shot,
        &dir.path().join("state"),
        &[("VK_ICD_FILENAMES", "/nonexistent.json")],
    );
    let meta = crate::json_file(&shot.with_extension("json"));
    let status = meta["preview_status"].as_str().unwrap();
    assert!(
        status.starts_with("no preview") && status.contains("mesa-vulkan-drivers"),
        "{status}"
    );
    assert!(image::open(&shot).is_ok(), "the window drew");
}

#[test]
fn the_editor_window_shows_a_live_preview() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("editor.png");
    window_run(&shot, &dir.path().join("state"), &[]);

    let img = image::open(&shot)
        .expect("a screenshot was saved")
        .to_rgba8();
    assert!(
        img.width() >= 1000 && img.height() >= 600,
        "{}x{}",
        img.width(),
        img.height()
    );
    let meta = crate::json_file(&shot.with_extension("json"));
    let r: Vec<u32> = meta["preview_rect"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as u32)
        .collect();
    let (x0, y0, w, h) = (r[0], r[1], r[2], r[3]);
    assert!(w > 100 && h > 50 && x0 + w <= img.width() && y0 + h <= img.height());
    // the preview is not blank: its pixels vary, and it is neither black
    // nor the placeholder grey
    let lum: Vec<f64> = (y0 + 2..y0 + h - 2)
        .flat_map(|y| (x0 + 2..x0 + w - 2).map(move |x| (x, y)))
        .map(|(x, y)| {
            let p = img.get_pixel(x, y);
            0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
        })
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let sd = (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt();
    assert!(sd > 12.0, "the preview varies (sd {sd:.1}, mean {mean:.1})");
    assert!(mean > 8.0, "the preview is not black (mean {mean:.1})");
    let distinct: std::collections::BTreeSet<[u8; 4]> = (y0..y0 + h)
        .step_by(3)
        .flat_map(|y| (x0..x0 + w).step_by(3).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect();
    assert!(distinct.len() > 200, "{} distinct colours", distinct.len());

    // RAINFORGE_BLESS=1 refreshes the README's screenshot from this run
    let docs = crate::root().join("docs/editor.png");
    if std::env::var_os("RAINFORGE_BLESS").is_some() {
        std::fs::create_dir_all(docs.parent().unwrap()).unwrap();
        std::fs::copy(&shot, &docs).unwrap();
    }
    let readme = image::open(&docs).expect("docs/editor.png exists (RAINFORGE_BLESS=1 takes it)");
    assert!(readme.width() >= 1000);
}

fn request_close(h: &mut Harness<'_, Editor>) {
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.run_steps(1);
    if let Some(v) = h.input_mut().viewports.get_mut(&egui::ViewportId::ROOT) {
        v.events.clear();
    }
    h.run_steps(2);
}

#[test]
fn quitting_with_unsaved_changes_asks_first() {
    let state = tempfile::tempdir().unwrap();
    // no changes: closes at once
    let mut h = harness(editor(Doc::untitled(), state.path(), false));
    h.run_steps(2);
    request_close(&mut h);
    assert!(h.state().quit);

    let mut e = editor(Doc::untitled(), state.path(), false);
    e.add_node("math.add", egui::pos2(0.0, 0.0)).unwrap();
    let mut h = harness(e);
    h.run_steps(2);
    request_close(&mut h);
    assert!(!h.state().quit, "the close is held back");
    h.get_by_label("Unsaved changes");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert!(!h.state().quit);
    assert!(h.query_by_label("Unsaved changes").is_none());
    request_close(&mut h);
    h.get_by_label("Discard").click();
    h.run_steps(2);
    assert!(h.state().quit, "discarding closes");
}

#[test]
fn renaming_a_parameter_renames_its_readers_in_one_step() {
    let state = tempfile::tempdir().unwrap();
    let doc = Doc::open(&crate::root().join("examples/porous_wet.ron")).unwrap();
    let e = editor(doc, state.path(), false);
    let old = e.graph().parameters[0].name.clone();
    let readers = |e: &Editor, name: &str| {
        e.graph()
            .nodes
            .iter()
            .filter(|n| {
                n.settings
                    .values()
                    .any(|s| *s == rainforge_graph::Setting::Text(name.into()))
            })
            .count()
    };
    let n = readers(&e, &old);
    assert!(n > 0, "the example reads its parameter");
    let mut h = harness(e);
    settle(&mut h);
    let steps = h.state().session.history().undo_len();
    // type a new name into the parameter panel's name field
    let field = h
        .get_all_by_role(egui::accesskit::Role::TextInput)
        .find(|f| f.value().as_deref() == Some(old.as_str()))
        .expect("the name field");
    field.focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.event(egui::Event::Text("wetness_gain".into()));
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    let e = h.state();
    assert!(e.graph().parameter("wetness_gain").is_some());
    assert_eq!(readers(e, "wetness_gain"), n);
    assert_eq!(readers(e, &old), 0);
    assert_eq!(e.session.history().undo_len(), steps + 1);
    settle(&mut h);
    assert!(h.state().session.failed().is_none(), "still compiles");
    h.state_mut().undo();
    assert_eq!(readers(h.state(), &old), n);
}

#[test]
fn home_frames_the_whole_graph() {
    let state = tempfile::tempdir().unwrap();
    let mut e = open_example("examples/puddles.ron", state.path());
    // a node far away from the others
    let far = e.add_node("math.add", egui::pos2(5000.0, 4000.0)).unwrap();
    let mut h = harness(e);
    h.run_steps(3);
    h.hover_at(egui::pos2(600.0, 300.0));
    h.key_press(egui::Key::Home);
    h.run_steps(3);
    let e = h.state();
    assert_every_node_in_view(e, "puddles");
    assert!(e.node_screen_rect(far).is_some());
}

/// Every node of the graph drawn, and inside the graph view.
fn assert_every_node_in_view(e: &Editor, what: &str) {
    let view = e.graph_view_rect();
    for n in &e.graph().nodes {
        let r = e.node_screen_rect(n.id).expect("drawn");
        assert!(
            view.contains_rect(r),
            "{what}: node #{} at {r:?} is outside the view {view:?}",
            n.id.0
        );
    }
}

#[test]
fn the_editor_opens_with_every_node_in_view_and_its_text_readable() {
    let state = tempfile::tempdir().unwrap();
    for (preset, whole_fits) in [("heavy-rain", false), ("untitled", true)] {
        let doc = Doc::builtin(preset).unwrap_or_else(Doc::untitled);
        let e = editor(doc, state.path(), false);
        let mut h = Harness::builder()
            .with_size(egui::vec2(1600.0, 1000.0))
            .with_max_steps(40)
            .build_ui_state(|ui, e: &mut Editor| e.ui(ui), e);
        h.run_steps(4);
        let e = h.state();
        assert_every_node_in_view(e, preset);
        // no text under 12 points: a graph too large to read whole shows
        // its nodes in overview (titles at 12 points), a small one at 100 %
        let smallest = e.view.smallest_text.expect("text drawn");
        assert!(smallest >= 12.0 - 1e-3, "{preset}: text {smallest} points");
        let n = e.graph().nodes.len();
        if whole_fits {
            assert_eq!(e.view.overviewed, 0, "{preset}: drawn in full");
        } else {
            assert_eq!(e.view.overviewed, n, "{preset}: in overview");
            // closer in, the nodes are drawn in full, at 12 points or more
            let out = node_of(e, "output.material");
            h.state_mut().frame_nodes(&[out]);
            h.run_steps(3);
            let e = h.state();
            assert_eq!(e.view.overviewed, 0);
            let smallest = e.view.smallest_text.unwrap();
            assert!(smallest >= 12.0 - 1e-3, "{preset} close: {smallest}");
            assert!(title_shown(&h, out));
        }
    }
}

#[test]
fn the_interface_scale_follows_ctrl_plus_minus_zero_and_is_saved() {
    let state = tempfile::tempdir().unwrap();
    let mut h = harness(editor(Doc::untitled(), state.path(), false));
    h.run_steps(2);
    assert_eq!(h.ctx.zoom_factor(), 1.0);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Plus);
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Plus);
    h.run_steps(2);
    assert!((h.ctx.zoom_factor() - 1.2).abs() < 1e-4);
    assert!((h.state().settings.ui_scale - 1.2).abs() < 1e-4);
    // a new editor opens at the saved scale
    let again = editor(Doc::untitled(), state.path(), false);
    assert!((again.settings.ui_scale - 1.2).abs() < 1e-4);
    let mut h2 = harness(again);
    h2.run_steps(2);
    assert!((h2.ctx.zoom_factor() - 1.2).abs() < 1e-4);
    // Ctrl - then Ctrl 0: back to 100 %, saved
    h2.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Minus);
    h2.run_steps(2);
    assert!((h2.state().settings.ui_scale - 1.1).abs() < 1e-4);
    h2.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Num0);
    h2.run_steps(2);
    assert_eq!(h2.ctx.zoom_factor(), 1.0);
    let saved = rainforge::editor::files::Settings::load(state.path());
    assert_eq!(saved.ui_scale, 1.0);
}

/// Node rectangles in graph space, by node.
fn node_rects(e: &Editor) -> Vec<(NodeId, egui::Rect)> {
    e.graph()
        .nodes
        .iter()
        .map(|n| (n.id, e.graph_rect_of(n.id).expect("drawn")))
        .collect()
}

fn title_shown(h: &Harness<'_, Editor>, id: NodeId) -> bool {
    h.query_by_label_contains(&format!("#{} ", id.0)).is_some()
}

#[test]
fn nodes_outside_the_view_keep_their_place_and_size_without_being_drawn() {
    let state = tempfile::tempdir().unwrap();
    let mut doc = Doc::builtin("wet-asphalt").unwrap();
    doc.preset.graph = rainforge_graph::ops::big_graph(150);
    let mut h = harness(editor(doc, state.path(), false));
    settle(&mut h);
    // close up on one node (the graph opens whole, in overview)
    let first = h.state().graph().nodes[0].id;
    let close = h.state().graph_rect_of(first).unwrap().center();
    h.state_mut().view.look_at(close, 1.0);
    h.run_steps(3);
    for previews in [false, true] {
        h.state_mut().previews.all = previews;
        h.run_steps(3);
        let culled = h.state().view.culled;
        let opening = node_rects(h.state());
        let view = h.state().graph_view_rect();
        let outside: Vec<NodeId> = opening
            .iter()
            .filter(|(id, _)| {
                let r = h.state().node_screen_rect(*id).unwrap();
                !r.expand(40.0).intersects(view)
            })
            .map(|(id, _)| *id)
            .collect();
        assert!(
            culled >= outside.len() && outside.len() > 20,
            "previews {previews}: {culled} nodes drawn as room only, {} well outside",
            outside.len()
        );
        // the nodes in view are drawn, those outside it only take their room
        let inside = opening
            .iter()
            .find(|(id, _)| view.contains_rect(h.state().node_screen_rect(*id).unwrap()))
            .map(|(id, _)| *id)
            .expect("a node in view");
        assert!(title_shown(&h, inside));
        assert!(!title_shown(&h, outside[0]));
        // the widget draws the wires that may show: every one with an end
        // in view, not those far from it
        let e = h.state();
        let (given, wires) = e.view.wires_given();
        assert!(given < wires / 2, "{given} of {wires} wires given");
        let near = |id: NodeId| e.node_screen_rect(id).unwrap().intersects(view);
        let mut into_view = 0;
        for l in &e.graph().links {
            if near(l.from.node) || near(l.to.node) {
                into_view += 1;
                assert!(e.view.wire_shown(l), "the wire {l:?} in view is drawn");
            }
        }
        assert!(into_view > 10);
        // every node in view (Home): all drawn, each where and as large as
        // it was while outside
        h.state_mut().frame_nodes(&[]);
        h.run_steps(3);
        assert_eq!(h.state().view.culled, 0);
        // too many to read whole: each in overview, at full size
        assert_eq!(h.state().view.overviewed, h.state().graph().nodes.len());
        let (given, wires) = h.state().view.wires_given();
        assert_eq!(given, wires);
        let all = node_rects(h.state());
        for ((id, a), (_, b)) in opening.iter().zip(&all) {
            assert!(
                (a.min - b.min).length() < 0.6 && (a.max - b.max).length() < 0.6,
                "previews {previews}: node #{} at {a:?} outside the view, at {b:?} in it",
                id.0
            );
        }
        h.state_mut().view.look_at(close, 1.0);
        h.run_steps(3);
    }
}

#[test]
fn selecting_a_node_highlights_its_wgsl() {
    let (_state, mut h) = settled_example("examples/wet_asphalt.ron");
    h.get_by_label("WGSL").click();
    h.run_steps(2);
    let target = node_of(h.state(), "wet.darken_gloss");
    click_node(&mut h, target);
    let spans: Vec<_> = h
        .state()
        .session
        .good()
        .unwrap()
        .shader
        .source_map
        .spans_of(target)
        .collect();
    assert!(!spans.is_empty(), "the node generated code");
    // the code view shows the module
    h.get_by_label_contains("fn material(");
}

#[test]
fn a_wire_dropped_on_empty_space_offers_compatible_nodes_and_links_the_new_one() {
    use rainforge::editor::ops::{kinds_accepting, kinds_feeding};
    use rainforge_graph::ValueType;
    let lib = rainforge_graph::library();
    // from a vec2 output: nodes with an input a vec2 can flow into
    let from_vec2: Vec<&str> = kinds_accepting(lib, Some(ValueType::Vec2))
        .iter()
        .map(|(d, _)| d.kind)
        .collect();
    assert!(from_vec2.contains(&"vector.split"));
    assert!(
        from_vec2.contains(&"math.add"),
        "generic inputs take anything"
    );
    // the material output has no input a vec2 converts to (f32 and vec3 only)
    assert!(!from_vec2.contains(&"output.material"));
    // into an f32 input: nodes with an output that is or becomes f32
    let into_f32: Vec<&str> = kinds_feeding(lib, Some(ValueType::F32))
        .iter()
        .map(|(d, _)| d.kind)
        .collect();
    assert!(into_f32.contains(&"vector.split"));
    assert!(!into_f32.contains(&"input.uv"), "uv is vec2 only");

    // picking one from the dropped-wire menu adds it linked to the wire
    let state = tempfile::tempdir().unwrap();
    let mut e = editor(Doc::untitled(), state.path(), false);
    let uv = e.add_node("input.uv", egui::pos2(0.0, 0.0)).unwrap();
    let mut g = e.graph().clone();
    let mut hist = rainforge_graph::History::new();
    let id = rainforge_graph::ops::insert_node(
        &mut g,
        &mut hist,
        lib,
        "vector.split",
        (200.0, 0.0),
        Some(rainforge_graph::PortRef::new(uv, "uv")),
        None,
    )
    .unwrap();
    assert!(g.links.iter().any(|l| l.from.node == uv && l.to.node == id));
    assert_eq!(hist.undo_len(), 1, "node and link are one step");
}

#[test]
fn export_bundle_from_the_editor_loads_in_the_runtime_format() {
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut e = editor(
        Doc::builtin("shallow-puddles").unwrap(),
        state.path(),
        false,
    );
    let out = dir.path().join("bundle");
    e.export_bundle(&out).unwrap();
    let b = rainforge_presets::bundle::load(&out).expect("the bundle loads");
    let compiled = rainforge_codegen::compile(e.graph()).unwrap();
    assert_eq!(b.wgsl, compiled.wgsl);
}

#[test]
fn arrange_lays_nodes_out_without_overlaps_in_one_step() {
    let state = tempfile::tempdir().unwrap();
    let mut e = open_example("examples/puddles.ron", state.path());
    // pile every node on one spot
    for id in e.graph().nodes.iter().map(|n| n.id).collect::<Vec<_>>() {
        e.apply(Edit::Move {
            node: id,
            x: 0.0,
            y: 0.0,
        })
        .unwrap();
    }
    let mut h = harness(e);
    h.run_steps(3);
    let steps = h.state().session.history().undo_len();
    h.get_by_label("Edit").click();
    h.run_steps(2);
    h.get_by_label("Arrange nodes").click();
    h.run_steps(4);
    let e = h.state();
    assert_eq!(e.session.history().undo_len(), steps + 1);
    let rects: Vec<(NodeId, egui::Rect)> = e
        .graph()
        .nodes
        .iter()
        .map(|n| (n.id, e.node_screen_rect(n.id).expect("drawn")))
        .collect();
    for (i, (a, ra)) in rects.iter().enumerate() {
        for (b, rb) in &rects[i + 1..] {
            assert!(
                !ra.shrink(1.0).intersects(rb.shrink(1.0)),
                "#{} and #{} overlap",
                a.0,
                b.0
            );
        }
    }
    // the output is the rightmost node
    let out = node_of(e, "output.material");
    let right = e.node_screen_rect(out).unwrap().right();
    assert!(rects.iter().all(|(_, r)| r.right() <= right + 0.5));
}

#[test]
fn a_graph_without_positions_opens_arranged_and_unchanged() {
    let state = tempfile::tempdir().unwrap();
    let e = open_example("examples/porous_wet.ron", state.path());
    assert!(e.graph().layout.is_empty(), "the example has no layout");
    let mut h = harness(e);
    h.run_steps(4);
    assert!(!h.state().is_dirty(), "showing it changes nothing");
    assert!(h.state().graph().layout.is_empty());
    let e = h.state();
    let rects: Vec<egui::Rect> = e
        .graph()
        .nodes
        .iter()
        .map(|n| e.node_screen_rect(n.id).expect("drawn"))
        .collect();
    let overlaps = rects
        .iter()
        .enumerate()
        .flat_map(|(i, a)| rects[i + 1..].iter().map(move |b| (a, b)))
        .filter(|(a, b)| a.shrink(1.0).intersects(b.shrink(1.0)))
        .count();
    assert_eq!(overlaps, 0, "estimated sizes keep nodes apart");
}

#[test]
fn bench_editor_reports_ui_frame_times() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    let r = crate::cli::run(&["bench", "--editor", "40", "--frames", "3"]);
    assert_eq!(r.code, 0, "{}", r.err);
    let out = r.stdout();
    for row in [
        "opening view, paused",
        "all nodes in view, running",
        "opening view, node previews",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("{out}"));
        let ms: f64 = line[row.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(ms > 0.0 && ms.is_finite());
    }
    // structural edits reach the screen by a material swap, not a new renderer
    assert!(
        out.contains("structural edit to pixels, median of")
            && out.contains("renderer built 1 time(s)"),
        "{out}"
    );
    // node previews: drawn, and refreshed in the background
    assert!(
        out.contains("node previews of the") && out.contains("refreshed in"),
        "{out}"
    );
    assert!(!out.contains("(0 node previews drawn)"), "{out}");
    assert_eq!(crate::cli::run(&["bench", "--editor", "0"]).code, 2);
}

#[test]
fn the_path_prompt_lists_folders_and_ron_files_to_pick_from() {
    use rainforge::editor::files::{folder_of, listing};
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::fs::create_dir(dir.path().join(".hidden")).unwrap();
    std::fs::copy(
        crate::root().join("examples/puddles.ron"),
        dir.path().join("b.ron"),
    )
    .unwrap();
    std::fs::write(dir.path().join("a.txt"), "x").unwrap();
    let l = listing(dir.path(), true, 100);
    let names: Vec<(&str, bool)> = l.iter().map(|e| (e.name.as_str(), e.is_dir)).collect();
    assert_eq!(names, vec![("sub", true), ("b.ron", false)]);
    assert_eq!(
        listing(dir.path(), false, 100).len(),
        1,
        "folders only for bundles"
    );
    assert_eq!(
        folder_of(&dir.path().join("b.ron").display().to_string()),
        dir.path()
    );
    assert_eq!(folder_of(""), Path::new("."));

    // File > Open..., type the folder, pick the file
    let state = tempfile::tempdir().unwrap();
    let mut h = harness(editor(Doc::untitled(), state.path(), false));
    h.run_steps(2);
    h.get_by_label("File").click();
    h.run_steps(2);
    h.get_by_label("Open…   Ctrl+O").click();
    h.run_steps(2);
    let field = h.get_by_role(egui::accesskit::Role::TextInput);
    field.focus();
    h.run_steps(1);
    h.event(egui::Event::Text(format!("{}/", dir.path().display())));
    h.run_steps(2);
    let item = h.get_by_label("   b.ron");
    let p = item.rect().center();
    h.hover_at(p);
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: p,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::default(),
        });
        h.run_steps(1);
    }
    // a click picks the file into the field; Enter opens it
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(
        h.state().session.doc().path.as_deref(),
        Some(dir.path().join("b.ron").as_path()),
        "{:?}",
        h.state().panels.status
    );
    assert_eq!(count(h.state(), "wet.puddle_mask"), 1);
}

#[test]
fn an_input_is_exposed_as_a_parameter_from_the_node_menu() {
    let state = tempfile::tempdir().unwrap();
    let mut e = editor(Doc::untitled(), state.path(), false);
    let out = node_of(&e, "output.material");
    e.apply(Edit::SetLiteral {
        node: out,
        port: "roughness".into(),
        value: Some(Value::F32(0.35)),
    })
    .unwrap();
    let mut h = harness(e);
    settle(&mut h);
    let steps = h.state().session.history().undo_len();
    // right-click the node, Expose as parameter > roughness
    click_node_with(&mut h, out, egui::PointerButton::Secondary);
    h.get_by_label_contains("Expose as parameter").hover();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Button, "roughness")
        .click();
    h.run_steps(2);
    let e = h.state();
    let param = e.graph().parameter("roughness").expect("declared");
    assert_eq!(param.default, Value::F32(0.35), "keeps the literal's value");
    let link = e
        .graph()
        .link_into(&rainforge_graph::PortRef::new(out, "roughness"))
        .expect("linked");
    assert_eq!(
        e.graph().node(link.from.node).unwrap().kind,
        "input.parameter"
    );
    assert_eq!(e.session.history().undo_len(), steps + 1);
    settle(&mut h);
    assert!(
        h.state().session.failed().is_none(),
        "{:?}",
        h.state().session.failed()
    );
    let iface = &h.state().session.good().unwrap().shader.interface;
    assert!(
        iface
            .uniforms
            .as_ref()
            .is_some_and(|u| u.fields.iter().any(|f| f.name == "roughness")),
        "the parameter is a uniform"
    );
    h.get_by_label("roughness : f32");
    // a second exposure of the same name gets a fresh one
    let mut g = h.state().graph().clone();
    let mut hist = rainforge_graph::History::new();
    let name = rainforge::editor::ops::expose_input(
        &mut g,
        &mut hist,
        rainforge_graph::library(),
        out,
        "metallic",
    )
    .unwrap();
    assert_eq!(name, "metallic");
    assert!(
        rainforge::editor::ops::expose_input(
            &mut g,
            &mut hist,
            rainforge_graph::library(),
            out,
            "metallic"
        )
        .is_err(),
        "a linked input cannot be exposed"
    );
}

#[test]
fn an_effect_graph_opens_with_its_contexts_and_previews_live() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    let state = tempfile::tempdir().unwrap();
    let doc = Doc::builtin_effect("rain").unwrap();
    let mut h = harness(editor(doc, state.path(), true));
    settle(&mut h);
    assert!(
        h.state().session.failed().is_none(),
        "{:?}",
        h.state().session.failed()
    );
    assert!(
        h.state()
            .session
            .good()
            .is_some_and(|g| g.shader.interface.effect.is_some()),
        "the effect compiled as an effect"
    );
    // the contexts show as nodes
    for (kind, name) in [("effect.spawn", "Spawn"), ("effect.update", "Update")] {
        let id = node_of(h.state(), kind);
        h.state_mut().frame_nodes(&[id]);
        h.run_steps(2);
        h.get_by_label(&format!("#{} {name}", id.0));
    }
    // the palette offers effect nodes and no material-only ones
    h.hover_at(egui::pos2(700.0, 500.0));
    h.key_press(egui::Key::Tab);
    h.run_steps(3);
    h.event(egui::Event::Text("uv".into()));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("UV   (").is_none(),
        "a material input offered in an effect"
    );
    h.key_press(egui::Key::Escape);
    h.run_steps(2);

    // the preview renders the rain over the road
    let ctx = first_preview(&mut h, 120);
    let (frames, hash) = (h.state().live.frames, h.state().live.hash);
    let revision = h.state().session.good().unwrap().revision;
    // a parameter edit: new uniforms only, a different frame
    set_parameter(&mut h, "brightness", Value::F32(6.0));
    assert!(!h.state().compile_pending(), "a parameter edit recompiles");
    h.run_steps(2);
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, frames, Duration::from_secs(120))
    );
    h.run_steps(2);
    assert_eq!(h.state().session.good().unwrap().revision, revision);
    assert_ne!(h.state().live.hash, hash, "brighter drops, same picture");
    // a structural edit: the effect recompiles and the preview follows
    let (frames, hash) = (h.state().live.frames, h.state().live.hash);
    let spawn = node_of(h.state(), "effect.spawn");
    h.state_mut()
        .apply(Edit::SetSetting {
            node: spawn,
            name: "capacity".into(),
            value: Some(rainforge_graph::Setting::Int(20_000)),
        })
        .unwrap();
    settle(&mut h);
    assert!(
        h.state().session.failed().is_none(),
        "{:?}",
        h.state().session.failed()
    );
    assert!(h.state().session.good().unwrap().revision > revision);
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, frames, Duration::from_secs(120))
    );
    h.run_steps(2);
    assert_ne!(h.state().live.hash, hash, "fewer drops, same picture");
}

#[test]
fn the_built_in_splash_spray_and_glow_effects_open_change_and_preview() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    // a time when the first car drives 15 m ahead of the preview's camera
    let traffic = rainforge_runtime::traffic::Traffic {
        speed_kmh: 90.0,
        ..Default::default()
    };
    let car =
        rainforge_runtime::traffic::cars(1, &traffic, &rainforge_runtime::traffic::builtin_lanes())
            [0]
        .clone();
    let span = 400.0 - 5.0 - rainforge_runtime::traffic::EGO_GAP;
    let ahead = (15.0 - rainforge_runtime::traffic::EGO_GAP - car.start - car.speed * 900.0)
        .rem_euclid(span);
    let near_car = 900.0 + ahead / car.speed;
    for (effect, parameter, value) in [
        // the preview's clock stands still: a value of the output context
        // shows at once (one of spawn or initialize with the next steps)
        ("splash", "brightness", 8.0),
        ("spray", "opacity", 40.0),
        ("spray_mist", "density", 0.8),
        ("glow", "strength", 8.0),
    ] {
        let state = tempfile::tempdir().unwrap();
        let mut doc = Doc::builtin_effect(effect).unwrap();
        doc.preset.weather.time = near_car;
        let mut h = harness(editor(doc, state.path(), true));
        settle(&mut h);
        assert!(
            h.state().session.failed().is_none(),
            "{effect}: {:?}",
            h.state().session.failed()
        );
        // the weather panel has the traffic's speed; the spray's document
        // drives at motorway speed, the glow's at night
        h.get_by_label("cars");
        let p = &h.state().session.doc().preset;
        match effect {
            "spray" | "spray_mist" => assert_eq!(p.traffic.speed_kmh, 90.0),
            "glow" => assert_eq!(p.weather.sky, rainforge_presets::weather::Sky::Night),
            _ => {}
        }
        the_preview_follows(&mut h, effect, parameter, value);
    }
}

/// Waits for an effect's first preview frame, sets `parameter` to `value`
/// as an artist would, and waits for a frame that differs.
fn the_preview_follows(h: &mut Harness<'_, Editor>, effect: &str, parameter: &str, value: f32) {
    let ctx = first_preview(h, 120);
    let (frames, hash) = (h.state().live.frames, h.state().live.hash);
    // an artist's change: the preview follows
    set_parameter(h, parameter, Value::F32(value));
    h.run_steps(2);
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, frames, Duration::from_secs(120)),
        "{effect}: no new frame"
    );
    h.run_steps(2);
    assert_ne!(
        h.state().live.hash,
        hash,
        "{effect}: {parameter} changed nothing"
    );
}

#[test]
fn the_built_in_lens_effects_open_change_and_preview() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    for (effect, parameter, value) in [
        ("windscreen", "refraction", 1.5),
        ("lens_drops", "opacity", 0.1),
    ] {
        let state = tempfile::tempdir().unwrap();
        let doc = Doc::builtin_effect(effect).unwrap();
        // behind glass at night in heavy rain, at motorway speed
        assert_eq!(doc.preset.traffic.speed_kmh, 90.0);
        assert_eq!(
            doc.preset.weather.sky,
            rainforge_presets::weather::Sky::Night
        );
        let mut h = harness(editor(doc, state.path(), true));
        settle(&mut h);
        assert!(
            h.state().session.failed().is_none(),
            "{effect}: {:?}",
            h.state().session.failed()
        );
        the_preview_follows(&mut h, effect, parameter, value);
    }
}

#[test]
fn the_weather_panel_turns_the_water_simulations_off() {
    let state = tempfile::tempdir().unwrap();
    let e = editor(Doc::builtin("deep-puddles").unwrap(), state.path(), false);
    // tall enough for the whole side panel
    let mut h = Harness::builder()
        .with_size(egui::vec2(1400.0, 2000.0))
        .with_max_steps(40)
        .build_ui_state(|ui, e: &mut Editor| e.ui(ui), e);
    settle(&mut h);
    assert!(h.state().session.doc().preset.water.simulation);
    assert!(!h.state().is_dirty());
    h.get_by_label("water").click();
    h.run_steps(3);
    h.get_by_label("simulation").click();
    h.run_steps(3);
    assert!(!h.state().session.doc().preset.water.simulation);
    assert!(h.state().is_dirty(), "a water change is a change to save");
    // the saved preset keeps it
    let text = h.state().session.doc().preset.to_ron();
    let back = rainforge_presets::Preset::from_ron(&text).unwrap().preset;
    assert!(!back.water.simulation);
}

/// Waits for a preview frame after the first `after`.
fn await_frame(h: &mut Harness<'_, Editor>, after: u64) {
    let ctx = h.ctx.clone();
    let arrived = h
        .state_mut()
        .wait_for_preview(&ctx, after, Duration::from_secs(60));
    assert!(
        arrived,
        "a preview frame after {after}: {}",
        h.state().live.status
    );
}

#[test]
fn a_field_graph_previews_its_outputs_baked_and_tiled() {
    let _gpu = crate::render::lock();
    crate::render::gpu();
    let state = tempfile::tempdir().unwrap();
    let doc = Doc::open(&crate::root().join("examples/fields/cobblestones.ron")).unwrap();
    let mut h = harness(editor(doc, state.path(), true));
    settle(&mut h);
    assert!(
        h.state().session.failed().is_none(),
        "{:?}",
        h.state().session.failed()
    );
    await_frame(&mut h, 0);
    let first = h.state().preview_frames_image_hash();
    // another output: another image
    let frames = h.state().live.frames;
    h.get_by_label("albedo").click();
    h.run_steps(3);
    await_frame(&mut h, frames);
    let albedo = h.state().preview_frames_image_hash();
    assert_ne!(first, albedo, "the albedo shows, not the height");
    // a parameter edit bakes again
    let frames = h.state().live.frames;
    set_parameter(&mut h, "stones", Value::F32(20.0));
    await_frame(&mut h, frames);
    let edited = h.state().preview_frames_image_hash();
    assert_ne!(edited, albedo);
    // the seed: the next one bakes another pattern
    let frames = h.state().live.frames;
    h.get_by_label("next").click();
    h.run_steps(3);
    await_frame(&mut h, frames);
    assert_ne!(
        h.state().preview_frames_image_hash(),
        edited,
        "another seed"
    );
    // a field has no weather
    assert!(
        h.query_by_label("Weather").is_none(),
        "no weather panel for a field"
    );
    assert!(
        h.query_by_label("driver").is_none(),
        "no cameras for a flat field"
    );
    // the preview tiles the output 2 x 2: the quarters are the same texture
    let g = crate::fields_graph("cobblestones");
    let c = rainforge_codegen::compile(&g).unwrap();
    let baked = rainforge_runtime::bake::bake(
        crate::render::gpu(),
        &c.wgsl,
        &c.interface,
        64,
        0,
        &Default::default(),
    )
    .unwrap();
    let img = rainforge::editor::worker::field_preview(&baked.outputs[1], 256, 144);
    let side = 72;
    let x0 = (256 - 2 * side) / 2;
    for y in 0..side {
        for x in 0..side {
            let p = *img.get_pixel(x0 + x, y);
            assert_eq!(p, *img.get_pixel(x0 + x + side, y + side), "({x}, {y})");
        }
    }
}

/// A double click on the title of a node.
fn double_click_header(h: &mut Harness<'_, Editor>, id: NodeId) {
    h.state_mut().frame_nodes(&[id]);
    h.run_steps(2);
    let r = h.state().node_screen_rect(id).expect("the node is drawn");
    // on the title: past the collapse button, in the header's middle (60
    // and 14 points of graph space from the corner)
    let scale = r.width() / h.state().graph_rect_of(id).unwrap().width();
    let p = egui::pos2(r.left() + 60.0 * scale, r.top() + 14.0 * scale);
    h.hover_at(p);
    h.run_steps(1);
    // both clicks in one frame: the harness runs a frame per queued event,
    // a quarter second apart, slower than a double click
    for _ in 0..2 {
        for pressed in [true, false] {
            h.input_mut().events.push(egui::Event::PointerButton {
                pos: p,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::default(),
            });
        }
    }
    h.run_steps(3);
}

/// Types `text` into the open path prompt (the field holding a .ron path;
/// the graph's parameter nodes have name fields) and confirms it.
fn answer_path_prompt(h: &mut Harness<'_, Editor>, text: &str) {
    let names: Vec<String> = h
        .state()
        .graph()
        .parameters
        .iter()
        .map(|p| p.name.clone())
        .collect();
    let field = h
        .get_all_by_role(egui::accesskit::Role::TextInput)
        .find(|f| {
            f.value().is_some_and(|v| v.ends_with(".ron"))
                && !names
                    .iter()
                    .any(|n| f.value().as_deref() == Some(n.as_str()))
        })
        .expect("the path field");
    field.focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.event(egui::Event::Text(text.into()));
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

fn function_definitions(e: &Editor) -> usize {
    let g = e.session.good().expect("compiled");
    g.shader
        .wgsl
        .lines()
        .filter(|l| l.starts_with("fn fn_"))
        .count()
}

#[test]
fn make_function_enter_edit_and_leave_keep_the_look_in_one_history() {
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("puddles.ron");
    std::fs::copy(crate::root().join("examples/puddles.ron"), &src).unwrap();
    let mut h = harness(editor(Doc::open(&src).unwrap(), state.path(), false));
    settle(&mut h);
    let before = h.state().session.good().unwrap().shader.wgsl.clone();
    assert_eq!(function_definitions(h.state()), 0);

    // select the puddle nodes, Ctrl+G, name the file
    h.state_mut().view.selection = [8, 9, 11, 12, 13, 14].map(NodeId).to_vec();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::G);
    h.run_steps(2);
    answer_path_prompt(&mut h, "functions/stack.ron");
    settle(&mut h);
    assert!(
        dir.path().join("functions/stack.ron").exists(),
        "the function's file"
    );
    assert_eq!(count(h.state(), "function.call"), 1);
    assert_eq!(count(h.state(), "wet.puddle_mask"), 0);
    assert_eq!(function_definitions(h.state()), 1, "one WGSL function");
    assert!(
        h.state().session.node_errors().is_empty(),
        "{:?}",
        h.state().session.node_errors()
    );

    // the same pixels: the saved graph renders as the original
    let made = dir.path().join("puddles_fn.ron");
    h.state_mut().save_as(&made).unwrap();
    let a = crate::functions::render_through_a_bundle(&src, dir.path(), "a");
    let b = crate::functions::render_through_a_bundle(&made, dir.path(), "b");
    assert_eq!(crate::functions::worst_difference(&a, &b), 0);

    // double-click enters the function; an edit inside previews in the graph
    let call = node_of(h.state(), "function.call");
    double_click_header(&mut h, call);
    assert_eq!(
        h.state().session.depth(),
        1,
        "entered: {:?}",
        h.state().panels.status
    );
    assert!(h.state().session.doc().is_function());
    h.get_by_label("⬆ leave");
    let mask = node_of(h.state(), "wet.puddle_mask");
    h.state_mut()
        .apply(Edit::SetLiteral {
            node: mask,
            port: "height_weight".into(),
            value: Some(Value::F32(0.9)),
        })
        .unwrap();
    settle(&mut h);
    let inside = h.state().session.good().unwrap().shader.wgsl.clone();
    assert!(
        inside.contains("0.9f") && inside.contains("fn material("),
        "the preview compiles the graph with the edited function"
    );

    // leaving saves the function; the graph above reads it again
    h.get_by_label("⬆ leave").click();
    h.run_steps(2);
    settle(&mut h);
    assert!((h.state().session.depth() == 0));
    assert!(
        std::fs::read_to_string(dir.path().join("functions/stack.ron"))
            .unwrap()
            .contains("0.9")
    );
    let after = h.state().session.good().unwrap().shader.wgsl.clone();
    assert!(after.contains("0.9f"), "the edit reached the caller");

    // a call of the function inside itself is refused naming the chain
    double_click_header(&mut h, call);
    assert_eq!(h.state().session.depth(), 1);
    let id = h
        .state_mut()
        .add_node("function.call", egui::pos2(0.0, 0.0))
        .unwrap();
    h.state_mut()
        .apply(Edit::SetSetting {
            node: id,
            name: "path".into(),
            value: Some(rainforge_graph::Setting::Text("stack.ron".into())),
        })
        .unwrap();
    settle(&mut h);
    let msgs = h
        .state()
        .session
        .node_errors()
        .get(&id)
        .cloned()
        .unwrap_or_default()
        .join("\n");
    assert!(
        msgs.contains("a function calls itself") && msgs.contains("stack.ron"),
        "{msgs}"
    );
    h.state_mut().undo();
    h.state_mut().undo();
    h.state_mut().leave_function(1).unwrap();
    settle(&mut h);

    // Ctrl+Z in the graph takes the function back out (the file stays)
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    settle(&mut h);
    assert_eq!(count(h.state(), "function.call"), 0);
    assert_eq!(count(h.state(), "wet.puddle_mask"), 1);
    assert_eq!(h.state().session.good().unwrap().shader.wgsl, before);
}

/// A file dropped on the window.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_texture_file_set_through_the_prompt_or_dropped_appears_in_the_preset() {
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("road.ron");
    Doc::builtin("wet-asphalt")
        .unwrap()
        .save_to(&preset)
        .unwrap();
    std::fs::create_dir_all(dir.path().join("tex")).unwrap();
    let png = dir.path().join("tex/stripes.png");
    image::RgbaImage::from_fn(8, 8, |x, _| image::Rgba([(x * 30) as u8, 90, 40, 255]))
        .save(&png)
        .unwrap();
    let mut h = harness(editor(Doc::open(&preset).unwrap(), state.path(), false));
    settle(&mut h);
    let field_binds = |h: &Harness<'_, Editor>, b: &str| {
        h.state()
            .doc()
            .preset
            .fields
            .iter()
            .any(|f| f.textures.contains_key(b))
    };
    assert!(
        field_binds(&h, "albedo"),
        "the asphalt field feeds the albedo"
    );

    // the texture node's menu asks for the file
    let albedo = h
        .state()
        .graph()
        .nodes
        .iter()
        .find(|n| {
            n.kind == "texture.sample"
                && n.settings.get("texture")
                    == Some(&rainforge_graph::Setting::Text("albedo".into()))
        })
        .unwrap()
        .id;
    click_node_with(&mut h, albedo, egui::PointerButton::Secondary);
    h.get_by_label("Set texture file…   or drop a PNG").click();
    h.run_steps(3);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.event(egui::Event::Text(png.display().to_string()));
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    settle(&mut h);
    assert_eq!(
        h.state()
            .doc()
            .preset
            .textures
            .get("albedo")
            .map(String::as_str),
        Some("tex/stripes.png"),
        "recorded relative to the preset: {:?}",
        h.state().panels.status
    );
    assert!(!field_binds(&h, "albedo"), "a binding has one source");
    assert!(h.state().session.failed().is_none());
    // one undo step puts the field back
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert!(!h.state().doc().preset.textures.contains_key("albedo"));
    assert!(field_binds(&h, "albedo"));

    // a dropped image with no texture node selected becomes one
    h.state_mut().view.selection.clear();
    let nodes = count(h.state(), "texture.sample");
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(Dropped(png.clone())));
    h.run_steps(3);
    settle(&mut h);
    assert_eq!(count(h.state(), "texture.sample"), nodes + 1);
    assert_eq!(
        h.state()
            .doc()
            .preset
            .textures
            .get("stripes")
            .map(String::as_str),
        Some("tex/stripes.png")
    );
    // and is saved with the preset
    h.state_mut().save_as(&preset).unwrap();
    let text = std::fs::read_to_string(&preset).unwrap();
    assert!(text.contains(r#""stripes": "tex/stripes.png""#), "{text}");
    // a file that is no image is refused with its name
    let bad = dir.path().join("notes.png");
    std::fs::write(&bad, "not an image").unwrap();
    let e = h.state_mut().set_texture("albedo", &bad).unwrap_err();
    assert!(e.contains("notes.png"), "{e}");
}

#[test]
fn comments_and_reroutes_survive_save_and_reopen_and_leave_the_wgsl_alone() {
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("puddles.ron");
    std::fs::copy(crate::root().join("examples/puddles.ron"), &src).unwrap();
    let wgsl_of = |path: &Path| {
        let r = crate::cli::run(&["compile", &path.display().to_string()]);
        assert_eq!(r.code, 0, "{}", r.err);
        r.stdout()
    };
    let before = wgsl_of(&src);
    let mut h = harness(editor(Doc::open(&src).unwrap(), state.path(), false));
    settle(&mut h);
    let compiles = h.state().session.good().unwrap().revision;

    // a comment around the puddle nodes, a reroute on the wire into the mask
    h.state_mut().view.selection = [8, 9].map(NodeId).to_vec();
    let c = h.state_mut().comment_selection("puddle stack").unwrap();
    let reroute = h
        .state_mut()
        .insert_reroute(&rainforge_graph::PortRef::new(NodeId(8), "water_level"))
        .unwrap();
    settle(&mut h);
    assert_eq!(
        h.state().session.good().unwrap().revision,
        compiles,
        "layout only: no recompilation"
    );
    assert!(h.state().session.node_errors().is_empty());
    h.get_by_label("▤ puddle stack");

    // dragging the comment's title moves the nodes it frames, one step
    let at = |h: &Harness<'_, Editor>, n: u32| {
        let l = h.state().graph().layout[&NodeId(n)];
        (l.x, l.y)
    };
    let (p8, p9, p10) = (at(&h, 8), at(&h, 9), at(&h, 10));
    let title = h.get_by_label("▤ puddle stack").rect().center();
    h.drag_at(title);
    h.run_steps(1);
    for k in 1..=4 {
        h.hover_at(title + egui::vec2(20.0 * k as f32, 10.0 * k as f32));
        h.run_steps(1);
    }
    h.drop_at(title + egui::vec2(80.0, 40.0));
    h.run_steps(2);
    let (q8, q9) = (at(&h, 8), at(&h, 9));
    assert!(q8.0 > p8.0 + 10.0 && q8.1 > p8.1 + 5.0, "{p8:?} -> {q8:?}");
    assert!(
        ((q8.0 - p8.0) - (q9.0 - p9.0)).abs() < 0.01
            && ((q8.1 - p8.1) - (q9.1 - p9.1)).abs() < 0.01,
        "the framed nodes move together"
    );
    assert_eq!(at(&h, 10), p10, "a node outside the comment stays");
    h.state_mut().undo();
    assert_eq!(
        (at(&h, 8), at(&h, 9)),
        (p8, p9),
        "the drag is one undo step"
    );
    h.state_mut().redo();

    // saved and reopened, both are there and the code is the same
    let saved = dir.path().join("commented.ron");
    h.state_mut().save_as(&saved).unwrap();
    let back = Doc::open(&saved).unwrap();
    let g = back.graph();
    assert_eq!(g.comments.len(), 1);
    assert_eq!(g.comments[0].id, c);
    assert_eq!(g.comments[0].text, "puddle stack");
    assert_eq!(g.comments[0].nodes, vec![NodeId(8), NodeId(9)]);
    assert_eq!(
        g.node(reroute).map(|n| n.kind.as_str()),
        Some("util.reroute")
    );
    assert_eq!(
        wgsl_of(&saved),
        before,
        "comments and reroutes write no code"
    );
}

#[test]
fn instances_show_their_overrides_reset_them_and_follow_their_parent() {
    use rainforge_presets::Preset;
    let state = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base.ron");
    let base_text = std::fs::read_to_string(crate::root().join("examples/puddles.ron")).unwrap();
    std::fs::write(&base, &base_text).unwrap();
    // three instances of one base graph, values only
    for (name, intensity) in [("a", 1.2), ("b", 0.3), ("c", 0.75)] {
        let graph = rainforge_graph::Graph::from_ron(&base_text).unwrap();
        let mut p = Preset::new(
            name,
            graph,
            rainforge_presets::weather::Weather::raining(10.0, 1800.0),
        );
        p.parent = Some("base.ron".into());
        p.fields = rainforge_presets::fields::defaults_for(&p.graph);
        if intensity != 0.75 {
            p.parameters
                .insert("puddle_intensity".into(), Value::F32(intensity));
        }
        let text = p.to_ron();
        assert!(!text.contains("nodes:"), "an instance saves no graph");
        std::fs::write(dir.path().join(format!("{name}.ron")), text).unwrap();
    }
    let a = dir.path().join("a.ron");
    let mut h = harness(editor(Doc::open(&a).unwrap(), state.path(), false));
    settle(&mut h);
    h.get_by_label("an instance of base.ron: values only");
    h.get_by_label("overrides 0.75");
    assert!(h.state().doc().overrides("puddle_intensity"));
    assert!(!h.state().doc().overrides("wave_speed"));

    // reset takes the parent's value back, as one undo step
    h.get_by_label("reset").click();
    h.run_steps(2);
    let value = |h: &Harness<'_, Editor>, n: &str| h.state().graph().parameter(n).unwrap().default;
    assert_eq!(value(&h, "puddle_intensity"), Value::F32(0.75));
    assert!(!h.state().doc().overrides("puddle_intensity"));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert_eq!(value(&h, "puddle_intensity"), Value::F32(1.2));

    // another override, saved: values only, still no graph
    set_parameter(&mut h, "wave_speed", Value::F32(2.5));
    h.run_steps(2);
    h.state_mut().save_as(&a).unwrap();
    let saved = std::fs::read_to_string(&a).unwrap();
    assert!(!saved.contains("nodes:"), "{saved}");
    assert!(
        saved.contains("\"wave_speed\": F32(2.5)")
            && saved.contains("\"puddle_intensity\": F32(1.2)"),
        "{saved}"
    );

    // an edit of the parent reaches every instance
    std::fs::write(
        &base,
        base_text.replace(
            r#""height_weight": F32(0.6)"#,
            r#""height_weight": F32(0.9)"#,
        ),
    )
    .unwrap();
    for name in ["a", "b", "c"] {
        let doc = Doc::open(&dir.path().join(format!("{name}.ron"))).unwrap();
        let wgsl = rainforge_codegen::compile(doc.graph()).unwrap().wgsl;
        assert!(wgsl.contains("0.9f"), "{name} follows its parent");
    }
    let r = crate::cli::run(&["validate", &dir.path().join("b.ron").display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.err);
}

/// Node previews show the weather the live preview and a render at the same
/// time show: after the rain stopped they see none falling (the set rate is
/// the event's), and the wind blows in them too.
#[test]
fn node_previews_take_the_weather_of_the_live_preview() {
    let state = tempfile::tempdir().unwrap();
    let mut doc = Doc::open(&crate::root().join("examples/porous_wet.ron")).unwrap();
    let w = &mut doc.preset.weather;
    w.rain_rate = 10.0;
    w.stopped_after = Some(600.0);
    w.time = 900.0;
    w.wind.speed = 6.0;
    let mut h = harness(editor(doc, state.path(), false));
    settle(&mut h);
    let tone = NodeId(5);
    h.state_mut().set_node_preview(tone, true);
    h.state_mut().frame_nodes(&[tone]);
    h.run_steps(3);
    let ctx = h.ctx.clone();
    assert!(
        h.state_mut()
            .wait_for_previews(&ctx, Duration::from_secs(60))
    );
    let shown = h.state().previews.weather.expect("a preview was asked for");
    let w = h.state().doc().preset.weather.clone();
    let (wk, d) = rainforge_runtime::preset::weather_at(&w, w.time);
    let live = rainforge_runtime::preset::frame_state(
        &wk,
        &d,
        rainforge_runtime::CameraPreset::Driver,
        true,
    );
    assert_eq!(shown, live.weather);
    assert_eq!(shown.rain_rate, 0.0, "the rain stopped 300 s ago");
    assert!(
        shown.wetness > 0.5 && (shown.wind[0].hypot(shown.wind[1]) - 6.0).abs() < 1e-4,
        "{shown:?}"
    );
}

/// A node preview the CPU cannot compute as the GPU does says what it shows
/// instead: the ripples' and the waves' still water.
#[test]
fn the_water_nodes_previews_say_they_show_still_water() {
    let (_state, mut h) = settled_example("examples/puddles.ron");
    let (ripples, waves) = (
        node_of(h.state(), "water.ripples"),
        node_of(h.state(), "water.waves"),
    );
    for id in [ripples, waves] {
        h.state_mut().set_node_preview(id, true);
    }
    h.state_mut().frame_nodes(&[ripples, waves]);
    h.run_steps(3);
    let ctx = h.ctx.clone();
    assert!(
        h.state_mut()
            .wait_for_previews(&ctx, Duration::from_secs(60))
    );
    h.run_steps(2);
    assert!(h.state().previews.drawn.contains(&ripples));
    h.get_by_label("still water: the rings run in the live preview");
    h.get_by_label("still water: the waves run in the live preview");
}

#[test]
fn a_node_preview_shows_its_output_and_follows_an_upstream_literal() {
    let (_state, mut h) = settled_example("examples/porous_wet.ron");
    let (noise, tone, dark) = (NodeId(2), NodeId(5), NodeId(3));
    // a node's menu turns its preview on; a shown one has a switch on its
    // title
    click_node_with(&mut h, tone, egui::PointerButton::Secondary);
    h.get_by_label("Show preview").click();
    h.run_steps(2);
    assert!(h.state().previewed(tone));
    h.get_by_label("👁");
    h.state_mut().set_node_preview(dark, true);
    // previews are computed for the nodes in view
    h.state_mut().frame_nodes(&[tone, dark, noise]);
    h.run_steps(3);
    let ctx = h.ctx.clone();
    assert!(
        h.state_mut()
            .wait_for_previews(&ctx, Duration::from_secs(60))
    );
    h.run_steps(2);
    assert!(
        h.state().previews.drawn.contains(&tone),
        "drawn in the node"
    );
    assert!(
        !h.state().previews.drawn.contains(&noise),
        "off for the others"
    );
    let before = h.state().node_preview(tone).unwrap();
    // the tone varies over the patch (noise between two tones) ...
    let distinct: std::collections::BTreeSet<&[u8]> = before.chunks(4).collect();
    assert!(distinct.len() > 20, "{} colours", distinct.len());
    // ... a parameter read is one colour: the parameter's, through sRGB
    let swatch = h.state().node_preview(dark).unwrap();
    let one: std::collections::BTreeSet<&[u8]> = swatch.chunks(4).collect();
    assert_eq!(one.len(), 1);
    let v = h
        .state()
        .graph()
        .parameter("asphalt_dark")
        .unwrap()
        .default
        .components()
        .to_vec();
    let srgb = |x: f32| {
        (if x <= 0.0031308 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        } * 255.0)
            .round() as u8
    };
    assert_eq!(&swatch[..3], &[srgb(v[0]), srgb(v[1]), srgb(v[2])]);

    // an upstream literal (the noise's scale) changes the image
    h.state_mut()
        .apply(Edit::SetLiteral {
            node: noise,
            port: "scale".into(),
            value: Some(Value::F32(1.5)),
        })
        .unwrap();
    h.run_steps(2);
    assert!(
        h.state_mut()
            .wait_for_previews(&ctx, Duration::from_secs(60))
    );
    let after = h.state().node_preview(tone).unwrap();
    assert_ne!(before, after, "the preview follows the edit");
    assert_eq!(
        h.state().node_preview(dark).unwrap(),
        swatch,
        "unrelated previews stay"
    );
    // off again: not drawn
    h.state_mut().set_node_preview(tone, false);
    h.run_steps(2);
    assert!(!h.state().previews.drawn.contains(&tone));
}

#[test]
fn an_effect_opens_framed_on_its_particles_with_the_street_one_click_away() {
    // splashes: the road just ahead, where the drops land
    let (_s, mut h) = settled_example("examples/effects/splash.ron");
    let view = h
        .state()
        .live
        .effect_view
        .expect("a close-up of the splashes");
    assert_eq!(h.state().live.camera.close_up, Some(view));
    assert!(view.target.y.abs() < 0.01 && view.target.z > view.position.z);
    assert!((view.target - view.position).length() < 5.0, "{view:?}");
    // the street views one click away, the close-up one back
    h.get_by_label("driver").click();
    h.run_steps(2);
    assert_eq!(h.state().live.camera.close_up, None);
    h.get_by_label("effect").click();
    h.run_steps(2);
    assert_eq!(h.state().live.camera.close_up, Some(view));
    // spray: a lane's wheels from its pavement, at wheel height
    let (_s, h) = settled_example("examples/effects/spray.ron");
    let view = h
        .state()
        .live
        .effect_view
        .expect("a close-up of the wheels");
    assert!(
        view.position.y < 1.0 && (view.target.x - 1.75).abs() < 0.5,
        "{view:?}"
    );
    // glows: a street lamp
    let (_s, h) = settled_example("examples/effects/glow.ron");
    let view = h.state().live.effect_view.expect("a close-up of a lamp");
    assert!(view.target.y > 5.0, "{view:?}");
    // the rain fills the view: the street
    let (_s, h) = settled_example("examples/effects/rain.ron");
    assert_eq!(h.state().live.effect_view, None);
    assert_eq!(h.state().live.camera.close_up, None);
}

/// Waits up to `secs` for the live preview's first frame, then lets the UI
/// take it; the context to wait for later frames with.
fn first_preview(h: &mut Harness<'_, Editor>, secs: u64) -> egui::Context {
    let ctx = h.ctx.clone();
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, 0, Duration::from_secs(secs)),
        "a preview frame arrives: {}",
        h.state().live.status
    );
    h.run_steps(2);
    ctx
}

/// Steps the editor until `done` holds, waiting on the file watcher (a
/// 300 ms debounce) between frames; false after 20 s.
fn step_until(h: &mut Harness<'_, Editor>, mut done: impl FnMut(&Editor) -> bool) -> bool {
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_secs(20) {
        h.step();
        if done(h.state()) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

#[test]
fn a_preset_changed_on_disk_reloads_as_one_undo_step_and_a_broken_one_keeps_the_look() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.ron");
    let original =
        std::fs::read_to_string(crate::root().join("presets/library/wet-asphalt.ron")).unwrap();
    assert!(original.contains("        rain_rate: 5.0,"));
    std::fs::write(&path, &original).unwrap();
    let e = editor(Doc::open(&path).unwrap(), dir.path(), true);
    let mut h = harness(e);
    settle(&mut h);
    let ctx = first_preview(&mut h, 60);
    let (frames, hash) = (h.state().live.frames, h.state().live.hash);
    let rate = |e: &Editor| e.doc().preset.weather.rain_rate;
    // another program changes the rain rate
    std::fs::write(
        &path,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 9.0,"),
    )
    .unwrap();
    assert!(
        step_until(&mut h, |e| rate(e) == 9.0),
        "the editor took the file's version"
    );
    // and the preview follows: a wetter road
    assert!(
        h.state_mut()
            .wait_for_preview(&ctx, frames, Duration::from_secs(60))
    );
    h.run_steps(2);
    assert_ne!(h.state().live.hash, hash, "the preview changed");
    assert!(!h.state().is_dirty(), "the document is the file");
    // one undo step takes it back, and redo again
    h.state_mut().undo();
    assert_eq!(rate(h.state()), 5.0);
    h.state_mut().redo();
    assert_eq!(rate(h.state()), 9.0);
    // a version that does not read keeps the look and names the line
    std::fs::write(
        &path,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 9.0,,,"),
    )
    .unwrap();
    assert!(
        step_until(&mut h, |e| e
            .panels
            .status
            .as_ref()
            .is_some_and(|(m, _)| m.contains("mine.ron:9:"))),
        "the broken file's error names its line: {:?}",
        h.state().panels.status
    );
    assert_eq!(rate(h.state()), 9.0, "the last good look stays");
    // over unsaved edits, the editor asks first
    h.state_mut().session.advance_clock(1.0);
    std::fs::write(
        &path,
        original.replace("        rain_rate: 5.0,", "        rain_rate: 12.0,"),
    )
    .unwrap();
    let asked = step_until(&mut h, |e| {
        matches!(
            e.panels.prompt,
            Some(rainforge::editor::panels::Prompt::FileChanged(_))
        )
    });
    assert!(asked, "a prompt over the unsaved edits");
    assert_eq!(rate(h.state()), 9.0, "nothing taken before the answer");
    // the modal laid out where it stays
    h.run_steps(3);
    h.get_by_label("Take the file's version").click();
    h.run_steps(3);
    assert!(h.state().panels.prompt.is_none(), "answered");
    assert_eq!(rate(h.state()), 12.0, "{:?}", h.state().panels.status);
}

#[test]
fn the_rain_clock_plays_where_it_rains_without_editing_the_document() {
    let dir = tempfile::tempdir().unwrap();
    let opened = |name: &str| {
        Editor::new(
            Doc::builtin(name).unwrap(),
            Options {
                preview: false,
                state_dir: dir.path().to_path_buf(),
                play: true,
            },
            Arc::new(|| {}),
        )
    };
    let dry = harness(opened("dry-asphalt"));
    assert!(!dry.state().live.playing, "no rain, no clock");
    let mut h = harness(opened("heavy-rain"));
    assert!(h.state().live.playing, "it rains: the clock plays");
    let time = h.state().doc().preset.weather.time;
    for _ in 0..5 {
        h.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(h.state().live.clock_s > 0.0, "the preview's clock ran");
    assert_eq!(
        h.state().doc().preset.weather.time,
        time,
        "the document's time stays"
    );
    assert!(!h.state().is_dirty(), "a playing clock is no edit");
    // the control sits on the preview
    h.get_by_label("⏸ rain clock").click();
    h.run_steps(2);
    assert!(!h.state().live.playing);
    h.get_by_label("▶ rain clock").click();
    h.run_steps(2);
    assert!(h.state().live.playing);
}

#[test]
fn the_preview_looks_through_the_presets_camera_path_and_its_scenes_cameras() {
    use rainforge::editor::live::View;
    use rainforge_runtime::scene::rig::{camera_names, parse_path};
    let dir = tempfile::tempdir().unwrap();
    for sub in ["presets", "scenes"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
    }
    let preset = dir.path().join("presets/drive.ron");
    let glb = dir.path().join("scenes/side_street.glb");
    std::fs::copy(
        crate::root().join("examples/presets/side_street_drive.ron"),
        &preset,
    )
    .unwrap();
    std::fs::copy(crate::root().join("examples/scenes/side_street.glb"), &glb).unwrap();
    let state = tempfile::tempdir().unwrap();
    let mut h = harness(editor(Doc::open(&preset).unwrap(), state.path(), false));
    h.run_steps(3);
    // the preset's scene is drawn: its cameras are the views
    assert_eq!(camera_names(h.state().live.scene()), ["driver", "ego"]);
    // it opens on its camera path, as render follows it
    assert_eq!(h.state().live.camera.view, View::Path);
    let text = h.state().doc().preset.camera_path.clone().unwrap();
    let rig = parse_path(&text).unwrap();
    let frame_at = |h: &mut Harness<'_, Editor>, t: f32| {
        h.state_mut().live.ride_s = t;
        let e = h.state();
        e.live.frame(&e.session)
    };
    for t in [0.0, 3.0, 8.0, 12.0] {
        let f = frame_at(&mut h, t);
        let want = rig.at(t);
        assert!((f.camera.position - want.camera.position).length() < 1e-4);
        assert!((f.camera.target - want.camera.target).length() < 1e-4);
        assert_eq!(f.camera_velocity, want.velocity, "at {t} s");
    }
    // halfway between the first two keys (0 s and 6 s), moving at 5 m/s
    let f = frame_at(&mut h, 3.0);
    assert!((f.camera.position - glam::Vec3::new(-1.5, 1.3, 15.0)).length() < 1e-3);
    assert!(
        (f.camera_velocity.z - 5.0).abs() < 1e-3,
        "{:?}",
        f.camera_velocity
    );
    // the camera's clock runs with the frames' time (the rain clock a
    // minute a second) while the rain clock plays
    h.state_mut().live.ride_s = 0.0;
    h.state_mut().live.clock_s = 0.0;
    h.state_mut().live.playing = true;
    h.run_steps(5);
    let (ride, rain) = (h.state().live.ride_s, h.state().live.clock_s);
    assert!(
        ride > 0.0 && (rain / ride - 60.0).abs() < 0.01,
        "{ride} s, {rain} s"
    );
    h.state_mut().live.playing = false;
    // the scene's own camera
    h.get_by_label("driver").click();
    h.run_steps(2);
    let f = frame_at(&mut h, 5.0);
    let driver = h.state().live.scene().camera("driver").unwrap();
    assert_eq!(f.camera.position, driver.position);
    assert_eq!(f.camera_velocity, glam::Vec3::ZERO);
    // riding ego: the seat moving at the traffic's speed
    h.get_by_label("ego").click();
    h.run_steps(2);
    let f = frame_at(&mut h, 2.0);
    let speed = h.state().doc().preset.traffic.speed_kmh / 3.6;
    assert!((f.camera.position.z - (driver.position.z + 2.0 * speed)).abs() < 1e-3);
    // the scene changed on disk: read again, its cameras are the views
    let r = crate::cli::run(&["scene", "export", "--out", &glb.display().to_string()]);
    assert_eq!(r.code, 0, "{}", r.err);
    assert!(
        step_until(&mut h, |e| camera_names(e.live.scene())
            .contains(&"roadside".to_string())),
        "the new scene's cameras: {:?}",
        camera_names(h.state().live.scene())
    );
    // a scene that does not read keeps the last one and names the file
    std::fs::write(&glb, b"not a glTF").unwrap();
    assert!(
        step_until(&mut h, |e| e.panels.status.as_ref().is_some_and(
            |(m, _)| m.contains("side_street.glb") && m.contains("stays")
        )),
        "{:?}",
        h.state().panels.status
    );
    assert!(camera_names(h.state().live.scene()).contains(&"roadside".to_string()));
}
