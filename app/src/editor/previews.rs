//! Node previews: every node's output over a flat patch of road, computed
//! off the UI thread in one pass for all of them. The graph is evaluated
//! once per texel of the patch (the reference evaluator gives every port's
//! value at once), and each previewed node's value fills its tile of one
//! atlas image: one evaluation and one texture however many nodes show a
//! preview.

use rainforge_graph::eval::{Derivatives, Surface, Texels, evaluate_quad};
use rainforge_graph::library::{FUNCTION_OUTPUT, MATERIAL_OUTPUT};
use rainforge_graph::{Graph, NodeId, PortRef, Value};
use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};

/// The textures previews sample, by binding name.
pub type TextureSet = std::sync::Arc<BTreeMap<String, Texels>>;

/// Texels along each side of a node's preview.
pub const TILE: u32 = 32;
/// Metres of road the patch spans.
pub const PATCH_M: f32 = 4.0;

/// What the previews are computed for.
pub struct PreviewJob {
    /// The request's number (each request has its own).
    pub seq: u64,
    pub revision: u64,
    pub graph: Graph,
    pub nodes: Vec<NodeId>,
    /// The weather at the preview's time, and the time in seconds.
    pub weather: rainforge_graph::WeatherBlock,
    pub time: f32,
    /// The textures the graph samples (files and baked fields), as far as
    /// they are read yet.
    pub textures: TextureSet,
}

/// Texels of an image for the previews, at most 256 a side (the patch is
/// a few metres: finer detail would not show in a tile).
pub fn texels_of(img: &image::DynamicImage) -> Texels {
    let img = if img.width() > 256 || img.height() > 256 {
        img.resize(256, 256, image::imageops::FilterType::Triangle)
    } else {
        img.clone()
    };
    let f = img.to_rgba32f();
    Texels {
        width: f.width(),
        height: f.height(),
        data: f.pixels().map(|p| p.0).collect(),
    }
}

/// The atlas of the previewed nodes' outputs.
pub struct PreviewAtlas {
    pub seq: u64,
    pub revision: u64,
    pub image: image::RgbaImage,
    /// The tile of each previewed node (index in row-major tile order).
    pub tiles: BTreeMap<NodeId, usize>,
    pub columns: u32,
    pub elapsed: Duration,
}

impl PreviewAtlas {
    /// The pixels of a node's tile, row by row (for tests and tools).
    pub fn tile_pixels(&self, id: NodeId) -> Option<Vec<u8>> {
        let &k = self.tiles.get(&id)?;
        let (x0, y0) = (
            (k as u32 % self.columns) * TILE,
            (k as u32 / self.columns) * TILE,
        );
        let mut out = Vec::with_capacity((TILE * TILE * 4) as usize);
        for y in 0..TILE {
            for x in 0..TILE {
                out.extend_from_slice(&self.image.get_pixel(x0 + x, y0 + y).0);
            }
        }
        Some(out)
    }

    /// A node's tile in the atlas's texture coordinates.
    pub fn uv_of(&self, id: NodeId) -> Option<egui::Rect> {
        let &k = self.tiles.get(&id)?;
        let (w, h) = (self.image.width() as f32, self.image.height() as f32);
        let (x0, y0) = (
            ((k as u32 % self.columns) * TILE) as f32,
            ((k as u32 / self.columns) * TILE) as f32,
        );
        Some(egui::Rect::from_min_max(
            egui::pos2(x0 / w, y0 / h),
            egui::pos2((x0 + TILE as f32) / w, (y0 + TILE as f32) / h),
        ))
    }
}

/// A value as a display colour: a scalar grey, a vector's components as
/// red, green and blue; linear values shown through the sRGB curve.
fn colour(v: Value) -> [u8; 4] {
    let c = v.components();
    let rgb = match c.len() {
        1 => [c[0]; 3],
        2 => [c[0], c[1], 0.0],
        _ => [c[0], c[1], c[2]],
    };
    let srgb = |x: f32| {
        let x = if x.is_finite() {
            x.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let s = if x <= 0.003_130_8 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    [srgb(rgb[0]), srgb(rgb[1]), srgb(rgb[2]), 255]
}

/// The value a node's preview shows from an evaluation: its first output,
/// or for an output node the value feeding its first input.
fn shown(
    graph: &Graph,
    lib: &rainforge_graph::Library,
    id: NodeId,
    values: &rainforge_graph::eval::QuadValues,
    pixel: usize,
) -> Option<Value> {
    let node = graph.node(id)?;
    let def = lib.def_of(graph, node)?;
    if node.kind == MATERIAL_OUTPUT || node.kind == FUNCTION_OUTPUT {
        let input = def.inputs.first()?;
        return match graph.link_into(&PortRef::new(id, input.name)) {
            Some(l) => {
                let from = graph.node(l.from.node)?;
                let port = lib.def_of(graph, from)?.output(&l.from.port)?.name;
                values.get(&(l.from.node, port)).map(|v| v[pixel])
            }
            None => Some(*node.inputs.get(input.name).unwrap_or(&input.default)),
        };
    }
    let out = def.outputs.first()?;
    values.get(&(id, out.name)).map(|v| v[pixel])
}

/// Computes the atlas: the graph evaluated once per texel of the patch.
pub fn compute(job: &PreviewJob) -> PreviewAtlas {
    let start = Instant::now();
    let lib = rainforge_graph::library();
    let graph = if rainforge_graph::function::has_calls(&job.graph) {
        rainforge_graph::function::inline(&job.graph, lib)
    } else {
        job.graph.clone()
    };
    let graph = rainforge_graph::ops::without_reroutes(&graph).unwrap_or(graph);
    let analysis = rainforge_graph::analyze(&graph, lib);
    let n = job.nodes.len().max(1) as u32;
    let columns = (n as f32).sqrt().ceil() as u32;
    let rows = n.div_ceil(columns);
    let mut image =
        image::RgbaImage::from_pixel(columns * TILE, rows * TILE, image::Rgba([40, 40, 40, 255]));
    let tiles: BTreeMap<NodeId, usize> = job
        .nodes
        .iter()
        .enumerate()
        .map(|(k, id)| (*id, k))
        .collect();
    let params = |name: &str| graph.parameter(name).map(|p| p.default);
    let texel = |x: u32, y: u32| {
        let u = (x as f32 + 0.5) / TILE as f32 * PATCH_M;
        let v = (y as f32 + 0.5) / TILE as f32 * PATCH_M;
        Surface {
            world_position: [u - PATCH_M / 2.0, 0.0, v + 8.0],
            uv: [u, v],
            normal: [0.0, 1.0, 0.0],
            view_dir: [0.0, 0.6, -0.8],
            time: job.time,
            weather: job.weather,
            ..Default::default()
        }
    };
    // quads of 2 x 2 texels, so that derivative nodes see their neighbours
    for qy in (0..TILE).step_by(2) {
        for qx in (0..TILE).step_by(2) {
            let quad = [
                texel(qx, qy),
                texel(qx + 1, qy),
                texel(qx, qy + 1),
                texel(qx + 1, qy + 1),
            ];
            let Ok((_, values)) = evaluate_quad(
                &graph,
                lib,
                &analysis,
                &quad,
                &params,
                job.textures.as_ref(),
                Derivatives::Fine,
            ) else {
                continue;
            };
            for (id, &k) in &tiles {
                let (x0, y0) = ((k as u32 % columns) * TILE, (k as u32 / columns) * TILE);
                for (p, (dx, dy)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                    if let Some(v) = shown(&graph, lib, *id, &values, p) {
                        image.put_pixel(x0 + qx + dx, y0 + qy + dy, image::Rgba(colour(v)));
                    }
                }
            }
        }
    }
    PreviewAtlas {
        seq: job.seq,
        revision: job.revision,
        image,
        tiles,
        columns,
        elapsed: start.elapsed(),
    }
}

/// Computes previews on a thread of its own, newest job first.
pub struct Previewer {
    jobs: Sender<PreviewJob>,
    results: Receiver<PreviewAtlas>,
    /// The newest request sent, while it is outstanding.
    pub requested: Option<u64>,
    sent: u64,
}

impl Previewer {
    pub fn spawn(wake: super::worker::Wake) -> Previewer {
        let (jobs, results) =
            super::worker::spawn_latest("rainforge-previews", |job| compute(&job), wake);
        Previewer {
            jobs,
            results,
            requested: None,
            sent: 0,
        }
    }

    pub fn request(&mut self, mut job: PreviewJob) {
        self.sent += 1;
        job.seq = self.sent;
        self.requested = Some(job.seq);
        let _ = self.jobs.send(job);
    }

    /// The newest finished atlas, if one arrived.
    pub fn poll(&mut self) -> Option<PreviewAtlas> {
        let mut last = None;
        while let Ok(a) = self.results.try_recv() {
            last = Some(a);
        }
        if last.as_ref().map(|a| Some(a.seq)) == Some(self.requested) {
            self.requested = None;
        }
        last
    }

    /// Waits for the atlas of the newest request.
    pub fn wait(&mut self, timeout: Duration) -> Option<PreviewAtlas> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            let a = self.results.recv_timeout(left).ok()?;
            if Some(a.seq) == self.requested {
                self.requested = None;
                return Some(a);
            }
        }
    }
}

/// The editor's node previews: which nodes show one, the newest atlas and
/// its texture, and the requests made of the [`Previewer`].
pub struct NodePreviews {
    /// On for every node, or for these.
    pub all: bool,
    pub on: std::collections::BTreeSet<NodeId>,
    previewer: Previewer,
    /// The newest atlas, and its texture.
    pub atlas: Option<PreviewAtlas>,
    tex: Option<egui::TextureHandle>,
    /// The nodes the last request covered, its revision, and when it was
    /// made if some textures it samples were not baked yet.
    asked: Option<(u64, Vec<NodeId>, Option<Instant>)>,
    /// Nodes whose preview the last frame drew.
    pub drawn: Vec<NodeId>,
    /// The weather the last request was computed under: the live
    /// preview's (`rainforge_runtime::preset::weather_block` of the
    /// preset's weather at its time).
    pub weather: Option<rainforge_graph::WeatherBlock>,
    /// The textures the previews sample, for the preset's files and fields
    /// (by what they were read for), and whether all of them were there.
    textures: Option<(String, bool, TextureSet)>,
}

impl NodePreviews {
    pub fn new(wake: super::session::Wake) -> NodePreviews {
        NodePreviews {
            all: false,
            on: Default::default(),
            previewer: Previewer::spawn(Box::new(move || wake())),
            atlas: None,
            tex: None,
            asked: None,
            drawn: Vec::new(),
            weather: None,
            textures: None,
        }
    }

    /// Whether node `id` shows its preview.
    pub fn shows(&self, id: NodeId) -> bool {
        self.all || self.on.contains(&id)
    }

    /// Turns one node's preview on or off.
    pub fn set(&mut self, id: NodeId, on: bool) {
        if on {
            self.on.insert(id);
        } else {
            self.on.remove(&id);
        }
    }

    /// Turns one node's preview over; one off of all leaves the others on.
    pub fn toggle(&mut self, id: NodeId, graph: &Graph) {
        let on = !self.shows(id);
        if self.all && !on {
            self.all = false;
            self.on = graph.nodes.iter().map(|n| n.id).collect();
        }
        self.set(id, on);
    }

    /// Whether the shown previews are older than revision `revision`.
    pub fn pending(&self, revision: u64) -> bool {
        self.atlas.as_ref().is_some_and(|a| a.revision != revision)
            || self.previewer.requested.is_some()
    }

    /// Whether a request is being computed.
    pub fn busy(&self) -> bool {
        self.previewer.requested.is_some()
    }

    /// What the graph view draws in node bodies.
    pub fn view(&self, revision: u64) -> PreviewsView<'_> {
        PreviewsView {
            all: self.all,
            on: &self.on,
            atlas: self.atlas.as_ref().zip(self.tex.as_ref().map(|t| t.id())),
            stale: self.pending(revision),
        }
    }

    /// Asks for the previews of the previewed nodes in view (`in_view`)
    /// when the graph or the set changed since the last request.
    pub fn request(&mut self, session: &super::session::Session, in_view: impl Fn(NodeId) -> bool) {
        let mut nodes: Vec<NodeId> = session
            .graph()
            .nodes
            .iter()
            .map(|n| n.id)
            .filter(|id| self.shows(*id) && in_view(*id))
            .collect();
        nodes.sort();
        if nodes.is_empty() {
            return;
        }
        let rev = session.revision();
        if let Some((r, n, incomplete)) = &self.asked
            && *r == rev
            && *n == nodes
            // textures still baking: asked again now and then
            && incomplete.is_none_or(|t| t.elapsed() < Duration::from_secs(1))
        {
            return;
        }
        let textures = self.textures_for(session.doc());
        let w = &session.doc().preset.weather;
        let (wk, d) = rainforge_runtime::preset::weather_at(w, w.time);
        let weather = rainforge_runtime::preset::weather_block(&wk, &d);
        self.weather = Some(weather);
        self.previewer.request(PreviewJob {
            seq: 0,
            textures,
            revision: rev,
            graph: session.graph().clone(),
            nodes: nodes.clone(),
            weather,
            time: w.time,
        });
        let complete = self.textures.as_ref().is_some_and(|t| t.1);
        self.asked = Some((rev, nodes, (!complete).then(Instant::now)));
    }

    /// The preset's texture files and baked fields as the previews read
    /// them; fields not baked yet (the live preview bakes them) read black
    /// until they are.
    fn textures_for(&mut self, doc: &super::files::Doc) -> TextureSet {
        let preset = &doc.preset;
        let key = format!("{:?}{:?}", preset.textures, preset.fields);
        if let Some((k, complete, t)) = &self.textures
            && *k == key
            && *complete
        {
            return t.clone();
        }
        let base = doc.base_dir();
        let mut map = BTreeMap::new();
        let mut complete = true;
        for (name, rel) in &preset.textures {
            match image::open(base.join(rel)) {
                Ok(img) => {
                    map.insert(name.clone(), texels_of(&img));
                }
                Err(_) => complete = false,
            }
        }
        match rainforge_runtime::preset::fields_of_preset(preset, &base) {
            Ok(sources) => {
                for src in sources {
                    match rainforge_runtime::fields::remembered(&src) {
                        Some(t) => {
                            for (binding, output) in &src.textures {
                                if let Some(img) = t.outputs.get(output) {
                                    map.insert(binding.clone(), texels_of(img));
                                }
                            }
                        }
                        None => complete = false,
                    }
                }
            }
            Err(_) => complete = false,
        }
        let t = std::sync::Arc::new(map);
        self.textures = Some((key, complete, t.clone()));
        t
    }

    fn take(&mut self, ctx: &egui::Context, a: PreviewAtlas) {
        let size = [a.image.width() as usize, a.image.height() as usize];
        let color = egui::ColorImage::from_rgba_unmultiplied(size, a.image.as_raw());
        match &mut self.tex {
            Some(t) => t.set(color, egui::TextureOptions::NEAREST),
            None => {
                self.tex =
                    Some(ctx.load_texture("node-previews", color, egui::TextureOptions::NEAREST))
            }
        }
        self.atlas = Some(a);
    }

    /// Takes the newest atlas if one arrived.
    pub fn poll(&mut self, ctx: &egui::Context) {
        if let Some(a) = self.previewer.poll() {
            self.take(ctx, a);
        }
    }

    /// Waits until the previews of the newest request arrived.
    pub fn wait(&mut self, ctx: &egui::Context, timeout: Duration) -> bool {
        if self.previewer.requested.is_none() {
            return self.atlas.is_some();
        }
        match self.previewer.wait(timeout) {
            Some(a) => {
                self.take(ctx, a);
                true
            }
            None => false,
        }
    }

    /// The pixels of a node's preview in the newest atlas.
    pub fn pixels(&self, id: NodeId) -> Option<Vec<u8>> {
        self.atlas.as_ref()?.tile_pixels(id)
    }
}

/// What the node previews are for one frame.
pub struct PreviewsView<'a> {
    pub all: bool,
    pub on: &'a std::collections::BTreeSet<NodeId>,
    pub atlas: Option<(&'a PreviewAtlas, egui::TextureId)>,
    /// The atlas is older than the graph: a refresh is under way.
    pub stale: bool,
}

impl PreviewsView<'_> {
    pub(crate) fn shows(&self, id: NodeId) -> bool {
        self.all || self.on.contains(&id)
    }
}
