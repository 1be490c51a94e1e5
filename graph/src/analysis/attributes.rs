//! What an effect's particles read: attributes some context writes, the
//! event or source they are born from; what filters and landings need.

use super::pass::*;

/// The checks of this file, on the used nodes.
pub(super) fn check(cx: &mut Pass) {
    check_attributes(cx.graph, &cx.defs, &cx.a, &cx.incoming, &mut cx.errors);
}

/// Attributes that exist only where an effect writes them (size, colour,
/// custom): a read of one that neither the initialize context (connected or
/// set) nor the update context (connected) writes is an error on the reader.
fn check_attributes(
    graph: &Graph,
    defs: &BTreeMap<NodeId, &NodeDef>,
    a: &Analysis,
    incoming: &HashMap<NodeId, BTreeMap<&str, &PortRef>>,
    errors: &mut Vec<GraphError>,
) {
    let root = |kind: &str| a.roots.iter().map(|r| r.1).find(|id| defs[id].kind == kind);
    // what a particle is born from must exist: events, or an emitter's sources
    if let Some(spawn) = root("effect.spawn").and_then(|id| graph.node(id)) {
        let text = |name: &str| match spawn.settings.get(name) {
            Some(crate::document::Setting::Text(t)) => t.as_str(),
            _ => "",
        };
        let no_events = text("events_of").is_empty();
        let no_sources = matches!(text("emitter"), "" | "none");
        for n in &graph.nodes {
            if !a.reachable.contains(&n.id) {
                continue;
            }
            let missing = match n.kind.as_str() {
                "particle.event" if no_events => Some((
                    "particle.event",
                    "the event a particle was born from",
                    "events_of (the effect whose events spawn particles)",
                )),
                "particle.source" if no_sources => Some((
                    "particle.source",
                    "the source spawn runs for",
                    "emitter (wheels or lights)",
                )),
                _ => None,
            };
            if let Some((kind, what, setting)) = missing {
                errors.push(GraphError::NoSource {
                    node: n.id,
                    kind,
                    what,
                    spawn: spawn.id,
                    setting,
                });
            }
        }
    }
    let linked =
        |node: NodeId, port: &str| incoming.get(&node).is_some_and(|m| m.contains_key(port));
    // a filter reads its input around the texel: it must come from a node
    for n in &graph.nodes {
        if let Some(port) = crate::library::neighbour_port(&n.kind)
            && a.reachable.contains(&n.id)
            && !linked(n.id, port)
        {
            errors.push(GraphError::ConstantArgument {
                node: n.id,
                port: port.into(),
                message: "a filter reads its input around the texel: connect a node to it (a constant has nothing to filter)".into(),
            });
        }
    }
    // landings are events: they need the event input
    if let Some(update) = root("effect.update").and_then(|id| graph.node(id))
        && matches!(update.settings.get("landings"), Some(crate::document::Setting::Text(t)) if t == "ripples")
        && !linked(update.id, "event")
        && !update.inputs.contains_key("event")
    {
        errors.push(GraphError::BadSetting {
            node: update.id,
            setting: "landings".into(),
            message:
                "landings on the ripples are the effect's events: connect or set the event input"
                    .into(),
        });
    }
    let (Some(init), Some(update)) = (root("effect.initialize"), root("effect.update")) else {
        return;
    };
    let init_node = graph.node(init);
    for attribute in ["size", "color", "custom"] {
        let written = linked(init, attribute)
            || init_node.is_some_and(|n| n.inputs.contains_key(attribute))
            || linked(update, attribute);
        if written {
            continue;
        }
        let mut readers: BTreeSet<NodeId> = BTreeSet::new();
        for l in &graph.links {
            if l.from.port == attribute
                && a.reachable.contains(&l.from.node)
                && a.reachable.contains(&l.to.node)
                && defs
                    .get(&l.from.node)
                    .is_some_and(|d| d.kind == "particle.attributes")
            {
                readers.insert(l.from.node);
            }
        }
        for node in readers {
            errors.push(GraphError::UnwrittenAttribute {
                node,
                attribute: attribute.into(),
            });
        }
    }
}
