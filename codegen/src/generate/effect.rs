//! An effect module: one function per context, around the effect
//! contract.

use super::emitter::*;

/// An effect module: the effect contract's prelude, parameters, helpers,
/// one function per context, the budget constants and the entry points.
pub(crate) fn effect(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::effect_contract as fx;
    let uniforms = parameter_block(graph, fx::PARAMS_GROUP, "EffectParams");
    let mut em = Emitter::new(graph, lib, analysis);
    let s = emit::SURFACE;
    let mut functions: Vec<(String, Body)> = Vec::new();
    let mut spawn = None;
    // the rain layer and its slices (none: 0, and no code for it)
    let layer = analysis.roots.iter().map(|r| r.1).find(|&id| {
        graph
            .node(id)
            .is_some_and(|n| n.kind == rainforge_graph::library::RAIN_LAYER)
    });
    let layer_slices = layer
        .and_then(|id| graph.node(id))
        .and_then(|n| lib.get(&n.kind).map(|d| d.int_setting(n, "slices")))
        .unwrap_or(0)
        .clamp(0, 16) as u32;
    // a camera effect: its output context draws on the glass (space: lens)
    let lens = analysis.roots.iter().map(|r| r.1).find(|&id| {
        graph
            .node(id)
            .is_some_and(|n| n.kind == rainforge_graph::nodes::LENS_OUTPUT)
    });
    // and drops that touch merge before its update
    let merge = graph
        .nodes
        .iter()
        .find(|n| n.kind == rainforge_graph::nodes::LENS_MERGE);
    let merge_contact = merge
        .and_then(|n| lib.get(&n.kind).map(|d| d.int_setting(n, "contact_angle")))
        .map(|a| a.clamp(5, 175));
    for &(stage, root) in &analysis.roots {
        let (name, ret_ty): (&str, &str) = match stage {
            _ if Some(root) == layer => {
                if layer_slices == 0 {
                    continue;
                }
                ("effect_layer", "LayerOutput")
            }
            Stage::Spawn => {
                spawn = Some(root);
                ("effect_spawn", "SpawnOutput")
            }
            Stage::Initialize => ("effect_initialize", "InitializeOutput"),
            Stage::Update => ("effect_update", "UpdateOutput"),
            _ if lens == Some(root) => ("effect_output", "LensOutput"),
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
    // a soft blob is drawn at half resolution unless its output says
    let resolution = match context_setting(Stage::Output, "resolution").as_str() {
        "full" => 1,
        "half" => 2,
        "quarter" => 4,
        _ if shape == 1 => 2,
        _ => 1,
    };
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
    let layer_resolution = match layer
        .and_then(|id| graph.node(id))
        .and_then(|n| lib.get(&n.kind).map(|d| d.text_setting(n, "resolution")))
        .as_deref()
    {
        Some("full") => 1,
        Some("half") => 2,
        Some("quarter") => 4,
        _ => 0,
    };
    // the entry points hash (a steady start's ages)
    em.helpers_used.insert("rf_hash_u32");
    if layer_slices > 0 {
        // the layer's drops are the rain nodes' drops
        em.helpers_used.extend(fx::LAYER_HELPERS);
    }
    if merge_contact.is_some() {
        em.helpers_used.extend(fx::LENS_HELPERS);
    }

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
                "\n// Births from the events of effect \"{}\".\n@group(2) @binding({}) var<storage, read> source_events: array<EventRecord>;\n// What is read of that effect's state: its first words (its counts\n// are atomic in its own module, and an atomic cannot be read-only).\nstruct RfSourceState {{\n    spawned: u32,\n    spawn_base: u32,\n    spawn_count: u32,\n    live: u32,\n    carry: f32,\n    rate: f32,\n    events: u32,\n}}\n\n@group(2) @binding({}) var<storage, read> source_state: RfSourceState;\n\nfn rf_event_count() -> u32 {{\n    return source_state.events;\n}}\n\nfn rf_source_event(i: u32) -> EventRecord {{\n    return source_events[i];\n}}\n",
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
    if lens.is_some() {
        wgsl.push_str(&fx::lens_draw());
        if let Some(angle) = merge_contact {
            let _ = write!(
                wgsl,
                "\n// Drops merge on contact (node {}): their contact angle, degrees.\nconst RF_LENS_CONTACT: f32 = {angle}.0;\n",
                merge.expect("a merge has a node").id.0
            );
            wgsl.push_str(fx::LENS_MERGE);
        }
    } else {
        wgsl.push_str(&fx::world_draw());
    }
    if layer_slices > 0 {
        let _ = write!(
            wgsl,
            "\n// The rain layer (node {}): depth slices.\nconst RF_LAYER_SLICES: u32 = {layer_slices}u;\n",
            layer.expect("a layer has a node").0
        );
        wgsl.push_str(fx::LAYER);
    }

    Generated::new(
        wgsl,
        Interface {
            contract_version: fx::CONTRACT_VERSION,
            entry_point: if lens.is_some() {
                fx::LENS_FRAGMENT_ENTRY
            } else {
                fx::FRAGMENT_ENTRY
            }
            .into(),
            gbuffer_targets: 0,
            uniforms,
            sampler: None,
            textures: Vec::new(),
            effect: Some(fx::EffectInterface {
                spawn_node: spawn.0,
                capacity,
                step_hz: int("step_hz").max(1),
                prewarm_ms: int("prewarm_ms"),
                prewarm: match spawn_def.text_setting(spawn_node, "prewarm").as_str() {
                    "steady" => "steady",
                    _ => "simulate",
                }
                .into(),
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
                .iter()
                .chain(if merge_contact.is_some() && lens.is_some() {
                    &fx::LENS_MERGE_ENTRIES[..]
                } else {
                    &[]
                })
                .map(|e| e.to_string())
                .collect(),
                raises_events,
                emitter: ["none", "wheels", "lights"][emitter].into(),
                events_of,
                landings,
                layer_slices,
                layer_resolution: if layer_slices > 0 {
                    layer_resolution
                } else {
                    1
                },
                resolution,
                space: if lens.is_some() { "lens" } else { "world" }.into(),
                merge: lens.is_some() && merge_contact.is_some(),
                vertex: if lens.is_some() {
                    fx::LENS_VERTEX_ENTRY
                } else {
                    fx::VERTEX_ENTRY
                }
                .into(),
                fragment: if lens.is_some() {
                    fx::LENS_FRAGMENT_ENTRY
                } else {
                    fx::FRAGMENT_ENTRY
                }
                .into(),
            }),
            field: None,
            simulations: Vec::new(),
            surface: false,
        },
        analysis,
        em.values,
        spans,
    )
}
