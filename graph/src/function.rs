//! Functions: reusable parts of materials, each a graph of kind `function`
//! in its own file. A function's parameters are its inputs and its
//! `output.function` nodes its outputs; a `function.call` node names the
//! file by a path relative to the calling graph's file. [`load`] reads the
//! files a graph calls (and the ones they call), refusing a function that
//! calls itself; the code generator writes each function once as a WGSL
//! function; [`inline`] replaces the calls by the functions' nodes for the
//! CPU evaluator.

use crate::analysis::analyze;
use crate::document::{Graph, GraphKind, Link, Node, NodeId, PortRef, Setting};
use crate::library::{
    Category, FUNCTION_CALL, FUNCTION_OUTPUT, Hint, InputDef, Library, NodeDef, OutputDef,
    OutputType, PortType, SettingDef, SettingKind, Stage,
};
use crate::types::ValueType;
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// Why the functions a graph calls could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FunctionError {
    #[error("node {node}: the function call names no file (set its path)")]
    NoPath { node: NodeId },
    #[error("node {node}: cannot read the function {path}: {message}")]
    Read {
        node: NodeId,
        path: String,
        message: String,
    },
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        node: NodeId,
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("node {node}: {path} is a {kind} graph, not a function")]
    NotAFunction {
        node: NodeId,
        path: String,
        kind: GraphKind,
    },
    #[error("node {node}: a function calls itself: {}", chain.join(" -> "))]
    Recursive { node: NodeId, chain: Vec<String> },
}

impl FunctionError {
    /// The node of the calling graph the problem starts at.
    pub fn node(&self) -> NodeId {
        match self {
            FunctionError::NoPath { node }
            | FunctionError::Read { node, .. }
            | FunctionError::Parse { node, .. }
            | FunctionError::NotAFunction { node, .. }
            | FunctionError::Recursive { node, .. } => *node,
        }
    }
}

pub use crate::document::path_of;

/// `a/./b/../c` as `a/c`, without touching the disk.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Reads the function graphs `graph` calls into `graph.functions`, and the
/// ones those call, from `dir` (the folder of the graph's file). `own` is
/// the graph's own file, when it has one: a function that calls itself,
/// directly or through others, is refused naming the chain.
pub fn load(graph: &mut Graph, dir: &Path, own: Option<&Path>) -> Result<(), FunctionError> {
    let mut stack: Vec<PathBuf> = own.map(normalize).into_iter().collect();
    let mut cache = HashMap::new();
    load_in(graph, dir, &mut stack, &mut cache)
}

fn load_in(
    graph: &mut Graph,
    dir: &Path,
    stack: &mut Vec<PathBuf>,
    cache: &mut HashMap<PathBuf, Graph>,
) -> Result<(), FunctionError> {
    graph.functions.clear();
    let calls: Vec<(NodeId, Option<String>)> = graph
        .nodes
        .iter()
        .filter(|n| n.kind == FUNCTION_CALL)
        .map(|n| (n.id, path_of(n).map(str::to_string)))
        .collect();
    for (node, rel) in calls {
        let rel = rel.ok_or(FunctionError::NoPath { node })?;
        if graph.functions.contains_key(&rel) {
            continue;
        }
        let full = normalize(&dir.join(&rel));
        let shown = |p: &Path| p.display().to_string();
        if let Some(i) = stack.iter().position(|p| *p == full) {
            let mut chain: Vec<String> = stack[i..].iter().map(|p| shown(p)).collect();
            chain.push(shown(&full));
            return Err(FunctionError::Recursive { node, chain });
        }
        let f = match cache.get(&full) {
            Some(f) => f.clone(),
            None => {
                let text = std::fs::read_to_string(&full).map_err(|e| FunctionError::Read {
                    node,
                    path: shown(&full),
                    message: e.to_string(),
                })?;
                let mut f = Graph::from_ron(&text).map_err(|e| FunctionError::Parse {
                    node,
                    path: shown(&full),
                    line: e.line,
                    column: e.column,
                    message: e.message,
                })?;
                if f.kind != GraphKind::Function {
                    return Err(FunctionError::NotAFunction {
                        node,
                        path: shown(&full),
                        kind: f.kind,
                    });
                }
                stack.push(full.clone());
                let fdir = full.parent().map(Path::to_path_buf).unwrap_or_default();
                let r = load_in(&mut f, &fdir, stack, cache);
                stack.pop();
                // the chain is named from the call that starts it
                r.map_err(|e| match e {
                    FunctionError::Recursive { chain, .. } => {
                        FunctionError::Recursive { node, chain }
                    }
                    other => other,
                })?;
                cache.insert(full.clone(), f.clone());
                f
            }
        };
        graph.functions.insert(rel, f);
    }
    Ok(())
}

/// A function's inputs (its parameters) and outputs (name and type).
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    pub inputs: Vec<crate::document::Parameter>,
    pub outputs: Vec<(String, ValueType)>,
}

/// The outputs of a function graph: its `output.function` nodes in node
/// order, each with its name and the type of the value it receives.
pub fn signature(f: &Graph, lib: &Library) -> Signature {
    let a = analyze(f, lib);
    let outputs = f
        .nodes
        .iter()
        .filter(|n| n.kind == FUNCTION_OUTPUT)
        .map(|n| {
            let name = match n.settings.get("name") {
                Some(Setting::Text(t)) => t.clone(),
                _ => "out".into(),
            };
            (
                name,
                a.generic.get(&n.id).copied().unwrap_or(ValueType::F32),
            )
        })
        .collect();
    Signature {
        inputs: f.parameters.clone(),
        outputs,
    }
}

/// A stable 64-bit hash (FNV-1a) of a function graph's text (but its
/// layout, comments, reroutes and the paths of its calls) and of the functions it calls: the
/// same content gives the same hash on every run, wherever it is saved.
pub fn content_hash(f: &Graph) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    // where the functions it calls live does not change what it computes
    // nor do its layout, comments and reroutes
    let mut g = without_reroutes(f).unwrap_or_else(|| f.clone());
    for n in g.nodes.iter_mut().filter(|n| n.kind == FUNCTION_CALL) {
        n.settings.remove("path");
    }
    g.layout.clear();
    g.comments.clear();
    eat(g.to_ron().as_bytes());
    let mut called: Vec<u64> = f.functions.values().map(content_hash).collect();
    called.sort();
    for h in called {
        eat(&h.to_le_bytes());
    }
    h
}

/// The WGSL name of a function: its graph's name (as an identifier) and
/// its content hash, so two functions never share one.
pub fn wgsl_name(f: &Graph) -> String {
    let stem: String = f
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .take(32)
        .collect();
    let stem = stem.trim_matches('_');
    let stem = if stem.is_empty() { "function" } else { stem };
    format!("fn_{stem}_{:08x}", content_hash(f) as u32)
}

/// The WGSL name of a function's output struct field for output `name`.
pub fn output_field(name: &str) -> String {
    format!("o_{name}")
}

fn intern(s: &str) -> &'static str {
    static STRINGS: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = STRINGS
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(|p| p.into_inner());
    if let Some(s) = set.get(s) {
        return s;
    }
    let leaked: &'static str = Box::leak(s.to_string().into_boxed_str());
    set.insert(leaked);
    leaked
}

/// The node definition of a call of the function `graph` loaded for
/// `node`: inputs from its parameters, outputs from its output nodes. One
/// definition per function content, made once.
pub fn call_def(graph: &Graph, node: &Node, lib: &Library) -> Option<&'static NodeDef> {
    let f = graph.functions.get(path_of(node)?)?;
    static DEFS: OnceLock<Mutex<HashMap<u64, &'static NodeDef>>> = OnceLock::new();
    let key = content_hash(f);
    let defs = DEFS.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(d) = defs.lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
        return Some(d);
    }
    let base = lib.get(FUNCTION_CALL)?;
    let sig = signature(f, lib);
    let name = if f.name.is_empty() {
        path_of(node).unwrap_or("function")
    } else {
        &f.name
    };
    let def = NodeDef {
        kind: FUNCTION_CALL,
        name: intern(name),
        category: Category::Function,
        doc: intern(&f.description),
        version: f.version,
        inputs: sig
            .inputs
            .iter()
            .map(|p| InputDef {
                name: intern(&p.name),
                ty: PortType::Fixed(p.ty),
                default: p.default,
                range: p.range,
                hint: Hint::None,
                doc: intern(&p.doc),
            })
            .collect(),
        outputs: sig
            .outputs
            .iter()
            .map(|(n, t)| OutputDef {
                name: intern(n),
                ty: OutputType::Fixed(*t),
                doc: "",
            })
            .collect(),
        settings: vec![SettingDef {
            name: "path",
            kind: SettingKind::FunctionPath,
            default: Setting::Text(String::new()),
            doc: base.settings.first().map(|s| s.doc).unwrap_or(""),
        }],
        rules: Vec::new(),
        const_expr: false,
        eval: base.eval,
        stages: &[Stage::Surface],
        function: Some(intern(&wgsl_name(f))),
        preview_note: None,
    };
    let def: &'static NodeDef = Box::leak(Box::new(def));
    defs.lock()
        .unwrap_or_else(|p| p.into_inner())
        .insert(key, def);
    Some(def)
}

/// Whether `graph` calls functions.
pub fn has_calls(graph: &Graph) -> bool {
    graph.nodes.iter().any(|n| n.kind == FUNCTION_CALL)
}

/// `graph` with every call replaced by the function's nodes (the
/// functions' own calls too): an input becomes a constant node fed by what
/// fed the call's input (or holding its literal), an output a constant
/// node its readers read. Calls whose function is not loaded stay.
pub fn inline(graph: &Graph, lib: &Library) -> Graph {
    let mut g = graph.clone();
    g.functions.clear();
    let mut next = graph.next_id().0;
    let mut fresh = || {
        let id = NodeId(next);
        next += 1;
        id
    };
    let const_kind = |t: ValueType| match t {
        ValueType::F32 => "const.float",
        ValueType::Vec2 => "const.vec2",
        ValueType::Vec3 => "const.vec3",
        ValueType::Vec4 => "const.vec4",
    };
    for call in graph.nodes.iter().filter(|n| n.kind == FUNCTION_CALL) {
        let Some(f) = path_of(call).and_then(|p| graph.functions.get(p)) else {
            continue;
        };
        let f = inline(f, lib);
        let sig = signature(&f, lib);
        let mut ids: BTreeMap<NodeId, NodeId> = BTreeMap::new();
        for n in &f.nodes {
            ids.insert(n.id, fresh());
        }
        // inputs: one constant per parameter, fed as the call's input was
        let mut input_of: BTreeMap<String, NodeId> = BTreeMap::new();
        for p in &sig.inputs {
            let id = fresh();
            let mut c = Node::new(id, const_kind(p.ty));
            let literal = call.inputs.get(&p.name).copied().unwrap_or(p.default);
            c.inputs.insert("value".into(), literal);
            g.nodes.push(c);
            if let Some(l) = graph.link_into(&PortRef::new(call.id, p.name.clone())) {
                g.links
                    .push(Link::new(l.from.clone(), PortRef::new(id, "value")));
            }
            input_of.insert(p.name.clone(), id);
        }
        // the function's nodes; its parameter reads become the constants,
        // its outputs constants of the output's type
        let mut out_of: BTreeMap<String, NodeId> = BTreeMap::new();
        let mut replaced: BTreeMap<NodeId, NodeId> = BTreeMap::new();
        for n in &f.nodes {
            let setting = |k: &str| match n.settings.get(k) {
                Some(Setting::Text(t)) => t.clone(),
                _ => String::new(),
            };
            if n.kind == "input.parameter"
                && let Some(c) = input_of.get(&setting("name"))
            {
                replaced.insert(n.id, *c);
                continue;
            }
            let mut m = n.clone();
            m.id = ids[&n.id];
            if n.kind == FUNCTION_OUTPUT {
                let name = if setting("name").is_empty() {
                    "out".into()
                } else {
                    setting("name")
                };
                let t = sig
                    .outputs
                    .iter()
                    .find(|o| o.0 == name)
                    .map_or(ValueType::F32, |o| o.1);
                m = Node::new(m.id, const_kind(t));
                if let Some(v) = n.inputs.get("value") {
                    m.inputs.insert("value".into(), v.convert(t).unwrap_or(*v));
                }
                out_of.insert(name, m.id);
            }
            g.nodes.push(m);
        }
        let port_out = |n: NodeId, port: &str| -> Option<PortRef> {
            match replaced.get(&n) {
                Some(c) => Some(PortRef::new(*c, "out")),
                None => ids.get(&n).map(|id| PortRef::new(*id, port)),
            }
        };
        // a link to or from a node the function lacks is left out (analysis
        // reports it on the call)
        for l in &f.links {
            if replaced.contains_key(&l.to.node) {
                continue;
            }
            if let (Some(from), Some(to)) =
                (port_out(l.from.node, &l.from.port), ids.get(&l.to.node))
            {
                g.links
                    .push(Link::new(from, PortRef::new(*to, l.to.port.clone())));
            }
        }
        // the call's readers read the outputs' constants
        for l in g.links.iter_mut() {
            if l.from.node == call.id
                && let Some(o) = out_of.get(&l.from.port)
            {
                l.from = PortRef::new(*o, "out");
            }
        }
        g.links.retain(|l| l.to.node != call.id);
        g.nodes.retain(|n| n.id != call.id);
        g.layout.remove(&call.id);
    }
    g
}

/// What [`make_function`] makes: the function graph, and the edits that
/// replace the nodes by one call of it (one undo step when applied in a
/// group).
pub struct MadeFunction {
    pub function: Graph,
    pub edits: Vec<crate::edit::Edit>,
    /// The call node the edits add.
    pub call: NodeId,
}

/// Turns the nodes `nodes` of `graph` into a function graph saved at
/// `path` (as the call names it): every value flowing in becomes an input
/// (a parameter of the function, named after the port it feeds), every
/// value flowing out an output (named after the port it leaves); parameter
/// reads stay in the calling graph and feed inputs. The graph's other
/// nodes see the same values, so it renders the same pixels.
pub fn make_function(
    graph: &Graph,
    lib: &Library,
    nodes: &[NodeId],
    path: &str,
    name: &str,
) -> Result<MadeFunction, String> {
    use crate::document::{NodeLayout, Parameter};
    use crate::edit::Edit;
    let analysis = analyze(graph, lib);
    let inside: std::collections::BTreeSet<NodeId> = nodes
        .iter()
        .copied()
        .filter(|id| graph.node(*id).is_some_and(|n| n.kind != "input.parameter"))
        .collect();
    if inside.is_empty() {
        return Err("select the nodes to make a function of".into());
    }
    for id in &inside {
        let n = graph.node(*id).ok_or("a selected node is gone")?;
        if lib.def_of(graph, n).is_none_or(|d| d.is_output()) {
            return Err(format!(
                "node {id} ({}) cannot go into a function (outputs and unknown kinds stay)",
                n.kind
            ));
        }
    }
    let unique = |taken: &mut BTreeSet<String>, want: &str| -> String {
        let base = if crate::document::is_identifier(want) {
            want.to_string()
        } else {
            "value".into()
        };
        let mut n = base.clone();
        let mut k = 2;
        while !taken.insert(n.clone()) {
            n = format!("{base}_{k}");
            k += 1;
        }
        n
    };
    use std::collections::BTreeSet;
    // inputs: one per outside value read inside (in link order)
    let mut inputs: Vec<(PortRef, String, ValueType)> = Vec::new();
    let mut taken = BTreeSet::new();
    let mut links = graph.links.clone();
    links.sort();
    for l in &links {
        if inside.contains(&l.to.node)
            && !inside.contains(&l.from.node)
            && !inputs.iter().any(|(p, _, _)| *p == l.from)
        {
            let ty = analysis
                .output_type(l.from.node, &l.from.port)
                .unwrap_or(ValueType::F32);
            // a parameter read keeps the parameter's name
            let want = match graph.node(l.from.node) {
                Some(n) if n.kind == "input.parameter" => match n.settings.get("name") {
                    Some(Setting::Text(t)) => t.clone(),
                    _ => l.to.port.clone(),
                },
                // a one-letter operand says less than the value's own name
                _ if l.to.port.len() <= 1 => l.from.port.clone(),
                _ => l.to.port.clone(),
            };
            inputs.push((l.from.clone(), unique(&mut taken, &want), ty));
        }
    }
    let mut outputs: Vec<(PortRef, String)> = Vec::new();
    let mut taken = BTreeSet::new();
    for l in &links {
        if inside.contains(&l.from.node)
            && !inside.contains(&l.to.node)
            && !outputs.iter().any(|(p, _)| *p == l.from)
        {
            outputs.push((l.from.clone(), unique(&mut taken, &l.from.port)));
        }
    }
    if outputs.is_empty() {
        return Err("nothing outside reads the selected nodes: a function needs an output".into());
    }
    // the function graph
    let mut f = Graph::new();
    f.kind = GraphKind::Function;
    f.name = name.to_string();
    let pos = |id: &NodeId| graph.layout.get(id).map(|l| (l.x, l.y));
    let (mut x0, mut x1, mut y0) = (f32::MAX, f32::MIN, 0.0f32);
    for id in &inside {
        f.nodes
            .push(graph.node(*id).cloned().ok_or("a selected node is gone")?);
        if let Some((x, y)) = pos(id) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            f.layout.insert(*id, NodeLayout::at(x, y));
        }
    }
    if x0 > x1 {
        (x0, x1) = (0.0, 400.0);
    }
    for l in &links {
        if inside.contains(&l.from.node) && inside.contains(&l.to.node) {
            f.links.push(l.clone());
        }
    }
    let mut next = graph.next_id().0;
    let mut fresh = || {
        let id = NodeId(next);
        next += 1;
        id
    };
    for (k, (from, pname, ty)) in inputs.iter().enumerate() {
        f.parameters.push(Parameter {
            name: pname.clone(),
            ty: *ty,
            default: crate::types::Value::splat(*ty, 0.0),
            range: None,
            doc: String::new(),
        });
        let id = fresh();
        f.nodes.push(
            Node::new(id, "input.parameter").with_setting("name", Setting::Text(pname.clone())),
        );
        f.layout
            .insert(id, NodeLayout::at(x0 - 300.0, y0 + 90.0 * k as f32));
        for l in &links {
            if l.from == *from && inside.contains(&l.to.node) {
                f.links
                    .push(Link::new(PortRef::new(id, "value"), l.to.clone()));
            }
        }
    }
    for (k, (from, oname)) in outputs.iter().enumerate() {
        let id = fresh();
        f.nodes.push(
            Node::new(id, FUNCTION_OUTPUT).with_setting("name", Setting::Text(oname.clone())),
        );
        f.layout
            .insert(id, NodeLayout::at(x1 + 300.0, y0 + 90.0 * k as f32));
        f.links
            .push(Link::new(from.clone(), PortRef::new(id, "value")));
    }
    // the caller: the nodes out, one call in, wired as they were
    let call = fresh();
    let mut edits: Vec<Edit> = inside.iter().map(|id| Edit::RemoveNode(*id)).collect();
    let (cx, cy, count) = inside
        .iter()
        .filter_map(pos)
        .fold((0.0, 0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1, a.2 + 1.0));
    edits.push(Edit::AddNode {
        node: Node::new(call, FUNCTION_CALL).with_setting("path", Setting::Text(path.to_string())),
        layout: (count > 0.0).then(|| NodeLayout::at(cx / count, cy / count)),
    });
    for (from, pname, _) in &inputs {
        edits.push(Edit::Connect(Link::new(
            from.clone(),
            PortRef::new(call, pname.clone()),
        )));
    }
    for l in &links {
        if inside.contains(&l.from.node) && !inside.contains(&l.to.node) {
            let (_, oname) = outputs
                .iter()
                .find(|(p, _)| *p == l.from)
                .expect("every outflow is an output");
            edits.push(Edit::Connect(Link::new(
                PortRef::new(call, oname.clone()),
                l.to.clone(),
            )));
        }
    }
    Ok(MadeFunction {
        function: f,
        edits,
        call,
    })
}

/// `graph` with its reroutes linked through: every link out of a reroute
/// starts where the reroute's input comes from. `None` when it has no
/// reroute to remove (a reroute whose input is unlinked stays: it passes
/// its literal on).
pub fn without_reroutes(graph: &Graph) -> Option<Graph> {
    use crate::library::REROUTE;
    let reroutes: BTreeSet<NodeId> = graph
        .nodes
        .iter()
        .filter(|n| n.kind == REROUTE)
        .filter(|n| graph.link_into(&PortRef::new(n.id, "in")).is_some())
        .map(|n| n.id)
        .collect();
    if reroutes.is_empty() {
        return None;
    }
    // the source behind a chain of reroutes (a cycle of them stays put)
    let source = |from: &PortRef| -> PortRef {
        let mut at = from.clone();
        for _ in 0..=reroutes.len() {
            if !reroutes.contains(&at.node) {
                return at;
            }
            match graph.link_into(&PortRef::new(at.node, "in")) {
                Some(l) => at = l.from.clone(),
                None => return at,
            }
        }
        from.clone()
    };
    let mut g = graph.clone();
    g.links = graph
        .links
        .iter()
        .filter(|l| !reroutes.contains(&l.to.node))
        .map(|l| Link::new(source(&l.from), l.to.clone()))
        .collect();
    g.nodes.retain(|n| !reroutes.contains(&n.id));
    for id in &reroutes {
        g.layout.remove(id);
    }
    Some(g)
}

impl Library {
    /// The definition of a node of `graph`: its kind's, or for a function
    /// call the function's signature (ports named after its inputs and
    /// outputs), when the function is loaded.
    pub fn def_of<'a>(
        &'a self,
        graph: &Graph,
        node: &crate::document::Node,
    ) -> Option<&'a NodeDef> {
        if node.kind == FUNCTION_CALL {
            return call_def(graph, node, self).or_else(|| self.get(&node.kind));
        }
        self.get(&node.kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A function file with a link to a node it lacks: inlined without it
    /// (analysis reports the link on the call), not a panic.
    #[test]
    fn inlining_a_function_with_a_dangling_link_leaves_the_link_out() {
        let mut f = Graph::new();
        f.kind = GraphKind::Function;
        f.nodes.push(Node::new(NodeId(1), FUNCTION_OUTPUT));
        f.links.push(Link::new(
            PortRef::new(NodeId(9), "out"),
            PortRef::new(NodeId(1), "value"),
        ));
        let mut g = Graph::new();
        g.nodes
            .push(Node::new(NodeId(1), crate::library::MATERIAL_OUTPUT));
        g.nodes.push(
            Node::new(NodeId(2), FUNCTION_CALL).with_setting("path", Setting::Text("f.ron".into())),
        );
        g.functions.insert("f.ron".into(), f);
        let inlined = inline(&g, crate::library());
        assert!(!has_calls(&inlined));
        assert!(
            inlined
                .links
                .iter()
                .all(|l| inlined.node(l.from.node).is_some())
        );
    }

    #[test]
    fn normalize_removes_dots() {
        assert_eq!(
            normalize(Path::new("a/./b/../c.ron")),
            PathBuf::from("a/c.ron")
        );
        assert_eq!(normalize(Path::new("../x.ron")), PathBuf::from("../x.ron"));
    }
}
