//! The problems analysis reports, each with the nodes and port it is about.

use crate::document::{GraphKind, Link, NodeId, PortRef};
use crate::library::Stage;
use crate::types::ValueType;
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
