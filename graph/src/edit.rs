//! Undoable edits of a graph document.
//!
//! Every [`Edit`] is broken into primitive operations, each of which returns
//! its exact inverse when applied, so undo restores the document bit for bit
//! (including the order of nodes and links). Edits made between
//! [`History::begin_group`] and [`History::end_group`] form one undo step: a
//! slider drag, a paste of many nodes.

use crate::document::{Graph, Link, Node, NodeId, NodeLayout, Parameter, PortRef, Setting};
use crate::types::Value;

/// An edit a user makes.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Adds a node (its id must be unused), optionally placed in the editor.
    AddNode {
        node: Node,
        layout: Option<NodeLayout>,
    },
    /// Removes a node and every link touching it.
    RemoveNode(NodeId),
    /// Links an output to an input, replacing any link already into it.
    Connect(Link),
    /// Removes the link into an input port.
    Disconnect(PortRef),
    /// Sets (or with `None` clears) the literal of an input.
    SetLiteral {
        node: NodeId,
        port: String,
        value: Option<Value>,
    },
    /// Sets (or with `None` resets) a node setting.
    SetSetting {
        node: NodeId,
        name: String,
        value: Option<Setting>,
    },
    /// Moves a node in the editor.
    Move { node: NodeId, x: f32, y: f32 },
    /// Declares a parameter (its name must be unused).
    AddParameter(Parameter),
    /// Removes a declared parameter.
    RemoveParameter(String),
    /// Replaces the declaration of parameter `name` (rename, range, default).
    UpdateParameter { name: String, parameter: Parameter },
    /// Adds, replaces (same id) or with `None` removes comment `id`.
    SetComment {
        id: u32,
        comment: Option<crate::document::Comment>,
    },
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    #[error("node {0} does not exist")]
    NoSuchNode(NodeId),
    #[error("node id {0} is already used")]
    IdInUse(NodeId),
    #[error("input {0} has no link")]
    NotConnected(PortRef),
    #[error("a node cannot feed itself ({0})")]
    SelfLink(NodeId),
    #[error("parameter {0:?} does not exist")]
    NoSuchParameter(String),
    #[error("parameter {0:?} already exists")]
    ParameterExists(String),
}

/// A primitive operation. Applying one returns its inverse.
#[derive(Debug, Clone, PartialEq)]
enum Op {
    InsertNode {
        index: usize,
        node: Node,
        layout: Option<NodeLayout>,
    },
    RemoveNode {
        id: NodeId,
    },
    InsertLink {
        index: usize,
        link: Link,
    },
    RemoveLink {
        to: PortRef,
    },
    RemoveLinkAt {
        index: usize,
    },
    SetLiteral {
        node: NodeId,
        port: String,
        value: Option<Value>,
    },
    SetSetting {
        node: NodeId,
        name: String,
        value: Option<Setting>,
    },
    SetLayout {
        node: NodeId,
        layout: Option<NodeLayout>,
    },
    InsertParameter {
        index: usize,
        parameter: Parameter,
    },
    RemoveParameter {
        name: String,
    },
    ReplaceParameter {
        index: usize,
        parameter: Parameter,
    },
    SetComment {
        id: u32,
        comment: Option<crate::document::Comment>,
    },
}

fn apply_op(g: &mut Graph, op: Op) -> Result<Op, EditError> {
    Ok(match op {
        Op::SetComment { id, comment } => {
            let old = g.comments.iter().position(|c| c.id == id);
            let before = old.map(|i| g.comments.remove(i));
            if let Some(mut c) = comment {
                c.id = id;
                g.comments.insert(old.unwrap_or(g.comments.len()), c);
            }
            Op::SetComment {
                id,
                comment: before,
            }
        }
        Op::InsertNode {
            index,
            node,
            layout,
        } => {
            if g.node(node.id).is_some() {
                return Err(EditError::IdInUse(node.id));
            }
            let id = node.id;
            g.nodes.insert(index.min(g.nodes.len()), node);
            match layout {
                Some(l) => {
                    g.layout.insert(id, l);
                }
                None => {
                    g.layout.remove(&id);
                }
            }
            Op::RemoveNode { id }
        }
        Op::RemoveNode { id } => {
            let index = g.node_index(id).ok_or(EditError::NoSuchNode(id))?;
            let node = g.nodes.remove(index);
            let layout = g.layout.remove(&id);
            Op::InsertNode {
                index,
                node,
                layout,
            }
        }
        Op::InsertLink { index, link } => {
            let index = index.min(g.links.len());
            g.links.insert(index, link);
            Op::RemoveLinkAt { index }
        }
        Op::RemoveLinkAt { index } => {
            let link = g.links.remove(index);
            Op::InsertLink { index, link }
        }
        Op::RemoveLink { to } => {
            let index = g
                .links
                .iter()
                .position(|l| l.to == to)
                .ok_or_else(|| EditError::NotConnected(to.clone()))?;
            let link = g.links.remove(index);
            Op::InsertLink { index, link }
        }
        Op::SetLiteral { node, port, value } => {
            let n = g.node_mut(node).ok_or(EditError::NoSuchNode(node))?;
            let old = match value {
                Some(v) => n.inputs.insert(port.clone(), v),
                None => n.inputs.remove(&port),
            };
            Op::SetLiteral {
                node,
                port,
                value: old,
            }
        }
        Op::SetSetting { node, name, value } => {
            let n = g.node_mut(node).ok_or(EditError::NoSuchNode(node))?;
            let old = match value {
                Some(v) => n.settings.insert(name.clone(), v),
                None => n.settings.remove(&name),
            };
            Op::SetSetting {
                node,
                name,
                value: old,
            }
        }
        Op::SetLayout { node, layout } => {
            if g.node(node).is_none() {
                return Err(EditError::NoSuchNode(node));
            }
            let old = match layout {
                Some(l) => g.layout.insert(node, l),
                None => g.layout.remove(&node),
            };
            Op::SetLayout { node, layout: old }
        }
        Op::InsertParameter { index, parameter } => {
            if g.parameter(&parameter.name).is_some() {
                return Err(EditError::ParameterExists(parameter.name));
            }
            let name = parameter.name.clone();
            g.parameters
                .insert(index.min(g.parameters.len()), parameter);
            Op::RemoveParameter { name }
        }
        Op::RemoveParameter { name } => {
            let index = g
                .parameters
                .iter()
                .position(|p| p.name == name)
                .ok_or(EditError::NoSuchParameter(name))?;
            let parameter = g.parameters.remove(index);
            Op::InsertParameter { index, parameter }
        }
        Op::ReplaceParameter { index, parameter } => {
            let slot = g
                .parameters
                .get_mut(index)
                .ok_or_else(|| EditError::NoSuchParameter(parameter.name.clone()))?;
            let old = std::mem::replace(slot, parameter);
            Op::ReplaceParameter {
                index,
                parameter: old,
            }
        }
    })
}

/// Breaks an edit into primitive operations against the current document.
fn plan(g: &Graph, edit: Edit) -> Result<Vec<Op>, EditError> {
    Ok(match edit {
        Edit::AddNode { node, layout } => {
            if g.node(node.id).is_some() {
                return Err(EditError::IdInUse(node.id));
            }
            vec![Op::InsertNode {
                index: g.nodes.len(),
                node,
                layout,
            }]
        }
        Edit::RemoveNode(id) => {
            if g.node(id).is_none() {
                return Err(EditError::NoSuchNode(id));
            }
            let mut ops: Vec<Op> = g
                .links
                .iter()
                .filter(|l| l.from.node == id || l.to.node == id)
                .map(|l| Op::RemoveLink { to: l.to.clone() })
                .collect();
            ops.push(Op::RemoveNode { id });
            ops
        }
        Edit::Connect(link) => {
            for n in [link.from.node, link.to.node] {
                if g.node(n).is_none() {
                    return Err(EditError::NoSuchNode(n));
                }
            }
            if link.from.node == link.to.node {
                return Err(EditError::SelfLink(link.to.node));
            }
            let mut ops = Vec::new();
            if g.link_into(&link.to).is_some() {
                ops.push(Op::RemoveLink {
                    to: link.to.clone(),
                });
            }
            ops.push(Op::InsertLink {
                index: usize::MAX,
                link,
            });
            ops
        }
        Edit::Disconnect(to) => {
            if g.link_into(&to).is_none() {
                return Err(EditError::NotConnected(to));
            }
            vec![Op::RemoveLink { to }]
        }
        Edit::SetLiteral { node, port, value } => vec![Op::SetLiteral { node, port, value }],
        Edit::SetSetting { node, name, value } => vec![Op::SetSetting { node, name, value }],
        Edit::Move { node, x, y } => {
            let collapsed = g.layout.get(&node).is_some_and(|l| l.collapsed);
            vec![Op::SetLayout {
                node,
                layout: Some(NodeLayout { x, y, collapsed }),
            }]
        }
        Edit::AddParameter(parameter) => vec![Op::InsertParameter {
            index: usize::MAX,
            parameter,
        }],
        Edit::RemoveParameter(name) => vec![Op::RemoveParameter { name }],
        Edit::SetComment { id, comment } => vec![Op::SetComment { id, comment }],
        Edit::UpdateParameter { name, parameter } => {
            let index = g
                .parameters
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| EditError::NoSuchParameter(name.clone()))?;
            if parameter.name != name && g.parameter(&parameter.name).is_some() {
                return Err(EditError::ParameterExists(parameter.name));
            }
            vec![Op::ReplaceParameter { index, parameter }]
        }
    })
}

#[derive(Debug, Clone, Default, PartialEq)]
struct Step {
    forward: Vec<Op>,
    inverse: Vec<Op>,
}

/// Undo and redo stacks for one document.
#[derive(Debug, Clone, Default)]
pub struct History {
    undo: Vec<Step>,
    redo: Vec<Step>,
    open: Option<Step>,
    depth: usize,
}

impl History {
    pub fn new() -> History {
        History::default()
    }

    /// Applies an edit and records it. A failed edit changes nothing.
    pub fn apply(&mut self, g: &mut Graph, edit: Edit) -> Result<(), EditError> {
        let ops = plan(g, edit)?;
        let mut step = Step::default();
        for op in ops {
            match apply_op(g, op.clone()) {
                Ok(inv) => {
                    step.forward.push(op);
                    step.inverse.push(inv);
                }
                Err(e) => {
                    for inv in step.inverse.into_iter().rev() {
                        apply_op(g, inv).expect("inverse of an applied op applies");
                    }
                    return Err(e);
                }
            }
        }
        self.redo.clear();
        match &mut self.open {
            Some(open) => {
                open.forward.extend(step.forward);
                open.inverse.extend(step.inverse);
            }
            None => self.undo.push(step),
        }
        Ok(())
    }

    /// Starts a group: the edits until the matching [`History::end_group`]
    /// undo as one step. Groups nest; the outermost one counts.
    pub fn begin_group(&mut self) {
        if self.depth == 0 {
            self.open = Some(Step::default());
        }
        self.depth += 1;
    }

    pub fn end_group(&mut self) {
        if self.depth == 0 {
            return;
        }
        self.depth -= 1;
        if self.depth == 0
            && let Some(step) = self.open.take()
            && !step.forward.is_empty()
        {
            self.undo.push(step);
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Undoes the last step; false when there is none.
    pub fn undo(&mut self, g: &mut Graph) -> bool {
        self.close_open_group();
        let Some(step) = self.undo.pop() else {
            return false;
        };
        for inv in step.inverse.iter().rev() {
            apply_op(g, inv.clone()).expect("history matches the document");
        }
        self.redo.push(step);
        true
    }

    /// Redoes the last undone step; false when there is none.
    pub fn redo(&mut self, g: &mut Graph) -> bool {
        self.close_open_group();
        let Some(step) = self.redo.pop() else {
            return false;
        };
        for op in &step.forward {
            apply_op(g, op.clone()).expect("history matches the document");
        }
        self.undo.push(step);
        true
    }

    /// Number of steps that can be undone.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    fn close_open_group(&mut self) {
        if self.depth > 0 {
            self.depth = 1;
            self.end_group();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Graph {
        let mut g = Graph::new();
        g.nodes.push(Node::new(NodeId(1), "input.uv"));
        g.nodes.push(Node::new(NodeId(2), "noise.value"));
        g.links.push(Link::new(
            PortRef::new(NodeId(1), "uv"),
            PortRef::new(NodeId(2), "uv"),
        ));
        g
    }

    #[test]
    fn remove_node_and_undo_restores_links() {
        let mut g = sample();
        let before = g.clone();
        let mut h = History::new();
        h.apply(&mut g, Edit::RemoveNode(NodeId(1))).unwrap();
        assert!(g.links.is_empty());
        assert!(h.undo(&mut g));
        assert_eq!(g, before);
        assert!(h.redo(&mut g));
        assert!(g.node(NodeId(1)).is_none());
    }

    #[test]
    fn group_is_one_step() {
        let mut g = sample();
        let before = g.clone();
        let mut h = History::new();
        h.begin_group();
        for i in 0..10 {
            h.apply(
                &mut g,
                Edit::SetLiteral {
                    node: NodeId(2),
                    port: "scale".into(),
                    value: Some(Value::F32(i as f32)),
                },
            )
            .unwrap();
        }
        h.end_group();
        assert_eq!(h.undo_len(), 1);
        h.undo(&mut g);
        assert_eq!(g, before);
    }

    #[test]
    fn failed_edit_changes_nothing() {
        let mut g = sample();
        let before = g.clone();
        let mut h = History::new();
        assert_eq!(
            h.apply(&mut g, Edit::RemoveNode(NodeId(9))),
            Err(EditError::NoSuchNode(NodeId(9)))
        );
        assert_eq!(
            h.apply(
                &mut g,
                Edit::AddNode {
                    node: Node::new(NodeId(1), "input.uv"),
                    layout: None
                }
            ),
            Err(EditError::IdInUse(NodeId(1)))
        );
        assert_eq!(g, before);
        assert!(!h.can_undo());
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use crate::document::Parameter;
    use crate::types::ValueType;
    use proptest::prelude::*;

    fn base() -> Graph {
        Graph::from_ron(
            r#"(
            format_version: 1,
            parameters: [(name: "k", ty: F32, default: F32(0.5))],
            nodes: [
                (id: 1, kind: "input.uv"),
                (id: 2, kind: "noise.value", inputs: {"scale": F32(3.0)}),
                (id: 3, kind: "math.mul"),
                (id: 4, kind: "output.material"),
            ],
            links: [
                (from: (node: 1, port: "uv"), to: (node: 2, port: "uv")),
                (from: (node: 2, port: "value"), to: (node: 3, port: "a")),
                (from: (node: 3, port: "out"), to: (node: 4, port: "roughness")),
            ],
            layout: {1: (x: 0.0, y: 0.0), 4: (x: 300.0, y: 0.0)},
        )"#,
        )
        .expect("base graph parses")
    }

    const KINDS: &[&str] = &[
        "math.add",
        "input.uv",
        "noise.fbm",
        "wet.darken_gloss",
        "output.material",
    ];
    const PORTS: &[&str] = &["a", "b", "uv", "out", "value", "albedo", "roughness", "x"];

    /// Random edits; ids in 1..8 so many refer to existing nodes and some
    /// fail (which must change nothing).
    fn edit() -> impl Strategy<Value = Edit> {
        let id = (1u32..8).prop_map(NodeId);
        let port = proptest::sample::select(PORTS).prop_map(|p| p.to_string());
        prop_oneof![
            (id.clone(), proptest::sample::select(KINDS), any::<bool>()).prop_map(
                |(id, k, placed)| Edit::AddNode {
                    node: Node::new(id, k),
                    layout: placed.then(|| NodeLayout::at(id.0 as f32, 1.0)),
                }
            ),
            id.clone().prop_map(Edit::RemoveNode),
            (id.clone(), port.clone(), id.clone(), port.clone()).prop_map(|(a, pa, b, pb)| {
                Edit::Connect(Link::new(PortRef::new(a, pa), PortRef::new(b, pb)))
            }),
            (id.clone(), port.clone()).prop_map(|(n, p)| Edit::Disconnect(PortRef::new(n, p))),
            (id.clone(), port.clone(), proptest::option::of(-5.0f32..5.0)).prop_map(
                |(node, port, v)| Edit::SetLiteral {
                    node,
                    port,
                    value: v.map(Value::F32),
                }
            ),
            (id.clone(), proptest::option::of(0i64..100)).prop_map(|(node, s)| Edit::SetSetting {
                node,
                name: "seed".into(),
                value: s.map(Setting::Int),
            }),
            (id.clone(), -100.0f32..100.0, -100.0f32..100.0).prop_map(|(node, x, y)| Edit::Move {
                node,
                x,
                y
            }),
            proptest::sample::select(&["k", "m", "n"][..]).prop_map(|n| Edit::AddParameter(
                Parameter {
                    name: n.into(),
                    ty: ValueType::F32,
                    default: Value::F32(1.0),
                    range: None,
                    doc: String::new(),
                }
            )),
            proptest::sample::select(&["k", "m"][..]).prop_map(|n| Edit::RemoveParameter(n.into())),
            (
                proptest::sample::select(&["k", "m"][..]),
                proptest::sample::select(&["k", "m", "z"][..])
            )
                .prop_map(|(from, to)| Edit::UpdateParameter {
                    name: from.into(),
                    parameter: Parameter {
                        name: to.into(),
                        ty: ValueType::Vec2,
                        default: Value::Vec2([0.0, 1.0]),
                        range: Some((0.0, 1.0)),
                        doc: "changed".into(),
                    },
                }),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any edit sequence, then undo all: the original document, exactly.
        /// Then redo all: the edited document, exactly.
        #[test]
        fn undo_all_restores_and_redo_all_replays(edits in proptest::collection::vec(edit(), 0..40), groups in proptest::collection::vec(any::<bool>(), 40)) {
            let original = base();
            let mut g = original.clone();
            let mut h = History::new();
            let mut grouped = false;
            for (e, open) in edits.into_iter().zip(groups) {
                if open != grouped {
                    if open { h.begin_group() } else { h.end_group() }
                    grouped = open;
                }
                let before = g.clone();
                if h.apply(&mut g, e).is_err() {
                    prop_assert_eq!(&g, &before, "a failed edit changed the document");
                }
            }
            h.end_group();
            let edited = g.clone();
            while h.undo(&mut g) {}
            prop_assert_eq!(&g, &original);
            while h.redo(&mut g) {}
            prop_assert_eq!(&g, &edited);
        }
    }
}
