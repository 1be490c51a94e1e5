//! A field module: its outputs compiled to compute passes by level.

use super::emitter::*;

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
    let node_def = |id: NodeId| node_def(graph, lib, id);
    let source = |id: NodeId, port: &str| source(graph, id, port);
    let (level, mids) = levels(graph, lib, analysis);
    let outputs = field_outputs(graph, lib, analysis);
    let intermediates = intermediates_of(&mids, analysis);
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
    // the images of the field.image nodes the passes read
    let mut image_nodes: Vec<&rainforge_graph::Node> = graph
        .nodes
        .iter()
        .filter(|n| n.kind == "field.image" && em.names.contains_key(&n.id))
        .collect();
    image_nodes.sort_by_key(|n| n.id);
    let images: Vec<fc::FieldImage> = image_nodes
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let def = node_def(n.id).1;
            fc::FieldImage {
                node: n.id.0,
                file: def.text_setting(n, "file"),
                srgb: def.text_setting(n, "color_space") != "linear",
                binding: fc::IMAGE_BINDING_OFFSET + k as u32,
            }
        })
        .collect();
    if !images.is_empty() {
        wgsl.push_str("\n// The images the field reads (field.image nodes).\n");
        for i in &images {
            let _ = writeln!(
                wgsl,
                "@group({}) @binding({}) var {}: texture_2d<f32>;",
                fc::OUTPUT_GROUP,
                i.binding,
                crate::emit::image_var(i.node)
            );
        }
    }
    write_bindings_and_entries(&mut wgsl, &outputs, &intermediates, &passes);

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
                images,
            }),
            simulations: Vec::new(),
            surface: false,
        },
        analysis,
        em.values,
        spans,
    )
}

/// Each node's level (the filters on its longest path from the
/// generators), and the values filters read, in the order the analysis
/// visits the nodes (inputs in definition order).
fn levels(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
) -> (HashMap<NodeId, usize>, Vec<(NodeId, String)>) {
    use rainforge_graph::library::neighbour_port;
    let node_def = |id: NodeId| node_def(graph, lib, id);
    let source = |id: NodeId, port: &str| source(graph, id, port);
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
    (level, mids)
}

/// The outputs the bake writes, one binding each.
fn field_outputs(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
) -> Vec<crate::field_contract::FieldOutput> {
    use crate::field_contract as fc;
    let node_def = |id: NodeId| node_def(graph, lib, id);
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
    outputs
}

/// The textures of the values filters read, one binding each.
fn intermediates_of(
    mids: &[(NodeId, String)],
    analysis: &Analysis,
) -> Vec<crate::field_contract::FieldIntermediate> {
    use crate::field_contract as fc;
    mids.iter()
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
        .collect()
}

/// The storage textures of the outputs and intermediates, and each pass's
/// entry point storing what it computes per texel.
fn write_bindings_and_entries(
    wgsl: &mut String,
    outputs: &[crate::field_contract::FieldOutput],
    intermediates: &[crate::field_contract::FieldIntermediate],
    passes: &[crate::field_contract::FieldPass],
) {
    use crate::field_contract as fc;
    wgsl.push('\n');
    for o in outputs {
        let _ = writeln!(
            wgsl,
            "@group({}) @binding({}) var rf_out_{}: texture_storage_2d<{}, write>;",
            fc::OUTPUT_GROUP,
            o.binding,
            o.binding,
            o.format
        );
    }
    for m in intermediates {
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
}

/// An analysed node and its definition.
fn node_def<'g>(
    graph: &'g Graph,
    lib: &'g Library,
    id: NodeId,
) -> (
    &'g rainforge_graph::Node,
    &'g rainforge_graph::library::NodeDef,
) {
    let node = graph.node(id).expect("analysed nodes exist");
    (node, lib.get(&node.kind).expect("analysed kinds exist"))
}

/// The output linked into `port` of node `id`, if one is.
fn source(graph: &Graph, id: NodeId, port: &str) -> Option<(NodeId, String)> {
    graph
        .links
        .iter()
        .find(|l| l.to.node == id && l.to.port == port)
        .map(|l| (l.from.node, l.from.port.clone()))
}
