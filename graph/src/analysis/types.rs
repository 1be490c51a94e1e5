//! The type of every output port, in dependency order: a generic node takes
//! the widest type among its generic inputs, and every value must convert
//! to the port it flows into (a scalar splats, a vector truncates).

use super::constants;
use super::pass::*;
use crate::document::Setting;
use crate::library::PortType;

/// Types every node off a cycle whose inputs are typed.
pub(super) fn infer(cx: &mut Pass) {
    let graph = cx.graph;
    for &id in &cx.topo {
        if cx.in_cycle.contains(&id) {
            continue;
        }
        let node = &graph.nodes[cx.index[&id]];
        let def = cx.defs[&id];
        let inc = cx.incoming.get(&id);
        let mut source_types: Vec<Option<ValueType>> = Vec::new();
        let mut known = true;
        for input in &def.inputs {
            let t = match inc.and_then(|m| m.get(input.name)) {
                Some(from) => match cx.a.outputs.get(&(from.node, from.port.clone())) {
                    Some(t) => Some(*t),
                    None => {
                        // the source failed to type: say why if it is a
                        // missing split component, else stay quiet
                        if let (Some(sdef), Some(g)) =
                            (cx.defs.get(&from.node), cx.a.generic.get(&from.node))
                            && sdef.kind == "vector.split"
                        {
                            cx.errors.push(GraphError::MissingComponent {
                                node: from.node,
                                port: from.port.clone(),
                                ty: *g,
                                consumer: id,
                            });
                        }
                        known = false;
                        None
                    }
                },
                None => Some(node.inputs.get(input.name).unwrap_or(&input.default).ty()),
            };
            source_types.push(t);
        }
        if !known {
            continue;
        }
        let generic = def
            .inputs
            .iter()
            .zip(&source_types)
            .filter(|(i, _)| i.ty == PortType::Generic)
            .filter_map(|(_, t)| *t)
            .max_by_key(|t| t.components())
            .unwrap_or(ValueType::F32);
        let mut ok = true;
        for (input, t) in def.inputs.iter().zip(&source_types) {
            let expected = match input.ty {
                PortType::Fixed(t) => t,
                PortType::Generic => generic,
            };
            let t = t.expect("known");
            if !t.converts_to(expected) {
                ok = false;
                match inc.and_then(|m| m.get(input.name)) {
                    Some(from) => cx.errors.push(GraphError::TypeMismatch {
                        node: id,
                        port: input.name.to_string(),
                        from: (*from).clone(),
                        found: t,
                        expected,
                    }),
                    None => cx.errors.push(GraphError::LiteralType {
                        node: id,
                        port: input.name.to_string(),
                        expected,
                        found: t,
                    }),
                }
            }
        }
        if !ok {
            continue;
        }
        let param = node
            .settings
            .get("name")
            .and_then(|s| match s {
                Setting::Text(n) => graph.parameter(n),
                _ => None,
            })
            .map(|p| p.ty);
        constants::check(node, def, generic, inc, &mut cx.errors);
        cx.a.generic.insert(id, generic);
        for out in &def.outputs {
            if let Some(t) = output_port_type(def, out.name, generic, param) {
                cx.a.outputs.insert((id, out.name.to_string()), t);
            }
        }
    }
}
