//! The node library: every node kind rainforge knows, defined here and only
//! here (ports, defaults, ranges, docs, version). How a kind is turned into
//! shader code lives in the code generator, keyed by the kind id; the
//! definition says *what* a node is, the generator says *how* it runs.

use crate::document::{Graph, GraphKind, Setting};
use crate::eval::{self, EvalFn};
use crate::types::{Value, ValueType};
use std::collections::HashMap;
use std::sync::OnceLock;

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
    /// What the node computes, on the CPU ([`crate::eval`]).
    pub eval: EvalFn,
    /// Where the node may be used: the stages (material fragments, effect
    /// contexts) its code can run in. Analysis refuses it elsewhere.
    pub stages: &'static [Stage],
    /// For a function call's definition: the WGSL function it calls.
    pub function: Option<&'static str>,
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

/// All node definitions, in library order (by category, then as listed).
pub struct Library {
    defs: Vec<NodeDef>,
    by_kind: HashMap<&'static str, usize>,
}

impl Library {
    pub fn get(&self, kind: &str) -> Option<&NodeDef> {
        self.by_kind.get(kind).map(|&i| &self.defs[i])
    }
    /// The definition of a node of `graph`: its kind's, or for a function
    /// call the function's signature (ports named after its inputs and
    /// outputs), when the function is loaded.
    pub fn def_of<'a>(
        &'a self,
        graph: &Graph,
        node: &crate::document::Node,
    ) -> Option<&'a NodeDef> {
        if node.kind == FUNCTION_CALL {
            return crate::function::call_def(graph, node, self).or_else(|| self.get(&node.kind));
        }
        self.get(&node.kind)
    }
    pub fn defs(&self) -> &[NodeDef] {
        &self.defs
    }
    /// Kinds whose name, kind id, category or doc contain every word of the
    /// query (case-insensitive), for search palettes.
    pub fn search<'a>(&'a self, query: &str) -> impl Iterator<Item = &'a NodeDef> + 'a {
        let words: Vec<String> = query.split_whitespace().map(|w| w.to_lowercase()).collect();
        self.defs.iter().filter(move |d| {
            let mut hay = format!("{} {} {} {}", d.name, d.kind, d.category.name(), d.doc);
            for i in &d.inputs {
                hay.push(' ');
                hay.push_str(i.name);
            }
            for s in &d.settings {
                hay.push(' ');
                hay.push_str(s.name);
            }
            let hay = hay.to_lowercase();
            words.iter().all(|w| hay.contains(w.as_str()))
        })
    }
}

/// The built-in node library.
pub fn library() -> &'static Library {
    static LIB: OnceLock<Library> = OnceLock::new();
    LIB.get_or_init(|| {
        let defs = definitions();
        let by_kind = defs.iter().enumerate().map(|(i, d)| (d.kind, i)).collect();
        Library { defs, by_kind }
    })
}

// ---------------------------------------------------------------------------
// Definitions. Small builder helpers keep each node to a few lines.

struct B(NodeDef);

fn node(kind: &'static str, name: &'static str, category: Category, doc: &'static str) -> B {
    B(NodeDef {
        kind,
        name,
        category,
        doc,
        version: 1,
        inputs: Vec::new(),
        outputs: Vec::new(),
        settings: Vec::new(),
        rules: Vec::new(),
        const_expr: matches!(
            category,
            Category::Math | Category::Vector | Category::Constant
        ),
        eval: eval::for_kind(kind).unwrap_or_else(|| panic!("{kind} has no evaluation")),
        // arithmetic works in fields too
        stages: if matches!(
            category,
            Category::Math | Category::Vector | Category::Constant
        ) {
            &Stage::EVERY
        } else {
            &Stage::ALL
        },
        function: None,
    })
}

const SURFACE: &[Stage] = &[Stage::Surface];
const FIELD: &[Stage] = &[Stage::Field];
const PER_PARTICLE: &[Stage] = &[Stage::Initialize, Stage::Update, Stage::Output];
const SIMULATION: &[Stage] = &[Stage::Spawn, Stage::Initialize, Stage::Update];
const UPDATE: &[Stage] = &[Stage::Update];

/// Noise nodes scale their coordinates before the helper call.
const UV_SCALE: ConstRule = ConstRule::FiniteProduct {
    a: "uv",
    b: "scale",
};
const T: PortType = PortType::Generic;
const F: PortType = PortType::Fixed(ValueType::F32);
const V2: PortType = PortType::Fixed(ValueType::Vec2);
const V3: PortType = PortType::Fixed(ValueType::Vec3);
const OF: OutputType = OutputType::Fixed(ValueType::F32);
const OV2: OutputType = OutputType::Fixed(ValueType::Vec2);
const OV3: OutputType = OutputType::Fixed(ValueType::Vec3);
const OV4: OutputType = OutputType::Fixed(ValueType::Vec4);
const OT: OutputType = OutputType::Generic;

fn f(x: f32) -> Value {
    Value::F32(x)
}
fn v2(x: f32, y: f32) -> Value {
    Value::Vec2([x, y])
}
fn v3(x: f32, y: f32, z: f32) -> Value {
    Value::Vec3([x, y, z])
}

impl B {
    /// A rain rate and a range of drop diameters.
    fn sizes(self) -> B {
        self.r("rain_rate", F, f(10.0), (0.0, 300.0), "Rain rate, mm/h.")
            .r("min", F, f(0.5), (0.05, 8.0), "Smallest diameter, mm.")
            .r("max", F, f(6.0), (0.05, 8.0), "Largest diameter, mm.")
    }
    /// Where the node may be used.
    fn only(mut self, stages: &'static [Stage]) -> B {
        self.0.stages = stages;
        self
    }
    fn rule(mut self, rule: ConstRule) -> B {
        self.0.rules.push(rule);
        self
    }
    /// The node's code calls a helper function: never a constant expression.
    fn helper(mut self) -> B {
        self.0.const_expr = false;
        self
    }
    fn i(mut self, name: &'static str, ty: PortType, default: Value, doc: &'static str) -> B {
        self.0.inputs.push(InputDef {
            name,
            ty,
            default,
            range: None,
            hint: Hint::None,
            doc,
        });
        self
    }
    /// An input with a slider range.
    fn r(
        mut self,
        name: &'static str,
        ty: PortType,
        default: Value,
        range: (f32, f32),
        doc: &'static str,
    ) -> B {
        self.0.inputs.push(InputDef {
            name,
            ty,
            default,
            range: Some(range),
            hint: Hint::None,
            doc,
        });
        self
    }
    fn color(mut self, name: &'static str, default: Value, doc: &'static str) -> B {
        self.0.inputs.push(InputDef {
            name,
            ty: V3,
            default,
            range: Some((0.0, 1.0)),
            hint: Hint::Color,
            doc,
        });
        self
    }
    fn dir(mut self, name: &'static str, default: Value, doc: &'static str) -> B {
        self.0.inputs.push(InputDef {
            name,
            ty: V3,
            default,
            range: Some((-1.0, 1.0)),
            hint: Hint::Direction,
            doc,
        });
        self
    }
    fn o(mut self, name: &'static str, ty: OutputType, doc: &'static str) -> B {
        self.0.outputs.push(OutputDef { name, ty, doc });
        self
    }
    fn seed(mut self) -> B {
        self.0.settings.push(SettingDef {
            name: "seed",
            kind: SettingKind::Int {
                min: 0,
                max: u32::MAX as i64,
            },
            default: Setting::Int(0),
            doc: "Seed of the pattern: the same seed gives the same pattern everywhere.",
        });
        self
    }
    fn s(
        mut self,
        name: &'static str,
        kind: SettingKind,
        default: Setting,
        doc: &'static str,
    ) -> B {
        self.0.settings.push(SettingDef {
            name,
            kind,
            default,
            doc,
        });
        self
    }
}

fn unary(kind: &'static str, name: &'static str, doc: &'static str) -> NodeDef {
    node(kind, name, Category::Math, doc)
        .i("x", T, f(0.0), "Input value.")
        .o("out", OT, "Result, per component.")
        .0
}

fn binary(kind: &'static str, name: &'static str, a: f32, b: f32, doc: &'static str) -> NodeDef {
    node(kind, name, Category::Math, doc)
        .i("a", T, f(a), "First operand.")
        .i("b", T, f(b), "Second operand.")
        .o("out", OT, "Result, per component.")
        .0
}

fn definitions() -> Vec<NodeDef> {
    use Category::*;
    let mut d = vec![
        // ---- inputs ---------------------------------------------------------
        node("input.uv", "UV", Input, "Surface texture coordinates. On the road both are in metres: u across the road from the left kerb (0 to the road width), v along it.")
            .o("uv", OV2, "Texture coordinates.").only(SURFACE).0,
        node("input.world_position", "World position", Input, "Position of the shaded point in world space, metres (y up).")
            .o("position", OV3, "World-space position.").only(SURFACE).0,
        node("input.normal", "Normal", Input, "Geometric normal of the surface, world space, unit length.")
            .o("normal", OV3, "World-space normal.").only(SURFACE).0,
        node("input.view_dir", "View direction", Input, "Unit vector from the shaded point towards the camera, world space.")
            .o("view_dir", OV3, "Direction to the viewer.").only(SURFACE).0,
        node("input.time", "Time", Input, "Animation time in seconds.")
            .o("time", OF, "Seconds.").0,
        node("input.weather", "Weather", Input, "The weather block driven by the rain-control model: rain rate, surface wetness, water level and wind.")
            .o("rain_rate", OF, "Rain rate in mm/h.")
            .o("wetness", OF, "Surface wetness, 0 dry to 1 drenched.")
            .o("water_level", OF, "Standing-water level, 0 none to 1 full puddles.")
            .o("wind", OV2, "Wind velocity over the ground (x, z), m/s.").0,
        node("input.parameter", "Parameter", Input, "Reads an exposed parameter of the graph; the runtime sets it as a uniform without recompiling.")
            .s("name", SettingKind::ParameterName, Setting::Text(String::new()), "Name of the exposed parameter.")
            .o("value", OutputType::Parameter, "The parameter's value.").only(&Stage::EVERY).0,
        // ---- constants ------------------------------------------------------
        node("const.float", "Float", Constant, "A constant number. Also passes through a connected value.")
            .i("value", F, f(0.0), "The value.").o("out", OF, "The value.").0,
        node("const.vec2", "Vector 2", Constant, "A constant 2-vector.")
            .i("value", V2, v2(0.0, 0.0), "The value.").o("out", OV2, "The value.").0,
        node("const.vec3", "Vector 3", Constant, "A constant 3-vector.")
            .i("value", V3, v3(0.0, 0.0, 0.0), "The value.").o("out", OV3, "The value.").0,
        node("const.color", "Colour", Constant, "A constant linear RGB colour.")
            .color("value", v3(0.5, 0.5, 0.5), "The colour (linear RGB).").o("out", OV3, "The colour.").0,
        node("const.vec4", "Vector 4", Constant, "A constant 4-vector.")
            .i("value", PortType::Fixed(ValueType::Vec4), Value::Vec4([0.0; 4]), "The value.").o("out", OV4, "The value.").0,
        // ---- math -----------------------------------------------------------
        binary("math.add", "Add", 0.0, 0.0, "a + b."),
        binary("math.sub", "Subtract", 0.0, 0.0, "a - b."),
        binary("math.mul", "Multiply", 1.0, 1.0, "a * b, per component."),
        binary("math.div", "Divide", 1.0, 1.0, "a / b, per component."),
        binary("math.min", "Minimum", 0.0, 0.0, "The smaller of a and b, per component."),
        binary("math.max", "Maximum", 0.0, 0.0, "The larger of a and b, per component."),
        binary("math.pow", "Power", 1.0, 1.0, "a raised to the power b (a should be non-negative)."),
        binary("math.step", "Step", 0.5, 0.0, "0 where b < a (the edge), else 1."),
        node("math.lerp", "Lerp", Math, "Linear interpolation a + (b - a) * t (WGSL mix).")
            .i("a", T, f(0.0), "Value at t = 0.")
            .i("b", T, f(1.0), "Value at t = 1.")
            .r("t", T, f(0.5), (0.0, 1.0), "Blend factor.")
            .o("out", OT, "Interpolated value.").0,
        node("math.clamp", "Clamp", Math, "x limited to [lo, hi].")
            .i("x", T, f(0.0), "Input value.")
            .i("lo", T, f(0.0), "Lower bound.")
            .i("hi", T, f(1.0), "Upper bound.")
            .o("out", OT, "Clamped value.")
            .rule(ConstRule::NotAbove { lo: "lo", hi: "hi" }).0,
        unary("math.saturate", "Saturate", "x clamped to [0, 1]."),
        unary("math.one_minus", "One minus", "1 - x."),
        unary("math.abs", "Absolute", "|x|, per component."),
        unary("math.negate", "Negate", "-x."),
        unary("math.floor", "Floor", "The largest integer not above x, per component."),
        unary("math.fract", "Fraction", "x - floor(x), per component."),
        unary("math.sqrt", "Square root", "The square root of x (x should be non-negative)."),
        unary("math.sin", "Sine", "sin(x), x in radians."),
        unary("math.cos", "Cosine", "cos(x), x in radians."),
        node("math.smoothstep", "Smoothstep", Math, "Hermite step from 0 at edge0 to 1 at edge1.")
            .i("edge0", T, f(0.0), "Where the step starts.")
            .i("edge1", T, f(1.0), "Where the step ends.")
            .i("x", T, f(0.5), "Input value.")
            .o("out", OT, "Smoothed step.")
            .rule(ConstRule::Below { lo: "edge0", hi: "edge1" }).0,
        node("math.remap", "Remap", Math, "Maps x linearly from [in_min, in_max] to [out_min, out_max] (not clamped).")
            .i("x", T, f(0.5), "Input value.")
            .i("in_min", T, f(0.0), "Input range start.")
            .i("in_max", T, f(1.0), "Input range end (must differ from in_min).")
            .i("out_min", T, f(0.0), "Output range start.")
            .i("out_max", T, f(1.0), "Output range end.")
            .o("out", OT, "Remapped value.")
            .helper().0,
        // ---- vector ---------------------------------------------------------
        node("vector.dot", "Dot product", Vector, "a . b (for scalars, a * b).")
            .i("a", T, f(0.0), "First vector.")
            .i("b", T, f(0.0), "Second vector.")
            .o("out", OF, "Dot product.").0,
        node("vector.normalize", "Normalize", Vector, "x scaled to unit length (for a scalar, its sign).")
            .i("x", T, v3(0.0, 0.0, 1.0), "Vector.")
            .o("out", OT, "Unit vector.").0,
        node("vector.length", "Length", Vector, "Euclidean length of x.")
            .i("x", T, f(0.0), "Vector.")
            .o("out", OF, "Length.").0,
        node("vector.split", "Split", Vector, "Splits a vector into its components. Reading a component the input lacks is an error.")
            .i("v", T, Value::Vec4([0.0; 4]), "Vector to split.")
            .o("x", OF, "First component.")
            .o("y", OF, "Second component.")
            .o("z", OF, "Third component.")
            .o("w", OF, "Fourth component.").0,
        node("vector.combine", "Combine", Vector, "Builds vectors from components.")
            .i("x", F, f(0.0), "First component.")
            .i("y", F, f(0.0), "Second component.")
            .i("z", F, f(0.0), "Third component.")
            .i("w", F, f(0.0), "Fourth component.")
            .o("xy", OV2, "(x, y).")
            .o("xyz", OV3, "(x, y, z).")
            .o("xyzw", OV4, "(x, y, z, w).").0,
        // ---- noise ----------------------------------------------------------
        node("noise.value", "Value noise", Noise, "Smoothly interpolated random values on a lattice, in [0, 1].")
            .i("uv", V2, v2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Lattice cells per unit.")
            .o("value", OF, "Noise in [0, 1].")
            .seed().rule(UV_SCALE).0,
        node("noise.gradient", "Gradient noise", Noise, "Perlin-style gradient noise, remapped to [0, 1].")
            .i("uv", V2, v2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Lattice cells per unit.")
            .o("value", OF, "Noise in [0, 1].")
            .seed().rule(UV_SCALE).0,
        node("noise.fbm", "fBm", Noise, "Fractal Brownian motion: octaves of gradient (or value) noise summed with falling amplitude, in [0, 1].")
            .i("uv", V2, v2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Cells per unit of the first octave.")
            .r("lacunarity", F, f(2.0), (1.0, 4.0), "Frequency factor between octaves.")
            .r("gain", F, f(0.5), (0.0, 1.0), "Amplitude factor between octaves.")
            .o("value", OF, "Noise in [0, 1].")
            .seed()
            .s("octaves", SettingKind::Int { min: 1, max: 12 }, Setting::Int(5), "Number of octaves.")
            .s("basis", SettingKind::Choice(&["gradient", "value"]), Setting::Text("gradient".into()), "Noise summed per octave.")
            .rule(UV_SCALE).0,
        node("noise.cellular", "Cellular noise", Noise, "Worley noise: distance to the nearest of one random point per cell.")
            .i("uv", V2, v2(0.0, 0.0), "Coordinates.")
            .r("scale", F, f(1.0), (0.0, 100.0), "Cells per unit.")
            .r("jitter", F, f(1.0), (0.0, 1.0), "How far points wander from cell centres.")
            .o("distance", OF, "Distance to the nearest point, in cells (about 0 to 1).")
            .o("cell", OF, "A random value in [0, 1] per nearest cell.")
            .seed().rule(UV_SCALE).0,
        // ---- road -----------------------------------------------------------
        node("road.lane_markings", "Lane markings", Road, "Paint mask of a two-lane road: solid edge lines and a dashed centre line. uv in metres: u across the road from the left kerb, v along it.")
            .i("uv", V2, v2(0.0, 0.0), "Road coordinates in metres (u across from the left kerb, v along).")
            .r("road_width", F, f(7.0), (2.0, 30.0), "Width of the road, metres.")
            .r("line_width", F, f(0.15), (0.05, 0.5), "Width of a painted line, metres.")
            .r("edge_inset", F, f(0.3), (0.0, 2.0), "Distance of the edge lines from the kerb, metres.")
            .r("dash_length", F, f(3.0), (0.5, 20.0), "Length of a centre-line dash, metres.")
            .r("gap_length", F, f(9.0), (0.0, 30.0), "Gap between dashes, metres.")
            .o("mask", OF, "1 on paint, 0 on asphalt, anti-aliased (by screen-space derivatives: materials only).")
            .only(SURFACE).0,
        node("road.rut_profile", "Rut profile", Road, "Height across a lane worn by wheel tracks: two ruts per lane, 0 on the crown, -depth at the bottom of a rut. Water gathers in the ruts first.")
            .i("uv", V2, v2(0.0, 0.0), "Road coordinates in metres (u across from the left kerb, v along).")
            .r("road_width", F, f(7.0), (2.0, 30.0), "Width of the road, metres.")
            .r("track_width", F, f(1.8), (1.0, 2.5), "Distance between the two wheel tracks of a lane, metres.")
            .r("rut_width", F, f(0.6), (0.1, 1.5), "Width of one rut, metres.")
            .r("depth", F, f(1.0), (0.0, 1.0), "Rut depth (normalised height units).")
            .o("height", OF, "Height in [-depth, 0].").0,
        // ---- normals --------------------------------------------------------
        node("normal.from_height", "Height to normal", Normal, "Tangent-space normal from a height field, using screen-space derivatives of the height against the uv.")
            .i("height", F, f(0.0), "Height, in the units of uv.")
            .i("uv", V2, v2(0.0, 0.0), "The coordinates the height is a function of.")
            .r("strength", F, f(1.0), (0.0, 10.0), "Bump strength.")
            .o("normal", OV3, "Tangent-space unit normal.").only(SURFACE).0,
        node("normal.blend_udn", "Blend normals (UDN)", Normal, "Combines a base and a detail tangent-space normal the UDN way: normalize(base.xy + detail.xy, base.z).")
            .dir("base", v3(0.0, 0.0, 1.0), "Base normal.")
            .dir("detail", v3(0.0, 0.0, 1.0), "Detail normal.")
            .o("normal", OV3, "Blended unit normal.").0,
        node("normal.strength", "Normal strength", Normal, "Scales a tangent-space normal's deviation from flat; 0 gives flat, 1 leaves it.")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Strength.")
            .o("normal", OV3, "Adjusted unit normal.").0,
        // ---- texture --------------------------------------------------------
        node("texture.sample", "Texture sample", Texture, "Samples a 2D texture bound by the runtime with a repeating linear sampler.")
            .i("uv", V2, v2(0.0, 0.0), "Coordinates.")
            .s("texture", SettingKind::TextureName, Setting::Text("albedo".into()), "Name of the texture binding.")
            .o("rgba", OV4, "Colour and alpha.")
            .o("rgb", OV3, "Colour.")
            .o("a", OF, "Alpha.").only(SURFACE).0,
        // ---- wet surfaces ---------------------------------------------------
        node("wet.darken_gloss", "Wet darkening", Wet, "Wet surface of the thesis and Lagarde: albedo *= lerp(1, 0.3, wetness); smoothness = min(1, smoothness * lerp(1, 2.5, wetness)).")
            .color("albedo", v3(0.5, 0.5, 0.5), "Dry albedo.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Dry roughness.")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness, 0 to 1.")
            .o("albedo", OV3, "Wet albedo.")
            .o("roughness", OF, "Wet roughness.").0,
        node("wet.porous", "Porous wet surface", Wet, "Lagarde's porosity variant: rough (porous) surfaces darken more, metals not at all. porosity = sat(((1 - gloss) - 0.5) / 0.4); factor = lerp(1, 0.2, (1 - metallic) * porosity); albedo *= lerp(1, factor, wet); gloss = lerp(1, gloss, lerp(1, factor, 0.5 wet)).")
            .color("albedo", v3(0.5, 0.5, 0.5), "Dry albedo.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Dry roughness.")
            .r("metallic", F, f(0.0), (0.0, 1.0), "Metalness.")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness, 0 to 1.")
            .o("albedo", OV3, "Wet albedo.")
            .o("roughness", OF, "Wet roughness.").0,
        node("wet.puddle_mask", "Puddle mask", Wet, "Thesis puddles: blends a large puddle map with the road height, then puddle = saturate((water_level - blended) / softness). Also gives water depth for the output.")
            .r("puddle_map", F, f(0.5), (0.0, 1.0), "Large-scale puddle map (noise), 0 high, 1 low.")
            .r("height", F, f(0.0), (-1.0, 1.0), "Road height (ruts, cracks): negative is low.")
            .r("water_level", F, f(0.0), (0.0, 1.0), "Water level, 0 to 1.")
            .r("height_weight", F, f(0.5), (0.0, 1.0), "Share of the road height in the blend.")
            .r("softness", F, f(0.05), (0.001, 1.0), "Width of the puddle edge.")
            .o("mask", OF, "1 inside a puddle, 0 outside.")
            .o("depth", OF, "Water above the surface, normalised (max(0, level - blended)).").0,
        node("wet.puddle_surface", "Puddle surface", Wet, "Applies standing water: albedo = lerp(albedo, 0.8 albedo, puddle); roughness -> water roughness; the normal flattens towards the water surface.")
            .color("albedo", v3(0.5, 0.5, 0.5), "Albedo of the surface under the water.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Roughness of the surface.")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal of the surface.")
            .r("puddle", F, f(0.0), (0.0, 1.0), "Puddle mask.")
            .dir("water_normal", v3(0.0, 0.0, 1.0), "Tangent-space normal of the water (ripples, waves).")
            .r("water_roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water surface.")
            .o("albedo", OV3, "Albedo.")
            .o("roughness", OF, "Roughness.")
            .o("normal", OV3, "Tangent-space normal.").0,
        // ---- dynamic water ---------------------------------------------------
        node("water.ambient", "Ambient waves", Water, "Small wind-driven waves on standing water (thesis 4.4.1): four directional swells scrolled with the wind, added to the incoming normal. Height in mm; the normal is the road's tangent space (x across, y along the road).")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal to add the waves to.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the waves (wave displacement).")
            .r("scale", F, f(1.0), (0.05, 10.0), "Size of the waves: 1 gives wavelengths of about 0.3 to 0.9 m.")
            .r("speed", F, f(1.0), (0.0, 4.0), "How fast the waves travel, times their deep-water speed.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the waves.").only(SURFACE).0,
        node("water.ripples", "Rain ripples", Water, "Rings of the rain's drops on standing water: samples the runtime's ripple simulation (a wave-equation grid struck at the weather's drop flux), tiled over the road. A pixel that spans n x n cells sees their mean slope (1/n of it) and the rest as roughness. Flat where the simulation is off.")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal to add the ripples to.")
            .r("roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water without the ripples.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the rings.")
            .r("scale", F, f(1.0), (0.1, 10.0), "Size of the tile, times the simulation's.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the rings a pixel resolves.")
            .o("roughness", OF, "Roughness with the rings too fine for a pixel (their slopes' spread).").only(SURFACE).0,
        node("water.waves", "Puddle waves", Water, "Waves the cars' wheels push through standing water: samples the runtime's puddle simulation over the road in front of the camera. Flat outside it and where the simulation is off.")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal to add the waves to.")
            .r("roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water without the waves.")
            .r("strength", F, f(1.0), (0.0, 4.0), "Steepness of the waves.")
            .o("height", OF, "Surface height, mm.")
            .o("normal", OV3, "Tangent-space normal with the waves a pixel resolves.")
            .o("roughness", OF, "Roughness with the waves too fine for a pixel.").only(SURFACE).0,
        node("wet.fresnel_schlick", "Fresnel (Schlick)", Wet, "Schlick's approximation F = f0 + (1 - f0)(1 - cos)^5; water has f0 = 0.02 (IOR 1.33), so reflections rise steeply at grazing angles.")
            .r("f0", F, f(0.02), (0.0, 1.0), "Reflectance at normal incidence.")
            .dir("normal", v3(0.0, 1.0, 0.0), "World-space normal.")
            .dir("view_dir", v3(0.0, 1.0, 0.0), "World-space direction to the viewer.")
            .o("fresnel", OF, "Reflectance.").0,
        // ---- output ---------------------------------------------------------
        node(MATERIAL_OUTPUT, "Material output", Output, "The surface the runtime lights. Exactly one per material graph.")
            .color("base_color", v3(0.5, 0.5, 0.5), "Base colour (linear RGB).")
            .r("roughness", F, f(0.5), (0.0, 1.0), "Perceptual roughness.")
            .r("metallic", F, f(0.0), (0.0, 1.0), "Metalness.")
            .dir("normal", v3(0.0, 0.0, 1.0), "Tangent-space normal.")
            .i("emission", V3, v3(0.0, 0.0, 0.0), "Emitted radiance (linear RGB).")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness the runtime uses for rain effects.")
            .r("water_depth", F, f(0.0), (0.0, 1.0), "Standing water depth (puddle), normalised.").only(SURFACE).0,
        // ---- fields ---------------------------------------------------------
        node("field.uv", "Texture coordinates", Field, "Where the texel lies in the field, [0, 1) along each side (its centre).")
            .o("uv", OV2, "Texture coordinates.").only(FIELD).0,
        node("field.noise", "Tiling noise", Field, "fBm of value or gradient noise over the field that tiles: octave o has 2^o x scale cells across it (scale rounded to whole cells), amplitude gain^o; normalised to [0, 1]. Its seed derives from the bake's seed and its own.")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields (a field that tiles keeps the result tiling).")
            .r("scale", F, f(8.0), (1.0, 256.0), "Cells across the field at the first octave (whole cells: it tiles).")
            .r("gain", F, f(0.5), (0.0, 1.0), "Amplitude kept per octave (roughness).")
            .s("basis", SettingKind::Choice(&["gradient", "value"]), Setting::Text("gradient".into()), "Noise summed per octave.")
            .s("octaves", SettingKind::Int { min: 1, max: 12 }, Setting::Int(5), "Octaves summed.")
            .seed()
            .o("value", OF, "Noise in [0, 1].").helper().only(FIELD).0,
        node("field.cells", "Tiling cells", Field, "Cellular (Worley) noise over the field that tiles: scale x scale cells, each with a feature point jittered inside it. Gives the distance to the nearest point (in cells), the distance to the edge between the two nearest (F2 - F1: small along the edges, which makes cracks and stones) and the nearest cell's random value.")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("scale", F, f(8.0), (1.0, 256.0), "Cells across the field (whole cells: it tiles).")
            .r("jitter", F, f(1.0), (0.0, 1.0), "How far feature points stray from their cell's centre.")
            .seed()
            .o("distance", OF, "Distance to the nearest feature point, cells.")
            .o("edge", OF, "F2 - F1: distance to the nearest cell edge (0 on the edge), cells.")
            .o("cell", OF, "Random value of the nearest cell, [0, 1].").helper().only(FIELD).0,
        node("field.gradient", "Tiling gradient", Field, "A shape over the field that tiles: symmetric about the field's centre, so equal across opposite edges.")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .s("shape", SettingKind::Choice(&["ramp_u", "ramp_v", "radial", "square"]), Setting::Text("radial".into()), "ramp_u / ramp_v: 0 at the edges, 1 across the middle along u / v; radial: 0 at the centre, 1 at the edge midpoints (distance from the centre x 2); square: the same in the maximum norm.")
            .o("value", OF, "The shape's value.").only(FIELD).0,
        node("field.bricks", "Bricks", Field, "A running-bond brick (or paving-stone) pattern over the field that tiles: whole columns and rows, every other row shifted.")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("columns", F, f(4.0), (1.0, 128.0), "Bricks across the field (whole bricks).")
            .r("rows", F, f(8.0), (1.0, 128.0), "Rows down the field (whole rows).")
            .r("mortar", F, f(0.1), (0.0, 1.0), "Mortar width, in brick heights.")
            .r("offset", F, f(0.5), (0.0, 1.0), "Shift of every other row, in bricks.")
            .seed()
            .o("mask", OF, "1 on a brick, 0 in the mortar.")
            .o("edge", OF, "Distance to the brick's edge, in brick heights (0 on the edge).")
            .o("brick", OF, "Random value of the brick, [0, 1].").helper().only(FIELD).0,
        node("field.wheel_paths", "Wheel paths", Field, "The wheel paths of lanes that run along v, for worn roads: per lane two ruts (pressed down by the wheels, deepest under them), the tyre tracks in their middle (polished, rubber-stained) and the distance from the lane's centre line (where oil drips). The lanes wander sideways in whole waves down the field, so it tiles.")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("lanes", F, f(2.0), (1.0, 16.0), "Lanes across the field (whole lanes).")
            .r("track_width", F, f(0.51), (0.0, 1.0), "Distance between a lane's two wheel paths, in lane widths (1.8 m of a 3.5 m lane: 0.51).")
            .r("rut_width", F, f(0.17), (0.01, 1.0), "Width of a rut, in lane widths (the tyre track is half of it).")
            .r("wander", F, f(0.02), (0.0, 0.5), "How far the paths wander sideways, in lane widths.")
            .r("waves", F, f(2.0), (1.0, 64.0), "Sideways waves down the field (whole waves).")
            .seed()
            .o("rut", OF, "Rut depth: 0 on the crown, 1 at the bottom of a rut ((1 - d^2)^2 across it).")
            .o("track", OF, "Tyre track: 1 under the wheels, falling to 0 at half the rut's width.")
            .o("centre", OF, "Distance from the lane's centre line, in half lane widths (0 on it, 1 at the lane's edge).").helper().only(FIELD).0,
        node("field.patches", "Patches", Field, "Rectangles of repaired surface over the field that tiles (asphalt patches, utility cuts): in each of scale x scale cells, with a chance of amount, one axis-aligned patch of random width and height inside the cell, at least 0.05 cells from its edges (so that patches never touch, nor meet the field's edge).")
            .i("warp", V2, v2(0.0, 0.0), "Offset of the texture coordinates, in fields.")
            .r("scale", F, f(4.0), (1.0, 64.0), "Cells across the field (whole cells: it tiles).")
            .r("amount", F, f(0.3), (0.0, 1.0), "Chance that a cell has a patch.")
            .r("min_size", F, f(0.3), (0.0, 1.0), "Smallest side of a patch, in cells (at most 0.9).")
            .r("max_size", F, f(0.8), (0.0, 1.0), "Largest side of a patch, in cells (at most 0.9).")
            .seed()
            .o("mask", OF, "1 on a patch, 0 elsewhere.")
            .o("edge", OF, "Distance to the patch's edge, in cells (0 off a patch).")
            .o("tone", OF, "Random value of the patch (its shade), [0, 1] (0 off a patch).").helper().only(FIELD).0,
        node("field.levels", "Levels", Field, "Levels as in an image editor: [in_low, in_high] stretched to [0, 1], a midtone gamma, then mapped to [out_low, out_high], per component.")
            .i("value", T, f(0.5), "Input.")
            .i("in_low", F, f(0.0), "Input black point.")
            .i("in_high", F, f(1.0), "Input white point.")
            .r("gamma", F, f(1.0), (0.01, 10.0), "Midtone gamma (above 1 brightens).")
            .i("out_low", F, f(0.0), "Output black.")
            .i("out_high", F, f(1.0), "Output white.")
            .o("out", OT, "The adjusted value.").only(FIELD).0,
        node("field.histogram_scan", "Histogram scan", Field, "A threshold with a soft edge, per component, to cut masks out of noise: values above 1 - position go to 1, below to 0, over a ramp 1 - contrast wide centred there.")
            .i("value", T, f(0.5), "Input.")
            .r("position", F, f(0.5), (0.0, 1.0), "Where the cut lies: 0 keeps nothing, 1 keeps everything.")
            .r("contrast", F, f(0.5), (0.0, 1.0), "Hardness of the edge: 1 is a hard threshold, 0 a ramp over [0, 1].")
            .o("out", OT, "The mask.").only(FIELD).0,
        node("field.curves", "Curves", Field, "A tone curve through five points (x, y) in order of x, per component: below the first point its y, above the last its y, between two points linear or smooth (smoothstep) interpolation.")
            .i("value", T, f(0.5), "Input.")
            .i("p0", V2, v2(0.0, 0.0), "First point (x, y).")
            .i("p1", V2, v2(0.25, 0.25), "Second point.")
            .i("p2", V2, v2(0.5, 0.5), "Third point.")
            .i("p3", V2, v2(0.75, 0.75), "Fourth point.")
            .i("p4", V2, v2(1.0, 1.0), "Fifth point.")
            .s("interpolation", SettingKind::Choice(&["linear", "smooth"]), Setting::Text("linear".into()), "Between two points: straight, or eased in and out.")
            .o("out", OT, "The curve's value.").helper().only(FIELD).0,
        node("field.blend", "Blend", Field, "Blends a layer over a base with a blend mode and an opacity, per component (values in [0, 1]).")
            .i("base", T, f(0.0), "The base.")
            .i("layer", T, f(1.0), "The layer blended over it.")
            .r("opacity", F, f(1.0), (0.0, 1.0), "How much of the blend shows.")
            .s("mode", SettingKind::Choice(&["normal", "multiply", "screen", "overlay", "add", "subtract", "lighten", "darken"]), Setting::Text("normal".into()), "How the layer combines with the base.")
            .o("out", OT, "The blend.").only(FIELD).0,
        node("field.blur", "Blur", Field, "Gaussian blur of its input over the field (a filter: the input is baked in an earlier pass, read around the texel, wrapping at the edges so that a tiling input stays tiling). 7 x 7 taps spread over the radius.")
            .i("value", T, f(0.0), "What is blurred.")
            .r("radius", F, f(0.01), (0.0, 0.25), "Radius (about 3 sigma), in fields.")
            .o("out", OT, "The blurred value.").helper().only(FIELD).0,
        node("field.normal", "Height to normal", Field, "Tangent-space normal of a height over the field, from central differences of the neighbouring texels (a filter: the height is baked in an earlier pass; wraps at the edges). x along u, y along v, z up.")
            .i("height", F, f(0.0), "Height, 0 to 1.")
            .r("strength", F, f(1.0), (0.0, 100.0), "Steepness: at 1, a height step of 1 over 1/256 of the field tilts the normal by 45 degrees.")
            .o("normal", OV3, "Unit normal.")
            .o("encoded", OV3, "The normal as a colour, n * 0.5 + 0.5 (a normal map).").helper().only(FIELD).0,
        node("field.transform", "Transform", Field, "Tiles, rotates and offsets its input over the field (a filter: the input is baked in an earlier pass and read bilinearly, wrapping). Safe mode keeps a tiling input tiling: the tiling is rounded to whole repeats and the rotation to quarter turns.")
            .i("value", T, f(0.0), "What is transformed.")
            .r("tile", F, f(1.0), (0.05, 64.0), "Repeats of the input across the field.")
            .i("offset", V2, v2(0.0, 0.0), "Shift, in fields.")
            .r("rotation", F, f(0.0), (-360.0, 360.0), "Rotation, degrees counterclockwise.")
            .s("mode", SettingKind::Choice(&["safe", "free"]), Setting::Text("safe".into()), "safe: whole repeats and quarter turns, so that the result tiles; free: as given.")
            .o("out", OT, "The transformed input.").helper().only(FIELD).0,
        node("field.warp", "Warp", Field, "Displaces its input by a vector per texel (a filter: the input is baked in an earlier pass and read bilinearly at uv + intensity x vector, wrapping). A vector that tiles keeps a tiling input tiling.")
            .i("value", T, f(0.0), "What is warped.")
            .i("vector", V2, v2(0.0, 0.0), "Direction and amount per texel (a noise, a normal's xy; centred on 0).")
            .r("intensity", F, f(0.05), (0.0, 1.0), "Displacement for a vector of length 1, in fields.")
            .o("out", OT, "The warped input.").helper().only(FIELD).0,
        node("field.directional_blur", "Directional blur", Field, "Blurs its input along one direction (a filter: 9 bilinear taps, evenly weighted, centred on the texel, wrapping): streaks, brushed and dragged looks.")
            .i("value", T, f(0.0), "What is blurred.")
            .r("angle", F, f(90.0), (-360.0, 360.0), "Direction, degrees counterclockwise from +u (90: along v, down the road).")
            .r("length", F, f(0.02), (0.0, 0.5), "Length of the streak, in fields.")
            .o("out", OT, "The blurred input.").helper().only(FIELD).0,
        node("field.slope_blur", "Slope blur", Field, "Smears its input along a direction per texel, one-sided (a filter: 9 bilinear taps from the texel to uv + intensity x slope, evenly weighted, wrapping): fed a height's slope (a normal's xy), it drags the input downhill as rain and wear do.")
            .i("value", T, f(0.0), "What is smeared.")
            .i("slope", V2, v2(0.0, 0.0), "Direction per texel (a normal's xy: downhill).")
            .r("intensity", F, f(0.05), (0.0, 1.0), "Length of the smear for a slope of length 1, in fields.")
            .o("out", OT, "The smeared input.").helper().only(FIELD).0,
        node("field.edge_detect", "Edge detect", Field, "Where its input changes: the Sobel gradient's magnitude per component (a filter over the 3 x 3 texels around, wrapping), a step from 0 to 1 giving 1 at strength 1.")
            .i("value", T, f(0.0), "What is searched for edges.")
            .r("strength", F, f(1.0), (0.0, 16.0), "Gain: edges of a smaller step show at a higher strength.")
            .o("out", OT, "Edges, 0 to 1.").helper().only(FIELD).0,
        node("field.morphology", "Dilate / erode", Field, "Grows (dilate: the maximum) or shrinks (erode: the minimum) its input over a disc of the given radius, per component (a filter: 7 x 7 taps spread over the radius, those inside the disc, wrapping).")
            .i("value", T, f(0.0), "What is grown or shrunk.")
            .r("radius", F, f(0.01), (0.0, 0.25), "Radius, in fields.")
            .s("mode", SettingKind::Choice(&["dilate", "erode"]), Setting::Text("dilate".into()), "dilate: the maximum around; erode: the minimum.")
            .o("out", OT, "The grown or shrunk input.").helper().only(FIELD).0,
        node("field.distance", "Distance", Field, "Distance to the nearest texel of a mask (its first component at or above 0.5), as a share of the radius: 0 on the mask, 1 at the radius and beyond (a filter: 15 x 15 taps over a disc of the radius, wrapping; exact to a seventh of the radius).")
            .i("mask", F, f(0.0), "The mask.")
            .r("radius", F, f(0.05), (0.0, 0.5), "How far to search, in fields.")
            .o("distance", OF, "Distance to the mask over the radius, 0 to 1.").helper().only(FIELD).0,
        node(FIELD_OUTPUT, "Field output", Output, "One texture the bake writes: named (the file name), grey (the first component) or colour, 8 or 16 bits per channel or float. A field graph has one or more.")
            .i("value", T, f(0.0), "The texel's value: a scalar fills the colour channels, a vector fills them in order (alpha 1 where it has no fourth); in [0, 1] per channel for PNG, stored as it is (no gamma).")
            .s("name", SettingKind::OutputName, Setting::Text("out".into()), "Name of the output and of its file (letters, digits, _ and -).")
            .s("channels", SettingKind::Choice(&["grey", "rgb", "rgba"]), Setting::Text("grey".into()), "Channels written: grey takes the first component.")
            .s("bits", SettingKind::Choice(&["8", "16", "float"]), Setting::Text("8".into()), "Bits per channel: 8 or 16 (PNG, values clamped to [0, 1]) or float (OpenEXR, as they are). `bake --format` overrides it.")
            .only(FIELD).0,
        // ---- utility --------------------------------------------------------
        node(REROUTE, "Reroute", Utility, "A dot on a wire that passes its value on unchanged, to route wires tidily. The code generator links through it: it writes no code.")
            .i("in", T, f(0.0), "The value.")
            .o("out", OT, "The same value.").only(&Stage::EVERY).0,
        // ---- functions ------------------------------------------------------
        node(FUNCTION_OUTPUT, "Function output", Output, "One output of a function graph, named: the function's callers read it from the port of that name. A function has one or more; its parameters are its inputs.")
            .i("value", T, f(0.0), "The output's value (its type is the function output's type).")
            .s("name", SettingKind::Identifier, Setting::Text("out".into()), "Name of the output (an identifier).")
            .only(SURFACE).0,
        node(FUNCTION_CALL, "Function", Function, "Calls a function graph (its own .ron file, named by path relative to this graph's file): its inputs are the function's parameters, its outputs the function's outputs. The code generator writes the function once, as a WGSL function, however many nodes call it.")
            .s("path", SettingKind::FunctionPath, Setting::Text(String::new()), "The function graph file, relative to this graph's file.")
            .only(SURFACE).0,
        // ---- effect contexts ------------------------------------------------
        node("effect.spawn", "Spawn", Output, "Spawn context of an effect: how many particles are born per second, out of a fixed budget. Runs once per simulation step, or once per source of its emitter (each wheel of the cars, each lit light), where Source reads the source; the fractional part of rate x step carries over, so the same rate gives the same births at any frame rate.")
            .r("rate", F, f(100.0), (0.0, 1_000_000.0), "Particles born per second (per source of the emitter; not negative).")
            .r("per_event", F, f(1.0), (0.0, 1000.0), "Births per event of events_of (not negative): 0.25 takes one event in four, spread evenly over the step's events; 3 gives three per event. Read once a step (not per source).")
            .r("burst", F, f(0.0), (0.0, 100_000.0), "Births every step (per source of the emitter), besides the rate: 1 keeps one particle per source alive when it lives one step.")
            .s("capacity", SettingKind::Int { min: 1, max: MAX_CAPACITY }, Setting::Int(65_536), "Particle budget: most particles alive at once. Past it the oldest are replaced.")
            .s("step_hz", SettingKind::Int { min: 10, max: 480 }, Setting::Int(60), "Simulation steps per second (fixed, independent of the frame rate).")
            .s("prewarm_ms", SettingKind::Int { min: 0, max: 60_000 }, Setting::Int(0), "Milliseconds simulated before the first frame, so that a steady effect (rain) is already in its steady state.")
            .s("events_of", SettingKind::EffectName, Setting::Text(String::new()), "The effect (by name, earlier in the preset, at the same step rate) whose events spawn particles here (per_event each), besides the rate; empty for none. The new particle reads its event with Particle event.")
            .s("emitter", SettingKind::Choice(&["none", "wheels", "lights"]), Setting::Text("none".into()), "What spawn runs for: none: once a step; wheels: each wheel of the cars nearest the camera; lights: each lit street lamp, headlight and tail light nearest it. Source reads the one spawn runs for, and the one a particle was born from.")
            .only(&[Stage::Spawn]).0,
        node("effect.initialize", "Initialize", Output, "Initialize context: the attributes of a particle at its birth. Size, colour and custom are written only where an input is connected or set.")
            .i("position", V3, v3(0.0, 0.0, 0.0), "World position, m.")
            .i("velocity", V3, v3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .r("lifetime", F, f(1.0), (0.0, 60.0), "Seconds until the particle dies (if nothing kills it before).")
            .r("size", F, f(0.001), (0.0, 1.0), "Size (a drop's diameter), m.")
            .color("color", v3(1.0, 1.0, 1.0), "Colour (linear RGB).")
            .i("custom", PortType::Fixed(ValueType::Vec4), Value::Vec4([0.0; 4]), "A free attribute for the effect's own use.")
            .only(&[Stage::Initialize]).0,
        node("effect.update", "Update", Output, "Update context: runs per particle each simulation step. A connected input replaces the attribute; an unconnected one keeps it. Then the position moves by velocity x step, the age grows, and the particle dies when kill > 0.5 or its age passes its lifetime.")
            .i("velocity", V3, v3(0.0, 0.0, 0.0), "New velocity, m/s (forces act here).")
            .i("size", F, f(0.001), "New size, m.")
            .color("color", v3(1.0, 1.0, 1.0), "New colour.")
            .i("custom", PortType::Fixed(ValueType::Vec4), Value::Vec4([0.0; 4]), "New custom attribute.")
            .r("kill", F, f(0.0), (0.0, 1.0), "The particle dies this step where kill > 0.5 (a collision).")
            .r("event", F, f(0.0), (0.0, 1.0), "The particle raises the effect's event this step where event > 0.5 (a collision, a death): an effect that spawns on this one's events gets a particle for it, at its position.")
            .s("landings", SettingKind::Choice(&["none", "ripples"]), Setting::Text("none".into()), "none: the events are for other effects only; ripples: they are drops landing, and those on the road (below 0.25 m) in the ripple tile ahead of the camera strike the rain-ripple simulation where they land, with the energy of their diameter (custom.x in mm where positive, else size) and speed, in place of as many of its seeded drops (rings spread where the drawn drops land on standing water). Needs the event input.")
            .only(UPDATE).0,
        node("effect.output", "Output", Output, "Output context: how a live particle is drawn each frame, as a camera-facing quad stretched along `streak` (a motion-blurred streak) or, for a zero streak, a square. Blended over the lit scene before tone mapping, hidden behind geometry.")
            .i("color", V3, v3(1.0, 1.0, 1.0), "Radiance of the particle (linear RGB, the units of the lit scene).")
            .r("alpha", F, f(1.0), (0.0, 1.0), "Opacity where the particle covers the pixel fully.")
            .r("width", F, f(0.001), (0.0, 1.0), "Width, m. Thinner than a pixel, it is drawn a pixel wide with its opacity scaled down, so that it keeps its weight.")
            .i("streak", V3, v3(0.0, 0.0, 0.0), "World-space segment the particle covers behind its position (velocity x exposure).")
            .s("shape", SettingKind::Choice(&["streak", "soft"]), Setting::Text("streak".into()), "streak: a quad along `streak` with a soft edge across, colour blended by alpha; soft: a round blob `width` wide whose colour is radiance added (over a profile of mean 1) and alpha how much of what is behind it hides (a glow: alpha 0; a mist: both).")
            .only(&[Stage::Output]).0,
        // ---- particles ------------------------------------------------------
        node("particle.attributes", "Particle attributes", Particle, "The particle's attributes as the update or output context sees them.")
            .o("position", OV3, "World position, m.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("age", OF, "Seconds since birth.")
            .o("lifetime", OF, "Lifetime, s.")
            .o("age_fraction", OF, "age / lifetime, 0 to 1.")
            .o("size", OF, "Size, m (written by initialize or update).")
            .o("color", OV3, "Colour (written by initialize or update).")
            .o("custom", OV4, "The custom attribute (written by initialize or update).")
            .o("id", OF, "The particle's birth number (exact below 2^24).")
            .only(&[Stage::Update, Stage::Output]).0,
        node("particle.random", "Random", Particle, "Random numbers in [0, 1), stable per particle and seed: the same particle gets the same numbers on every machine and at every frame rate. `vary` per step gives new numbers each simulation step.")
            .o("value", OF, "One number.")
            .o("vector", OV3, "Three independent numbers.")
            .seed()
            .s("vary", SettingKind::Choice(&["particle", "step"]), Setting::Text("particle".into()), "particle: fixed for the particle's life; step: new each simulation step.")
            .only(PER_PARTICLE).0,
        node("particle.event", "Particle event", Particle, "The event a particle was born from (spawn's events_of): where the source particle was, its velocity, size and custom attribute. Zero for particles born from the rate.")
            .o("position", OV3, "The source particle's position, m.")
            .o("velocity", OV3, "Its velocity, m/s.")
            .o("size", OF, "Its size, m.")
            .o("custom", OV4, "Its custom attribute.")
            .o("from_event", OF, "1 when born from an event, else 0.")
            .only(&[Stage::Initialize]).0,
        node("particle.source", "Source", Particle, "The source of spawn's emitter: in spawn the one it runs for, in initialize the one the particle was born from (zero for none). A wheel: its road contact, velocity, travel direction, tyre width and radius, the outward side, and the water under it (texture + film + puddle, mm). A light: its position, velocity, spot axis, radiant intensity and cone.")
            .o("position", OV3, "A wheel's road contact or a light's position, m.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("speed", OF, "Speed, m/s.")
            .o("direction", OV3, "A wheel's travel direction; a spot light's axis (zero for omni lights).")
            .o("outward", OV3, "Horizontal unit vector from the car's centre line out past the wheel.")
            .o("width", OF, "Tyre width, m.")
            .o("radius", OF, "Wheel radius, m.")
            .o("water_depth", OF, "Water under the wheel, mm: held in the road texture (its mean depth x wetness) + the film above it + the puddle there.")
            .o("puddle_depth", OF, "The puddle's part of water_depth, mm.")
            .o("intensity", OV3, "A light's radiant intensity (linear RGB, the scene's units).")
            .o("cone", OF, "A spot light's cone cosine (-2 for omni lights).")
            .o("index", OF, "The source's index in this step's list.")
            .only(&[Stage::Spawn, Stage::Initialize]).0,
        node("effect.delta_time", "Delta time", Input, "The fixed simulation step, seconds.")
            .o("dt", OF, "Seconds per step.").only(SIMULATION).0,
        node("effect.camera", "Camera", Input, "The camera the effect is seen from: its position, its horizontal forward and right axes, its velocity and its exposure time.")
            .o("position", OV3, "World position, m.")
            .o("forward", OV3, "Horizontal unit vector along the view.")
            .o("right", OV3, "Horizontal unit vector to the right.")
            .o("velocity", OV3, "Velocity, m/s.")
            .o("exposure", OF, "Exposure time, s (motion blur of streaks).")
            .only(&Stage::EFFECT).0,
        node("effect.collision", "Collision", Force, "Whether the particle is at or below the scene's surfaces: the road, the kerbs and pavements, and the cars of the frame.")
            .i("position", V3, v3(0.0, 0.0, 0.0), "The point tested (the particle's position).")
            .o("hit", OF, "1 on or under a surface, else 0.")
            .o("height", OF, "Height of the top of what is under the point (road, kerb, pavement or a car), m.")
            .s("with", SettingKind::Choice(&["scene", "ground"]), Setting::Text("scene".into()), "scene: the ground and the cars; ground: the road, kerbs and pavements only (spray born at a wheel, under the car's body).")
            .only(&[Stage::Initialize, Stage::Update]).0,
        // ---- forces ---------------------------------------------------------
        node("force.gravity", "Gravity", Force, "velocity + (0, -g, 0) x step.")
            .i("velocity", V3, v3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .r("g", F, f(9.81), (0.0, 30.0), "Acceleration, m/s².")
            .o("velocity", OV3, "New velocity.").only(UPDATE).0,
        node("force.drag", "Drag", Force, "Relaxes velocity towards a target velocity (the air's motion plus terminal fall) with a time constant: v + (target - v)(1 - exp(-step / tau)).")
            .i("velocity", V3, v3(0.0, 0.0, 0.0), "Velocity, m/s.")
            .i("target", V3, v3(0.0, 0.0, 0.0), "Velocity the drag pulls towards, m/s.")
            .r("time_constant", F, f(0.5), (0.001, 10.0), "Seconds to close 63 % of the gap.")
            .o("velocity", OV3, "New velocity.").only(UPDATE).0,
        // ---- rain -----------------------------------------------------------
        node("rain.terminal_velocity", "Terminal velocity", Rain, "Fall speed of a raindrop in still air at sea level, Gunn & Kinzer (1949): their table, linear between points.")
            .r("diameter", F, f(1.0), (0.0, 8.0), "Drop diameter, mm.")
            .o("speed", OF, "Fall speed, m/s.").helper().0,
        node("rain.drop_diameter", "Drop diameter", Rain, "Samples a drop diameter from Marshall-Palmer N(D) = N0 exp(-Lambda D), Lambda = 4.1 R^-0.21, truncated to [min, max]. weight flux draws from N(D) v(D): the drops that cross a plane, which is how drops born at the top of a volume must be drawn for the volume to hold N(D).")
            .r("u", F, f(0.5), (0.0, 1.0), "A uniform random number.")
            .sizes()
            .o("diameter", OF, "Diameter, mm.")
            .s("weight", SettingKind::Choice(&["number", "flux"]), Setting::Text("flux".into()), "number: as the drops in a volume; flux: as the drops crossing a plane.")
            .helper().0,
        node("rain.drop_flux", "Drop flux", Rain, "Drops crossing a horizontal m² per second with diameters in [min, max]: the integral of N(D) v(D).")
            .sizes()
            .o("flux", OF, "Drops per m² per s.").helper().0,
        node("rain.drop_density", "Drop density", Rain, "Drops per m³ with diameters in [min, max]: N0 / Lambda (exp(-Lambda min) - exp(-Lambda max)).")
            .sizes()
            .o("density", OF, "Drops per m³.").helper().0,
        node("rain.container", "Rain container", Rain, "The thesis's rain container: a box that follows the camera (width across the view, depth along it from `near`, drops born at `top` and falling to the ground). Points are denser near the camera: the density falls linearly to far_density at the far end, and `scale` (1 / density) grows the drops there so the rain keeps its weight. `area` is the box's top area weighted by that density: spawn rate = drop flux x area keeps the volume at the physical drop density.")
            .i("u", V2, v2(0.5, 0.5), "Two uniform random numbers (across, along).")
            .r("width", F, f(10.0), (0.1, 200.0), "Width across the view, m.")
            .r("depth", F, f(12.0), (0.1, 400.0), "Depth along the view, m.")
            .r("near", F, f(-1.0), (-50.0, 50.0), "Where the box starts along the view from the camera, m (negative: behind it).")
            .r("top", F, f(6.0), (0.1, 100.0), "Height of the box's top above the road, m.")
            .r("far_density", F, f(0.25), (0.01, 1.0), "Density at the far end relative to the near end.")
            .o("position", OV3, "A point on the box's top, world space.")
            .o("scale", OF, "1 / relative density at that point.")
            .o("area", OF, "Density-weighted top area, m².")
            .helper().only(&[Stage::Spawn, Stage::Initialize]).0,
        node("rain.splash_fraction", "Splash fraction", Rain, "Fraction of the drops landing that splash, after the thesis (Table 4.4): 0.5 for light rain (2 mm/h and below), 0.33 for moderate (5 mm/h), 0.25 for heavy (10 mm/h and above), interpolated in log R between; 0 without rain. The weather model's splash probability is the same function.")
            .r("rain_rate", F, f(10.0), (0.0, 300.0), "Rain rate, mm/h.")
            .o("fraction", OF, "Splashing fraction, 0 to 1.").helper().0,
        node("rain.extinction", "Extinction", Rain, "Extinction coefficient of the air this frame, 1/m: the rain's drops (large-sphere extinction of the Marshall-Palmer distribution) plus the fog, as the weather model derives it.")
            .o("beta", OF, "Extinction, 1/m.").only(&Stage::EFFECT).0,
        node("spray.water", "Tyre water", Rain, "Water a tyre can throw, Flintsch et al.: M_w = v b WFD rho_w (kg/s), spent on the mechanisms in Flintsch's order: capillary adhesion (the first `capillary` mm of water: fine mist behind the tyre), tread pickup (up to `tread` mm: drops flung up and back), then bow and side waves (the rest: large drops, low and sideways). Thrown water fades in between the onset and full speeds (no measurable spray below about 48 km/h).")
            .r("speed", F, f(25.0), (0.0, 80.0), "Tyre speed, m/s.")
            .r("width", F, f(0.205), (0.05, 0.5), "Tyre width, m.")
            .r("depth", F, f(1.0), (0.0, 100.0), "Water depth under the tyre, mm.")
            .r("capillary", F, f(0.3), (0.0, 5.0), "Water depth capillary adhesion takes, mm.")
            .r("tread", F, f(1.0), (0.0, 10.0), "Water depth up to which tread pickup takes the rest, mm.")
            .r("onset_kmh", F, f(48.0), (0.0, 200.0), "Speed below which nothing is thrown, km/h.")
            .r("full_kmh", F, f(64.0), (0.0, 250.0), "Speed from which all the water is thrown, km/h.")
            .o("available", OF, "M_w: water under the tyre's path, kg/s.")
            .o("mist", OF, "Thrown by capillary adhesion, kg/s.")
            .o("tread_pickup", OF, "Thrown by tread pickup, kg/s.")
            .o("waves", OF, "Thrown by the bow and side waves, kg/s.").helper().0,
        node("light.glow", "Glow", Rain, "Glow of a point light seen through rain, after Sun et al. (2005): light scattered once on its way to the camera, whose share grows with the optical thickness T = beta d (strength T exp(-T)) and whose angular size grows with it; zero in clear air. Gives the halo's size at the light and its mean radiance over it.")
            .i("position", V3, v3(0.0, 5.0, 0.0), "The light's position.")
            .i("intensity", V3, v3(10.0, 10.0, 10.0), "Its radiant intensity (linear RGB).")
            .i("direction", V3, v3(0.0, 0.0, 0.0), "A spot's axis (zero: omni).")
            .r("cone", F, f(-2.0), (-2.0, 1.0), "A spot's cone cosine (-2: omni).")
            .r("beta", F, f(0.0), (0.0, 1.0), "Extinction coefficient, 1/m.")
            .r("spread", F, f(1.0), (0.0, 10.0), "Gain on the halo's angular size.")
            .o("radius", OF, "Halo radius at the light, m.")
            .o("radiance", OV3, "Mean radiance over the halo (linear RGB).")
            .helper().only(&[Stage::Output]).0,
        node("rain.drop_radiance", "Drop radiance", Rain, "Radiance of a raindrop, after Garg & Nayar: a drop refracts a wide view (about 165 degrees) of its surroundings, passing about 94 % of it, so it looks like the mean radiance around it, brighter than the background it covers. Here: 0.94 x (sky light + the irradiance of the lamps and headlights at the drop / pi).")
            .i("position", V3, v3(0.0, 1.0, 0.0), "The drop's world position.")
            .o("radiance", OV3, "Radiance, linear RGB.").helper().only(&[Stage::Output]).0,
    ];
    d.sort_by_key(|n| n.category);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_are_unique_and_documented() {
        let lib = library();
        let mut seen = std::collections::HashSet::new();
        for d in lib.defs() {
            assert!(seen.insert(d.kind), "duplicate kind {}", d.kind);
            assert!(!d.doc.is_empty(), "{} has no doc", d.kind);
            // a call's outputs are its function's
            assert!(
                !d.outputs.is_empty() || d.is_output() || d.kind == FUNCTION_CALL,
                "{} has no outputs",
                d.kind
            );
            for i in &d.inputs {
                assert!(!i.doc.is_empty(), "{}.{} has no doc", d.kind, i.name);
                if let PortType::Fixed(t) = i.ty {
                    assert_eq!(i.default.ty(), t, "{}.{} default type", d.kind, i.name);
                }
            }
        }
        assert!(lib.get(MATERIAL_OUTPUT).is_some());
    }

    #[test]
    fn search_finds_by_doc_and_category() {
        let lib = library();
        let hits: Vec<_> = lib.search("puddle").map(|d| d.kind).collect();
        assert!(hits.contains(&"wet.puddle_mask"));
        let hits: Vec<_> = lib.search("noise seed").map(|d| d.kind).collect();
        assert!(hits.contains(&"noise.fbm"), "{hits:?}");
    }
}
