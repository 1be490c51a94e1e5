//! Validation and type inference over a graph document.
//!
//! [`analyze`] runs one check per concern, in order, each adding to the
//! [`Analysis`] and its errors: the document's structure (ids, kinds,
//! versions, ports, literals, settings, parameters, links:
//! `structure`), the outputs and contexts a graph of its kind needs and
//! where each node may run (`stages`), the order of the nodes and their
//! cycles, naming every node on each (`order`), what an effect's
//! particles read and are born from (`attributes`), the type of every
//! output port with the implicit conversions of [`crate::types`]
//! (`types`), the WGSL rules on constant arguments and the settings'
//! values (`constants`), and the function graphs a graph calls
//! (`functions`). Errors carry the node ids and port they are about so
//! an editor can mark them (`error`).
//!
//! A new check is a function in the module of its concern (or a module of
//! its own) that reads and adds to `Pass`, and one line in [`analyze`].

mod attributes;
mod constants;
mod error;
mod functions;
mod order;
mod stages;
mod structure;
mod types;

pub use error::{Direction, GraphError, LinkText, supported_formats};

mod pass;

use crate::document::Graph;
use crate::library::Library;
use pass::Pass;
pub use pass::{Analysis, output_port_type};

/// Checks and types a graph against a node library.
pub fn analyze(graph: &Graph, lib: &Library) -> Analysis {
    let mut cx = Pass::new(graph, lib, analyze);
    structure::format_version(&mut cx);
    structure::parameters(&mut cx);
    structure::nodes(&mut cx);
    stages::roots(&mut cx);
    structure::links(&mut cx);
    // past a structural error, only the order and cycles are looked for
    let structural = !cx.errors.is_empty();
    order::sort(&mut cx);
    order::reach(&mut cx);
    if !structural {
        stages::contexts(&mut cx);
        attributes::check(&mut cx);
        types::infer(&mut cx);
    }
    cx.finish()
}
