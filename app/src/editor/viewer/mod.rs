//! The node editor's view of the graph: egui-snarl's viewer over the graph
//! document, which it reads only. Snarl holds only node ids and positions
//! for drawing; what the user changes comes back as edits (one undo step
//! each) and requests, which the editor hands to the session after the
//! frame; the snarl is then brought back in line with the graph (see
//! `GraphView::sync`).

mod node;

use egui::emath::TSTransform;
use egui::{Color32, Pos2, Rect, Ui};
use egui_snarl::ui::{AnyPins, PinInfo, SnarlViewer};
use egui_snarl::{InPin, NodeId as SnarlId, OutPin, Snarl};
use rainforge_graph::library::PortType;
use rainforge_graph::ops::{self, check_link, def_of};
use rainforge_graph::{Analysis, Edit, Graph, Library, NodeId, PortRef, ValueType};
use std::collections::BTreeMap;

/// Pin and wire colours by value type.
pub fn type_color(t: Option<ValueType>) -> Color32 {
    match t {
        Some(ValueType::F32) => Color32::from_rgb(160, 160, 170),
        Some(ValueType::Vec2) => Color32::from_rgb(90, 190, 120),
        Some(ValueType::Vec3) => Color32::from_rgb(230, 190, 60),
        Some(ValueType::Vec4) => Color32::from_rgb(170, 110, 230),
        None => Color32::from_rgb(90, 90, 90),
    }
}

/// What the view asks the editor to do after the frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    /// Open the search palette at a graph position, optionally to link the
    /// new node to a dragged wire.
    Insert {
        kind: String,
        at: Pos2,
        link_from: Option<PortRef>,
        link_to: Option<PortRef>,
    },
    Delete(NodeId),
    Duplicate(NodeId),
    /// Turn an unconnected input's literal into an exposed parameter.
    Expose(NodeId, String),
    /// Edit the function a call node calls.
    Enter(NodeId),
    /// Make a function of the selection (or of this node).
    MakeFunction(NodeId),
    /// Frame the selection (or this node) in a comment box.
    Comment(NodeId),
    /// Put a reroute dot on the wire into this input.
    Reroute(PortRef),
    /// Turn a node's preview on or off.
    TogglePreview(NodeId),
    /// Pick the image file of a texture binding.
    SetTexture(String),
}

pub use super::previews::PreviewsView;

pub struct Viewer<'a> {
    pub graph: &'a Graph,
    pub lib: &'a Library,
    pub analysis: &'a Analysis,
    pub errors: &'a BTreeMap<NodeId, Vec<String>>,
    /// The edits made this frame, one undo step each, in order.
    pub edits: Vec<Vec<Edit>>,
    /// Why the last link was refused.
    pub refusal: Option<String>,
    pub requests: Vec<Request>,
    /// The transform from graph to screen, read each frame; when
    /// `set_transform` is given it replaces the current one.
    pub transform: TSTransform,
    pub set_transform: Option<TSTransform>,
    /// Node rectangles in graph space, as drawn.
    pub rects: BTreeMap<NodeId, Rect>,
    /// Last frame's node rectangles: where comment boxes are drawn.
    pub last_rects: BTreeMap<NodeId, Rect>,
    /// Node previews to draw in node bodies.
    pub previews: Option<PreviewsView<'a>>,
    /// Nodes whose preview was drawn.
    pub previews_drawn: Vec<NodeId>,
    /// The palette's query in context menus.
    pub query: &'a mut String,
    /// The graph-space rectangle the view shows, read before the nodes are
    /// drawn.
    pub viewport: Option<Rect>,
    /// The size each part of a node took when it was last drawn (see
    /// `part`).
    pub parts: PartSizes,
    /// Nodes drawn as room only this frame (outside the view).
    pub culled: usize,
    /// Nodes drawn in overview this frame (see [`Viewer::overview`]).
    pub overviewed: usize,
    /// The smallest text drawn this frame, in screen points.
    pub smallest_text: Option<f32>,
    /// Where each node is in the graph's list, and its definition, as the
    /// frame began (looked up for every pin of every node).
    index: std::collections::HashMap<NodeId, (usize, Option<&'a rainforge_graph::NodeDef>)>,
}

/// A part of a drawn node: its header, an input or output row, its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    Header,
    In(usize),
    Out(usize),
    Body,
}

/// The sizes of the parts of nodes as last drawn.
pub type PartSizes = std::collections::HashMap<(NodeId, Part), egui::Vec2>;

/// How far outside the view a node still has its contents drawn (graph
/// units).
const CULL_MARGIN: f32 = 24.0;

/// The smallest text the graph view draws, in screen points: below the
/// zoom at which the nodes' text would be smaller, nodes are drawn in
/// overview (their titles at this size, their pins as dots).
pub const READABLE_TEXT: f32 = 12.0;

/// The side of a node's preview, in graph units.
const PREVIEW_SIZE: f32 = 96.0;

/// The size of the nodes' text (egui's body and button styles) at zoom 1.
pub const NODE_TEXT: f32 = 12.5;

impl<'a> Viewer<'a> {
    /// A viewer over the document for one frame (or one hook call).
    pub fn new(
        session: &'a super::session::Session,
        transform: TSTransform,
        query: &'a mut String,
    ) -> Viewer<'a> {
        let graph = session.graph();
        let lib = session.lib();
        let index = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id, (i, lib.def_of(graph, n))))
            .collect();
        Viewer {
            index,
            graph,
            lib,
            analysis: session.analysis(),
            errors: session.node_errors(),
            edits: Vec::new(),
            refusal: None,
            requests: Vec::new(),
            transform,
            set_transform: None,
            rects: BTreeMap::new(),
            last_rects: BTreeMap::new(),
            previews: None,
            previews_drawn: Vec::new(),
            query,
            viewport: None,
            parts: PartSizes::new(),
            culled: 0,
            overviewed: 0,
            smallest_text: None,
        }
    }

    /// A node of the graph.
    fn node(&self, id: NodeId) -> Option<&rainforge_graph::Node> {
        self.index
            .get(&id)
            .and_then(|(i, _)| self.graph.nodes.get(*i))
            .filter(|n| n.id == id)
            .or_else(|| self.graph.node(id))
    }

    /// A node's definition.
    fn def(&self, id: NodeId) -> Option<&'a rainforge_graph::NodeDef> {
        match self.index.get(&id) {
            Some((_, d)) => *d,
            None => def_of(self.graph, self.lib, id),
        }
    }

    /// True for a node whose last drawn rectangle lies well outside the
    /// view: its contents are not drawn.
    fn outside(&self, id: NodeId) -> bool {
        match (self.viewport, self.last_rects.get(&id)) {
            (Some(view), Some(r)) => !r.expand(CULL_MARGIN).intersects(view),
            _ => false,
        }
    }

    /// Draws one part of a node; for a node outside the view (whose part was
    /// drawn before) it only takes the room the part took then, so that the
    /// node keeps its size and its pins stay where they were: the wires that
    /// lead into the view end where they should. Laying out the labels and
    /// fields of every node of a large graph each frame is most of the
    /// view's cost.
    fn part<R>(
        &mut self,
        id: NodeId,
        part: Part,
        ui: &mut Ui,
        draw: impl FnOnce(&mut Self, &mut Ui) -> R,
    ) -> Option<R> {
        if self.outside(id)
            && let Some(size) = self.parts.get(&(id, part))
        {
            ui.allocate_space(*size);
            if part == Part::Header {
                self.culled += 1;
            }
            return None;
        }
        if self.overview() {
            // the room the part takes at full detail (measured unseen when
            // it was not drawn yet), so that the node keeps its size and
            // shape at every zoom
            let size = match self.parts.get(&(id, part)) {
                Some(size) => {
                    let (_, _) = ui.allocate_exact_size(*size, egui::Sense::hover());
                    *size
                }
                None => {
                    let r = ui.scope(|ui| {
                        ui.set_invisible();
                        draw(self, ui)
                    });
                    r.response.rect.size()
                }
            };
            self.parts.insert((id, part), size);
            match part {
                Part::Header => {
                    self.overviewed += 1;
                    self.overview_title(id, ui);
                }
                // a node's preview is a picture: it shows at any zoom
                Part::Body => self.overview_preview(id, ui),
                _ => {}
            }
            return None;
        }
        let r = ui.scope(|ui| draw(self, ui));
        self.parts.insert((id, part), r.response.rect.size());
        self.saw_text(NODE_TEXT);
        Some(r.inner)
    }

    /// Whether the view is zoomed out so far that the nodes' text would be
    /// smaller than [`READABLE_TEXT`]: the nodes are then drawn in
    /// overview, their titles at a readable size over them and their pins
    /// as dots (as node editors do at a distance).
    pub fn overview(&self) -> bool {
        NODE_TEXT * self.transform.scaling < READABLE_TEXT - 1e-3
    }

    /// Notes text of `size` graph units drawn.
    fn saw_text(&mut self, size: f32) {
        let px = size * self.transform.scaling;
        self.smallest_text = Some(self.smallest_text.map_or(px, |s| s.min(px)));
    }

    /// A node's preview in overview, where the body draws it in full.
    fn overview_preview(&mut self, id: NodeId, ui: &mut Ui) {
        let Some(p) = self.previews.as_ref().filter(|p| p.shows(id)) else {
            return;
        };
        let Some((tex, uv)) = p.atlas.and_then(|(a, tex)| a.uv_of(id).map(|uv| (tex, uv))) else {
            return;
        };
        let tint = if p.stale {
            Color32::from_gray(130)
        } else {
            Color32::WHITE
        };
        let at = ui.min_rect().left_top();
        let rect = Rect::from_min_size(at, egui::Vec2::splat(PREVIEW_SIZE));
        ui.painter().image(tex, rect, uv, tint);
        self.previews_drawn.push(id);
    }

    /// A node's title in overview: at [`READABLE_TEXT`] on screen, wrapped
    /// to the node's width over its rows (which show no labels).
    fn overview_title(&mut self, id: NodeId, ui: &mut Ui) {
        let scale = self.transform.scaling.max(1e-3);
        let size = READABLE_TEXT / scale;
        let Some(node) = self.last_rects.get(&id).copied() else {
            return;
        };
        let at = ui.min_rect().left_top();
        let width = (node.right() - at.x - 4.0 / scale).max(size * 2.0);
        let color = if self.errors.contains_key(&id) {
            Color32::from_rgb(255, 90, 80)
        } else {
            ui.visuals().strong_text_color()
        };
        // the node's name without its number (the full title is there
        // when zoomed in), on as many lines as the node has room for
        let name = self
            .def(id)
            .map(|d| d.name.to_string())
            .unwrap_or_else(|| self.title_of(id));
        let name = match self.graph.node(id) {
            Some(n) if n.kind == rainforge_graph::library::REROUTE => return,
            Some(n) if n.kind == rainforge_graph::library::FUNCTION_CALL => {
                format!("ƒ {}", self.title_of(id))
            }
            _ => name,
        };
        let title = match self.errors.contains_key(&id) {
            true => format!("⚠ {name}"),
            false => name,
        };
        let font = egui::FontId::proportional(size);
        let line = ui.fonts_mut(|f| f.row_height(&font));
        let rows = ((node.bottom() - at.y) / line).floor().max(1.0) as usize;
        let mut job =
            egui::text::LayoutJob::single_section(title, egui::TextFormat::simple(font, color));
        job.wrap = egui::text::TextWrapping {
            max_width: width,
            max_rows: rows,
            break_anywhere: false,
            overflow_character: Some('…'),
        };
        let galley = ui.painter().layout_job(job);
        ui.painter()
            .with_clip_rect(node.intersect(ui.clip_rect()))
            .galley(at, galley, color);
        self.saw_text(size);
    }

    /// Asks for an edit (one undo step).
    fn apply(&mut self, edit: Edit) {
        self.edits.push(vec![edit]);
    }

    fn in_port(&self, snarl: &Snarl<NodeId>, pin: &egui_snarl::InPinId) -> Option<PortRef> {
        let id = *snarl.get_node(pin.node)?;
        let def = self.def(id)?;
        Some(PortRef::new(id, def.inputs.get(pin.input)?.name))
    }

    fn out_port(&self, snarl: &Snarl<NodeId>, pin: &egui_snarl::OutPinId) -> Option<PortRef> {
        let id = *snarl.get_node(pin.node)?;
        let def = self.def(id)?;
        Some(PortRef::new(id, def.outputs.get(pin.output)?.name))
    }
}

#[allow(refining_impl_trait)]
impl SnarlViewer<NodeId> for Viewer<'_> {
    fn title(&mut self, node: &NodeId) -> String {
        self.title_of(*node)
    }

    fn show_header(
        &mut self,
        node: SnarlId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<NodeId>,
    ) {
        let id = snarl[node];
        self.part(id, Part::Header, ui, |v, ui| v.header_ui(id, ui));
    }

    fn inputs(&mut self, node: &NodeId) -> usize {
        self.def(*node).map_or(0, |d| d.inputs.len())
    }

    fn outputs(&mut self, node: &NodeId) -> usize {
        self.def(*node).map_or(0, |d| d.outputs.len())
    }

    fn show_input(&mut self, pin: &InPin, ui: &mut Ui, snarl: &mut Snarl<NodeId>) -> PinInfo {
        let id = snarl[pin.id.node];
        let Some(def) = self.def(id) else {
            return PinInfo::circle();
        };
        let Some(input) = def.inputs.get(pin.id.input) else {
            return PinInfo::circle();
        };
        let ty = match input.ty {
            PortType::Fixed(t) => Some(t),
            PortType::Generic => self.analysis.generic.get(&id).copied(),
        };
        self.part(id, Part::In(pin.id.input), ui, |v, ui| {
            ui.add(egui::Label::new(input.name).selectable(false))
                .on_hover_text(input.doc);
            let linked = v.graph.link_into(&PortRef::new(id, input.name)).is_some();
            if !linked {
                v.literal_ui(ui, id, input);
            }
        });
        let c = type_color(ty);
        let info = PinInfo::circle().with_fill(c).with_wire_color(c);
        if matches!(input.ty, PortType::Generic) {
            info.with_stroke(egui::Stroke::new(1.5, Color32::WHITE))
        } else {
            info
        }
    }

    fn show_output(&mut self, pin: &OutPin, ui: &mut Ui, snarl: &mut Snarl<NodeId>) -> PinInfo {
        let id = snarl[pin.id.node];
        let Some(def) = self.def(id) else {
            return PinInfo::circle();
        };
        let Some(out) = def.outputs.get(pin.id.output) else {
            return PinInfo::circle();
        };
        let ty = self.analysis.output_type(id, out.name);
        self.part(id, Part::Out(pin.id.output), ui, |_, ui| {
            let tname = ty.map(|t| t.to_string()).unwrap_or_else(|| "?".into());
            ui.add(egui::Label::new(format!("{} : {tname}", out.name)).selectable(false))
                .on_hover_text(out.doc);
        });
        let c = type_color(ty);
        PinInfo::circle().with_fill(c).with_wire_color(c)
    }

    fn has_body(&mut self, node: &NodeId) -> bool {
        self.previews.as_ref().is_some_and(|p| p.shows(*node))
            || self.def(*node).is_some_and(|d| !d.settings.is_empty())
    }

    fn show_body(
        &mut self,
        node: SnarlId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<NodeId>,
    ) {
        let id = snarl[node];
        self.part(id, Part::Body, ui, |v, ui| v.body_ui(id, ui));
    }

    fn has_on_hover_popup(&mut self, _node: &NodeId) -> bool {
        false
    }

    fn connect(&mut self, from: &OutPin, to: &InPin, snarl: &mut Snarl<NodeId>) {
        let (Some(f), Some(t)) = (self.out_port(snarl, &from.id), self.in_port(snarl, &to.id))
        else {
            return;
        };
        match check_link(self.graph, self.lib, self.analysis, &f, &t) {
            Ok(link) => self.apply(Edit::Connect(link)),
            Err(why) => self.refusal = Some(why),
        }
    }

    fn disconnect(&mut self, _from: &OutPin, to: &InPin, snarl: &mut Snarl<NodeId>) {
        if let Some(t) = self.in_port(snarl, &to.id) {
            self.apply(Edit::Disconnect(t));
        }
    }

    fn drop_inputs(&mut self, pin: &InPin, snarl: &mut Snarl<NodeId>) {
        if let Some(t) = self.in_port(snarl, &pin.id)
            && self.graph.link_into(&t).is_some()
        {
            self.apply(Edit::Disconnect(t));
        }
    }

    fn drop_outputs(&mut self, pin: &OutPin, snarl: &mut Snarl<NodeId>) {
        let Some(f) = self.out_port(snarl, &pin.id) else {
            return;
        };
        let targets: Vec<PortRef> = self
            .graph
            .links
            .iter()
            .filter(|l| l.from == f)
            .map(|l| l.to.clone())
            .collect();
        self.edits
            .push(targets.into_iter().map(Edit::Disconnect).collect());
    }

    fn has_graph_menu(&mut self, _pos: Pos2, _snarl: &mut Snarl<NodeId>) -> bool {
        true
    }

    fn show_graph_menu(&mut self, pos: Pos2, ui: &mut Ui, _snarl: &mut Snarl<NodeId>) {
        ui.label("Add node");
        let all = self.lib.defs().iter().map(|d| (d.kind, "")).collect();
        self.palette(ui, pos, all, (None, None));
    }

    fn has_dropped_wire_menu(&mut self, _src: AnyPins, _snarl: &mut Snarl<NodeId>) -> bool {
        true
    }

    fn show_dropped_wire_menu(
        &mut self,
        pos: Pos2,
        ui: &mut Ui,
        src: AnyPins,
        snarl: &mut Snarl<NodeId>,
    ) {
        ui.label("Add a linked node");
        match src {
            AnyPins::Out(pins) => {
                let Some(f) = pins.first().and_then(|p| self.out_port(snarl, p)) else {
                    return;
                };
                let ty = self.analysis.output_type(f.node, &f.port);
                let list = ops::kinds_accepting(self.lib, ty)
                    .into_iter()
                    .map(|(d, p)| (d.kind, p))
                    .collect();
                self.palette(ui, pos, list, (Some(f), None));
            }
            AnyPins::In(pins) => {
                let Some(t) = pins.first().and_then(|p| self.in_port(snarl, p)) else {
                    return;
                };
                let want = self
                    .def(t.node)
                    .and_then(|d| d.input(&t.port))
                    .and_then(|i| match i.ty {
                        PortType::Fixed(v) => Some(v),
                        PortType::Generic => None,
                    });
                let list = ops::kinds_feeding(self.lib, want)
                    .into_iter()
                    .map(|(d, p)| (d.kind, p))
                    .collect();
                self.palette(ui, pos, list, (None, Some(t)));
            }
        }
    }

    fn has_node_menu(&mut self, _node: &NodeId) -> bool {
        true
    }

    fn show_node_menu(
        &mut self,
        node: SnarlId,
        _inputs: &[InPin],
        _outputs: &[OutPin],
        ui: &mut Ui,
        snarl: &mut Snarl<NodeId>,
    ) {
        let id = snarl[node];
        if ui.button("Duplicate   Ctrl+D").clicked() {
            self.requests.push(Request::Duplicate(id));
            ui.close();
        }
        if ui.button("Delete   Del").clicked() {
            self.requests.push(Request::Delete(id));
            ui.close();
        }
        let shown = self.previews.as_ref().is_some_and(|p| p.shows(id));
        if ui
            .button(if shown {
                "Hide preview"
            } else {
                "Show preview"
            })
            .clicked()
        {
            self.requests.push(Request::TogglePreview(id));
            ui.close();
        }
        if ui.button("Comment   C").clicked() {
            self.requests.push(Request::Comment(id));
            ui.close();
        }
        if ui.button("Make function…   Ctrl+G").clicked() {
            self.requests.push(Request::MakeFunction(id));
            ui.close();
        }
        if self
            .graph
            .node(id)
            .is_some_and(|n| n.kind == rainforge_graph::library::FUNCTION_CALL)
            && ui.button("Edit function   double-click").clicked()
        {
            self.requests.push(Request::Enter(id));
            ui.close();
        }
        if let Some(n) = self.node(id).filter(|n| n.kind == "texture.sample")
            && let Some(rainforge_graph::Setting::Text(binding)) = n.settings.get("texture")
            && ui.button("Set texture file…   or drop a PNG").clicked()
        {
            self.requests.push(Request::SetTexture(binding.clone()));
            ui.close();
        }
        let (linked, unlinked): (Vec<&'static str>, Vec<&'static str>) = self
            .def(id)
            .map(|d| d.inputs.iter().map(|i| i.name).collect::<Vec<_>>())
            .unwrap_or_default()
            .into_iter()
            .partition(|name| self.graph.link_into(&PortRef::new(id, *name)).is_some());
        if !linked.is_empty() {
            ui.menu_button("Reroute the wire into", |ui| {
                for name in linked {
                    if ui.button(name).clicked() {
                        self.requests.push(Request::Reroute(PortRef::new(id, name)));
                        ui.close();
                    }
                }
            });
        }
        if !unlinked.is_empty() {
            ui.separator();
            ui.menu_button("Expose as parameter", |ui| {
                for name in unlinked {
                    if ui.button(name).clicked() {
                        self.requests.push(Request::Expose(id, name.to_string()));
                        ui.close();
                    }
                }
            });
        }
    }

    fn final_node_rect(
        &mut self,
        node: SnarlId,
        rect: Rect,
        _ui: &mut Ui,
        snarl: &mut Snarl<NodeId>,
    ) {
        self.rects.insert(snarl[node], rect);
    }

    fn draw_background(
        &mut self,
        background: Option<&egui_snarl::ui::BackgroundPattern>,
        viewport: &Rect,
        snarl_style: &egui_snarl::ui::SnarlStyle,
        style: &egui::Style,
        painter: &egui::Painter,
        _snarl: &Snarl<NodeId>,
    ) {
        self.viewport = Some(*viewport);
        if let Some(b) = background {
            b.draw(viewport, snarl_style, style, painter);
        }
        // comment boxes behind the nodes they frame
        for c in &self.graph.comments {
            let Some(r) = comment_rect(c, &self.last_rects) else {
                continue;
            };
            painter.rect(
                r,
                6.0,
                Color32::from_rgba_unmultiplied(90, 120, 160, 38),
                egui::Stroke::new(1.5, Color32::from_rgb(110, 140, 180)),
                egui::StrokeKind::Inside,
            );
        }
    }

    fn current_transform(&mut self, to_global: &mut TSTransform, _snarl: &mut Snarl<NodeId>) {
        if let Some(t) = self.set_transform.take() {
            *to_global = t;
        }
        self.transform = *to_global;
    }
}

/// Height of a comment box's title bar, in graph units.
pub const COMMENT_TITLE: f32 = 30.0;

/// A comment box in graph space: around its nodes as drawn, with room for
/// its title above them. `None` while none of its nodes is drawn.
pub fn comment_rect(
    c: &rainforge_graph::document::Comment,
    rects: &BTreeMap<NodeId, Rect>,
) -> Option<Rect> {
    let mut bb = Rect::NOTHING;
    for id in &c.nodes {
        if let Some(r) = rects.get(id) {
            bb = bb.union(*r);
        }
    }
    bb.is_positive().then(|| {
        let r = bb.expand(18.0);
        Rect::from_min_max(egui::pos2(r.min.x, r.min.y - COMMENT_TITLE), r.max)
    })
}
