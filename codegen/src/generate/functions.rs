//! Function graphs: each written once as a WGSL function returning a
//! struct of its outputs, and a function graph compiled alone.

use super::emitter::*;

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
            contract_version: contract::CONTRACT_VERSION_WITHOUT_SURFACE,
            entry_point: String::new(),
            gbuffer_targets: 0,
            uniforms: None,
            sampler: None,
            textures: Vec::new(),
            effect: None,
            field: None,
            simulations: Vec::new(),
            surface: false,
        },
        analysis,
        em.values,
        Vec::new(),
    )
}
