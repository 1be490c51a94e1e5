//! The document's structure: its format version, parameters, nodes (ids,
//! kinds, versions, ports, literals, settings) and links.

use super::pass::*;
use super::{constants, functions};
use crate::document::{Node, Setting, is_identifier};
use crate::library::{PortType, SettingKind};

/// A format version this build reads.
pub(super) fn format_version(cx: &mut Pass) {
    let graph = cx.graph;
    if !(crate::document::OLDEST_FORMAT_VERSION..=crate::document::FORMAT_VERSION)
        .contains(&graph.format_version)
    {
        cx.errors.push(GraphError::UnsupportedFormat {
            found: graph.format_version,
        });
    }
}

/// The declared parameters: names, types, defaults and ranges.
pub(super) fn parameters(cx: &mut Pass) {
    let graph = cx.graph;
    let mut param_names = HashSet::new();
    for p in &graph.parameters {
        if !is_identifier(&p.name) {
            cx.errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message:
                    "the name must be an identifier (letters, digits, _; not starting with a digit)"
                        .into(),
            });
        }
        if !param_names.insert(p.name.as_str()) {
            cx.errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: "declared twice".into(),
            });
        }
        if p.default.ty() != p.ty {
            cx.errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: format!(
                    "the default is a {} but the parameter is a {}",
                    p.default.ty(),
                    p.ty
                ),
            });
        }
        if !p.default.is_finite() {
            cx.errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: "the default is not finite".into(),
            });
        }
        if let Some((lo, hi)) = p.range
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            cx.errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: format!("the range ({lo}, {hi}) is not an ordered pair of finite numbers"),
            });
        }
    }
}

/// Every node: a unique id, a known kind of a version this build reads,
/// allowed in the graph's kind; its literals and settings; what it calls.
pub(super) fn nodes(cx: &mut Pass) {
    let graph = cx.graph;
    for (i, n) in graph.nodes.iter().enumerate() {
        if !cx.ids.insert(n.id) {
            cx.errors.push(GraphError::DuplicateId { id: n.id });
            continue;
        }
        functions::loaded(cx, n);
        let Some(def) = cx.lib.def_of(graph, n) else {
            cx.errors.push(GraphError::UnknownKind {
                node: n.id,
                kind: n.kind.clone(),
            });
            continue;
        };
        kind(cx, n, def);
        constants::spawn(cx, n, def);
        literals(cx, n, def);
        settings(cx, n, def);
        functions::call(cx, n);
        cx.defs.insert(n.id, def);
        cx.index.insert(n.id, i);
    }
}

/// A version of the kind this build reads, allowed in the graph's kind.
fn kind(cx: &mut Pass, n: &Node, def: &NodeDef) {
    let graph = cx.graph;
    if n.version == 0 || n.version > def.version {
        cx.errors.push(GraphError::UnsupportedVersion {
            node: n.id,
            kind: n.kind.clone(),
            version: n.version,
            supported: def.version,
        });
    }
    if !def.allowed_in_kind(graph.kind) {
        cx.errors.push(GraphError::WrongKind {
            node: n.id,
            kind: n.kind.clone(),
            graph: graph.kind,
            allowed: def.stages.to_vec(),
        });
    } else if def.is_output() {
        cx.outputs.push(n.id);
    }
}

/// Literal inputs: ports the kind has, finite values that convert to them.
fn literals(cx: &mut Pass, n: &Node, def: &NodeDef) {
    for (port, value) in &n.inputs {
        let Some(input) = def.input(port) else {
            cx.errors.push(GraphError::UnknownPort {
                node: n.id,
                kind: n.kind.clone(),
                port: port.clone(),
                direction: Direction::Input,
            });
            continue;
        };
        if !value.is_finite() {
            cx.errors.push(GraphError::NonFinite {
                node: n.id,
                port: port.clone(),
            });
        }
        if let PortType::Fixed(t) = input.ty
            && !value.ty().converts_to(t)
        {
            cx.errors.push(GraphError::LiteralType {
                node: n.id,
                port: port.clone(),
                expected: t,
                found: value.ty(),
            });
        }
    }
}

/// Settings the kind has, with values of their kind; the names of
/// parameters and textures set, and the parameters declared.
fn settings(cx: &mut Pass, n: &Node, def: &NodeDef) {
    let graph = cx.graph;
    for (name, value) in &n.settings {
        let Some(sdef) = def.setting(name) else {
            cx.errors.push(GraphError::BadSetting {
                node: n.id,
                setting: name.clone(),
                message: format!("{} has no such setting", n.kind),
            });
            continue;
        };
        if let Some(message) = constants::setting(&sdef.kind, value) {
            cx.errors.push(GraphError::BadSetting {
                node: n.id,
                setting: name.clone(),
                message,
            });
        }
    }
    for sdef in &def.settings {
        let value = n.settings.get(sdef.name).unwrap_or(&sdef.default);
        if matches!(
            sdef.kind,
            SettingKind::ParameterName | SettingKind::TextureName
        ) {
            let Setting::Text(name) = value else { continue };
            if !n.settings.contains_key(sdef.name) && name.is_empty() {
                cx.errors.push(GraphError::BadSetting {
                    node: n.id,
                    setting: sdef.name.into(),
                    message: "no name is set".into(),
                });
            } else if sdef.kind == SettingKind::ParameterName
                && !name.is_empty()
                && graph.parameter(name).is_none()
                && is_identifier(name)
            {
                cx.errors.push(GraphError::UnknownParameter {
                    node: n.id,
                    name: name.clone(),
                });
            }
        }
    }
}

/// Every link joins ports that exist on nodes that exist, one per input.
pub(super) fn links(cx: &mut Pass) {
    let graph = cx.graph;
    for l in &graph.links {
        let mut ok = true;
        for (end, other, dir) in [
            (&l.from, &l.to, Direction::Output),
            (&l.to, &l.from, Direction::Input),
        ] {
            match cx.defs.get(&end.node) {
                None if !cx.ids.contains(&end.node) => {
                    cx.errors.push(GraphError::DanglingLink {
                        link: LinkText(l.clone()),
                        missing: end.node,
                        other: other.node,
                    });
                    ok = false;
                }
                None => ok = false, // unknown kind, reported already
                Some(def) => {
                    let exists = match dir {
                        Direction::Output => def.output(&end.port).is_some(),
                        Direction::Input => def.input(&end.port).is_some(),
                    };
                    if !exists {
                        cx.errors.push(GraphError::UnknownPort {
                            node: end.node,
                            kind: def.kind.to_string(),
                            port: end.port.clone(),
                            direction: dir,
                        });
                        ok = false;
                    }
                }
            }
        }
        if ok {
            let e = cx.incoming.entry(l.to.node).or_default();
            if e.insert(l.to.port.as_str(), &l.from).is_some() {
                cx.errors.push(GraphError::MultipleLinks {
                    node: l.to.node,
                    port: l.to.port.clone(),
                });
            }
        }
    }
}
