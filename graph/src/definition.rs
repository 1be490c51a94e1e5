//! What a node kind is: its ports, settings, rules, stages and the
//! signature of its CPU evaluation. Every kind is defined with these in
//! its category's file under [`crate::nodes`]; [`crate::library`](mod@crate::library) gathers
//! them.

use crate::document::{GraphKind, Node, Setting};
use crate::types::{Value, ValueType};
use std::collections::BTreeMap;

/// The type of a port as the definition declares it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortType {
    /// Always this type.
    Fixed(ValueType),
    /// The node's generic type `T`: the widest type among the values flowing
    /// into the node's generic inputs. Every generic input converts to `T`.
    Generic,
}

/// The type of an output port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputType {
    Fixed(ValueType),
    /// The node's generic type `T`.
    Generic,
    /// The type of the exposed parameter the node reads.
    Parameter,
}

/// How the editor should present a literal input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hint {
    None,
    /// An RGB colour: show a colour picker.
    Color,
    /// A unit vector (normals, directions).
    Direction,
}

#[derive(Debug, Clone, PartialEq)]
pub struct InputDef {
    pub name: &'static str,
    pub ty: PortType,
    pub default: Value,
    /// Slider range for literal editing.
    pub range: Option<(f32, f32)>,
    pub hint: Hint,
    pub doc: &'static str,
}

#[derive(Debug, Clone, PartialEq)]
pub struct OutputDef {
    pub name: &'static str,
    pub ty: OutputType,
    pub doc: &'static str,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SettingKind {
    /// An integer in an inclusive range.
    Int { min: i64, max: i64 },
    /// An identifier naming an exposed parameter.
    ParameterName,
    /// An identifier naming a texture binding.
    TextureName,
    /// One of a fixed set of words.
    Choice(&'static [&'static str]),
    /// Empty, or the name of another effect of the preset.
    EffectName,
    /// The name of a field's output (and of its file): 1 to 64 letters,
    /// digits, `_` and `-`.
    OutputName,
    /// An identifier naming a function's output.
    Identifier,
    /// The path of a function graph file (`.ron`), relative to the file of
    /// the graph that calls it.
    FunctionPath,
    /// The path of an image file (`.png`, 8 or 16 bits, or `.exr`),
    /// relative to the graph's file.
    ImagePath,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SettingDef {
    pub name: &'static str,
    pub kind: SettingKind,
    pub default: Setting,
    pub doc: &'static str,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Category {
    Input,
    Constant,
    Math,
    Vector,
    Noise,
    Road,
    Normal,
    Texture,
    Wet,
    Water,
    Particle,
    Force,
    Rain,
    Lens,
    Field,
    Function,
    Utility,
    Output,
}

/// Where a node's code runs: per fragment of a surface (material graphs),
/// or in one of an effect's contexts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// A material, per fragment (screen-space derivatives exist).
    Surface,
    /// An effect's spawn context: once per simulation step.
    Spawn,
    /// An effect's initialize context: once per particle, at its birth.
    Initialize,
    /// An effect's update context: per particle and simulation step.
    Update,
    /// An effect's output context: per particle and drawn frame.
    Output,
    /// A field graph, per texel of the baked texture.
    Field,
}

impl Stage {
    pub const ALL: [Stage; 5] = [
        Stage::Surface,
        Stage::Spawn,
        Stage::Initialize,
        Stage::Update,
        Stage::Output,
    ];
    /// The effect contexts.
    pub const EFFECT: [Stage; 4] = [
        Stage::Spawn,
        Stage::Initialize,
        Stage::Update,
        Stage::Output,
    ];

    /// Every stage, fields included (math, vectors, constants, parameters).
    pub const EVERY: [Stage; 6] = [
        Stage::Surface,
        Stage::Spawn,
        Stage::Initialize,
        Stage::Update,
        Stage::Output,
        Stage::Field,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Field => "field",
            Stage::Surface => "material",
            Stage::Spawn => "spawn",
            Stage::Initialize => "initialize",
            Stage::Update => "update",
            Stage::Output => "output",
        }
    }

    /// The graph kind the stage belongs to.
    pub fn graph_kind(self) -> GraphKind {
        match self {
            Stage::Surface => GraphKind::Material,
            Stage::Field => GraphKind::Field,
            _ => GraphKind::Effect,
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Category {
    /// The stem of the files that hold the category's nodes:
    /// `graph/src/nodes/<id>.rs` (definitions and evaluations) and
    /// `codegen/src/nodes/<id>.rs` (their WGSL).
    pub fn id(self) -> &'static str {
        match self {
            Category::Input => "input",
            Category::Constant => "constant",
            Category::Math => "math",
            Category::Vector => "vector",
            Category::Noise => "noise",
            Category::Road => "road",
            Category::Normal => "normal",
            Category::Texture => "texture",
            Category::Wet => "wet",
            Category::Water => "water",
            Category::Particle => "particle",
            Category::Force => "force",
            Category::Rain => "rain",
            Category::Lens => "lens",
            Category::Field => "field",
            Category::Function => "function",
            Category::Utility => "utility",
            Category::Output => "output",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Category::Input => "Input",
            Category::Constant => "Constant",
            Category::Math => "Math",
            Category::Vector => "Vector",
            Category::Noise => "Noise",
            Category::Road => "Road",
            Category::Normal => "Normal",
            Category::Texture => "Texture",
            Category::Wet => "Wet surface",
            Category::Water => "Water",
            Category::Particle => "Particle",
            Category::Force => "Force",
            Category::Rain => "Rain",
            Category::Lens => "Lens",
            Category::Field => "Field",
            Category::Function => "Function",
            Category::Utility => "Utility",
            Category::Output => "Output",
        }
    }
}

/// The definition of one node kind.
#[derive(Debug, Clone)]
pub struct NodeDef {
    /// Stable id used in documents, e.g. `"math.add"`.
    pub kind: &'static str,
    /// Display name, e.g. `"Add"`.
    pub name: &'static str,
    pub category: Category,
    pub doc: &'static str,
    /// Current version of the definition. Documents record the version a
    /// node was made with.
    pub version: u32,
    pub inputs: Vec<InputDef>,
    pub outputs: Vec<OutputDef>,
    pub settings: Vec<SettingDef>,
    /// Rules the WGSL specification sets on constant arguments of the
    /// built-ins this node's code calls: analysis refuses a literal input
    /// that breaks one, on the node.
    pub rules: Vec<ConstRule>,
    /// Whether the node's code is a WGSL constant expression when every input
    /// is a literal (built-ins and operators only, no helper calls, no
    /// surface reads): then its value must be finite, or a conforming
    /// compiler refuses the module.
    pub const_expr: bool,
    /// What the node computes, on the CPU (its category's file under
    /// [`crate::nodes`]; whole graphs in [`crate::eval`]).
    pub eval: EvalFn,
    /// Where the node may be used: the stages (material fragments, effect
    /// contexts) its code can run in. Analysis refuses it elsewhere.
    pub stages: &'static [Stage],
    /// For a function call's definition: the WGSL function it calls.
    pub function: Option<&'static str>,
    /// Where the CPU evaluation (and so a node preview) shows less than the
    /// GPU computes: what it shows instead. The editor writes it on the
    /// node's preview.
    pub preview_note: Option<&'static str>,
}

/// A shader-creation rule of the WGSL specification on constant arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstRule {
    /// `lo <= hi` per component when both are literals (`clamp`).
    NotAbove { lo: &'static str, hi: &'static str },
    /// `lo < hi` per component when both are literals (`smoothstep`).
    Below { lo: &'static str, hi: &'static str },
    /// `a * b` finite when both are literals (the product is a constant
    /// expression inside the node's code).
    FiniteProduct { a: &'static str, b: &'static str },
}

impl NodeDef {
    pub fn input(&self, name: &str) -> Option<&InputDef> {
        self.inputs.iter().find(|i| i.name == name)
    }
    pub fn output(&self, name: &str) -> Option<&OutputDef> {
        self.outputs.iter().find(|o| o.name == name)
    }
    pub fn setting(&self, name: &str) -> Option<&SettingDef> {
        self.settings.iter().find(|s| s.name == name)
    }
    pub fn is_output(&self) -> bool {
        self.category == Category::Output
    }
    /// Whether the node may run in `stage`.
    pub fn allowed_in(&self, stage: Stage) -> bool {
        self.stages.contains(&stage)
    }
    /// Whether the node may be used in a graph of `kind`.
    pub fn allowed_in_kind(&self, kind: GraphKind) -> bool {
        match (self.kind, kind) {
            // a function has outputs of its own instead of the material's
            (FUNCTION_OUTPUT, k) => k == GraphKind::Function,
            (MATERIAL_OUTPUT, GraphKind::Function) => false,
            // its nodes are those of a material surface
            (_, GraphKind::Function) => self.stages.contains(&Stage::Surface),
            _ => self.stages.iter().any(|s| s.graph_kind() == kind),
        }
    }
    /// The context an output node stands for, if it is one.
    pub fn context(&self) -> Option<Stage> {
        if !self.is_output() {
            return None;
        }
        match self.stages {
            [one] => Some(*one),
            _ => None,
        }
    }
    /// A node's value of setting `name`, or the definition's default.
    pub fn setting_of<'a>(
        &'a self,
        node: &'a crate::document::Node,
        name: &str,
    ) -> Option<&'a Setting> {
        node.settings
            .get(name)
            .or(self.setting(name).map(|s| &s.default))
    }
    /// A node's integer setting `name` (0 when it has none).
    pub fn int_setting(&self, node: &crate::document::Node, name: &str) -> i64 {
        match self.setting_of(node, name) {
            Some(Setting::Int(i)) => *i,
            _ => 0,
        }
    }
    /// A node's text setting `name` (empty when it has none).
    pub fn text_setting(&self, node: &crate::document::Node, name: &str) -> String {
        match self.setting_of(node, name) {
            Some(Setting::Text(t)) => t.clone(),
            _ => String::new(),
        }
    }
}

/// The input a filter node reads around the texel (baked in an earlier
/// pass), for the kinds that read neighbours.
pub fn neighbour_port(kind: &str) -> Option<&'static str> {
    match kind {
        "field.blur" => Some("value"),
        "field.normal" => Some("height"),
        "field.transform"
        | "field.warp"
        | "field.directional_blur"
        | "field.slope_blur"
        | "field.edge_detect"
        | "field.morphology" => Some("value"),
        "field.distance" => Some("mask"),
        _ => None,
    }
}

/// The kind id of the field output node.
pub const FIELD_OUTPUT: &str = "field.output";
/// The kind id of the material output node.
pub const MATERIAL_OUTPUT: &str = "output.material";
/// The kind id of a function graph's output nodes.
pub const FUNCTION_OUTPUT: &str = "output.function";
/// The kind id of a reroute: a dot on a wire that passes its value on (the
/// code generator links through it).
pub const REROUTE: &str = "util.reroute";
/// The kind id of the node that calls a function graph.
pub const FUNCTION_CALL: &str = "function.call";
/// The largest particle budget of one effect.
pub const MAX_CAPACITY: i64 = 16_777_216;
/// The kind ids of an effect's context nodes, in the order they run.
pub const EFFECT_CONTEXTS: [(Stage, &str); 4] = [
    (Stage::Spawn, "effect.spawn"),
    (Stage::Initialize, "effect.initialize"),
    (Stage::Update, "effect.update"),
    (Stage::Output, "effect.output"),
];
/// The kind id of a rain effect's optional layer (an output context read
/// once a frame, [`EFFECT_CONTEXTS`] being the required ones).
pub const RAIN_LAYER: &str = "rain.layer";

// ---------------------------------------------------------------------------
// The evaluation interface: what a node's CPU evaluation receives.

/// What the runtime's vertex stage and frame give a material at one point
/// (the contract's `MaterialInput`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Surface {
    pub world_position: [f32; 3],
    pub uv: [f32; 2],
    pub normal: [f32; 3],
    pub view_dir: [f32; 3],
    pub time: f32,
    /// The weather block at the point ([`crate::weather`]).
    pub weather: crate::weather::WeatherBlock,
    /// The bake's seed (field graphs: `FieldInput.seed`).
    pub seed: u32,
    /// What an effect's contexts read (particle, camera, step); zero in
    /// materials.
    pub effect: EffectPoint,
    /// The scene asset's own material at the point (`input.surface`).
    pub asset: AssetSurface,
}

/// What a scene's surface carries of its own (glTF metallic-roughness)
/// material at a point: its factors times its textures there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssetSurface {
    /// Linear RGB.
    pub base_color: [f32; 3],
    pub roughness: f32,
    pub metallic: f32,
    /// Tangent space, unit (the normal map's, scaled).
    pub normal: [f32; 3],
    /// Linear RGB radiance.
    pub emission: [f32; 3],
}

impl Default for AssetSurface {
    /// A surface without a material, as glTF defines it: white, fully
    /// rough, metallic 1 (the specification's defaults), flat, dark. The
    /// runtime gives a surface of the built-in street its own values.
    fn default() -> Self {
        AssetSurface {
            base_color: [1.0; 3],
            roughness: 1.0,
            metallic: 1.0,
            normal: [0.0, 0.0, 1.0],
            emission: [0.0; 3],
        }
    }
}

/// The particle, camera and simulation step an effect context sees (the
/// effect contract's `Particle` and `EffectFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EffectPoint {
    pub position: [f32; 3],
    pub velocity: [f32; 3],
    pub age: f32,
    pub lifetime: f32,
    pub size: f32,
    pub color: [f32; 3],
    pub custom: [f32; 4],
    /// Birth number of the particle.
    pub id: u32,
    /// What it stands for (initialize's weight).
    pub weight: f32,
    /// Number of the simulation step.
    pub step: u32,
    /// Seconds per step.
    pub dt: f32,
    pub camera_position: [f32; 3],
    pub camera_forward: [f32; 3],
    pub camera_right: [f32; 3],
    pub camera_velocity: [f32; 3],
    pub exposure: f32,
    /// Mean sky light around the particle (radiance, linear RGB).
    pub ambient: [f32; 3],
    /// The event the particle was born from: position, velocity, size,
    /// custom, and whether there was one.
    pub event_position: [f32; 3],
    pub event_velocity: [f32; 3],
    pub event_size: f32,
    pub event_custom: [f32; 4],
    pub from_event: bool,
    /// The emitter's source (the contract's `Source`, field by field:
    /// position, velocity, direction, outward, water, light).
    pub source: [[f32; 4]; 6],
    /// Extinction of the air, 1/m.
    pub extinction: f32,
    /// The view's height per pixel at 1 m: 2 tan(fov / 2) / height (0:
    /// unknown, every drop resolved).
    pub pixel_angle: f32,
    /// Whether rain is drawn drop by drop all the way (`rain.lod`).
    pub full_detail: bool,
    /// Directions of the view's four corner rays, world space (all zero:
    /// not known; `rain.lod` then keeps the whole box).
    pub view_corners: [[f32; 3]; 4],
}

/// Textures a graph samples, by binding name.
pub trait Textures {
    /// The filtered colour at `uv` (repeating, linear), as the runtime's
    /// sampler gives it.
    fn sample(&self, name: &str, uv: [f32; 2]) -> [f32; 4];
}

/// No textures: every sample is transparent black.
pub struct NoTextures;

impl Textures for NoTextures {
    fn sample(&self, _: &str, _: [f32; 2]) -> [f32; 4] {
        [0.0; 4]
    }
}

/// A texture held as RGBA texels, sampled like the runtime's sampler
/// (repeat addressing, bilinear filtering, texel centres at half-integers).
#[derive(Debug, Clone, PartialEq)]
pub struct Texels {
    pub width: u32,
    pub height: u32,
    /// Row-major, `width * height` texels.
    pub data: Vec<[f32; 4]>,
}

impl Texels {
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 4] {
        if self.width == 0
            || self.height == 0
            || self.data.len() < (self.width * self.height) as usize
        {
            return [0.0; 4]; // no texels: transparent black, as an unbound texture
        }
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv[0] * self.width as f32 - 0.5;
        let y = uv[1] * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |i: i64, j: i64| {
            let (i, j) = (i.rem_euclid(w), j.rem_euclid(h));
            self.data[(j * w + i) as usize]
        };
        let (i, j) = (x0 as i64, y0 as i64);
        let (a, b, c, d) = (
            texel(i, j),
            texel(i + 1, j),
            texel(i, j + 1),
            texel(i + 1, j + 1),
        );
        let mut out = [0.0; 4];
        for k in 0..4 {
            let top = a[k] * (1.0 - fx) + b[k] * fx;
            let bottom = c[k] * (1.0 - fx) + d[k] * fx;
            out[k] = top * (1.0 - fy) + bottom * fy;
        }
        out
    }
}

impl Textures for BTreeMap<String, Texels> {
    fn sample(&self, name: &str, uv: [f32; 2]) -> [f32; 4] {
        self.get(name).map(|t| t.sample(uv)).unwrap_or([0.0; 4])
    }
}

/// The arguments of one node evaluation.
pub struct Args<'a> {
    pub def: &'a NodeDef,
    pub node: &'a Node,
    /// The node's resolved generic type.
    pub t: ValueType,
    /// Input values in definition order, converted to their port types.
    pub inputs: &'a [Value],
    /// Screen-space derivatives of each input along x and y.
    pub ddx: &'a [Value],
    pub ddy: &'a [Value],
    pub surface: &'a Surface,
    /// Values of the graph's exposed parameters.
    pub parameters: &'a dyn Fn(&str) -> Option<Value>,
    pub textures: &'a dyn Textures,
}

/// A node kind's evaluation: one value per output port, in definition order.
pub type EvalFn = fn(&Args) -> Vec<Value>;

impl Args<'_> {
    /// Input `i` as components.
    pub fn c(&self, i: usize) -> &[f32] {
        self.inputs[i].components()
    }
    /// Input `i` as a scalar.
    pub fn f(&self, i: usize) -> f32 {
        self.inputs[i].components()[0]
    }
    pub fn v2(&self, i: usize) -> [f32; 2] {
        let c = self.c(i);
        [c[0], c[1]]
    }
    pub fn v3(&self, i: usize) -> [f32; 3] {
        let c = self.c(i);
        [c[0], c[1], c[2]]
    }
    pub fn int_setting(&self, name: &str) -> i64 {
        self.def.int_setting(self.node, name)
    }
    pub fn text_setting(&self, name: &str) -> String {
        self.def.text_setting(self.node, name)
    }
    pub fn seed(&self) -> u32 {
        self.int_setting("seed") as u32
    }

    /// Applies `f` per component to inputs `ins` (all of the node's type `t`).
    pub fn map(&self, ins: &[usize], f: impl Fn(&[f32]) -> f32) -> Value {
        let n = self.t.components();
        let mut out = [0.0f32; 4];
        let mut xs = [0.0f32; 8];
        for (k, o) in out.iter_mut().enumerate().take(n) {
            for (j, &i) in ins.iter().enumerate() {
                let c = self.c(i);
                xs[j] = if c.len() == 1 { c[0] } else { c[k] };
            }
            *o = f(&xs[..ins.len()]);
        }
        from_components(self.t, &out[..n])
    }
}

/// A value of type `ty` from its components.
pub fn from_components(ty: ValueType, c: &[f32]) -> Value {
    match ty {
        ValueType::F32 => Value::F32(c[0]),
        ValueType::Vec2 => Value::Vec2([c[0], c[1]]),
        ValueType::Vec3 => Value::Vec3([c[0], c[1], c[2]]),
        ValueType::Vec4 => Value::Vec4([c[0], c[1], c[2], c[3]]),
    }
}
