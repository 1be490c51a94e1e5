//! The node kinds, one file per category: each file defines its nodes
//! (ports, defaults, ranges, docs, version) and what each computes on the
//! CPU, side by side. The WGSL of each kind is in the file of the same name
//! under `codegen/src/nodes/`.
//!
//! To add a node kind: add its definition to `definitions` and its
//! evaluation to `eval` in its category's file here, its code to `emit` in
//! the same file of the code generator, and a test. The library refuses,
//! when it is built, a kind without an evaluation, naming it.

use crate::builtins::*;
use crate::definition::Category::*;
use crate::definition::*;
use crate::document::Setting;
use crate::types::{Value, ValueType};

mod constant;
mod field;
mod force;
mod function;
mod input;
mod lens;
mod math;
mod noise;
mod normal;
mod output;
mod particle;
mod rain;
mod road;
mod texture;
mod utility;
mod vector;
mod water;
mod wet;

pub use field::{field_seed, period};
pub use force::{KERB_AND_PAVEMENT, KERB_HEIGHT, ROAD_HALF_WIDTH, ground_height};
pub use lens::{LENS_MERGE, LENS_OUTPUT, is_lens_effect};
pub use noise::{cellular, fbm, gradient_noise, value_noise};
pub use particle::random4;

type Definitions = fn() -> Vec<NodeDef>;
type Evaluations = fn(&str) -> Option<EvalFn>;

/// The category files, in library order.
const CATEGORIES: &[(&str, Definitions, Evaluations)] = &[
    ("input", input::definitions, input::eval),
    ("constant", constant::definitions, constant::eval),
    ("math", math::definitions, math::eval),
    ("vector", vector::definitions, vector::eval),
    ("noise", noise::definitions, noise::eval),
    ("road", road::definitions, road::eval),
    ("normal", normal::definitions, normal::eval),
    ("texture", texture::definitions, texture::eval),
    ("wet", wet::definitions, wet::eval),
    ("water", water::definitions, water::eval),
    ("particle", particle::definitions, particle::eval),
    ("force", force::definitions, force::eval),
    ("rain", rain::definitions, rain::eval),
    ("lens", lens::definitions, lens::eval),
    ("field", field::definitions, field::eval),
    ("function", function::definitions, function::eval),
    ("utility", utility::definitions, utility::eval),
    ("output", output::definitions, output::eval),
];

/// Every node definition, in library order (by category, then as listed),
/// each with its evaluation.
///
/// # Panics
/// On a kind without an evaluation in its file, naming both.
pub(crate) fn definitions() -> Vec<NodeDef> {
    let mut all = Vec::new();
    for (file, definitions, eval) in CATEGORIES {
        for mut d in definitions() {
            d.eval = eval(d.kind).unwrap_or_else(|| {
                panic!(
                    "node kind {} has no evaluation in graph/src/nodes/{file}.rs",
                    d.kind
                )
            });
            all.push(d);
        }
    }
    all.sort_by_key(|n| n.category);
    all
}

/// Stands for a kind's evaluation until its file's is attached.
fn no_evaluation(_: &Args) -> Vec<Value> {
    Vec::new()
}

/// Values for the evaluations (`f` serves both).
fn v2(c: [f32; 2]) -> Value {
    Value::Vec2(c)
}
fn v3(c: [f32; 3]) -> Value {
    Value::Vec3(c)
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
        eval: no_evaluation,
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
        preview_note: None,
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
fn vec2(x: f32, y: f32) -> Value {
    Value::Vec2([x, y])
}
fn vec3(x: f32, y: f32, z: f32) -> Value {
    Value::Vec3([x, y, z])
}

impl B {
    /// A rain rate and a range of drop diameters.
    fn sizes(self) -> B {
        self.r("rain_rate", F, f(10.0), (0.0, 300.0), "Rain rate, mm/h.")
            .r("min", F, f(0.5), (0.05, 8.0), "Smallest diameter, mm.")
            .r("max", F, f(6.0), (0.05, 8.0), "Largest diameter, mm.")
    }
    /// What the node's preview shows where the CPU cannot follow the GPU.
    fn preview_note(mut self, note: &'static str) -> B {
        self.0.preview_note = Some(note);
        self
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

#[cfg(test)]
mod tests {
    #[test]
    fn every_kind_lives_in_its_categorys_file_with_an_evaluation() {
        // building the library attaches every kind's evaluation, or panics
        // naming the kind and its file
        let lib = crate::library::library();
        let mut files = 0;
        for (file, definitions, _) in super::CATEGORIES {
            for d in definitions() {
                files += 1;
                assert_eq!(d.category.id(), *file, "{} is defined in {file}.rs", d.kind);
            }
        }
        assert_eq!(files, lib.defs().len());
    }
}
