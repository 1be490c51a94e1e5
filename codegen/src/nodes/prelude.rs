//! What every category's emitter writes with: the emission helpers and the
//! graph's node and type names. Below the categories and their registry.

pub(super) use crate::emit::*;
pub(super) use rainforge_graph::ValueType;
pub(super) use rainforge_graph::document::Node;
pub(super) use rainforge_graph::library::{Category, NodeDef};
