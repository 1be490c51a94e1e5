//! Graph operations behind the editor's commands, free of any UI: which
//! links are allowed, copy and paste as RON, duplicate, delete, renaming a
//! parameter, exposing an input, and the automatic layout.

pub use crate::function::without_reroutes;
use crate::library::{OutputType, PortType};
use crate::{Analysis, Edit, Graph, History, Library, NodeDef, NodeId, ValueType};
use crate::{Link, NodeLayout, PortRef};
use std::collections::{BTreeMap, BTreeSet};

/// "#3 Add" for messages.
pub fn node_label(graph: &Graph, lib: &Library, id: NodeId) -> String {
    match graph.node(id) {
        Some(n) => match lib.def_of(graph, n) {
            Some(d) => format!("#{} {}", id.0, d.name),
            None => format!("#{} ({})", id.0, n.kind),
        },
        None => format!("#{}", id.0),
    }
}

/// The definition of a graph node, if its kind is known.
pub fn def_of<'a>(graph: &Graph, lib: &'a Library, id: NodeId) -> Option<&'a NodeDef> {
    graph.node(id).and_then(|n| lib.def_of(graph, n))
}

fn type_name(t: ValueType) -> String {
    t.to_string()
}

/// Checks a link from output `from` to input `to` and returns it, or the
/// reason it is refused (shown to the user).
pub fn check_link(
    graph: &Graph,
    lib: &Library,
    analysis: &Analysis,
    from: &PortRef,
    to: &PortRef,
) -> Result<Link, String> {
    if from.node == to.node {
        return Err("a node cannot feed its own input".into());
    }
    let (Some(fd), Some(td)) = (def_of(graph, lib, from.node), def_of(graph, lib, to.node)) else {
        return Err("one of the nodes has an unknown kind".into());
    };
    let Some(input) = td.input(&to.port) else {
        return Err(format!("{} has no input {:?}", td.name, to.port));
    };
    if fd.output(&from.port).is_none() {
        return Err(format!("{} has no output {:?}", fd.name, from.port));
    }
    if depends_on(graph, from.node, to.node) {
        return Err(format!(
            "linking {} into {} would make a cycle",
            node_label(graph, lib, from.node),
            node_label(graph, lib, to.node)
        ));
    }
    let out_ty = analysis.output_type(from.node, &from.port);
    if let (PortType::Fixed(want), Some(have)) = (input.ty, out_ty)
        && !have.converts_to(want)
    {
        let why = if want == ValueType::F32 {
            "a vector never narrows to f32; use Split to pick a component"
        } else {
            "nothing widens; use Combine to build the wider vector"
        };
        return Err(format!(
            "cannot link {}.{} ({}) into {}.{} ({}): {why}",
            node_label(graph, lib, from.node),
            from.port,
            type_name(have),
            node_label(graph, lib, to.node),
            to.port,
            type_name(want)
        ));
    }
    Ok(Link::new(from.clone(), to.clone()))
}

/// True when `node` already depends on `upstream_of` (so a link from
/// `node` into `upstream_of` would close a cycle).
fn depends_on(graph: &Graph, node: NodeId, upstream_of: NodeId) -> bool {
    // walk downstream from `upstream_of`: if we reach `node`, a cycle.
    let mut stack = vec![upstream_of];
    let mut seen = BTreeSet::new();
    while let Some(n) = stack.pop() {
        if n == node {
            return true;
        }
        if !seen.insert(n) {
            continue;
        }
        for l in &graph.links {
            if l.from.node == n {
                stack.push(l.to.node);
            }
        }
    }
    false
}

/// Kinds that have an input a value of type `ty` may flow into, with the
/// first such input.
pub fn kinds_accepting(lib: &Library, ty: Option<ValueType>) -> Vec<(&NodeDef, &'static str)> {
    lib.defs()
        .iter()
        .filter_map(|d| {
            d.inputs
                .iter()
                .find(|i| match (i.ty, ty) {
                    (PortType::Generic, _) | (_, None) => true,
                    (PortType::Fixed(want), Some(have)) => have.converts_to(want),
                })
                .map(|i| (d, i.name))
        })
        .collect()
}

/// Kinds that have an output able to feed an input of type `want`, with the
/// first such output.
pub fn kinds_feeding(lib: &Library, want: Option<ValueType>) -> Vec<(&NodeDef, &'static str)> {
    lib.defs()
        .iter()
        .filter_map(|d| {
            d.outputs
                .iter()
                .find(|o| match (o.ty, want) {
                    (_, None) | (OutputType::Generic, _) | (OutputType::Parameter, _) => true,
                    (OutputType::Fixed(have), Some(want)) => have.converts_to(want),
                })
                .map(|o| (d, o.name))
        })
        .collect()
}

/// The selected nodes, the links among them, their layout and the parameters
/// they read, as a graph document (the clipboard format).
pub fn copy_nodes(graph: &Graph, nodes: &[NodeId]) -> Graph {
    let set: BTreeSet<NodeId> = nodes.iter().copied().collect();
    let mut out = Graph::new();
    out.nodes = graph
        .nodes
        .iter()
        .filter(|n| set.contains(&n.id))
        .cloned()
        .collect();
    out.links = graph
        .links
        .iter()
        .filter(|l| set.contains(&l.from.node) && set.contains(&l.to.node))
        .cloned()
        .collect();
    out.layout = graph
        .layout
        .iter()
        .filter(|(id, _)| set.contains(id))
        .map(|(id, l)| (*id, *l))
        .collect();
    let read: BTreeSet<&str> = out
        .nodes
        .iter()
        .flat_map(|n| n.settings.values())
        .filter_map(|s| match s {
            crate::Setting::Text(t) => Some(t.as_str()),
            _ => None,
        })
        .collect();
    out.parameters = graph
        .parameters
        .iter()
        .filter(|p| read.contains(p.name.as_str()))
        .cloned()
        .collect();
    out
}

/// Adds the nodes of `clip` to `graph` under fresh ids, moved so that their
/// top-left corner lands at `at` (or offset by 40 when `at` is none), as one
/// undo step. Parameters the graph lacks are declared; ones it has are
/// shared. Returns the new ids.
pub fn paste(
    graph: &mut Graph,
    history: &mut History,
    clip: &Graph,
    at: Option<(f32, f32)>,
) -> Result<Vec<NodeId>, String> {
    if clip.nodes.is_empty() {
        return Err("the clipboard holds no nodes".into());
    }
    let min = clip.nodes.iter().fold((f32::MAX, f32::MAX), |m, n| {
        let l = clip
            .layout
            .get(&n.id)
            .copied()
            .unwrap_or(NodeLayout::at(0.0, 0.0));
        (m.0.min(l.x), m.1.min(l.y))
    });
    let offset = match at {
        Some((x, y)) => (x - min.0, y - min.1),
        None => (40.0, 40.0),
    };
    let map: BTreeMap<NodeId, NodeId> = clip
        .nodes
        .iter()
        .zip(graph.next_id().0..)
        .map(|(n, id)| (n.id, NodeId(id)))
        .collect();
    history.begin_group();
    let result = (|| {
        for p in &clip.parameters {
            if graph.parameter(&p.name).is_none() {
                history
                    .apply(graph, Edit::AddParameter(p.clone()))
                    .map_err(|e| e.to_string())?;
            }
        }
        for n in &clip.nodes {
            let mut node = n.clone();
            node.id = map[&n.id];
            let l = clip
                .layout
                .get(&n.id)
                .copied()
                .unwrap_or(NodeLayout::at(0.0, 0.0));
            history
                .apply(
                    graph,
                    Edit::AddNode {
                        node,
                        layout: Some(NodeLayout::at(l.x + offset.0, l.y + offset.1)),
                    },
                )
                .map_err(|e| e.to_string())?;
        }
        for l in &clip.links {
            let (Some(f), Some(t)) = (map.get(&l.from.node), map.get(&l.to.node)) else {
                continue;
            };
            let link = Link::new(
                PortRef::new(*f, l.from.port.clone()),
                PortRef::new(*t, l.to.port.clone()),
            );
            history
                .apply(graph, Edit::Connect(link))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })();
    history.end_group();
    if let Err(e) = result {
        history.undo(graph);
        return Err(e);
    }
    Ok(map.values().copied().collect())
}

/// Parses clipboard text as a graph.
pub fn parse_clipboard(text: &str) -> Result<Graph, String> {
    Graph::from_ron(text).map_err(|e| format!("the clipboard is not a rainforge graph: {e}"))
}

/// Removes nodes (and their links) as one undo step.
pub fn delete_nodes(graph: &mut Graph, history: &mut History, nodes: &[NodeId]) {
    if nodes.is_empty() {
        return;
    }
    history.begin_group();
    for n in nodes {
        let _ = history.apply(graph, Edit::RemoveNode(*n));
    }
    history.end_group();
}

/// Renames a parameter and every node that reads it, as one undo step.
pub fn rename_parameter(
    graph: &mut Graph,
    history: &mut History,
    old: &str,
    new: &str,
) -> Result<(), String> {
    if !crate::document::is_identifier(new) {
        return Err(format!(
            "{new:?} is not a valid name (letters, digits and _, not starting with a digit)"
        ));
    }
    if graph.parameter(new).is_some() {
        return Err(format!("a parameter named {new:?} exists already"));
    }
    let Some(mut p) = graph.parameter(old).cloned() else {
        return Err(format!("no parameter {old:?}"));
    };
    p.name = new.to_string();
    let readers: Vec<(NodeId, String)> = graph
        .nodes
        .iter()
        .flat_map(|n| {
            n.settings
                .iter()
                .filter(|(_, v)| **v == crate::Setting::Text(old.to_string()))
                .map(move |(k, _)| (n.id, k.clone()))
        })
        .collect();
    history.begin_group();
    let r = history
        .apply(
            graph,
            Edit::UpdateParameter {
                name: old.to_string(),
                parameter: p,
            },
        )
        .map_err(|e| e.to_string());
    if r.is_ok() {
        for (node, name) in readers {
            let _ = history.apply(
                graph,
                Edit::SetSetting {
                    node,
                    name,
                    value: Some(crate::Setting::Text(new.to_string())),
                },
            );
        }
    }
    history.end_group();
    r
}

/// The graph with parameter defaults and layout left out: two graphs with
/// the same key compile to the same WGSL, so a change between them needs new
/// uniform values only.
pub fn structure_key(graph: &Graph) -> String {
    // reroutes and comments change no code
    let mut g = without_reroutes(graph).unwrap_or_else(|| graph.clone());
    g.layout.clear();
    g.comments.clear();
    // nor does the order of nodes and links
    g.nodes.sort_by_key(|n| n.id);
    g.links.sort();
    for p in &mut g.parameters {
        p.default = crate::Value::splat(p.ty, 0.0);
        p.range = None;
        p.doc.clear();
    }
    // the functions it calls are part of its code
    let mut key = g.to_ron();
    for (path, f) in graph.functions.iter().filter(|(p, _)| {
        graph
            .nodes
            .iter()
            .any(|n| crate::function::path_of(n) == Some(p))
    }) {
        key.push_str(&format!(
            "\n{path}={:016x}",
            crate::function::content_hash(f)
        ));
    }
    key
}

/// A deterministic graph of about `n` nodes for measuring the editor: chains
/// of noise and arithmetic feeding the material output.
pub fn big_graph(n: usize) -> Graph {
    use crate::{Node, Value};
    let mut g = Graph::new();
    g.name = format!("{n} nodes");
    let out = NodeId(1);
    g.nodes.push(Node::new(out, crate::MATERIAL_OUTPUT));
    g.layout.insert(out, NodeLayout::at(0.0, 0.0));
    let chains = 8usize;
    let per = n.saturating_sub(1) / chains;
    let mut id = 2u32;
    let mut tails = Vec::new();
    for c in 0..chains {
        let mut prev: Option<NodeId> = None;
        for k in 0..per {
            let nid = NodeId(id);
            id += 1;
            let kind = if k % 2 == 0 { "math.add" } else { "math.mul" };
            g.nodes.push(
                Node::new(nid, kind)
                    .with_input("a", Value::F32(0.1 + 0.01 * k as f32))
                    .with_input("b", Value::F32(0.5)),
            );
            g.layout.insert(
                nid,
                NodeLayout::at(-200.0 * (k as f32 + 1.0), 120.0 * c as f32),
            );
            if let Some(p) = prev {
                g.links
                    .push(Link::new(PortRef::new(p, "out"), PortRef::new(nid, "a")));
            }
            prev = Some(nid);
        }
        tails.extend(prev);
    }
    // fold the chains pairwise into the roughness input
    let mut level = tails;
    while level.len() > 1 {
        let mut next = Vec::new();
        for pair in level.chunks(2) {
            if pair.len() == 1 {
                next.push(pair[0]);
                continue;
            }
            let nid = NodeId(id);
            id += 1;
            g.nodes
                .push(Node::new(nid, "math.lerp").with_input("t", Value::F32(0.5)));
            g.layout
                .insert(nid, NodeLayout::at(100.0, 60.0 * id as f32 % 900.0));
            g.links.push(Link::new(
                PortRef::new(pair[0], "out"),
                PortRef::new(nid, "a"),
            ));
            g.links.push(Link::new(
                PortRef::new(pair[1], "out"),
                PortRef::new(nid, "b"),
            ));
            next.push(nid);
        }
        level = next;
    }
    if let Some(last) = level.first() {
        let clamp = NodeId(id);
        g.nodes.push(Node::new(clamp, "math.saturate"));
        g.layout.insert(clamp, NodeLayout::at(200.0, 0.0));
        g.links.push(Link::new(
            PortRef::new(*last, "out"),
            PortRef::new(clamp, "x"),
        ));
        g.links.push(Link::new(
            PortRef::new(clamp, "out"),
            PortRef::new(out, "roughness"),
        ));
    }
    g
}

/// A tidy layout: the material output on the right, every other node in a
/// column by its distance from the output (the longest path), columns ordered
/// so that nodes sit near the nodes they feed. `size` gives each node's size
/// in graph units. Nodes the output does not use go below, by the same rule
/// among themselves. Returns the new position of every node.
pub fn arrange(graph: &Graph, size: impl Fn(NodeId) -> (f32, f32)) -> BTreeMap<NodeId, (f32, f32)> {
    const GAP_X: f32 = 70.0;
    const GAP_Y: f32 = 30.0;
    // consumers of each node
    let mut consumers: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for l in &graph.links {
        consumers.entry(l.from.node).or_default().push(l.to.node);
    }
    // column = longest path to a sink (memoised; cycles are cut)
    fn depth(
        n: NodeId,
        consumers: &BTreeMap<NodeId, Vec<NodeId>>,
        memo: &mut BTreeMap<NodeId, usize>,
        on_path: &mut BTreeSet<NodeId>,
    ) -> usize {
        if let Some(d) = memo.get(&n) {
            return *d;
        }
        if !on_path.insert(n) {
            return 0;
        }
        let d = consumers
            .get(&n)
            .map(|cs| {
                cs.iter()
                    .map(|c| depth(*c, consumers, memo, on_path) + 1)
                    .max()
                    .unwrap_or(0)
            })
            .unwrap_or(0);
        on_path.remove(&n);
        memo.insert(n, d);
        d
    }
    let mut memo = BTreeMap::new();
    let mut cols: BTreeMap<usize, Vec<NodeId>> = BTreeMap::new();
    for n in &graph.nodes {
        let d = depth(n.id, &consumers, &mut memo, &mut BTreeSet::new());
        cols.entry(d).or_default().push(n.id);
    }
    // x of each column, right to left
    let mut out = BTreeMap::new();
    let mut x = 0.0f32;
    let mut row_of: BTreeMap<NodeId, f32> = BTreeMap::new();
    for (_, ids) in cols.iter_mut() {
        // order by the mean row of consumers already placed (barycentre)
        let key = |id: &NodeId| {
            let ys: Vec<f32> = consumers
                .get(id)
                .map(|cs| cs.iter().filter_map(|c| row_of.get(c)).copied().collect())
                .unwrap_or_default();
            if ys.is_empty() {
                f32::MAX
            } else {
                ys.iter().sum::<f32>() / ys.len() as f32
            }
        };
        let mut keyed: Vec<(f32, NodeId)> = ids.iter().map(|id| (key(id), *id)).collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let width = keyed.iter().map(|(_, id)| size(*id).0).fold(0.0, f32::max);
        x -= width;
        let mut y = 0.0f32;
        for (_, id) in &keyed {
            out.insert(*id, (x, y));
            row_of.insert(*id, y);
            y += size(*id).1 + GAP_Y;
        }
        x -= GAP_X;
    }
    // centre each column vertically on the output's row
    let mut by_col: BTreeMap<i64, Vec<NodeId>> = BTreeMap::new();
    for (id, (x, _)) in &out {
        by_col.entry(*x as i64).or_default().push(*id);
    }
    for ids in by_col.values() {
        let bottom = ids
            .iter()
            .map(|id| out[id].1 + size(*id).1)
            .fold(0.0, f32::max);
        for id in ids {
            if let Some(p) = out.get_mut(id) {
                p.1 -= bottom / 2.0;
            }
        }
    }
    out
}

/// A node's size in graph units when it has not been drawn yet, from the
/// lengths of its labels, its literal editors and its settings.
pub fn estimated_size(graph: &Graph, lib: &Library, id: NodeId) -> (f32, f32) {
    const CHAR: f32 = 7.0;
    const FIELD: f32 = 45.0;
    let Some(d) = def_of(graph, lib, id) else {
        return (160.0, 60.0);
    };
    let left = d
        .inputs
        .iter()
        .map(|i| {
            let linked = graph.link_into(&PortRef::new(id, i.name)).is_some();
            let comps = graph
                .node(id)
                .and_then(|n| n.inputs.get(i.name))
                .unwrap_or(&i.default)
                .components()
                .len();
            CHAR * i.name.len() as f32 + if linked { 0.0 } else { FIELD * comps as f32 }
        })
        .fold(0.0, f32::max);
    let body = d
        .settings
        .iter()
        .map(|s| CHAR * s.name.len() as f32 + 80.0)
        .fold(0.0, f32::max);
    let right = d
        .outputs
        .iter()
        .map(|o| CHAR * (o.name.len() + 12) as f32)
        .fold(0.0, f32::max);
    let title = CHAR * (d.name.len() + 6) as f32;
    let width = (40.0 + left + body + right).max(title) * 1.1 + 10.0;
    let rows = d.inputs.len().max(d.outputs.len()).max(d.settings.len()) as f32;
    (width, 34.0 + 22.0 * rows)
}

/// Inserts a node of `kind` at `at` (graph space), linked to a wire when
/// asked: the new node's first compatible port is used. One undo step
/// (the editor's palette and its dropped-wire menu).
pub fn insert_node(
    graph: &mut Graph,
    history: &mut History,
    lib: &Library,
    kind: &str,
    at: (f32, f32),
    link_from: Option<PortRef>,
    link_to: Option<PortRef>,
) -> Result<NodeId, String> {
    let def = lib
        .get(kind)
        .ok_or_else(|| format!("unknown node kind {kind:?}"))?;
    let id = graph.next_id();
    let mut node = crate::Node::new(id, kind);
    node.version = def.version;
    for s in &def.settings {
        if let (crate::library::SettingKind::ParameterName, Some(p)) =
            (&s.kind, graph.parameters.first())
        {
            node.settings
                .insert(s.name.to_string(), crate::Setting::Text(p.name.clone()));
        }
    }
    history.begin_group();
    let mut result = history
        .apply(
            graph,
            Edit::AddNode {
                node,
                layout: Some(NodeLayout::at(at.0, at.1)),
            },
        )
        .map_err(|e| e.to_string());
    if result.is_ok() {
        let analysis = crate::analyze(graph, lib);
        if let Some(f) = link_from {
            let ty = analysis.output_type(f.node, &f.port);
            let port = kinds_accepting(lib, ty)
                .into_iter()
                .find(|(d, _)| d.kind == kind)
                .map(|(_, p)| p);
            if let Some(p) = port {
                result =
                    check_link(graph, lib, &analysis, &f, &PortRef::new(id, p)).and_then(|l| {
                        history
                            .apply(graph, Edit::Connect(l))
                            .map_err(|e| e.to_string())
                    });
            }
        } else if let Some(t) = link_to {
            let port = def.outputs.iter().find(|o| {
                !matches!(o.ty, OutputType::Fixed(_)) || {
                    let want = lib
                        .get(
                            &graph
                                .node(t.node)
                                .map(|n| n.kind.clone())
                                .unwrap_or_default(),
                        )
                        .and_then(|d| d.input(&t.port))
                        .map(|i| i.ty);
                    match (o.ty, want) {
                        (OutputType::Fixed(have), Some(PortType::Fixed(w))) => have.converts_to(w),
                        _ => true,
                    }
                }
            });
            if let Some(o) = port {
                let link = Link::new(PortRef::new(id, o.name), t);
                result = history
                    .apply(graph, Edit::Connect(link))
                    .map_err(|e| e.to_string());
            }
        }
    }
    history.end_group();
    result.map(|_| id)
}

/// Exposes the literal of an unconnected input as a parameter: declares it
/// (named after the input, made unique; its value, type and slider range
/// taken from the input), adds a Parameter node beside the node and links it
/// in. One undo step; returns the parameter's name.
pub fn expose_input(
    graph: &mut Graph,
    history: &mut History,
    lib: &Library,
    node: NodeId,
    port: &str,
) -> Result<String, String> {
    let def = def_of(graph, lib, node).ok_or_else(|| format!("#{} has an unknown kind", node.0))?;
    let input = def
        .input(port)
        .ok_or_else(|| format!("{} has no input {port:?}", def.name))?;
    if graph.link_into(&PortRef::new(node, port)).is_some() {
        return Err(format!(
            "{}.{port} is linked already",
            node_label(graph, lib, node)
        ));
    }
    let value = graph
        .node(node)
        .and_then(|n| n.inputs.get(port))
        .copied()
        .unwrap_or(input.default);
    let name = (1..)
        .map(|i| {
            if i == 1 {
                port.to_string()
            } else {
                format!("{port}_{i}")
            }
        })
        .find(|n| graph.parameter(n).is_none())
        .expect("some name is free");
    let at = graph
        .layout
        .get(&node)
        .map(|l| (l.x - 260.0, l.y))
        .unwrap_or((0.0, 0.0));
    let pid = graph.next_id();
    let mut pnode = crate::Node::new(pid, "input.parameter");
    pnode
        .settings
        .insert("name".into(), crate::Setting::Text(name.clone()));
    history.begin_group();
    let r = (|| {
        history
            .apply(
                graph,
                Edit::AddParameter(crate::Parameter {
                    name: name.clone(),
                    ty: value.ty(),
                    default: value,
                    range: input.range.or(Some((0.0, 1.0))),
                    doc: input.doc.to_string(),
                }),
            )
            .map_err(|e| e.to_string())?;
        history
            .apply(
                graph,
                Edit::AddNode {
                    node: pnode,
                    layout: Some(NodeLayout::at(at.0, at.1)),
                },
            )
            .map_err(|e| e.to_string())?;
        history
            .apply(
                graph,
                Edit::Connect(Link::new(
                    PortRef::new(pid, "value"),
                    PortRef::new(node, port),
                )),
            )
            .map_err(|e| e.to_string())
    })();
    history.end_group();
    if let Err(e) = r {
        history.undo(graph);
        return Err(e);
    }
    Ok(name)
}
