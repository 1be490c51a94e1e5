//! The WGSL of every node kind, one file per category, named as the file
//! under `graph/src/nodes/` that defines the kinds. A node's code is
//! chosen by its definition's category, then by its kind.
//!
//! To add a node kind: its definition and evaluation go in its category's
//! file of the graph crate, its code in the `emit` of the file of the same
//! name here (built with [`crate::emit`]'s `single`, `call` and `fields`,
//! with a helper from [`crate::helpers`] where it needs one).

use prelude::*;

mod constant;
mod field;
mod force;
mod function;
mod input;
mod lens;
mod math;
mod noise;
mod normal;
mod output;
mod particle;
mod prelude;
mod rain;
mod road;
mod texture;
mod utility;
mod vector;
mod water;
mod wet;

/// The code of one node. `t` is the node's resolved generic type, `a` its
/// arguments in the definition's input order. `None` for kinds without an
/// implementation, or for an output node whose code the compiler writes.
pub fn emit(def: &NodeDef, node: &Node, t: ValueType, a: &[String]) -> Option<NodeCode> {
    let of_category = match def.category {
        Category::Input => input::emit,
        Category::Constant => constant::emit,
        Category::Math => math::emit,
        Category::Vector => vector::emit,
        Category::Noise => noise::emit,
        Category::Road => road::emit,
        Category::Normal => normal::emit,
        Category::Texture => texture::emit,
        Category::Wet => wet::emit,
        Category::Water => water::emit,
        Category::Particle => particle::emit,
        Category::Force => force::emit,
        Category::Rain => rain::emit,
        Category::Lens => lens::emit,
        Category::Field => field::emit,
        Category::Function => function::emit,
        Category::Utility => utility::emit,
        Category::Output => output::emit,
    };
    of_category(def, node, t, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_library_kind_has_an_implementation() {
        let lib = rainforge_graph::library();
        for def in lib.defs() {
            // a call's code is its function's (the function tests cover it)
            if def.is_output() || def.kind == rainforge_graph::library::FUNCTION_CALL {
                continue;
            }
            let node = Node::new(rainforge_graph::NodeId(1), def.kind);
            let args: Vec<String> = def
                .inputs
                .iter()
                .map(|i| crate::emit::literal(&i.default))
                .collect();
            let code = emit(def, &node, ValueType::Vec3, &args).unwrap_or_else(|| {
                panic!(
                    "node kind {} has no WGSL in codegen/src/nodes/{}.rs",
                    def.kind,
                    def.category.id()
                )
            });
            assert_eq!(code.access.len(), def.outputs.len(), "{}", def.kind);
        }
    }
}
