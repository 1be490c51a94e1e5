//! Compiles a rainforge graph to a WGSL module that naga has validated.
//!
//! Passes, in order:
//! 1. **analyse** the document (graph crate): structure, cycles, types with
//!    implicit conversions; prune to what the material output uses;
//! 2. **order** the used nodes depth-first from the output, inputs in
//!    definition order, so the order depends on structure only;
//! 3. **share** identical subexpressions: two nodes of the same kind, settings
//!    and arguments become one value;
//! 4. **name** values by their position in that order (`v3_mul`), never by
//!    node id or file order;
//! 5. **emit** the contract prelude, the parameter uniform block and texture
//!    bindings, the helpers used (each once), `material()` and the G-buffer
//!    entry point;
//! 6. **validate** the whole module with naga; an error is mapped back through
//!    the source map to the node whose line it points at.
//!
//! Other targets (SPIR-V, GLSL, HLSL, MSL) are written from the validated
//! naga module, so nothing unvalidated reaches a back-end.

pub mod contract;
pub mod effect_contract;
mod emit;
pub mod field_contract;
mod generate;
mod helpers;
mod nodes;

use rainforge_graph::analysis::GraphError;
use rainforge_graph::document::{Graph, NodeId};
use rainforge_graph::library::Library;
use rainforge_graph::{Value, ValueType};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::ops::Range;
use std::time::{Duration, Instant};

pub use emit::{decimal, literal};
pub mod host;
pub mod probe;
pub mod ray;

/// Why a graph did not compile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// The graph itself is invalid.
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Graph(Vec<GraphError>),
    /// naga refused the generated module. `nodes` are the nodes whose code
    /// the error points at (empty when naga gave no usable location).
    #[error("{message}")]
    Shader {
        nodes: Vec<NodeId>,
        message: String,
        rendered: String,
    },
    /// A back-end could not write the target language.
    #[error("writing {target}: {message}")]
    Backend { target: Target, message: String },
}

impl CompileError {
    /// Every node the error names.
    pub fn nodes(&self) -> Vec<NodeId> {
        match self {
            CompileError::Graph(errors) => {
                let mut seen = BTreeSet::new();
                errors
                    .iter()
                    .flat_map(|e| e.nodes())
                    .filter(|n| seen.insert(*n))
                    .collect()
            }
            CompileError::Shader { nodes, .. } => nodes.clone(),
            CompileError::Backend { .. } => vec![],
        }
    }
}

/// Output languages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Target {
    Wgsl,
    SpirV,
    Glsl,
    Hlsl,
    Msl,
}

impl Target {
    pub fn name(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::SpirV => "spirv",
            Target::Glsl => "glsl",
            Target::Hlsl => "hlsl",
            Target::Msl => "msl",
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One field of the material's parameter uniform block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UniformField {
    /// The parameter's name in the graph.
    pub name: String,
    /// The field's name in WGSL.
    pub wgsl_name: String,
    pub ty: ValueType,
    /// Byte offset in the block.
    pub offset: u32,
    pub size: u32,
    pub default: Value,
    pub range: Option<(f32, f32)>,
    pub doc: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UniformBlock {
    pub group: u32,
    pub binding: u32,
    pub struct_name: String,
    /// Size of the block in bytes.
    pub size: u32,
    pub fields: Vec<UniformField>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TextureBinding {
    pub name: String,
    pub group: u32,
    pub binding: u32,
}

/// What the runtime must bind to run the module.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interface {
    pub contract_version: u32,
    pub entry_point: String,
    pub gbuffer_targets: u32,
    pub uniforms: Option<UniformBlock>,
    /// The sampler binding, when the material samples textures.
    pub sampler: Option<(u32, u32)>,
    pub textures: Vec<TextureBinding>,
    /// What an effect module needs besides (its budget, step, entry points);
    /// `None` for materials.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effect: Option<effect_contract::EffectInterface>,
    /// What a field module writes and in which passes; `None` for the
    /// other kinds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<field_contract::FieldInterface>,
    /// The water simulations the module samples (names of [`SIMULATIONS`]),
    /// so the runtime runs those and no others.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub simulations: Vec<String>,
    /// Whether the module reads the scene surface's own material
    /// (`input.surface`: group [`contract::SURFACE_GROUP`], bound per draw).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub surface: bool,
}

/// The runtime's water simulations a material may sample: (name, the WGSL
/// helper of the node that samples it). The interface lists a simulation
/// when a node of the graph (or of a function it calls) needs its helper,
/// whatever the functions of the module are called.
pub const SIMULATIONS: [(&str, &str); 2] = [
    ("ripples", "rf_water_ripples"),
    ("puddle_waves", "rf_water_waves"),
];

impl Interface {
    pub fn to_ron(&self) -> String {
        let mut s = ron::ser::to_string_pretty(
            self,
            ron::ser::PrettyConfig::new().indentor("    ".to_string()),
        )
        .expect("an interface always serialises");
        s.push('\n');
        s
    }
}

/// Figures about one compilation.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Nodes the output uses.
    pub nodes: usize,
    /// Values emitted after sharing identical subexpressions.
    pub values: usize,
    /// naga expressions in `material()` and the helpers it calls.
    pub naga_expressions: usize,
    /// Texture samples in `material()`.
    pub texture_samples: usize,
    /// Lines of WGSL.
    pub lines: usize,
}

/// Time spent per pass.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    /// Our passes: analysis, ordering, sharing, naming, emission.
    pub passes: Duration,
    /// naga's parse of the generated module.
    pub naga_parse: Duration,
    /// naga's validation of it.
    pub naga_validate: Duration,
}

/// A span of the WGSL text and the nodes whose code it is.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceSpan {
    pub range: Range<usize>,
    pub nodes: Vec<NodeId>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceMap {
    pub spans: Vec<SourceSpan>,
}

impl SourceMap {
    /// The nodes whose code covers byte `offset`.
    pub fn nodes_at(&self, offset: usize) -> &[NodeId] {
        self.spans
            .iter()
            .find(|s| s.range.contains(&offset))
            .map(|s| s.nodes.as_slice())
            .unwrap_or(&[])
    }

    /// The spans a node generated (for highlighting in the editor).
    pub fn spans_of(&self, node: NodeId) -> impl Iterator<Item = Range<usize>> + '_ {
        self.spans
            .iter()
            .filter(move |s| s.nodes.contains(&node))
            .map(|s| s.range.clone())
    }
}

/// A compiled material.
#[derive(Debug, Clone)]
pub struct CompiledShader {
    pub wgsl: String,
    pub interface: Interface,
    pub stats: Stats,
    pub source_map: SourceMap,
    pub timings: Timings,
    /// Problems in nodes the output does not use.
    pub warnings: Vec<GraphError>,
    module: naga::Module,
    info: naga::valid::ModuleInfo,
}

/// Options of a compilation.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Shown as the file name in rendered naga diagnostics.
    pub source_name: Option<String>,
}

/// Compiles a graph against the built-in library.
/// The WGSL of the named shared helpers and of those they depend on, in
/// emission order: for a runtime shader that shades as a node does (the
/// planar reflection's wet surfaces call `rf_wet_porous`, the
/// `wet.porous` node's function).
pub fn helper_source(names: &[&'static str]) -> String {
    let used: std::collections::BTreeSet<&'static str> = names.iter().copied().collect();
    helpers::closure(&used)
        .iter()
        .map(|h| h.code)
        .collect::<Vec<_>>()
        .join("\n")
}

pub fn compile(graph: &Graph) -> Result<CompiledShader, CompileError> {
    compile_with(graph, rainforge_graph::library(), &Options::default())
}

/// Compiles a graph against a library.
pub fn compile_with(
    graph: &Graph,
    lib: &Library,
    options: &Options,
) -> Result<CompiledShader, CompileError> {
    let start = Instant::now();
    // reroutes write no code: their wires are linked through
    let linked = rainforge_graph::ops::without_reroutes(graph);
    let graph = linked.as_ref().unwrap_or(graph);
    let analysis = rainforge_graph::analyze(graph, lib);
    let blocking: Vec<GraphError> = analysis.blocking_errors().into_iter().cloned().collect();
    if !blocking.is_empty() {
        return Err(CompileError::Graph(blocking));
    }
    let generated = generate::generate(graph, lib, &analysis);
    let passes = start.elapsed();

    let t = Instant::now();
    let module = naga::front::wgsl::parse_str(&generated.wgsl).map_err(|e| {
        let nodes = e
            .labels()
            .flat_map(|(span, _)| nodes_for(&generated.source_map, span))
            .collect();
        shader_error(
            nodes,
            e.message().to_string(),
            e.emit_to_string_with_path(&generated.wgsl, &source_path(options)),
        )
    })?;
    let naga_parse = t.elapsed();
    let t = Instant::now();
    let info = validator().validate(&module).map_err(|e| {
        let nodes = e
            .spans()
            .flat_map(|(span, _)| nodes_for(&generated.source_map, *span))
            .collect();
        shader_error(
            nodes,
            describe_validation(e.as_inner()),
            e.emit_to_string_with_path(&generated.wgsl, &source_path(options)),
        )
    })?;
    let naga_validate = t.elapsed();

    let mut interface = generated.interface;
    // offsets as naga laid the block out: the truth the runtime must match
    if let Some(block) = &mut interface.uniforms
        && let Some(ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(block.struct_name.as_str()))
        && let naga::TypeInner::Struct { members, span } = &ty.1.inner
    {
        block.size = *span;
        for (f, m) in block.fields.iter_mut().zip(members) {
            debug_assert_eq!(f.offset, m.offset, "uniform layout of {}", f.name);
            f.offset = m.offset;
        }
    }
    let mut stats = generated.stats;
    let (exprs, samples) = count_expressions(&module);
    stats.naga_expressions = exprs;
    stats.texture_samples = samples;
    stats.lines = generated.wgsl.lines().count();
    Ok(CompiledShader {
        wgsl: generated.wgsl,
        interface,
        stats,
        source_map: generated.source_map,
        timings: Timings {
            passes,
            naga_parse,
            naga_validate,
        },
        warnings: analysis.warnings().into_iter().cloned().collect(),
        module,
        info,
    })
}

/// Our passes alone (analysis through emission), without naga; for
/// benchmarks that split the cost. The text it returns is unvalidated.
#[doc(hidden)]
pub fn passes_only(graph: &Graph) -> Result<String, CompileError> {
    let lib = rainforge_graph::library();
    let analysis = rainforge_graph::analyze(graph, lib);
    let blocking: Vec<GraphError> = analysis.blocking_errors().into_iter().cloned().collect();
    if !blocking.is_empty() {
        return Err(CompileError::Graph(blocking));
    }
    Ok(generate::generate(graph, lib, &analysis).wgsl)
}

fn source_path(options: &Options) -> String {
    options
        .source_name
        .clone()
        .unwrap_or_else(|| "material.wgsl".into())
}

fn shader_error(mut nodes: Vec<NodeId>, message: String, rendered: String) -> CompileError {
    let mut seen = BTreeSet::new();
    nodes.retain(|n| seen.insert(*n));
    CompileError::Shader {
        nodes,
        message,
        rendered,
    }
}

fn nodes_for(map: &SourceMap, span: naga::Span) -> Vec<NodeId> {
    span.to_range()
        .map(|r| map.nodes_at(r.start).to_vec())
        .unwrap_or_default()
}

/// naga's validation messages name internal handles; say what they mean.
fn describe_validation(e: &naga::valid::ValidationError) -> String {
    use std::error::Error;
    let mut msg = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        write!(msg, ": {s}").ok();
        source = s.source();
    }
    msg
}

fn validator() -> naga::valid::Validator {
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
}

/// Expressions in `material()` (a field's pass functions) plus every
/// function it calls, and texture samples among them.
fn count_expressions(module: &naga::Module) -> (usize, usize) {
    let mut todo: Vec<naga::Handle<naga::Function>> = module
        .functions
        .iter()
        .filter(|(_, f)| {
            f.name.as_deref() == Some(contract::MATERIAL_FUNCTION)
                || f.name
                    .as_deref()
                    .is_some_and(|n| n.starts_with("field_pass_"))
        })
        .map(|(h, _)| h)
        .collect();
    let mut seen = BTreeSet::new();
    let (mut exprs, mut samples) = (0, 0);
    while let Some(h) = todo.pop() {
        if !seen.insert(h) {
            continue;
        }
        let f = &module.functions[h];
        exprs += f.expressions.len();
        for (_, e) in f.expressions.iter() {
            if matches!(e, naga::Expression::ImageSample { .. }) {
                samples += 1;
            }
        }
        collect_calls(&f.body, &mut todo);
    }
    (exprs, samples)
}

fn collect_calls(block: &naga::Block, out: &mut Vec<naga::Handle<naga::Function>>) {
    for s in block.iter() {
        match s {
            naga::Statement::Call { function, .. } => out.push(*function),
            naga::Statement::Block(b) => collect_calls(b, out),
            naga::Statement::If { accept, reject, .. } => {
                collect_calls(accept, out);
                collect_calls(reject, out);
            }
            naga::Statement::Loop {
                body, continuing, ..
            } => {
                collect_calls(body, out);
                collect_calls(continuing, out);
            }
            naga::Statement::Switch { cases, .. } => {
                cases.iter().for_each(|c| collect_calls(&c.body, out))
            }
            _ => {}
        }
    }
}

/// Text from a document (names, docs, labels) made safe to stand inside a
/// WGSL line comment: every character that WGSL takes as a line break (LF,
/// VT, FF, CR, NEL, LINE SEPARATOR, PARAGRAPH SEPARATOR), NUL and every other
/// control character, and the bidirectional overrides that make code read
/// differently from how it parses, become a space; `*/` is broken up in case
/// the text ever lands in a block comment. Everything generated goes through
/// here.
pub fn comment_text(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| {
            let bidi = matches!(c, '\u{200E}' | '\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}');
            if c.is_control() || bidi || matches!(c, '\u{2028}' | '\u{2029}') {
                ' '
            } else {
                c
            }
        })
        .collect();
    while out.contains("*/") || out.contains("/*") {
        out = out.replace("*/", "* /").replace("/*", "/ *");
    }
    out
}

impl CompiledShader {
    /// Writes the module in another language, from the validated module:
    /// a material's fragment entry point, or every entry point of an effect
    /// or a field (GLSL holds one entry point per file: use
    /// [`CompiledShader::emit_entry`]).
    pub fn emit(&self, target: Target) -> Result<Vec<u8>, CompileError> {
        self.emit_entry(target, None)
    }

    /// The entry points of the module, with their stages.
    pub fn entry_points(&self) -> Vec<(String, naga::ShaderStage)> {
        self.module
            .entry_points
            .iter()
            .map(|e| (e.name.clone(), e.stage))
            .collect()
    }

    /// Writes the module in another language; `entry` picks one entry point
    /// (by name). Without one: a material's fragment entry point, the one
    /// entry point of a module that has one, or all of them where the
    /// language holds several (GLSL holds one: pick it).
    pub fn emit_entry(&self, target: Target, entry: Option<&str>) -> Result<Vec<u8>, CompileError> {
        let err = |e: &dyn std::fmt::Display| CompileError::Backend {
            target,
            message: e.to_string(),
        };
        let names = || {
            self.entry_points()
                .iter()
                .map(|(n, _)| n.clone())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let chosen: Option<(naga::ShaderStage, String)> = match entry {
            Some(name) => {
                let found = self.entry_points().into_iter().find(|(n, _)| n == name);
                let Some((n, stage)) = found else {
                    return Err(err(&format!(
                        "the module has no entry point {name:?} (it has {})",
                        names()
                    )));
                };
                Some((stage, n))
            }
            // a material's fragment stage; the one entry point of a
            // module that has one; else all of them
            None => {
                let all = self.entry_points();
                match all
                    .iter()
                    .find(|(n, s)| {
                        n == contract::FRAGMENT_ENTRY && *s == naga::ShaderStage::Fragment
                    })
                    .or(if all.len() == 1 { all.first() } else { None })
                {
                    Some((n, s)) => Some((*s, n.clone())),
                    None => None,
                }
            }
        };
        if chosen.is_none() && target == Target::Glsl {
            return Err(err(&format!(
                "GLSL holds one entry point per file; pick one with --entry ({})",
                names()
            )));
        }
        let (stage, entry) = chosen
            .clone()
            .unwrap_or((naga::ShaderStage::Fragment, String::new()));
        let all = chosen.is_none();
        Ok(match target {
            Target::Wgsl => self.wgsl.clone().into_bytes(),
            Target::SpirV => {
                let options = naga::back::spv::Options {
                    lang_version: (1, 0),
                    flags: naga::back::spv::WriterFlags::ADJUST_COORDINATE_SPACE
                        | naga::back::spv::WriterFlags::LABEL_VARYINGS,
                    ..Default::default()
                };
                let pipeline = naga::back::spv::PipelineOptions {
                    shader_stage: stage,
                    entry_point: entry,
                };
                let words = naga::back::spv::write_vec(
                    &self.module,
                    &self.info,
                    &options,
                    (!all).then_some(&pipeline),
                )
                .map_err(|e| err(&e))?;
                words.iter().flat_map(|w| w.to_le_bytes()).collect()
            }
            Target::Glsl => {
                let options = naga::back::glsl::Options {
                    version: naga::back::glsl::Version::Desktop(450),
                    ..Default::default()
                };
                let pipeline = naga::back::glsl::PipelineOptions {
                    shader_stage: stage,
                    entry_point: entry,
                    multiview: None,
                };
                let mut out = String::new();
                let mut w = naga::back::glsl::Writer::new(
                    &mut out,
                    &self.module,
                    &self.info,
                    &options,
                    &pipeline,
                    naga::proc::BoundsCheckPolicies::default(),
                )
                .map_err(|e| err(&e))?;
                w.write().map_err(|e| err(&e))?;
                out.into_bytes()
            }
            Target::Hlsl => write_hlsl(&self.module, &self.info, (!all).then_some((stage, entry)))
                .map_err(|e| err(&e))?,
            Target::Msl => write_msl(&self.module, &self.info, (!all).then_some((stage, entry)))
                .map_err(|e| err(&e))?,
        })
    }

    /// The validated naga module.
    pub fn module(&self) -> &naga::Module {
        &self.module
    }
}

/// HLSL of a validated module: one entry point, or all of them (none: its
/// functions alone).
pub(crate) fn write_hlsl(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    entry: Option<(naga::ShaderStage, String)>,
) -> Result<Vec<u8>, naga::back::hlsl::Error> {
    let options = naga::back::hlsl::Options::default();
    let pipeline = naga::back::hlsl::PipelineOptions { entry_point: entry };
    let mut out = String::new();
    let mut w = naga::back::hlsl::Writer::new(&mut out, &options, &pipeline);
    w.write(module, info, None)?;
    Ok(out.into_bytes())
}

/// MSL 2.0 of a validated module: one entry point, or all of them.
pub(crate) fn write_msl(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    entry: Option<(naga::ShaderStage, String)>,
) -> Result<Vec<u8>, naga::back::msl::Error> {
    let options = naga::back::msl::Options {
        lang_version: (2, 0),
        ..Default::default()
    };
    let pipeline = naga::back::msl::PipelineOptions {
        entry_point: entry,
        ..Default::default()
    };
    let (out, _) = naga::back::msl::write_string(module, info, &options, &pipeline)?;
    Ok(out.into_bytes())
}

/// Parses and validates WGSL that the compiler derived from a compiled
/// module (no source map: the error names no node).
pub(crate) fn parse_derived(
    wgsl: &str,
) -> Result<(naga::Module, naga::valid::ModuleInfo), CompileError> {
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| CompileError::Shader {
        nodes: vec![],
        message: e.message().to_string(),
        rendered: e.emit_to_string(wgsl),
    })?;
    let info = validator()
        .validate(&module)
        .map_err(|e| CompileError::Shader {
            nodes: vec![],
            message: describe_validation(e.as_inner()),
            rendered: e.emit_to_string(wgsl),
        })?;
    Ok((module, info))
}

/// Counts the naga expressions of a WGSL module's function named `function`
/// and the functions it calls (for comparing generated and hand-written code).
pub fn expression_count(wgsl: &str, function: &str) -> Option<usize> {
    let module = naga::front::wgsl::parse_str(wgsl).ok()?;
    let f = module
        .functions
        .iter()
        .find(|(_, f)| f.name.as_deref() == Some(function))?;
    let mut todo = vec![f.0];
    let mut seen = BTreeSet::new();
    let mut n = 0;
    while let Some(h) = todo.pop() {
        if seen.insert(h) {
            n += module.functions[h].expressions.len();
            collect_calls(&module.functions[h].body, &mut todo);
        }
    }
    Some(n)
}

/// `module` with its `fn material(...)` replaced by `material_fn`: for
/// comparing generated code with hand-written code in the same module.
#[doc(hidden)]
pub fn replace_material(module: &str, material_fn: &str) -> Option<String> {
    let start = module.find("fn material(")?;
    let end = start + module[start..].find("\n}\n")? + 3;
    let mut out = module[..start].to_string();
    out.push_str(material_fn[material_fn.find("fn material(")?..].trim_end());
    out.push('\n');
    out.push_str(&module[end..]);
    Some(out)
}

/// Parses and validates a WGSL module with the same settings the compiler
/// uses; for checking output independently of the compiler.
pub fn validate_wgsl(wgsl: &str) -> Result<(), String> {
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
    validator()
        .validate(&module)
        .map_err(|e| e.emit_to_string(wgsl))?;
    Ok(())
}
