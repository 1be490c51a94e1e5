//! The builder every category's file writes its nodes with, and the
//! names they share: ports, stages, values. Below the categories and the
//! registry in `mod.rs`.

pub(super) use crate::builtins::*;
pub(super) use crate::definition::Category::*;
pub(super) use crate::definition::*;
pub(super) use crate::document::Setting;
pub(super) use crate::types::{Value, ValueType};

/// Stands for a kind's evaluation until its file's is attached.
pub(super) fn no_evaluation(_: &Args) -> Vec<Value> {
    Vec::new()
}

/// Values for the evaluations (`f` serves both).
pub(super) fn v2(c: [f32; 2]) -> Value {
    Value::Vec2(c)
}
pub(super) fn v3(c: [f32; 3]) -> Value {
    Value::Vec3(c)
}

// ---------------------------------------------------------------------------
// Definitions. Small builder helpers keep each node to a few lines.

pub(super) struct B(pub(super) NodeDef);

pub(super) fn node(
    kind: &'static str,
    name: &'static str,
    category: Category,
    doc: &'static str,
) -> B {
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

pub(super) const SURFACE: &[Stage] = &[Stage::Surface];
pub(super) const FIELD: &[Stage] = &[Stage::Field];
pub(super) const PER_PARTICLE: &[Stage] = &[Stage::Initialize, Stage::Update, Stage::Output];
pub(super) const SIMULATION: &[Stage] = &[Stage::Spawn, Stage::Initialize, Stage::Update];
pub(super) const UPDATE: &[Stage] = &[Stage::Update];

/// Noise nodes scale their coordinates before the helper call.
pub(super) const UV_SCALE: ConstRule = ConstRule::FiniteProduct {
    a: "uv",
    b: "scale",
};
pub(super) const T: PortType = PortType::Generic;
pub(super) const F: PortType = PortType::Fixed(ValueType::F32);
pub(super) const V2: PortType = PortType::Fixed(ValueType::Vec2);
pub(super) const V3: PortType = PortType::Fixed(ValueType::Vec3);
pub(super) const OF: OutputType = OutputType::Fixed(ValueType::F32);
pub(super) const OV2: OutputType = OutputType::Fixed(ValueType::Vec2);
pub(super) const OV3: OutputType = OutputType::Fixed(ValueType::Vec3);
pub(super) const OV4: OutputType = OutputType::Fixed(ValueType::Vec4);
pub(super) const OT: OutputType = OutputType::Generic;

pub(super) fn f(x: f32) -> Value {
    Value::F32(x)
}
pub(super) fn vec2(x: f32, y: f32) -> Value {
    Value::Vec2([x, y])
}
pub(super) fn vec3(x: f32, y: f32, z: f32) -> Value {
    Value::Vec3([x, y, z])
}

impl B {
    /// A rain rate and a range of drop diameters.
    pub(super) fn sizes(self) -> B {
        self.r("rain_rate", F, f(10.0), (0.0, 300.0), "Rain rate, mm/h.")
            .r("min", F, f(0.5), (0.05, 8.0), "Smallest diameter, mm.")
            .r("max", F, f(6.0), (0.05, 8.0), "Largest diameter, mm.")
    }
    /// What the node's preview shows where the CPU cannot follow the GPU.
    pub(super) fn preview_note(mut self, note: &'static str) -> B {
        self.0.preview_note = Some(note);
        self
    }
    /// Where the node may be used.
    pub(super) fn only(mut self, stages: &'static [Stage]) -> B {
        self.0.stages = stages;
        self
    }
    pub(super) fn rule(mut self, rule: ConstRule) -> B {
        self.0.rules.push(rule);
        self
    }
    /// The node's code calls a helper function: never a constant expression.
    pub(super) fn helper(mut self) -> B {
        self.0.const_expr = false;
        self
    }
    pub(super) fn i(
        mut self,
        name: &'static str,
        ty: PortType,
        default: Value,
        doc: &'static str,
    ) -> B {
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
    pub(super) fn r(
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
    pub(super) fn color(mut self, name: &'static str, default: Value, doc: &'static str) -> B {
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
    pub(super) fn dir(mut self, name: &'static str, default: Value, doc: &'static str) -> B {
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
    pub(super) fn o(mut self, name: &'static str, ty: OutputType, doc: &'static str) -> B {
        self.0.outputs.push(OutputDef { name, ty, doc });
        self
    }
    pub(super) fn seed(mut self) -> B {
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
    pub(super) fn s(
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

pub(super) fn unary(kind: &'static str, name: &'static str, doc: &'static str) -> NodeDef {
    node(kind, name, Category::Math, doc)
        .i("x", T, f(0.0), "Input value.")
        .o("out", OT, "Result, per component.")
        .0
}

pub(super) fn binary(
    kind: &'static str,
    name: &'static str,
    a: f32,
    b: f32,
    doc: &'static str,
) -> NodeDef {
    node(kind, name, Category::Math, doc)
        .i("a", T, f(a), "First operand.")
        .i("b", T, f(b), "Second operand.")
        .o("out", OT, "Result, per component.")
        .0
}
