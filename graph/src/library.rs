//! The node library: every node kind rainforge knows, defined here and only
//! here (ports, defaults, ranges, docs, version). How a kind is turned into
//! shader code lives in the code generator, keyed by the kind id; the
//! definition says *what* a node is, the generator says *how* it runs.

use crate::document::Setting;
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
    Output,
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

/// The kind id of the material output node.
pub const MATERIAL_OUTPUT: &str = "output.material";

/// All node definitions, in library order (by category, then as listed).
pub struct Library {
    defs: Vec<NodeDef>,
    by_kind: HashMap<&'static str, usize>,
}

impl Library {
    pub fn get(&self, kind: &str) -> Option<&NodeDef> {
        self.by_kind.get(kind).map(|&i| &self.defs[i])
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
    })
}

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
            .o("uv", OV2, "Texture coordinates.").0,
        node("input.world_position", "World position", Input, "Position of the shaded point in world space, metres (y up).")
            .o("position", OV3, "World-space position.").0,
        node("input.normal", "Normal", Input, "Geometric normal of the surface, world space, unit length.")
            .o("normal", OV3, "World-space normal.").0,
        node("input.view_dir", "View direction", Input, "Unit vector from the shaded point towards the camera, world space.")
            .o("view_dir", OV3, "Direction to the viewer.").0,
        node("input.time", "Time", Input, "Animation time in seconds.")
            .o("time", OF, "Seconds.").0,
        node("input.weather", "Weather", Input, "The weather block driven by the rain-control model: rain rate, surface wetness, water level and wind.")
            .o("rain_rate", OF, "Rain rate in mm/h.")
            .o("wetness", OF, "Surface wetness, 0 dry to 1 drenched.")
            .o("water_level", OF, "Standing-water level, 0 none to 1 full puddles.")
            .o("wind", OV2, "Wind velocity over the ground (x, z), m/s.").0,
        node("input.parameter", "Parameter", Input, "Reads an exposed parameter of the graph; the runtime sets it as a uniform without recompiling.")
            .s("name", SettingKind::ParameterName, Setting::Text(String::new()), "Name of the exposed parameter.")
            .o("value", OutputType::Parameter, "The parameter's value.").0,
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
            .o("mask", OF, "1 on paint, 0 on asphalt, anti-aliased.").0,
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
            .o("normal", OV3, "Tangent-space unit normal.").0,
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
            .o("a", OF, "Alpha.").0,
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
            .r("water_depth", F, f(0.0), (0.0, 1.0), "Standing water depth (puddle), normalised.").0,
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
            assert!(
                !d.outputs.is_empty() || d.is_output(),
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
