//! The passes that turn an analysed graph into WGSL text: ordering,
//! sharing, naming and emission, shared by every graph kind. A material is
//! one function (`material`) over the surface; an effect is one function per
//! context. Each kind's contract (`contract`, `effect_contract`) adds the
//! prelude, bindings and entry points around them.
//!
//! What every kind shares is here (the emitter, parameter blocks, helpers,
//! headers); each kind's module is in its own file: [`material`],
//! [`effect`], [`field`], and the function graphs of [`functions`].

mod effect;
mod emitter;
mod field;
mod functions;
mod material;

pub(crate) use effect::effect;
pub(crate) use emitter::*;
pub(crate) use field::field;
pub(crate) use functions::function_module;
pub(crate) use material::material;
use rainforge_graph::Analysis;
use rainforge_graph::document::Graph;
use rainforge_graph::library::Library;

/// The module of a graph of any kind.
pub(crate) fn generate(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    match graph.kind {
        rainforge_graph::document::GraphKind::Effect => effect(graph, lib, analysis),
        rainforge_graph::document::GraphKind::Field => field(graph, lib, analysis),
        rainforge_graph::document::GraphKind::Function => function_module(graph, lib, analysis),
        _ => material(graph, lib, analysis),
    }
}
