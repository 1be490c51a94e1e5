//! The rainforge graph: the document artists edit, the node library, type
//! rules, validation and undoable edits. Nothing here knows about GUIs or
//! GPUs; the code generator and the editor are built on top of it.

pub mod analysis;
pub mod builtins;
pub mod definition;
pub mod document;
pub mod edit;
pub mod eval;
pub mod function;
pub mod lens;
pub mod library;
pub mod nodes;
pub mod ops;
pub mod rain;
pub mod types;
pub mod weather;

pub use analysis::{Analysis, GraphError, analyze};
pub use document::{
    FORMAT_VERSION, Graph, Link, Node, NodeId, NodeLayout, Parameter, ParseError, PortRef, Setting,
};
pub use edit::{Edit, EditError, History};
pub use library::{Category, Library, MATERIAL_OUTPUT, NodeDef, library};
pub use types::{Conversion, Value, ValueType};
pub use weather::WeatherBlock;
