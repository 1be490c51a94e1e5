//! The outputs a graph of its kind needs (an effect's four contexts, a
//! function's or a field's named outputs, a material's one output), and
//! that every node runs only in the stages its definition allows.

use super::pass::*;
use crate::document::{GraphKind, Setting};
use crate::library::EFFECT_CONTEXTS;

/// The graph's roots: the nodes whose inputs are its results.
pub(super) fn roots(cx: &mut Pass) {
    let graph = cx.graph;
    match graph.kind {
        GraphKind::Effect => {
            for (stage, kind) in EFFECT_CONTEXTS {
                let found: Vec<NodeId> = cx
                    .outputs
                    .iter()
                    .copied()
                    // the output context draws in the world or on the
                    // glass before the camera (a lens effect)
                    .filter(|id| {
                        let k = cx.defs[id].kind;
                        k == kind || (stage == Stage::Output && k == crate::nodes::LENS_OUTPUT)
                    })
                    .collect();
                match found.len() {
                    0 => cx.errors.push(GraphError::MissingContext {
                        context: stage,
                        kind,
                    }),
                    1 => cx.a.roots.push((stage, found[0])),
                    _ => cx.errors.push(GraphError::MultipleContexts {
                        context: stage,
                        nodes: found,
                    }),
                }
            }
            if cx.a.roots.len() == EFFECT_CONTEXTS.len() {
                cx.a.output = cx.a.roots.last().map(|r| r.1);
            } else {
                cx.a.roots.clear();
            }
            // the optional rain layer: an output context of its own
            let layers: Vec<NodeId> = cx
                .outputs
                .iter()
                .copied()
                .filter(|id| cx.defs[id].kind == crate::library::RAIN_LAYER)
                .collect();
            if layers.len() > 1 {
                cx.errors.push(GraphError::MultipleContexts {
                    context: Stage::Output,
                    nodes: layers,
                });
            } else if let (Some(&layer), false) = (layers.first(), cx.a.roots.is_empty()) {
                cx.a.roots.push((Stage::Output, layer));
            }
        }
        // every output is one of a function's results or a texture of a
        // bake, named once
        GraphKind::Function | GraphKind::Field => {
            let stage = if graph.kind == GraphKind::Field {
                Stage::Field
            } else {
                Stage::Surface
            };
            let mut names: BTreeMap<String, NodeId> = BTreeMap::new();
            for &id in &cx.outputs {
                let name = match graph.node(id).and_then(|n| n.settings.get("name")) {
                    Some(Setting::Text(t)) => t.clone(),
                    _ => "out".to_string(),
                };
                if let Some(first) = names.insert(name.clone(), id) {
                    cx.errors.push(GraphError::BadSetting {
                        node: id,
                        setting: "name".into(),
                        message: format!("{name:?} is the name of node {first}'s output too"),
                    });
                }
                cx.a.roots.push((stage, id));
            }
            match cx.a.roots.first() {
                Some(r) => cx.a.output = Some(r.1),
                None => cx.errors.push(GraphError::MissingOutput),
            }
        }
        _ => match cx.outputs.len() {
            0 => cx.errors.push(GraphError::MissingOutput),
            1 => {
                cx.a.output = Some(cx.outputs[0]);
                cx.a.roots.push((Stage::Surface, cx.outputs[0]));
            }
            _ => cx.errors.push(GraphError::MultipleOutputs {
                nodes: cx.outputs.clone(),
            }),
        },
    }
}

/// Every used node may run in each stage that reads it.
pub(super) fn contexts(cx: &mut Pass) {
    for &id in &cx.a.order {
        let def = cx.defs[&id];
        for &stage in &cx.a.stages[&id] {
            if !def.allowed_in(stage) {
                cx.errors.push(GraphError::WrongContext {
                    node: id,
                    kind: def.kind.to_string(),
                    context: stage,
                    allowed: def.stages.to_vec(),
                });
            }
        }
    }
}
