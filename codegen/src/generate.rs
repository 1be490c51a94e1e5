//! The passes that turn an analysed graph into WGSL text: ordering,
//! sharing, naming and emission, shared by every graph kind. A material is
//! one function (`material`) over the surface; an effect is one function per
//! context. Each kind's contract (`contract`, `effect_contract`) adds the
//! prelude, bindings and entry points around them.

use crate::emit;
use crate::helpers;
use crate::{Interface, SourceMap, SourceSpan, Stats, TextureBinding, UniformBlock, UniformField};
use rainforge_graph::document::{Graph, NodeId, Setting};
use rainforge_graph::library::{Library, PortType, Stage};
use rainforge_graph::{Analysis, ValueType};
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use std::ops::Range;

pub(crate) struct Generated {
    pub(crate) wgsl: String,
    pub(crate) interface: Interface,
    pub(crate) stats: Stats,
    pub(crate) source_map: SourceMap,
}

impl Generated {
    fn new(
        wgsl: String,
        interface: Interface,
        analysis: &Analysis,
        values: usize,
        spans: Vec<SourceSpan>,
    ) -> Generated {
        Generated {
            wgsl,
            interface,
            stats: Stats {
                nodes: analysis.order.len(),
                values,
                ..Stats::default()
            },
            source_map: SourceMap { spans },
        }
    }
}

/// Short name of a kind for value names: `math.one_minus` -> `one_minus`.
fn short(kind: &str) -> &str {
    kind.rsplit('.').next().unwrap_or(kind)
}

fn setting_key(s: &Setting) -> String {
    match s {
        Setting::Int(i) => i.to_string(),
        Setting::Text(t) => format!("{t:?}"),
    }
}

/// The body of one generated function: its text and, per span of it, the
/// nodes whose code it is.
pub(crate) struct Body {
    pub(crate) text: String,
    pub(crate) spans: Vec<(Range<usize>, Vec<NodeId>)>,
}

/// Emits the values of a graph's nodes, function by function.
pub(crate) struct Emitter<'g> {
    pub(crate) graph: &'g Graph,
    lib: &'g Library,
    pub(crate) analysis: &'g Analysis,
    incoming: HashMap<(NodeId, &'g str), (NodeId, &'g str)>,
    index: HashMap<NodeId, usize>,
    pub(crate) helpers_used: BTreeSet<&'static str>,
    pub(crate) textures: BTreeSet<String>,
    /// Values emitted so far, over all functions (names stay unique).
    pub(crate) values: usize,
    /// Where set, the nodes a body emits (those its root uses).
    pub(crate) only: Option<std::collections::HashSet<NodeId>>,
    /// The value name of every node emitted so far (but roots).
    pub(crate) names: HashMap<NodeId, String>,
    /// Every output port's atom emitted so far, and its type.
    pub(crate) port_atoms: HashMap<(NodeId, String), (String, ValueType)>,
    /// Values a filter reads around the texel, as the texture variables
    /// that hold them (field graphs).
    pub(crate) textures_in: HashMap<(NodeId, String), String>,
    /// Inside a function: parameters are the function's arguments.
    pub(crate) arguments: bool,
}

impl<'g> Emitter<'g> {
    pub(crate) fn new(graph: &'g Graph, lib: &'g Library, analysis: &'g Analysis) -> Emitter<'g> {
        let mut incoming = HashMap::new();
        for l in &graph.links {
            incoming.insert(
                (l.to.node, l.to.port.as_str()),
                (l.from.node, l.from.port.as_str()),
            );
        }
        let index = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id, i))
            .collect();
        Emitter {
            graph,
            lib,
            analysis,
            incoming,
            index,
            helpers_used: BTreeSet::new(),
            textures: BTreeSet::new(),
            values: 0,
            only: None,
            names: HashMap::new(),
            port_atoms: HashMap::new(),
            textures_in: HashMap::new(),
            arguments: false,
        }
    }

    /// The body of the function of `stage`, which ends at `root`: the nodes
    /// the root uses in the analysis's order, identical values shared, then
    /// `ret` of the root's arguments (one atom per input, in definition
    /// order). `unlinked` may replace the literal of an unconnected root
    /// input (an update context keeps the attribute there).
    pub(crate) fn body(
        &mut self,
        stage: Stage,
        root: NodeId,
        ret: &dyn Fn(&[String]) -> String,
        unlinked: &dyn Fn(&str) -> Option<String>,
    ) -> Body {
        let mut text = String::new();
        let mut spans: Vec<(Range<usize>, Vec<NodeId>)> = Vec::new();
        let mut atoms: HashMap<(NodeId, &str), (String, ValueType)> = HashMap::new();
        let mut shared: HashMap<String, (usize, String)> = HashMap::new();
        let order: Vec<NodeId> = self
            .analysis
            .order
            .iter()
            .copied()
            .filter(|id| {
                self.analysis
                    .stages
                    .get(id)
                    .is_some_and(|s| s.contains(&stage))
                    && self.only.as_ref().is_none_or(|o| o.contains(id))
            })
            .collect();
        for id in order {
            let node = &self.graph.nodes[self.index[&id]];
            let def = self
                .lib
                .def_of(self.graph, node)
                .expect("analysed kinds exist");
            let t = self
                .analysis
                .generic
                .get(&id)
                .copied()
                .unwrap_or(ValueType::F32);
            let args: Vec<String> = def
                .inputs
                .iter()
                .map(|input| {
                    let to = match input.ty {
                        PortType::Fixed(t) => t,
                        PortType::Generic => t,
                    };
                    match self.incoming.get(&(id, input.name)) {
                        // a filter reads its input from the texture an
                        // earlier pass baked it into
                        Some(&(from, port))
                            if rainforge_graph::library::neighbour_port(def.kind)
                                == Some(input.name)
                                && self.textures_in.contains_key(&(from, port.to_string())) =>
                        {
                            self.textures_in[&(from, port.to_string())].clone()
                        }
                        // WGSL mixes scalars and vectors in arithmetic and in
                        // mix()'s blend factor: no splat needed there
                        Some(&(from, port))
                            if atoms[&(from, port)].1 == ValueType::F32
                                && emit::takes_scalar(def.kind, input.name) =>
                        {
                            atoms[&(from, port)].0.clone()
                        }
                        Some(&(from, port)) => {
                            let (atom, ty) = &atoms[&(from, port)];
                            emit::convert(atom, *ty, to)
                        }
                        None => match (id == root).then(|| unlinked(input.name)).flatten() {
                            Some(kept) => kept,
                            None => {
                                let v = node.inputs.get(input.name).unwrap_or(&input.default);
                                emit::literal(
                                    &v.convert(to).expect("analysis checked literal types"),
                                )
                            }
                        },
                    }
                })
                .collect();
            if id == root {
                let start = text.len();
                let _ = writeln!(text, "    {}", ret(&args));
                spans.push((start..text.len(), vec![id]));
                continue;
            }
            let mut code = crate::nodes::emit(def, node, t, &args)
                .expect("every library kind has an implementation");
            if self.arguments && def.kind == "input.parameter" {
                code.expr = argument(&def.text_setting(node, "name"));
            }
            // key: what the value is, independent of where it came from
            let mut key = format!("{}@{}:{}", def.kind, def.version, t.wgsl());
            for (name, value) in &node.settings {
                let _ = write!(key, ";{name}={}", setting_key(value));
            }
            let _ = write!(key, "({})", code.expr);
            let name = match shared.get(&key) {
                Some((span, name)) => {
                    spans[*span].1.push(id);
                    spans[*span].1.sort();
                    name.clone()
                }
                None => {
                    let name = format!("v{}_{}", self.values, short(def.kind));
                    self.values += 1;
                    let start = text.len();
                    let _ = writeln!(text, "    let {name} = {};", code.expr);
                    shared.insert(key, (spans.len(), name.clone()));
                    spans.push((start..text.len(), vec![id]));
                    if let Some(h) = code.helper {
                        self.helpers_used.insert(h);
                    }
                    if let Some(tex) = &code.texture {
                        self.textures.insert(tex.clone());
                    }
                    name
                }
            };
            self.names.insert(id, name.clone());
            for (port, access) in &code.access {
                let ty = self
                    .analysis
                    .output_type(id, port)
                    .unwrap_or(ValueType::F32);
                atoms.insert((id, port), (format!("{name}{access}"), ty));
                self.port_atoms
                    .insert((id, port.to_string()), (format!("{name}{access}"), ty));
            }
        }
        Body { text, spans }
    }
}

/// The exposed parameters as a uniform block at (`group`, binding 0), laid
/// out by WGSL rules; fields sorted by alignment (largest first), then
/// name, to waste little space.
pub(crate) fn parameter_block(
    graph: &Graph,
    group: u32,
    struct_name: &str,
) -> Option<UniformBlock> {
    let mut params: Vec<&rainforge_graph::Parameter> = graph.parameters.iter().collect();
    params.sort_by(|a, b| b.ty.align().cmp(&a.ty.align()).then(a.name.cmp(&b.name)));
    let mut offset = 0u32;
    let mut fields = Vec::new();
    for p in &params {
        offset = offset.div_ceil(p.ty.align()) * p.ty.align();
        fields.push(UniformField {
            name: p.name.clone(),
            wgsl_name: emit::param_field(&p.name),
            ty: p.ty,
            offset,
            size: p.ty.size(),
            default: p.default,
            range: p.range,
            doc: p.doc.clone(),
        });
        offset += p.ty.size();
    }
    (!fields.is_empty()).then(|| UniformBlock {
        group,
        binding: crate::contract::PARAMS_BINDING,
        struct_name: struct_name.into(),
        size: offset.div_ceil(16) * 16,
        fields,
    })
}

/// Writes the parameter block's struct and binding.
pub(crate) fn write_parameter_block(wgsl: &mut String, block: &UniformBlock) {
    let _ = writeln!(
        wgsl,
        "\n// Exposed parameters.\nstruct {} {{",
        block.struct_name
    );
    for f in &block.fields {
        let _ = writeln!(
            wgsl,
            "    {}: {}, // offset {}",
            f.wgsl_name,
            f.ty.wgsl(),
            f.offset
        );
    }
    wgsl.push_str("}\n\n");
    let _ = writeln!(
        wgsl,
        "@group({}) @binding({}) var<uniform> {}: {};",
        block.group,
        block.binding,
        emit::PARAMS,
        block.struct_name
    );
}

/// Writes the helpers the emitted code uses, each once.
pub(crate) fn write_helpers(wgsl: &mut String, used: &BTreeSet<&'static str>) {
    let helpers = helpers::closure(used);
    if !helpers.is_empty() {
        wgsl.push_str(
            "\n// ---- helpers ----------------------------------------------------------------\n",
        );
        for h in helpers {
            wgsl.push('\n');
            wgsl.push_str(h.code);
        }
    }
}

/// The first line of a generated module.
pub(crate) fn header(wgsl: &mut String, graph: &Graph) {
    let _ = write!(
        wgsl,
        "// Generated by rainforge from the {} graph",
        graph.kind
    );
    if !graph.name.is_empty() {
        let _ = write!(wgsl, " \"{}\"", crate::comment_text(&graph.name));
    }
    wgsl.push_str(". Do not edit.\n");
}

/// The start of a module: its header line, the contract's prelude, the
/// parameter block, the helpers used, and the heading of `section`.
fn module_head(
    graph: &Graph,
    prelude: &str,
    uniforms: &Option<UniformBlock>,
    helpers: &BTreeSet<&'static str>,
    section: &str,
) -> String {
    let mut wgsl = String::new();
    header(&mut wgsl, graph);
    wgsl.push_str(prelude);
    if let Some(block) = uniforms {
        write_parameter_block(&mut wgsl, block);
    }
    write_helpers(&mut wgsl, helpers);
    let rule = "-".repeat(82 - 9 - section.len());
    let _ = writeln!(wgsl, "\n// ---- {section} {rule}");
    wgsl
}

/// Spans of a body placed at `base` in the module.
pub(crate) fn place(
    spans: Vec<(Range<usize>, Vec<NodeId>)>,
    base: usize,
    out: &mut Vec<SourceSpan>,
) {
    out.extend(spans.into_iter().map(|(r, nodes)| SourceSpan {
        range: base + r.start..base + r.end,
        nodes,
    }));
}

/// The WGSL name of a function's argument for its parameter `name`.
fn argument(name: &str) -> String {
    format!("a_{name}")
}

/// The WGSL functions a graph calls, each once, callees before callers: the
/// text, with the helpers and textures their code uses merged into `into`.
pub(crate) fn functions(graph: &Graph, lib: &Library, into: &mut Emitter) -> String {
    let mut done = BTreeSet::new();
    let mut text = String::new();
    write_functions(graph, lib, into, &mut done, &mut text);
    text
}

fn write_functions(
    graph: &Graph,
    lib: &Library,
    into: &mut Emitter,
    done: &mut BTreeSet<String>,
    text: &mut String,
) {
    // the functions its calls name (in node order), not every one read
    let called: Vec<&Graph> = graph
        .nodes
        .iter()
        .filter_map(|n| rainforge_graph::function::path_of(n).and_then(|p| graph.functions.get(p)))
        .collect();
    let called = if graph.nodes.is_empty() {
        // a function compiled alone
        graph.functions.values().collect()
    } else {
        called
    };
    for f in called {
        let name = rainforge_graph::function::wgsl_name(f);
        if done.contains(&name) {
            continue;
        }
        write_functions(f, lib, into, done, text);
        done.insert(name.clone());
        let linked = rainforge_graph::ops::without_reroutes(f);
        let f = linked.as_ref().unwrap_or(f);
        let analysis = rainforge_graph::analyze(f, lib);
        let sig = rainforge_graph::function::signature(f, lib);
        let mut em = Emitter::new(f, lib, &analysis);
        em.arguments = true;
        // no root: every output is a value the function returns
        let body = em.body(
            Stage::Surface,
            NodeId(u32::MAX),
            &|_| String::new(),
            &|_| None,
        );
        let _ = write!(
            text,
            "\n// The function {:?}, version {}{}\nstruct {name}_out {{\n",
            crate::comment_text(&f.name),
            f.version,
            if f.description.is_empty() {
                ".".to_string()
            } else {
                format!(": {}", crate::comment_text(&f.description))
            },
        );
        for (o, t) in &sig.outputs {
            let _ = writeln!(
                text,
                "    {}: {},",
                rainforge_graph::function::output_field(o),
                t.wgsl()
            );
        }
        let mut params = vec![format!("{}: MaterialInput", emit::SURFACE)];
        params.extend(
            sig.inputs
                .iter()
                .map(|p| format!("{}: {}", argument(&p.name), p.ty.wgsl())),
        );
        let _ = write!(
            text,
            "}}\n\nfn {name}({}) -> {name}_out {{\n",
            params.join(", ")
        );
        text.push_str(&body.text);
        let values: Vec<String> = f
            .nodes
            .iter()
            .filter(|n| n.kind == rainforge_graph::library::FUNCTION_OUTPUT)
            .zip(&sig.outputs)
            .map(|(n, (_, t))| {
                let v = em.names.get(&n.id).cloned().unwrap_or_default();
                // the output's value, at the output's type
                match analysis.generic.get(&n.id) {
                    Some(have) if have != t => emit::convert(&v, *have, *t),
                    _ => v,
                }
            })
            .collect();
        let _ = writeln!(text, "    return {name}_out({});\n}}", values.join(", "));
        into.helpers_used.extend(em.helpers_used.iter().copied());
        into.textures.extend(em.textures.iter().cloned());
    }
}

/// A function graph's module: the material contract's prelude (the
/// surface its code reads), its parameters' uniforms where it is compiled
/// alone, the helpers and the functions.
pub(crate) fn function_module(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::contract;
    let mut em = Emitter::new(graph, lib, analysis);
    // the graph itself as a function, after the ones it calls
    let mut wrapper = Graph::new();
    wrapper.functions.insert(String::new(), graph.clone());
    let text = functions(&wrapper, lib, &mut em);
    let mut wgsl = String::new();
    header(&mut wgsl, graph);
    wgsl.push_str(contract::PRELUDE);
    texture_bindings(&mut wgsl, &em.textures);
    write_helpers(&mut wgsl, &em.helpers_used);
    wgsl.push_str(
        "\n// ---- functions ----------------------------------------------------------------\n",
    );
    wgsl.push_str(&text);
    Generated::new(
        wgsl,
        Interface {
            contract_version: contract::CONTRACT_VERSION,
            entry_point: String::new(),
            gbuffer_targets: 0,
            uniforms: None,
            sampler: None,
            textures: Vec::new(),
            effect: None,
            field: None,
        },
        analysis,
        em.values,
        Vec::new(),
    )
}

/// The material group's sampler and one texture binding per name sampled,
/// written into `wgsl`; the bindings as the interface lists them.
fn texture_bindings(wgsl: &mut String, names: &BTreeSet<String>) -> Vec<TextureBinding> {
    use crate::contract;
    if names.is_empty() {
        return Vec::new();
    }
    let _ = writeln!(
        wgsl,
        "\n@group({}) @binding({}) var {}: sampler;",
        contract::MATERIAL_GROUP,
        contract::SAMPLER_BINDING,
        emit::SAMPLER
    );
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let binding = contract::FIRST_TEXTURE_BINDING + i as u32;
            let _ = writeln!(
                wgsl,
                "@group({}) @binding({binding}) var {}: texture_2d<f32>;",
                contract::MATERIAL_GROUP,
                emit::texture_var(name)
            );
            TextureBinding {
                name: name.clone(),
                group: contract::MATERIAL_GROUP,
                binding,
            }
        })
        .collect()
}

/// A material module: the contract prelude, parameters, textures, helpers,
/// `material()` and the G-buffer entry point.
pub(crate) fn material(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::contract;
    let uniforms = parameter_block(graph, contract::MATERIAL_GROUP, "MaterialParams");
    let mut em = Emitter::new(graph, lib, analysis);
    let called = functions(graph, lib, &mut em);
    let output = analysis.output.expect("an analysed material has an output");
    let body = em.body(
        Stage::Surface,
        output,
        &|args| format!("return MaterialOutput({});", args.join(", ")),
        &|_| None,
    );

    let mut wgsl = String::new();
    header(&mut wgsl, graph);
    wgsl.push_str(contract::PRELUDE);
    if let Some(block) = &uniforms {
        write_parameter_block(&mut wgsl, block);
    }
    let texture_bindings = texture_bindings(&mut wgsl, &em.textures);
    write_helpers(&mut wgsl, &em.helpers_used);
    if !called.is_empty() {
        wgsl.push_str("\n// ---- functions ----------------------------------------------------------------\n");
        wgsl.push_str(&called);
    }
    let _ = write!(
        wgsl,
        "\n// ---- material -----------------------------------------------------------------\nfn {}({}: MaterialInput) -> MaterialOutput {{\n",
        contract::MATERIAL_FUNCTION,
        emit::SURFACE
    );
    let mut spans = Vec::new();
    place(body.spans, wgsl.len(), &mut spans);
    wgsl.push_str(&body.text);
    wgsl.push_str("}\n");
    wgsl.push_str(contract::EPILOGUE);

    Generated::new(
        wgsl,
        Interface {
            contract_version: contract::CONTRACT_VERSION,
            entry_point: contract::FRAGMENT_ENTRY.into(),
            gbuffer_targets: contract::GBUFFER_TARGETS,
            uniforms,
            sampler: (!texture_bindings.is_empty())
                .then_some((contract::MATERIAL_GROUP, contract::SAMPLER_BINDING)),
            textures: texture_bindings,
            effect: None,
            field: None,
        },
        analysis,
        em.values,
        spans,
    )
}

/// The module of a graph of any kind.
pub(crate) fn generate(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    match graph.kind {
        rainforge_graph::document::GraphKind::Effect => effect(graph, lib, analysis),
        rainforge_graph::document::GraphKind::Field => field(graph, lib, analysis),
        rainforge_graph::document::GraphKind::Function => function_module(graph, lib, analysis),
        _ => material(graph, lib, analysis),
    }
}

/// An effect module: the effect contract's prelude, parameters, helpers,
/// one function per context, the budget constants and the entry points.
pub(crate) fn effect(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::effect_contract as fx;
    let uniforms = parameter_block(graph, fx::PARAMS_GROUP, "EffectParams");
    let mut em = Emitter::new(graph, lib, analysis);
    let s = emit::SURFACE;
    let mut functions: Vec<(String, Body)> = Vec::new();
    let mut spawn = None;
    for &(stage, root) in &analysis.roots {
        let (name, ret_ty): (&str, &str) = match stage {
            Stage::Spawn => {
                spawn = Some(root);
                ("effect_spawn", "SpawnOutput")
            }
            Stage::Initialize => ("effect_initialize", "InitializeOutput"),
            Stage::Update => ("effect_update", "UpdateOutput"),
            _ => ("effect_output", "DrawOutput"),
        };
        // an update input left unconnected keeps the attribute
        let keep = |port: &str| {
            (stage == Stage::Update && ["velocity", "size", "color", "custom"].contains(&port))
                .then(|| format!("{s}.particle.{port}"))
        };
        let body = em.body(
            stage,
            root,
            &|args| format!("return {ret_ty}({});", args.join(", ")),
            &keep,
        );
        functions.push((
            format!("fn {name}({s}: EffectInput) -> {ret_ty} {{\n"),
            body,
        ));
    }
    let spawn = spawn.expect("an analysed effect has a spawn context");
    let spawn_node = graph.node(spawn).expect("the root exists");
    let spawn_def = lib.get(&spawn_node.kind).expect("analysed kinds exist");
    let int = |name: &str| spawn_def.int_setting(spawn_node, name).max(0) as u32;
    let capacity = int("capacity").max(1);
    let groups = capacity.div_ceil(fx::WORKGROUP);
    let emitter: usize = match spawn_def.text_setting(spawn_node, "emitter").as_str() {
        "wheels" => 1,
        "lights" => 2,
        _ => 0,
    };
    // a text setting of a context's node
    let context_setting = |stage: Stage, name: &str| {
        analysis
            .roots
            .iter()
            .find(|r| r.0 == stage)
            .and_then(|r| graph.node(r.1))
            .and_then(|n| lib.get(&n.kind).map(|d| d.text_setting(n, name)))
            .unwrap_or_default()
    };
    let shape = (context_setting(Stage::Output, "shape") == "soft") as u32;
    let events_of = spawn_def.text_setting(spawn_node, "events_of");
    let events_of = (!events_of.is_empty()).then_some(events_of);
    let raises_events = analysis
        .roots
        .iter()
        .find(|r| r.0 == Stage::Update)
        .and_then(|r| graph.node(r.1))
        .is_some_and(|n| {
            n.inputs.contains_key("event")
                || graph
                    .links
                    .iter()
                    .any(|l| l.to.node == n.id && l.to.port == "event")
        });

    let landings = context_setting(Stage::Update, "landings") == "ripples";

    let mut wgsl = module_head(graph, fx::PRELUDE, &uniforms, &em.helpers_used, "contexts");
    let mut spans = Vec::new();
    for (head, body) in functions {
        wgsl.push('\n');
        wgsl.push_str(&head);
        place(body.spans, wgsl.len(), &mut spans);
        wgsl.push_str(&body.text);
        wgsl.push_str("}\n");
    }
    let _ = write!(
        wgsl,
        "\n// The particle budget (spawn node {}), and workgroups of {} slots over it.\nconst RF_CAPACITY: u32 = {capacity}u;\nconst RF_GROUPS: u32 = {groups}u;\n// Sources spawn runs for: 0 none (once a step), 1 the wheels, 2 the lit lights.\nconst RF_EMITTER: u32 = {emitter}u;\n// How a particle is drawn: 0 a streak, 1 a soft round blob.\nconst RF_SHAPE: u32 = {shape}u;\n",
        spawn,
        fx::WORKGROUP
    );
    // where births from events come from
    match &events_of {
        Some(source) => {
            let _ = write!(
                wgsl,
                "\n// Births from the events of effect \"{}\".\n@group(2) @binding({}) var<storage, read> source_events: array<EventRecord>;\n@group(2) @binding({}) var<storage, read> source_state: EffectState;\n\nfn rf_event_count() -> u32 {{\n    return source_state.events;\n}}\n\nfn rf_source_event(i: u32) -> EventRecord {{\n    return source_events[i];\n}}\n",
                crate::comment_text(source),
                fx::SOURCE_EVENTS_BINDING,
                fx::SOURCE_STATE_BINDING
            );
        }
        None => wgsl.push_str(
            "\n// No births from events.\nfn rf_event_count() -> u32 {\n    return 0u;\n}\n\nfn rf_source_event(i: u32) -> EventRecord {\n    return rf_no_event();\n}\n",
        ),
    }
    wgsl.push_str(fx::EPILOGUE);

    Generated::new(
        wgsl,
        Interface {
            contract_version: fx::CONTRACT_VERSION,
            entry_point: fx::FRAGMENT_ENTRY.into(),
            gbuffer_targets: 0,
            uniforms,
            sampler: None,
            textures: Vec::new(),
            effect: Some(fx::EffectInterface {
                spawn_node: spawn.0,
                capacity,
                step_hz: int("step_hz").max(1),
                prewarm_ms: int("prewarm_ms"),
                workgroup: fx::WORKGROUP,
                groups,
                particle_stride: fx::PARTICLE_STRIDE,
                compute: [
                    fx::SPAWN_ENTRY,
                    fx::INITIALIZE_ENTRY,
                    fx::UPDATE_ENTRY,
                    fx::EVENT_SCAN_ENTRY,
                    fx::EVENT_COMPACT_ENTRY,
                    fx::SCAN_ENTRY,
                    fx::COMPACT_ENTRY,
                ]
                .map(String::from)
                .to_vec(),
                raises_events,
                emitter: ["none", "wheels", "lights"][emitter].into(),
                events_of,
                landings,
                vertex: fx::VERTEX_ENTRY.into(),
                fragment: fx::FRAGMENT_ENTRY.into(),
            }),
            field: None,
        },
        analysis,
        em.values,
        spans,
    )
}

/// A field module: the field contract's prelude, parameters, helpers, one
/// function per pass computing the pass's outputs (and the intermediates
/// later filters read) together, and the entry points that store them per
/// texel. A filter (a node that reads its input around the texel) reads it
/// from a texture an earlier pass wrote: a node's level is the number of
/// filters on its longest path from the generators, and level L's outputs
/// and intermediates are written by the passes of level L, at most
/// [`OUTPUTS_PER_PASS`](crate::field_contract::OUTPUTS_PER_PASS) each.
pub(crate) fn field(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::field_contract as fc;
    use rainforge_graph::library::neighbour_port;
    let uniforms = parameter_block(graph, fc::PARAMS_GROUP, "FieldParams");
    let mut em = Emitter::new(graph, lib, analysis);
    let s = emit::SURFACE;
    let node_def = |id: NodeId| {
        let node = graph.node(id).expect("analysed nodes exist");
        (node, lib.get(&node.kind).expect("analysed kinds exist"))
    };
    let source = |id: NodeId, port: &str| {
        graph
            .links
            .iter()
            .find(|l| l.to.node == id && l.to.port == port)
            .map(|l| (l.from.node, l.from.port.clone()))
    };
    // levels, and the values filters read (in the order the analysis
    // visits the nodes, inputs in definition order)
    let mut level: HashMap<NodeId, usize> = HashMap::new();
    let mut mids: Vec<(NodeId, String)> = Vec::new();
    for &id in &analysis.order {
        let (_, def) = node_def(id);
        let filter = neighbour_port(def.kind);
        let mut l = 0;
        for input in &def.inputs {
            if let Some((from, port)) = source(id, input.name) {
                let below = level.get(&from).copied().unwrap_or(0);
                if filter == Some(input.name) {
                    l = l.max(below + 1);
                    if !mids.contains(&(from, port.clone())) {
                        mids.push((from, port));
                    }
                } else {
                    l = l.max(below);
                }
            }
        }
        level.insert(id, l);
    }
    let mut outputs = Vec::new();
    for (i, &(_, root)) in analysis.roots.iter().enumerate() {
        let (node, def) = node_def(root);
        let (channels, bits) = (
            def.text_setting(node, "channels"),
            def.text_setting(node, "bits"),
        );
        outputs.push(fc::FieldOutput {
            name: def.text_setting(node, "name"),
            node: root.0,
            format: fc::storage_format(&channels, &bits).into(),
            channels,
            bits,
            binding: i as u32,
        });
    }
    let intermediates: Vec<fc::FieldIntermediate> = mids
        .iter()
        .enumerate()
        .map(|(k, (node, port))| fc::FieldIntermediate {
            node: node.0,
            port: port.clone(),
            format: match analysis.output_type(*node, port) {
                Some(ValueType::F32) | None => "r32float".into(),
                _ => "rgba32float".into(),
            },
            binding: k as u32,
        })
        .collect();
    em.textures_in = mids
        .iter()
        .enumerate()
        .map(|(k, m)| (m.clone(), format!("rf_mid_{k}")))
        .collect();
    // what each level writes, in passes of at most OUTPUTS_PER_PASS
    #[derive(Clone, Copy)]
    enum Item {
        Output(usize),
        Mid(usize),
    }
    let levels = level.values().copied().max().unwrap_or(0);
    let mut passes = Vec::new();
    let mut bodies: Vec<(Vec<Item>, Body, Vec<String>)> = Vec::new();
    for l in 0..=levels {
        // intermediates first: an output of the value a filter reads then
        // shares its pass
        let items: Vec<Item> = (0..mids.len())
            .filter(|&k| level.get(&mids[k].0).copied().unwrap_or(0) == l)
            .map(Item::Mid)
            .chain(
                (0..outputs.len())
                    .filter(|&i| level[&analysis.roots[i].1] == l)
                    .map(Item::Output),
            )
            .collect();
        for chunk in items.chunks(fc::OUTPUTS_PER_PASS) {
            // the nodes the chunk needs, filters' inputs read from textures
            let mut only = std::collections::HashSet::new();
            let mut todo: Vec<NodeId> = chunk
                .iter()
                .map(|it| match *it {
                    Item::Output(i) => analysis.roots[i].1,
                    Item::Mid(k) => mids[k].0,
                })
                .collect();
            while let Some(n) = todo.pop() {
                if !only.insert(n) {
                    continue;
                }
                let filter = neighbour_port(node_def(n).1.kind);
                for link in graph.links.iter().filter(|x| x.to.node == n) {
                    if filter != Some(link.to.port.as_str()) {
                        todo.push(link.from.node);
                    }
                }
            }
            // the intermediates its filters read
            let reads: Vec<usize> = (0..mids.len())
                .filter(|&k| {
                    only.iter().any(|&n| {
                        neighbour_port(node_def(n).1.kind)
                            .is_some_and(|p| source(n, p).as_ref() == Some(&mids[k]))
                    })
                })
                .collect();
            em.only = Some(only);
            // no root: every output is a value the pass returns
            let body = em.body(Stage::Field, NodeId(u32::MAX), &|_| String::new(), &|_| {
                None
            });
            let entry = format!("cs_field_{}", passes.len());
            passes.push(fc::FieldPass {
                entry,
                outputs: chunk
                    .iter()
                    .filter_map(|it| match *it {
                        Item::Output(i) => Some(i),
                        Item::Mid(_) => None,
                    })
                    .collect(),
                writes: chunk
                    .iter()
                    .filter_map(|it| match *it {
                        Item::Mid(k) => Some(k),
                        Item::Output(_) => None,
                    })
                    .collect(),
                reads,
            });
            // the values the pass returns
            let values: Vec<String> = chunk
                .iter()
                .map(|it| match *it {
                    Item::Output(i) => em.names[&analysis.roots[i].1].clone(),
                    Item::Mid(k) => {
                        let (atom, ty) = &em.port_atoms[&mids[k]];
                        fc::texel_of(atom, *ty)
                    }
                })
                .collect();
            bodies.push((chunk.to_vec(), body, values));
        }
    }
    em.only = None;

    let mut wgsl = module_head(graph, fc::PRELUDE, &uniforms, &em.helpers_used, "outputs");
    let mut spans = Vec::new();
    for (p, (items, body, values)) in bodies.into_iter().enumerate() {
        let _ = write!(wgsl, "\n// What pass {p} writes.\nstruct FieldPass{p} {{\n");
        for it in &items {
            match *it {
                Item::Output(i) => {
                    let _ = writeln!(wgsl, "    out_{i}: vec4<f32>, // \"{}\"", outputs[i].name);
                }
                Item::Mid(k) => {
                    let _ = writeln!(wgsl, "    mid_{k}: vec4<f32>, // read by a filter");
                }
            }
        }
        let _ = write!(
            wgsl,
            "}}\n\nfn field_pass_{p}({s}: FieldInput) -> FieldPass{p} {{\n"
        );
        place(body.spans, wgsl.len(), &mut spans);
        wgsl.push_str(&body.text);
        let _ = writeln!(wgsl, "    return FieldPass{p}({});\n}}", values.join(", "));
    }
    wgsl.push('\n');
    for o in &outputs {
        let _ = writeln!(
            wgsl,
            "@group({}) @binding({}) var rf_out_{}: texture_storage_2d<{}, write>;",
            fc::OUTPUT_GROUP,
            o.binding,
            o.binding,
            o.format
        );
    }
    for m in &intermediates {
        let _ = writeln!(
            wgsl,
            "@group({g}) @binding({}) var rf_mid_write_{k}: texture_storage_2d<{}, write>;\n@group({g}) @binding({}) var rf_mid_{k}: texture_2d<f32>;",
            fc::WRITE_BINDING_OFFSET + m.binding,
            m.format,
            fc::READ_BINDING_OFFSET + m.binding,
            g = fc::OUTPUT_GROUP,
            k = m.binding
        );
    }
    for (p, pass) in passes.iter().enumerate() {
        let _ = write!(
            wgsl,
            "\n@compute @workgroup_size({w}, {w})\nfn {}(@builtin(global_invocation_id) id: vec3<u32>) {{\n    if id.x >= rf_field_frame.tile || id.y >= rf_field_frame.tile {{\n        return;\n    }}\n    let at = rf_field_frame.origin + id.xy;\n    let texel = field_pass_{p}(rf_field_input(at));\n",
            pass.entry,
            w = fc::WORKGROUP
        );
        for &i in &pass.outputs {
            let _ = writeln!(
                wgsl,
                "    textureStore(rf_out_{i}, vec2<i32>(id.xy), texel.out_{i});"
            );
        }
        for &k in &pass.writes {
            let _ = writeln!(
                wgsl,
                "    textureStore(rf_mid_write_{k}, vec2<i32>(at), texel.mid_{k});"
            );
        }
        wgsl.push_str("}\n");
    }

    Generated::new(
        wgsl,
        Interface {
            contract_version: fc::CONTRACT_VERSION,
            entry_point: passes.first().map(|p| p.entry.clone()).unwrap_or_default(),
            gbuffer_targets: 0,
            uniforms,
            sampler: None,
            textures: Vec::new(),
            effect: None,
            field: Some(fc::FieldInterface {
                outputs,
                intermediates,
                passes,
                workgroup: fc::WORKGROUP,
            }),
        },
        analysis,
        em.values,
        spans,
    )
}
