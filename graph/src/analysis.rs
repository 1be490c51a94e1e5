//! Validation and type inference over a graph document.
//!
//! [`analyze`] checks the document's structure (ids, kinds, versions, ports,
//! links, literals, settings, parameters, the output node), finds cycles
//! (naming every node on each), infers the type of every output port with the
//! implicit conversions of [`crate::types`], and orders the nodes the material
//! output depends on. Errors carry the node ids and port they are about so an
//! editor can mark them.

use crate::document::{Graph, GraphKind, Link, NodeId, PortRef, Setting, is_identifier};
use crate::library::{
    ConstRule, EFFECT_CONTEXTS, Library, NodeDef, OutputType, PortType, SettingKind, Stage,
};
use crate::types::{Value, ValueType};
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::fmt;

/// One problem found in a graph.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    #[error(
        "node {node}: the function {path:?} is not loaded (its file was not read with the graph)"
    )]
    FunctionNotLoaded { node: NodeId, path: String },
    #[error("node {node}: in the function {path:?}: {message}")]
    InFunction {
        node: NodeId,
        path: String,
        message: String,
    },
    #[error("node {id}: the id is used by more than one node")]
    DuplicateId { id: NodeId },
    #[error("node {node}: unknown node kind {kind:?}")]
    UnknownKind { node: NodeId, kind: String },
    #[error(
        "node {node} ({kind}): made with version {version} of the node, this library has version {supported}"
    )]
    UnsupportedVersion {
        node: NodeId,
        kind: String,
        version: u32,
        supported: u32,
    },
    #[error("node {node} ({kind}): has no {direction} port {port:?}")]
    UnknownPort {
        node: NodeId,
        kind: String,
        port: String,
        direction: Direction,
    },
    #[error("link {link}: node {missing} does not exist")]
    DanglingLink {
        link: LinkText,
        missing: NodeId,
        other: NodeId,
    },
    #[error("node {node}: input {port:?} has more than one incoming link")]
    MultipleLinks { node: NodeId, port: String },
    #[error("node {node}: input {port:?} literal {found} cannot convert to {expected}")]
    LiteralType {
        node: NodeId,
        port: String,
        expected: ValueType,
        found: ValueType,
    },
    #[error("node {node}: input {port:?} literal is not a finite number")]
    NonFinite { node: NodeId, port: String },
    #[error(
        "node {node}: input {port:?} expects {expected}, but {from} gives {found}, which does not convert"
    )]
    TypeMismatch {
        node: NodeId,
        port: String,
        from: PortRef,
        found: ValueType,
        expected: ValueType,
    },
    #[error(
        "node {node}: output {port:?} (used by node {consumer}) reads a component that its {ty} input does not have"
    )]
    MissingComponent {
        node: NodeId,
        port: String,
        ty: ValueType,
        consumer: NodeId,
    },
    #[error("cycle through nodes {}", list(nodes))]
    Cycle { nodes: Vec<NodeId> },
    #[error(
        "the graph has no material output node ({})",
        crate::library::MATERIAL_OUTPUT
    )]
    MissingOutput,
    #[error("the graph has {} output nodes ({}); it needs exactly one", nodes.len(), nodes.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", "))]
    MultipleOutputs { nodes: Vec<NodeId> },
    #[error("node {node}: setting {setting:?}: {message}")]
    BadSetting {
        node: NodeId,
        setting: String,
        message: String,
    },
    #[error("node {node}: reads parameter {name:?}, which the graph does not declare")]
    UnknownParameter { node: NodeId, name: String },
    #[error("parameter {name:?}: {message}")]
    BadParameter { name: String, message: String },
    #[error(
        "the document has format version {found}; this rainforge reads graph format versions {}",
        supported_formats()
    )]
    UnsupportedFormat { found: u32 },
    /// A literal input breaks a rule of the WGSL specification on constant
    /// arguments (the shader would be refused by a conforming compiler).
    #[error("node {node}: input {port:?}: {message}")]
    ConstantArgument {
        node: NodeId,
        port: String,
        message: String,
    },
    #[error(
        "{kind} graphs are not supported by this build (it compiles material and effect graphs)"
    )]
    UnsupportedKind { kind: GraphKind },
    #[error(
        "node {node} ({kind}): cannot be used in {graph} graphs; it belongs in {}",
        stages_of(allowed)
    )]
    WrongKind {
        node: NodeId,
        kind: String,
        graph: GraphKind,
        allowed: Vec<Stage>,
    },
    #[error(
        "node {node} ({kind}): feeds the {context} context, where it cannot run; it belongs in {}",
        stages_of(allowed)
    )]
    WrongContext {
        node: NodeId,
        kind: String,
        context: Stage,
        allowed: Vec<Stage>,
    },
    #[error("the effect has no {context} context (a {kind} node)")]
    MissingContext { context: Stage, kind: &'static str },
    #[error("the effect has {} {context} contexts ({}); it needs exactly one", nodes.len(), list(nodes))]
    MultipleContexts { context: Stage, nodes: Vec<NodeId> },
    #[error(
        "node {node}: reads the particle attribute {attribute:?}, which nothing writes (connect or set it on the initialize or update context)"
    )]
    UnwrittenAttribute { node: NodeId, attribute: String },
    #[error(
        "node {node} ({kind}): reads {what}, but the spawn context ({spawn}) has none: set its {setting}"
    )]
    NoSource {
        node: NodeId,
        kind: &'static str,
        what: &'static str,
        spawn: NodeId,
        setting: &'static str,
    },
}

fn stages_of(stages: &[Stage]) -> String {
    let names: Vec<String> = stages
        .iter()
        .map(|s| match s {
            Stage::Surface => "material graphs".to_string(),
            s => format!("the {s} context"),
        })
        .collect();
    names.join(", ")
}

/// The graph format versions this build reads, for messages.
pub fn supported_formats() -> String {
    let (lo, hi) = (
        crate::document::OLDEST_FORMAT_VERSION,
        crate::document::FORMAT_VERSION,
    );
    if lo == hi {
        format!("{hi}")
    } else {
        format!("{lo} to {hi}")
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Input,
    Output,
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Direction::Input => "input",
            Direction::Output => "output",
        })
    }
}

/// A link, printed as `#1.out -> #2.a`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkText(pub Link);

impl fmt::Display for LinkText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} -> {}", self.0.from, self.0.to)
    }
}

fn list(nodes: &[NodeId]) -> String {
    nodes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(" -> ")
}

impl GraphError {
    /// The nodes the error is about, first the one to mark.
    pub fn nodes(&self) -> Vec<NodeId> {
        use GraphError::*;
        match self {
            DuplicateId { id } => vec![*id],
            UnknownKind { node, .. }
            | UnsupportedVersion { node, .. }
            | UnknownPort { node, .. }
            | MultipleLinks { node, .. }
            | LiteralType { node, .. }
            | NonFinite { node, .. }
            | BadSetting { node, .. }
            | UnknownParameter { node, .. }
            | ConstantArgument { node, .. }
            | WrongKind { node, .. }
            | WrongContext { node, .. }
            | UnwrittenAttribute { node, .. }
            | FunctionNotLoaded { node, .. }
            | InFunction { node, .. } => vec![*node],
            NoSource { node, spawn, .. } => vec![*node, *spawn],
            TypeMismatch { node, from, .. } => vec![*node, from.node],
            MissingComponent { node, consumer, .. } => vec![*node, *consumer],
            DanglingLink { other, .. } => vec![*other],
            Cycle { nodes } | MultipleOutputs { nodes } | MultipleContexts { nodes, .. } => {
                nodes.clone()
            }
            MissingOutput
            | BadParameter { .. }
            | UnsupportedFormat { .. }
            | UnsupportedKind { .. }
            | MissingContext { .. } => vec![],
        }
    }

    /// The port the error is about, if any.
    pub fn port(&self) -> Option<&str> {
        use GraphError::*;
        match self {
            UnknownPort { port, .. }
            | MultipleLinks { port, .. }
            | LiteralType { port, .. }
            | NonFinite { port, .. }
            | TypeMismatch { port, .. }
            | ConstantArgument { port, .. }
            | MissingComponent { port, .. } => Some(port),
            _ => None,
        }
    }

    /// Structural errors make the document unusable wherever they are; type
    /// errors and cycles only matter where the output depends on them.
    pub fn is_structural(&self) -> bool {
        !matches!(
            self,
            GraphError::TypeMismatch { .. }
                | GraphError::MissingComponent { .. }
                | GraphError::Cycle { .. }
                | GraphError::ConstantArgument { .. }
                | GraphError::WrongContext { .. }
                | GraphError::UnwrittenAttribute { .. }
        )
    }
}

/// What is known about a graph after analysis.
#[derive(Debug, Clone, Default)]
pub struct Analysis {
    /// The material output node, when there is exactly one; in an effect,
    /// its output context.
    pub output: Option<NodeId>,
    /// The nodes whose inputs are the graph's results: the material output,
    /// or an effect's context nodes (in the order they run).
    pub roots: Vec<(Stage, NodeId)>,
    /// The stages each used node runs in (the contexts that read it).
    pub stages: HashMap<NodeId, BTreeSet<Stage>>,
    /// Nodes the output depends on, dependencies first, in an order that
    /// depends only on the graph's structure (not on ids or file order).
    pub order: Vec<NodeId>,
    /// The resolved generic type `T` of each typed node.
    pub generic: HashMap<NodeId, ValueType>,
    /// The type of each typed output port.
    pub outputs: HashMap<(NodeId, String), ValueType>,
    /// Every problem found in the document.
    pub errors: Vec<GraphError>,
    reachable: HashSet<NodeId>,
}

impl Analysis {
    /// Errors that stop the graph from compiling: structural errors anywhere,
    /// and type errors or cycles in nodes the output depends on.
    pub fn blocking_errors(&self) -> Vec<&GraphError> {
        self.errors
            .iter()
            .filter(|e| e.is_structural() || self.touches_output(e))
            .collect()
    }

    fn touches_output(&self, e: &GraphError) -> bool {
        match e {
            // what matters is whether the reader of the component is used
            GraphError::MissingComponent { consumer, .. } => self.reachable.contains(consumer),
            _ => e.nodes().iter().any(|n| self.reachable.contains(n)),
        }
    }

    /// Errors in nodes the output does not use: worth a warning only.
    pub fn warnings(&self) -> Vec<&GraphError> {
        self.errors
            .iter()
            .filter(|e| !e.is_structural() && !self.touches_output(e))
            .collect()
    }

    pub fn is_reachable(&self, node: NodeId) -> bool {
        self.reachable.contains(&node)
    }

    pub fn output_type(&self, node: NodeId, port: &str) -> Option<ValueType> {
        self.outputs.get(&(node, port.to_string())).copied()
    }
}

/// The type a node's output port has, given its resolved generic type and,
/// for parameter nodes, the parameter's type.
pub fn output_port_type(
    def: &NodeDef,
    port: &str,
    generic: ValueType,
    parameter: Option<ValueType>,
) -> Option<ValueType> {
    let out = def.output(port)?;
    let ty = match out.ty {
        OutputType::Fixed(t) => t,
        OutputType::Generic => generic,
        OutputType::Parameter => parameter?,
    };
    if def.kind == "vector.split" {
        let index = ["x", "y", "z", "w"].iter().position(|c| *c == port)?;
        if index >= generic.components() {
            return None;
        }
    }
    Some(ty)
}

/// Checks and types a graph against a node library.
pub fn analyze(graph: &Graph, lib: &Library) -> Analysis {
    let mut a = Analysis::default();
    let mut errors = Vec::new();

    if !(crate::document::OLDEST_FORMAT_VERSION..=crate::document::FORMAT_VERSION)
        .contains(&graph.format_version)
    {
        errors.push(GraphError::UnsupportedFormat {
            found: graph.format_version,
        });
    }

    // ---- parameters
    let mut param_names = HashSet::new();
    for p in &graph.parameters {
        if !is_identifier(&p.name) {
            errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message:
                    "the name must be an identifier (letters, digits, _; not starting with a digit)"
                        .into(),
            });
        }
        if !param_names.insert(p.name.as_str()) {
            errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: "declared twice".into(),
            });
        }
        if p.default.ty() != p.ty {
            errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: format!(
                    "the default is a {} but the parameter is a {}",
                    p.default.ty(),
                    p.ty
                ),
            });
        }
        if !p.default.is_finite() {
            errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: "the default is not finite".into(),
            });
        }
        if let Some((lo, hi)) = p.range
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            errors.push(GraphError::BadParameter {
                name: p.name.clone(),
                message: format!("the range ({lo}, {hi}) is not an ordered pair of finite numbers"),
            });
        }
    }

    // ---- nodes
    let mut defs: BTreeMap<NodeId, &NodeDef> = BTreeMap::new();
    let mut index: HashMap<NodeId, usize> = HashMap::new();
    let mut ids = HashSet::new();
    let mut outputs = Vec::new();
    // the blocking errors of each called function, by path
    let mut called: HashMap<&str, Vec<String>> = HashMap::new();
    for (i, n) in graph.nodes.iter().enumerate() {
        if !ids.insert(n.id) {
            errors.push(GraphError::DuplicateId { id: n.id });
            continue;
        }
        if n.kind == crate::library::FUNCTION_CALL
            && let Some(path) = crate::document::path_of(n)
            && !graph.functions.contains_key(path)
        {
            errors.push(GraphError::FunctionNotLoaded {
                node: n.id,
                path: path.to_string(),
            });
        }
        let Some(def) = lib.def_of(graph, n) else {
            errors.push(GraphError::UnknownKind {
                node: n.id,
                kind: n.kind.clone(),
            });
            continue;
        };
        if n.version == 0 || n.version > def.version {
            errors.push(GraphError::UnsupportedVersion {
                node: n.id,
                kind: n.kind.clone(),
                version: n.version,
                supported: def.version,
            });
        }
        if !def.allowed_in_kind(graph.kind) {
            errors.push(GraphError::WrongKind {
                node: n.id,
                kind: n.kind.clone(),
                graph: graph.kind,
                allowed: def.stages.to_vec(),
            });
        } else if def.is_output() {
            outputs.push(n.id);
        }
        if def.kind == "effect.spawn" {
            for (port, what) in [
                ("rate", "a spawn rate"),
                ("per_event", "births per event"),
                ("burst", "a burst"),
            ] {
                if let Some(v) = n.inputs.get(port)
                    && v.components().iter().any(|r| *r < 0.0)
                {
                    errors.push(GraphError::ConstantArgument {
                        node: n.id,
                        port: port.into(),
                        message: format!("{what} must not be negative"),
                    });
                }
            }
            let setting = |name: &str| match n.settings.get(name) {
                Some(crate::document::Setting::Text(t)) => t.clone(),
                _ => String::new(),
            };
            let emitter = setting("emitter");
            if !setting("events_of").is_empty() && !emitter.is_empty() && emitter != "none" {
                errors.push(GraphError::ConstantArgument {
                    node: n.id,
                    port: "emitter".into(),
                    message: format!(
                        "spawn runs for the {emitter} and on events of {:?}: an effect takes one of the two",
                        setting("events_of")
                    ),
                });
            }
        }
        for (port, value) in &n.inputs {
            let Some(input) = def.input(port) else {
                errors.push(GraphError::UnknownPort {
                    node: n.id,
                    kind: n.kind.clone(),
                    port: port.clone(),
                    direction: Direction::Input,
                });
                continue;
            };
            if !value.is_finite() {
                errors.push(GraphError::NonFinite {
                    node: n.id,
                    port: port.clone(),
                });
            }
            if let PortType::Fixed(t) = input.ty
                && !value.ty().converts_to(t)
            {
                errors.push(GraphError::LiteralType {
                    node: n.id,
                    port: port.clone(),
                    expected: t,
                    found: value.ty(),
                });
            }
        }
        for (name, value) in &n.settings {
            let Some(sdef) = def.setting(name) else {
                errors.push(GraphError::BadSetting {
                    node: n.id,
                    setting: name.clone(),
                    message: format!("{} has no such setting", n.kind),
                });
                continue;
            };
            if let Some(message) = check_setting(&sdef.kind, value) {
                errors.push(GraphError::BadSetting {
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
                    errors.push(GraphError::BadSetting {
                        node: n.id,
                        setting: sdef.name.into(),
                        message: "no name is set".into(),
                    });
                } else if sdef.kind == SettingKind::ParameterName
                    && !name.is_empty()
                    && graph.parameter(name).is_none()
                    && is_identifier(name)
                {
                    errors.push(GraphError::UnknownParameter {
                        node: n.id,
                        name: name.clone(),
                    });
                }
            }
        }
        if n.kind == crate::library::FUNCTION_CALL
            && let Some((path, f)) =
                crate::document::path_of(n).and_then(|p| graph.functions.get(p).map(|f| (p, f)))
        {
            // a call compiles only when its function does
            let messages = called.entry(path).or_insert_with(|| {
                analyze(f, lib)
                    .blocking_errors()
                    .iter()
                    .map(|e| e.to_string())
                    .collect()
            });
            for message in messages.iter() {
                errors.push(GraphError::InFunction {
                    node: n.id,
                    path: path.to_string(),
                    message: message.clone(),
                });
            }
        }
        defs.insert(n.id, def);
        index.insert(n.id, i);
    }
    match graph.kind {
        GraphKind::Effect => {
            for (stage, kind) in EFFECT_CONTEXTS {
                let found: Vec<NodeId> = outputs
                    .iter()
                    .copied()
                    .filter(|id| defs[id].kind == kind)
                    .collect();
                match found.len() {
                    0 => errors.push(GraphError::MissingContext {
                        context: stage,
                        kind,
                    }),
                    1 => a.roots.push((stage, found[0])),
                    _ => errors.push(GraphError::MultipleContexts {
                        context: stage,
                        nodes: found,
                    }),
                }
            }
            if a.roots.len() == EFFECT_CONTEXTS.len() {
                a.output = a.roots.last().map(|r| r.1);
            } else {
                a.roots.clear();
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
            for &id in &outputs {
                let name = match graph.node(id).and_then(|n| n.settings.get("name")) {
                    Some(Setting::Text(t)) => t.clone(),
                    _ => "out".to_string(),
                };
                if let Some(first) = names.insert(name.clone(), id) {
                    errors.push(GraphError::BadSetting {
                        node: id,
                        setting: "name".into(),
                        message: format!("{name:?} is the name of node {first}'s output too"),
                    });
                }
                a.roots.push((stage, id));
            }
            match a.roots.first() {
                Some(r) => a.output = Some(r.1),
                None => errors.push(GraphError::MissingOutput),
            }
        }
        _ => match outputs.len() {
            0 => errors.push(GraphError::MissingOutput),
            1 => {
                a.output = Some(outputs[0]);
                a.roots.push((Stage::Surface, outputs[0]));
            }
            _ => errors.push(GraphError::MultipleOutputs { nodes: outputs }),
        },
    }

    // ---- links
    let mut incoming: HashMap<NodeId, BTreeMap<&str, &PortRef>> = HashMap::new();
    for l in &graph.links {
        let mut ok = true;
        for (end, other, dir) in [
            (&l.from, &l.to, Direction::Output),
            (&l.to, &l.from, Direction::Input),
        ] {
            match defs.get(&end.node) {
                None if !ids.contains(&end.node) => {
                    errors.push(GraphError::DanglingLink {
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
                        errors.push(GraphError::UnknownPort {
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
            let e = incoming.entry(l.to.node).or_default();
            if e.insert(l.to.port.as_str(), &l.from).is_some() {
                errors.push(GraphError::MultipleLinks {
                    node: l.to.node,
                    port: l.to.port.clone(),
                });
            }
        }
    }
    let structural = !errors.is_empty();

    // ---- order (all nodes, for typing) and cycles
    // Depth-first over inputs in definition order, so the order depends only
    // on structure. `state`: 1 = on the stack, 2 = done.
    let mut state: HashMap<NodeId, u8> = HashMap::new();
    let mut topo = Vec::new();
    let mut cycles: BTreeSet<Vec<NodeId>> = BTreeSet::new();
    let mut in_cycle: HashSet<NodeId> = HashSet::new();
    let deps = |id: NodeId| -> Vec<NodeId> {
        let (Some(def), Some(inc)) = (defs.get(&id), incoming.get(&id)) else {
            return vec![];
        };
        def.inputs
            .iter()
            .filter_map(|i| inc.get(i.name).map(|p| p.node))
            .collect()
    };
    let roots: Vec<NodeId> = a
        .roots
        .iter()
        .map(|r| r.1)
        .chain(defs.keys().copied())
        .collect();
    for root in roots {
        if state.contains_key(&root) {
            continue;
        }
        // iterative DFS: stack of (node, its deps, next dep index)
        let mut stack: Vec<(NodeId, Vec<NodeId>, usize)> = vec![(root, deps(root), 0)];
        state.insert(root, 1);
        while let Some((node, ds, i)) = stack.last_mut() {
            if *i < ds.len() {
                let d = ds[*i];
                *i += 1;
                match state.get(&d) {
                    None => {
                        state.insert(d, 1);
                        let dd = deps(d);
                        stack.push((d, dd, 0));
                    }
                    Some(1) => {
                        // back edge: the cycle is the stack from d up to here
                        let start = stack.iter().position(|(n, _, _)| *n == d).unwrap_or(0);
                        let mut cyc: Vec<NodeId> =
                            stack[start..].iter().map(|(n, _, _)| *n).collect();
                        in_cycle.extend(cyc.iter().copied());
                        // canonical rotation: start at the smallest id
                        let m = cyc
                            .iter()
                            .enumerate()
                            .min_by_key(|(_, n)| **n)
                            .map(|(i, _)| i)
                            .unwrap_or(0);
                        cyc.rotate_left(m);
                        cycles.insert(cyc);
                    }
                    _ => {}
                }
            } else {
                let node = *node;
                state.insert(node, 2);
                topo.push(node);
                stack.pop();
            }
        }
    }
    for c in cycles {
        errors.push(GraphError::Cycle { nodes: c });
    }

    // ---- reachability from the outputs (per stage), and the order
    let mut seen = HashSet::new();
    for &(stage, root) in &a.roots {
        let mut here = HashSet::new();
        let mut todo = vec![root];
        while let Some(n) = todo.pop() {
            if here.insert(n) {
                todo.extend(deps(n));
            }
        }
        for &n in &here {
            a.stages.entry(n).or_default().insert(stage);
        }
        seen.extend(here);
    }
    a.order = topo.iter().copied().filter(|n| seen.contains(n)).collect();
    a.reachable = seen;
    if !structural {
        for &id in &a.order {
            let def = defs[&id];
            for &stage in &a.stages[&id] {
                if !def.allowed_in(stage) {
                    errors.push(GraphError::WrongContext {
                        node: id,
                        kind: def.kind.to_string(),
                        context: stage,
                        allowed: def.stages.to_vec(),
                    });
                }
            }
        }
        check_attributes(graph, &defs, &a, &incoming, &mut errors);
    }

    // ---- types, in topological order
    if !structural {
        for &id in &topo {
            if in_cycle.contains(&id) {
                continue;
            }
            let node = &graph.nodes[index[&id]];
            let def = defs[&id];
            let inc = incoming.get(&id);
            let mut source_types: Vec<Option<ValueType>> = Vec::new();
            let mut known = true;
            for input in &def.inputs {
                let t = match inc.and_then(|m| m.get(input.name)) {
                    Some(from) => match a.outputs.get(&(from.node, from.port.clone())) {
                        Some(t) => Some(*t),
                        None => {
                            // the source failed to type: say why if it is a
                            // missing split component, else stay quiet
                            if let (Some(sdef), Some(g)) =
                                (defs.get(&from.node), a.generic.get(&from.node))
                                && sdef.kind == "vector.split"
                            {
                                errors.push(GraphError::MissingComponent {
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
                        Some(from) => errors.push(GraphError::TypeMismatch {
                            node: id,
                            port: input.name.to_string(),
                            from: (*from).clone(),
                            found: t,
                            expected,
                        }),
                        None => errors.push(GraphError::LiteralType {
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
            check_constants(node, def, generic, inc, &mut errors);
            a.generic.insert(id, generic);
            for out in &def.outputs {
                if let Some(t) = output_port_type(def, out.name, generic, param) {
                    a.outputs.insert((id, out.name.to_string()), t);
                }
            }
        }
    }
    // one report per problem, whatever path found it
    let mut seen = Vec::new();
    errors.retain(|e| {
        if seen.contains(e) {
            false
        } else {
            seen.push(e.clone());
            true
        }
    });
    a.errors = errors;
    a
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

/// The rules of the WGSL specification on constant arguments: the node's
/// [`ConstRule`]s on its literal inputs, and a finite value for a node whose
/// code is a constant expression because every input is a literal.
fn check_constants(
    node: &crate::document::Node,
    def: &NodeDef,
    generic: ValueType,
    inc: Option<&BTreeMap<&str, &PortRef>>,
    errors: &mut Vec<GraphError>,
) {
    let literal = |name: &str| -> Option<Value> {
        if inc.is_some_and(|m| m.contains_key(name)) {
            return None;
        }
        let input = def.input(name)?;
        let to = match input.ty {
            PortType::Fixed(t) => t,
            PortType::Generic => generic,
        };
        node.inputs.get(name).unwrap_or(&input.default).convert(to)
    };
    let mut refuse = |port: &str, message: String| {
        errors.push(GraphError::ConstantArgument {
            node: node.id,
            port: port.to_string(),
            message,
        })
    };
    for rule in &def.rules {
        match *rule {
            ConstRule::NotAbove { lo, hi } | ConstRule::Below { lo, hi } => {
                let (Some(l), Some(h)) = (literal(lo), literal(hi)) else {
                    continue;
                };
                let strict = matches!(rule, ConstRule::Below { .. });
                let bad = l
                    .components()
                    .iter()
                    .zip(h.components())
                    .any(|(l, h)| if strict { l >= h } else { l > h });
                if bad {
                    let (op, what) = if strict {
                        ("below", "the two edges must differ and be in order")
                    } else {
                        ("at most", "swap them or link one")
                    };
                    refuse(
                        hi,
                        format!(
                            "{lo} ({l}) must be {op} {hi} ({h}) when both are literals; WGSL refuses the shader otherwise ({what})"
                        ),
                    );
                }
            }
            ConstRule::FiniteProduct { a: x, b: y } => {
                let (Some(p), Some(q)) = (literal(x), literal(y)) else {
                    continue;
                };
                let s = q.components()[0];
                if p.components().iter().any(|c| !(c * s).is_finite()) {
                    refuse(
                        y,
                        format!(
                            "{x} ({p}) times {y} ({s}) is beyond the f32 range; WGSL refuses such a constant"
                        ),
                    );
                }
            }
        }
    }
    if def.const_expr
        && !def.inputs.is_empty()
        && def.inputs.iter().all(|i| literal(i.name).is_some())
    {
        let inputs: Vec<Value> = def.inputs.iter().filter_map(|i| literal(i.name)).collect();
        let zero: Vec<Value> = inputs.iter().map(|v| Value::splat(v.ty(), 0.0)).collect();
        let args = crate::definition::Args {
            def,
            node,
            t: generic,
            inputs: &inputs,
            ddx: &zero,
            ddy: &zero,
            surface: &crate::definition::Surface::default(),
            parameters: &|_| None,
            textures: &crate::definition::NoTextures,
        };
        if let Some((o, v)) = def
            .outputs
            .iter()
            .zip((def.eval)(&args))
            .find(|(_, v)| !v.is_finite())
        {
            let port = def.inputs.first().map(|i| i.name).unwrap_or("");
            refuse(
                port,
                format!(
                    "every input is a literal, and output {:?} evaluates to {v}, which is not a finite number; WGSL refuses such a constant (link an input or change the values)",
                    o.name
                ),
            );
        }
    }
}

fn check_setting(kind: &SettingKind, value: &Setting) -> Option<String> {
    match (kind, value) {
        (SettingKind::Int { min, max }, Setting::Int(i)) => {
            (i < min || i > max).then(|| format!("{i} is outside {min}..={max}"))
        }
        (SettingKind::ParameterName | SettingKind::TextureName, Setting::Text(s)) => {
            (!is_identifier(s)).then(|| {
                format!(
                    "{s:?} is not an identifier (letters, digits, _; not starting with a digit)"
                )
            })
        }
        (SettingKind::EffectName, Setting::Text(s)) => (s.chars().count() > 64
            || s.chars().any(char::is_control))
        .then(|| {
            format!("{s:?} is not an effect name (at most 64 characters, no control characters)")
        }),
        (SettingKind::OutputName, Setting::Text(s)) => (s.is_empty()
            || s.len() > 64
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        .then(|| format!("{s:?} is not an output name (1 to 64 letters, digits, _ and -)")),
        (SettingKind::Identifier, Setting::Text(s)) => (!is_identifier(s)).then(|| {
            format!("{s:?} is not an identifier (letters, digits, _; not starting with a digit)")
        }),
        (SettingKind::FunctionPath, Setting::Text(s)) => (!s.ends_with(".ron")
            || s.chars().any(char::is_control))
        .then(|| format!("{s:?} is not the path of a function graph file (.ron)")),
        (SettingKind::Choice(options), Setting::Text(s)) => (!options.contains(&s.as_str()))
            .then(|| format!("{s:?} is not one of {}", options.join(", "))),
        (SettingKind::Int { .. }, _) => Some("expects an integer, e.g. Int(3)".into()),
        _ => Some("expects text, e.g. Text(\"name\")".into()),
    }
}
