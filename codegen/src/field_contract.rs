//! The contract between generated field modules and the baker.
//!
//! A field graph compiles to one function per output, `fn field_<i>(surface:
//! FieldInput) -> vec4<f32>`, and compute entry points that evaluate them at
//! every texel of a square bake and store each into its output texture
//! (storage, of the format [`storage_format`] gives), one square tile of the bake per dispatch (the
//! tile's texel `id` is the field's texel `origin + id`; large bakes run in
//! tiles). An entry point writes at most
//! [`OUTPUTS_PER_PASS`] outputs (the storage textures a stage may bind
//! everywhere), so a field with more outputs runs several passes.
//!
//! Bind groups: group [`FRAME_GROUP`] binding 0 is the `FieldFrame` uniform
//! below; group [`PARAMS_GROUP`] binding 0 the exposed parameters; group
//! [`OUTPUT_GROUP`] binding i output i.

use rainforge_graph::{Value, ValueType};
use serde::{Deserialize, Serialize};

/// Version of this contract.
pub const CONTRACT_VERSION: u32 = 1;
pub const FRAME_GROUP: u32 = 0;
pub const PARAMS_GROUP: u32 = 1;
pub const OUTPUT_GROUP: u32 = 2;
/// Texels per side of a workgroup.
pub const WORKGROUP: u32 = 8;
/// Most textures (outputs and intermediates) one entry point writes.
pub const OUTPUTS_PER_PASS: usize = 4;

/// One texture a field writes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldOutput {
    /// Its name (and file name).
    pub name: String,
    /// The output node.
    pub node: u32,
    /// `grey`, `rgb` or `rgba`.
    pub channels: String,
    /// `8`, `16` or `float`.
    pub bits: String,
    /// Its binding in [`OUTPUT_GROUP`].
    pub binding: u32,
    /// The storage texture's format ([`storage_format`]).
    pub format: String,
}

/// The storage format an output is baked into: 8 bits to `rgba8unorm`
/// (what is read back is what is written), grey at 16 bits or float to
/// `r32float`, colour at 16 bits or float to `rgba32float`.
pub fn storage_format(channels: &str, bits: &str) -> &'static str {
    match (bits, channels) {
        ("8", _) => "rgba8unorm",
        (_, "grey") => "r32float",
        _ => "rgba32float",
    }
}

/// A value a filter reads around the texel: baked whole (not in tiles) by
/// an earlier pass, into its own texture.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldIntermediate {
    /// The node and output port whose value it holds.
    pub node: u32,
    pub port: String,
    /// `r32float` for a scalar, `rgba32float` for a vector.
    pub format: String,
    /// Its number k: a pass writes it at binding
    /// [`WRITE_BINDING_OFFSET`] + k, and reads it at
    /// [`READ_BINDING_OFFSET`] + k.
    pub binding: u32,
}

/// Bindings of intermediates a pass writes start here (outputs take the
/// first).
pub const WRITE_BINDING_OFFSET: u32 = 100;
/// And where a pass reads them, here.
pub const READ_BINDING_OFFSET: u32 = 200;
/// Where the images of `field.image` nodes are bound (every pass binds them
/// all), one each in the order of [`FieldInterface::images`].
pub const IMAGE_BINDING_OFFSET: u32 = 300;

/// An image a field reads (a `field.image` node's file).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldImage {
    /// The node that reads it.
    pub node: u32,
    /// The file, relative to the graph's file.
    pub file: String,
    /// Whether its colour is sRGB-encoded (decoded to linear on upload).
    pub srgb: bool,
    /// Its binding in [`OUTPUT_GROUP`], from [`IMAGE_BINDING_OFFSET`]: a
    /// `texture_2d<f32>` of 32-bit floats (exact for 16-bit files), read
    /// with `textureLoad`.
    pub binding: u32,
}

/// One compute pass of a bake: its entry point, the outputs and
/// intermediates it writes and the intermediates it reads.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldPass {
    pub entry: String,
    /// Indices into [`FieldInterface::outputs`].
    pub outputs: Vec<usize>,
    /// Indices into [`FieldInterface::intermediates`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub writes: Vec<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reads: Vec<usize>,
}

/// What the baker needs to know of a field module, besides its parameters.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FieldInterface {
    pub outputs: Vec<FieldOutput>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub intermediates: Vec<FieldIntermediate>,
    /// The passes, in the order they run.
    pub passes: Vec<FieldPass>,
    pub workgroup: u32,
    /// The images the field reads (its `field.image` nodes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub images: Vec<FieldImage>,
}

/// Types and the frame binding every field module starts with.
pub const PRELUDE: &str = r#"// ---- rainforge field contract v1 --------------------------------------------
// What a field's functions receive at one texel.
struct FieldInput {
    uv: vec2<f32>, // the texel's centre, [0, 1) along each side
    texel: f32,    // side of a texel, in fields (1 / size)
    seed: u32,     // the bake's seed
    id: vec2<u32>, // the texel, 0 to size - 1 along each side
}

struct FieldFrame {
    size: u32,           // texels along each side of the field
    seed: u32,           // the bake's seed
    origin: vec2<u32>,   // the first texel of the tile this dispatch bakes
    tile: u32,           // texels along each side of the tile
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> rf_field_frame: FieldFrame;

fn rf_field_input(texel: vec2<u32>) -> FieldInput {
    let n = f32(rf_field_frame.size);
    return FieldInput((vec2<f32>(texel) + 0.5) / n, 1.0 / n, rf_field_frame.seed, texel);
}
"#;

/// The texel an output stores for a value of type `ty` (WGSL): a scalar
/// fills the colour channels, a vector fills them in order, alpha 1 where
/// it has no fourth component.
pub fn texel_of(atom: &str, ty: ValueType) -> String {
    match ty {
        ValueType::F32 => format!("vec4<f32>(vec3<f32>({atom}), 1.0)"),
        ValueType::Vec2 => format!("vec4<f32>({atom}, 0.0, 1.0)"),
        ValueType::Vec3 => format!("vec4<f32>({atom}, 1.0)"),
        ValueType::Vec4 => atom.to_string(),
    }
}

/// [`texel_of`] on the CPU.
pub fn texel_value(v: &Value) -> [f32; 4] {
    let c = v.components();
    match c.len() {
        1 => [c[0], c[0], c[0], 1.0],
        2 => [c[0], c[1], 0.0, 1.0],
        3 => [c[0], c[1], c[2], 1.0],
        _ => [c[0], c[1], c[2], c[3]],
    }
}
