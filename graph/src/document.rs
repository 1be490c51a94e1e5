//! The graph document: what is saved in a `.ron` graph file.
//!
//! The semantic graph (nodes, links, parameters) is kept apart from the
//! layout (node positions, collapsed state), which only the editor reads.
//! Ordering of `nodes` and `links` carries no meaning for the compiler: the
//! generated code depends only on the graph's structure.

use crate::types::{Value, ValueType};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

/// The current version of the graph document format.
pub const FORMAT_VERSION: u32 = 1;
/// The oldest graph format version this build reads (and upgrades).
pub const OLDEST_FORMAT_VERSION: u32 = 1;

/// A node's stable id inside one document.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NodeId(pub u32);

impl fmt::Display for NodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// A non-port setting of a node: a noise seed, a parameter or texture name.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Setting {
    Int(i64),
    Text(String),
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Setting::Int(i) => write!(f, "{i}"),
            Setting::Text(s) => write!(f, "{s:?}"),
        }
    }
}

/// One node of the graph.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Node {
    pub id: NodeId,
    /// The node kind, e.g. `"math.add"`; see the node library.
    pub kind: String,
    /// The version of the kind's definition this node was made with.
    #[serde(default = "one")]
    pub version: u32,
    /// Literal values of unconnected inputs; inputs not listed take the
    /// definition's default.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inputs: BTreeMap<String, Value>,
    /// Settings (not ports) such as seeds and names.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, Setting>,
}

fn one() -> u32 {
    1
}

impl Node {
    pub fn new(id: NodeId, kind: impl Into<String>) -> Node {
        Node {
            id,
            kind: kind.into(),
            version: 1,
            inputs: BTreeMap::new(),
            settings: BTreeMap::new(),
        }
    }

    pub fn with_input(mut self, port: &str, value: Value) -> Node {
        self.inputs.insert(port.to_string(), value);
        self
    }

    pub fn with_setting(mut self, name: &str, value: Setting) -> Node {
        self.settings.insert(name.to_string(), value);
        self
    }
}

/// One end of a link: a node and one of its ports.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PortRef {
    pub node: NodeId,
    pub port: String,
}

impl PortRef {
    pub fn new(node: NodeId, port: impl Into<String>) -> PortRef {
        PortRef {
            node,
            port: port.into(),
        }
    }
}

impl fmt::Display for PortRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.node, self.port)
    }
}

/// A link from an output port to an input port. An input has at most one
/// incoming link; an output may feed any number of inputs.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    pub from: PortRef,
    pub to: PortRef,
}

impl Link {
    pub fn new(from: PortRef, to: PortRef) -> Link {
        Link { from, to }
    }
}

/// A parameter exposed to the artist and to the runtime as a uniform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// An identifier: ASCII letters, digits and `_`, not starting with a digit.
    pub name: String,
    pub ty: ValueType,
    pub default: Value,
    /// Inclusive slider range for every component.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f32, f32)>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub doc: String,
}

/// Editor-only state of one node.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeLayout {
    pub x: f32,
    pub y: f32,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub collapsed: bool,
}

impl NodeLayout {
    pub fn at(x: f32, y: f32) -> NodeLayout {
        NodeLayout {
            x,
            y,
            collapsed: false,
        }
    }
}

/// A comment box of the editor: a titled frame around some nodes, drawn
/// behind them and moving with them. Layout only: the compiler ignores it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Comment {
    /// Unique among the graph's comments.
    pub id: u32,
    pub text: String,
    /// The nodes it frames.
    pub nodes: Vec<NodeId>,
}

/// What a graph is: one document format, one node library, three
/// contracts.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum GraphKind {
    /// A surface material, shaded per fragment (one `output.material`).
    #[default]
    Material,
    /// A particle effect: the contexts spawn, initialize, update and output.
    Effect,
    /// A 2D procedural texture graph baked to images.
    Field,
    /// A reusable part of a material: its parameters are its inputs, its
    /// `output.function` nodes its outputs; material graphs (and other
    /// functions) call it with a `function.call` node.
    Function,
}

impl GraphKind {
    pub fn name(self) -> &'static str {
        match self {
            GraphKind::Material => "material",
            GraphKind::Effect => "effect",
            GraphKind::Field => "field",
            GraphKind::Function => "function",
        }
    }
    fn is_material(&self) -> bool {
        *self == GraphKind::Material
    }
}

impl fmt::Display for GraphKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A graph document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Graph {
    pub format_version: u32,
    /// Material (the default, and what documents without the field are),
    /// effect or field.
    #[serde(default, skip_serializing_if = "GraphKind::is_material")]
    pub kind: GraphKind,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    #[serde(default)]
    pub parameters: Vec<Parameter>,
    pub nodes: Vec<Node>,
    #[serde(default)]
    pub links: Vec<Link>,
    /// Positions of nodes in the editor, beside the semantic graph.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub layout: BTreeMap<NodeId, NodeLayout>,
    /// Comment boxes framing nodes, beside the layout (editor only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comments: Vec<Comment>,
    /// A function's version: raise it when its inputs or outputs change, so
    /// that calls made with an older one say so.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub version: u32,
    /// The function graphs this graph's `function.call` nodes name, by the
    /// path they give (relative to this graph's file), read from disk by
    /// [`crate::function::load`]; not saved with the graph.
    #[serde(skip)]
    pub functions: BTreeMap<String, Graph>,
}

fn is_one(v: &u32) -> bool {
    *v == 1
}

impl Default for Graph {
    fn default() -> Self {
        Graph::new()
    }
}

/// A RON syntax or structure error, with the position it was found at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct ParseError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl Graph {
    pub fn new() -> Graph {
        Graph {
            format_version: FORMAT_VERSION,
            kind: GraphKind::Material,
            name: String::new(),
            description: String::new(),
            parameters: Vec::new(),
            nodes: Vec::new(),
            links: Vec::new(),
            layout: BTreeMap::new(),
            comments: Vec::new(),
            version: 1,
            functions: BTreeMap::new(),
        }
    }

    /// Parses a graph from RON text. Unknown fields are errors.
    pub fn from_ron(text: &str) -> Result<Graph, ParseError> {
        ron::from_str(text).map_err(|e: ron::error::SpannedError| ParseError {
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Writes the graph as pretty RON. The output is deterministic.
    pub fn to_ron(&self) -> String {
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(2)
            .struct_names(false)
            .separate_tuple_members(false)
            .indentor("    ".to_string());
        let mut s =
            ron::ser::to_string_pretty(self, config).expect("a graph document always serialises");
        s.push('\n');
        s
    }

    pub fn node(&self, id: NodeId) -> Option<&Node> {
        self.nodes.iter().find(|n| n.id == id)
    }

    pub fn node_mut(&mut self, id: NodeId) -> Option<&mut Node> {
        self.nodes.iter_mut().find(|n| n.id == id)
    }

    pub fn node_index(&self, id: NodeId) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// The link feeding an input port, if any.
    pub fn link_into(&self, to: &PortRef) -> Option<&Link> {
        self.links.iter().find(|l| &l.to == to)
    }

    pub fn parameter(&self, name: &str) -> Option<&Parameter> {
        self.parameters.iter().find(|p| p.name == name)
    }

    /// An id not used by any node.
    pub fn next_id(&self) -> NodeId {
        NodeId(self.nodes.iter().map(|n| n.id.0 + 1).max().unwrap_or(1))
    }
}

/// Whether `name` is usable as a parameter or texture name.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    name.len() <= 64
        && !name.starts_with("__")
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The path a call node names, if it names one.
pub fn path_of(node: &Node) -> Option<&str> {
    match node.settings.get("path") {
        Some(Setting::Text(t)) if !t.is_empty() => Some(t),
        _ => None,
    }
}
