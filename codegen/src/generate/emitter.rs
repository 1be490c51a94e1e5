//! What every graph kind's generation shares: the emitter of a graph's
//! values, parameter blocks, helpers, headers and texture bindings, and
//! the pass over an analysed graph. Below each kind's module.

pub(super) use crate::emit;
pub(super) use crate::helpers;
pub(super) use crate::{
    Interface, SourceMap, SourceSpan, Stats, TextureBinding, UniformBlock, UniformField,
};
pub(super) use rainforge_graph::document::{Graph, NodeId, Setting};
pub(super) use rainforge_graph::library::{Library, PortType, Stage};
pub(super) use rainforge_graph::{Analysis, ValueType};
pub(super) use std::collections::{BTreeSet, HashMap, HashSet};
pub(super) use std::fmt::Write as _;
pub(super) use std::ops::Range;

pub(crate) struct Generated {
    pub(crate) wgsl: String,
    pub(crate) interface: Interface,
    pub(crate) stats: Stats,
    pub(crate) source_map: SourceMap,
}

impl Generated {
    pub(super) fn new(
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
pub(super) fn short(kind: &str) -> &str {
    kind.rsplit('.').next().unwrap_or(kind)
}

pub(super) fn setting_key(s: &Setting) -> String {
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
        // an effect's context reads the nodes its root reads (its output
        // context and its rain layer, both per frame, read their own)
        let effect = self.graph.kind == rainforge_graph::document::GraphKind::Effect;
        let mut upstream: HashSet<NodeId> = HashSet::from([root]);
        let mut todo = vec![root];
        while let Some(n) = todo.pop() {
            for l in self.graph.links.iter().filter(|l| l.to.node == n) {
                if upstream.insert(l.from.node) {
                    todo.push(l.from.node);
                }
            }
        }
        let order: Vec<NodeId> = self
            .analysis
            .order
            .iter()
            .copied()
            .filter(|id| {
                (!effect || upstream.contains(id))
                    && self
                        .analysis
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
pub(super) fn module_head(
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
pub(super) fn argument(name: &str) -> String {
    format!("a_{name}")
}

/// The material group's sampler and one texture binding per name sampled,
/// written into `wgsl`; the bindings as the interface lists them.
pub(crate) fn texture_bindings(wgsl: &mut String, names: &BTreeSet<String>) -> Vec<TextureBinding> {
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
