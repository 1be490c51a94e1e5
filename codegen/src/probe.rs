//! Probes: generated code run on the GPU over a buffer of inputs, one pixel
//! per evaluation, so that what a node or a whole material computes can be
//! read back and compared with the reference evaluator
//! (`rainforge_graph::eval`), or shown as a preview.
//!
//! A probe is a fragment shader (derivatives exist only there) drawn over a
//! `width` x `height` target. Pixel `(x, y)` reads its `stride` input slots
//! from texels `(x * stride + slot, y)` of the `Rgba32Float` texture
//! `probe_in`, and pixel `i = y * width + x` writes one `vec4<f32>` per
//! output to `probe_out[i * outputs ..]`, a storage buffer; both in group
//! [`PROBE_GROUP`]. The first [`SURFACE_SLOTS`] input slots hold the
//! contract's `MaterialInput`, packed as [`pack_surface`] does; a node probe
//! then has one slot per node input (its components in `.x`, `.y`, ...).
//! Derivatives are those of the pixel quads: neighbouring pixels are
//! neighbouring evaluations.

use crate::{CompiledShader, contract, emit, helpers};
use rainforge_graph::analysis::output_port_type;
use rainforge_graph::document::Node;
use rainforge_graph::eval::Surface;
use rainforge_graph::library::{NodeDef, PortType};
use rainforge_graph::{MATERIAL_OUTPUT, ValueType};
use std::collections::BTreeSet;
use std::fmt::Write as _;

pub const PROBE_GROUP: u32 = 2;
pub const INPUT_BINDING: u32 = 0;
pub const OUTPUT_BINDING: u32 = 1;
/// The fragment entry point of every probe.
pub const ENTRY: &str = "fs_probe";
/// vec4 slots of the packed `MaterialInput`.
pub const SURFACE_SLOTS: usize = 5;
/// The texture binding name a node probe samples.
pub const PROBE_TEXTURE: &str = "probe";
/// The parameter a node probe's `input.parameter` reads.
pub const PROBE_PARAMETER: &str = "probe";

/// `MaterialInput` as [`SURFACE_SLOTS`] vec4s.
pub fn pack_surface(s: &Surface) -> [[f32; 4]; SURFACE_SLOTS] {
    [
        [
            s.world_position[0],
            s.world_position[1],
            s.world_position[2],
            s.time,
        ],
        [s.uv[0], s.uv[1], s.weather.wind[0], s.weather.wind[1]],
        [s.normal[0], s.normal[1], s.normal[2], s.weather.rain_rate],
        [
            s.view_dir[0],
            s.view_dir[1],
            s.view_dir[2],
            s.weather.wetness,
        ],
        [
            s.weather.water_level,
            s.weather.drop_scale,
            s.weather.splash_probability,
            0.0,
        ],
    ]
}

/// The vertex entry point of every probe: one triangle over the target.
pub const VERTEX_ENTRY: &str = "vs_probe";

const UNPACK: &str = r#"
@vertex
fn vs_probe(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32(i & 1u), f32(i >> 1u)) * 4.0 - 1.0;
    return vec4<f32>(p, 0.0, 1.0);
}
// Slot `slot` of pixel `p`: texel (p.x * stride + slot, p.y). A texture
// rather than a storage buffer: helper invocations (the quad neighbours that
// derivatives need) must see it, which software rasterisers do not promise
// for storage loads.
fn probe_load(p: vec2<u32>, stride: u32, slot: u32) -> vec4<f32> {
    return textureLoad(probe_in, vec2<u32>(p.x * stride + slot, p.y), 0);
}

fn probe_surface(p: vec2<u32>, stride: u32) -> MaterialInput {
    let s0 = probe_load(p, stride, 0u);
    let s1 = probe_load(p, stride, 1u);
    let s2 = probe_load(p, stride, 2u);
    let s3 = probe_load(p, stride, 3u);
    let s4 = probe_load(p, stride, 4u);
    return MaterialInput(s0.xyz, s1.xy, s2.xyz, s3.xyz, s0.w, Weather(s2.w, s3.w, s4.x, s1.zw, s4.y, s4.z));
}
"#;

fn bindings() -> String {
    format!(
        "\n// ---- probe --------------------------------------------------------------------\n\
         @group({PROBE_GROUP}) @binding({INPUT_BINDING}) var probe_in: texture_2d<f32>;\n\
         @group({PROBE_GROUP}) @binding({OUTPUT_BINDING}) var<storage, read_write> probe_out: array<vec4<f32>>;\n{UNPACK}"
    )
}

/// Appends the probe's bindings and its fragment entry point running `body`
/// with `p` (the pixel) and `pixel` (its index) in scope.
fn push_entry(wgsl: &mut String, width: u32, body: &str) {
    wgsl.push_str(&bindings());
    let _ = write!(
        wgsl,
        "\n@fragment\nfn {ENTRY}(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {{\n    \
         let p = vec2<u32>(position.xy);\n    \
         let pixel = p.y * {width}u + p.x;\n{body}    return vec4<f32>(0.0);\n}}\n"
    );
}

/// `expr` of type `ty` widened to a vec4 with zeros.
fn to_vec4(expr: &str, ty: ValueType) -> String {
    match ty {
        ValueType::F32 => format!("vec4<f32>({expr}, 0.0, 0.0, 0.0)"),
        ValueType::Vec2 => format!("vec4<f32>({expr}, 0.0, 0.0)"),
        ValueType::Vec3 => format!("vec4<f32>({expr}, 0.0)"),
        ValueType::Vec4 => expr.to_string(),
    }
}

/// A probe module and its buffer layout.
#[derive(Debug, Clone)]
pub struct Probe {
    pub wgsl: String,
    /// vec4 slots read per pixel.
    pub stride: usize,
    /// vec4 slots written per pixel.
    pub outputs: usize,
    /// For each output slot: its port and type (`None`: a component the
    /// input lacks, written as zero).
    pub output_types: Vec<(&'static str, Option<ValueType>)>,
}

/// A probe of one node kind with resolved type `t`: each input comes from
/// the input buffer (converted to its port type); an `input.parameter` node
/// reads parameter [`PROBE_PARAMETER`] of type `parameter` (group 1, binding
/// 0, a uniform struct with that one field); a `texture.sample` node samples
/// texture [`PROBE_TEXTURE`] (group 1, sampler at binding 1, texture at 2).
pub fn node_module(
    def: &NodeDef,
    node: &Node,
    t: ValueType,
    parameter: ValueType,
    width: u32,
) -> Option<Probe> {
    let mut node = node.clone();
    if def.kind == "input.parameter" {
        node.settings.insert(
            "name".into(),
            rainforge_graph::Setting::Text(PROBE_PARAMETER.into()),
        );
    }
    if def.kind == "texture.sample" {
        node.settings.insert(
            "texture".into(),
            rainforge_graph::Setting::Text(PROBE_TEXTURE.into()),
        );
    }
    let stride = SURFACE_SLOTS + def.inputs.len();
    let mut args = Vec::new();
    let mut body = String::new();
    for (i, input) in def.inputs.iter().enumerate() {
        let ty = match input.ty {
            PortType::Fixed(t) => t,
            PortType::Generic => t,
        };
        let swizzle = &"xyzw"[..ty.components()];
        let _ = writeln!(
            body,
            "    let a{i} = probe_load(p, {stride}u, {}u).{swizzle};",
            SURFACE_SLOTS + i
        );
        args.push(format!("a{i}"));
    }
    let code = crate::nodes::emit(def, &node, t, &args)?;
    let _ = writeln!(body, "    let v = {};", code.expr);
    let mut output_types = Vec::new();
    for (k, (port, access)) in code.access.iter().enumerate() {
        let ty = output_port_type(def, port, t, Some(parameter));
        let value = match ty {
            Some(ty) => to_vec4(&format!("v{access}"), ty),
            None => "vec4<f32>(0.0)".into(),
        };
        let _ = writeln!(
            body,
            "    probe_out[pixel * {}u + {k}u] = {value};",
            code.access.len()
        );
        output_types.push((*port, ty));
    }

    let mut wgsl = String::new();
    let _ = writeln!(wgsl, "// Probe of node kind {}.", def.kind);
    wgsl.push_str(contract::PRELUDE);
    if def.kind == "input.parameter" {
        let _ = writeln!(
            wgsl,
            "\nstruct MaterialParams {{\n    {}: {},\n}}\n@group({}) @binding({}) var<uniform> {}: MaterialParams;",
            emit::param_field(PROBE_PARAMETER),
            parameter.wgsl(),
            contract::MATERIAL_GROUP,
            contract::PARAMS_BINDING,
            emit::PARAMS
        );
    }
    if let Some(tex) = &code.texture {
        let _ = writeln!(
            wgsl,
            "\n@group({g}) @binding({}) var {}: sampler;\n@group({g}) @binding({}) var {}: texture_2d<f32>;",
            contract::SAMPLER_BINDING,
            emit::SAMPLER,
            contract::FIRST_TEXTURE_BINDING,
            emit::texture_var(tex),
            g = contract::MATERIAL_GROUP,
        );
    }
    let used: BTreeSet<&'static str> = code.helper.into_iter().collect();
    for h in helpers::closure(&used) {
        wgsl.push('\n');
        wgsl.push_str(h.code);
    }
    let body = format!(
        "    let {} = probe_surface(p, {stride}u);\n{body}",
        emit::SURFACE
    );
    push_entry(&mut wgsl, width, &body);
    Some(Probe {
        wgsl,
        stride,
        outputs: code.access.len(),
        output_types,
    })
}

/// A probe of a whole compiled material: its module with an entry point
/// that calls `material()` on the surface from the input buffer and writes
/// the `MaterialOutput` fields in the output node's input order, one slot
/// each. The material's own bindings (parameters, sampler, textures) stay
/// where its interface says.
pub fn material_module(compiled: &CompiledShader, width: u32) -> Probe {
    let def = rainforge_graph::library()
        .get(MATERIAL_OUTPUT)
        .expect("the library has a material output");
    let mut body = String::new();
    let mut output_types = Vec::new();
    for (k, input) in def.inputs.iter().enumerate() {
        let PortType::Fixed(ty) = input.ty else {
            unreachable!("material output ports have fixed types")
        };
        let _ = writeln!(
            body,
            "    probe_out[pixel * {}u + {k}u] = {};",
            def.inputs.len(),
            to_vec4(&format!("out.{}", input.name), ty)
        );
        output_types.push((input.name, Some(ty)));
    }
    let mut wgsl = compiled.wgsl.clone();
    let body = format!(
        "    let out = {}(probe_surface(p, {SURFACE_SLOTS}u));\n{body}",
        contract::MATERIAL_FUNCTION
    );
    push_entry(&mut wgsl, width, &body);
    Probe {
        wgsl,
        stride: SURFACE_SLOTS,
        outputs: def.inputs.len(),
        output_types,
    }
}
