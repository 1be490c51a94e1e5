//! What the checks share: the analysis they build, the pass they read and
//! add to, and the errors they raise. Below the checks and [`super::analyze`]
//! that runs them.

pub(super) use super::error::*;
pub(super) use crate::document::{Graph, NodeId, PortRef};
pub(super) use crate::library::{Library, NodeDef, OutputType, Stage};
pub(super) use crate::types::ValueType;
pub(super) use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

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
    pub(super) reachable: HashSet<NodeId>,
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

    pub(super) fn touches_output(&self, e: &GraphError) -> bool {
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

/// What the checks share while they run: the document, the library, the
/// analysis so far, and what earlier checks found for later ones.
pub(super) struct Pass<'g> {
    /// The analysis a called function's graph gets ([`super::analyze`]).
    pub(super) analyze: fn(&Graph, &Library) -> Analysis,
    pub(super) graph: &'g Graph,
    pub(super) lib: &'g Library,
    pub(super) a: Analysis,
    pub(super) errors: Vec<GraphError>,
    /// The definition of every node of a known kind.
    pub(super) defs: BTreeMap<NodeId, &'g NodeDef>,
    /// Where each node is in the document's list.
    pub(super) index: HashMap<NodeId, usize>,
    /// Every node id seen.
    pub(super) ids: HashSet<NodeId>,
    /// The output nodes allowed in the graph's kind.
    pub(super) outputs: Vec<NodeId>,
    /// The blocking errors of each called function, by path.
    pub(super) called: HashMap<&'g str, Vec<String>>,
    /// The source of each linked input, by node and port.
    pub(super) incoming: HashMap<NodeId, BTreeMap<&'g str, &'g PortRef>>,
    /// Every node, dependencies first.
    pub(super) topo: Vec<NodeId>,
    /// The nodes on a cycle.
    pub(super) in_cycle: HashSet<NodeId>,
}

impl<'g> Pass<'g> {
    pub(super) fn new(
        graph: &'g Graph,
        lib: &'g Library,
        analyze: fn(&Graph, &Library) -> Analysis,
    ) -> Self {
        Pass {
            analyze,
            graph,
            lib,
            a: Analysis::default(),
            errors: Vec::new(),
            defs: BTreeMap::new(),
            index: HashMap::new(),
            ids: HashSet::new(),
            outputs: Vec::new(),
            called: HashMap::new(),
            incoming: HashMap::new(),
            topo: Vec::new(),
            in_cycle: HashSet::new(),
        }
    }

    /// The nodes feeding `id`'s inputs, in definition order.
    pub(super) fn deps(&self, id: NodeId) -> Vec<NodeId> {
        let (Some(def), Some(inc)) = (self.defs.get(&id), self.incoming.get(&id)) else {
            return vec![];
        };
        def.inputs
            .iter()
            .filter_map(|i| inc.get(i.name).map(|p| p.node))
            .collect()
    }

    /// The analysis, with one report per problem whatever path found it.
    pub(super) fn finish(self) -> Analysis {
        let mut a = self.a;
        let mut errors = self.errors;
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
}
