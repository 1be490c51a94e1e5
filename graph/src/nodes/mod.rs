//! The node kinds, one file per category: each file defines its nodes
//! (ports, defaults, ranges, docs, version) and what each computes on the
//! CPU, side by side. The WGSL of each kind is in the file of the same name
//! under `codegen/src/nodes/`.
//!
//! To add a node kind: add its definition to `definitions` and its
//! evaluation to `eval` in its category's file here, its code to `emit` in
//! the same file of the code generator, and a test. The library refuses,
//! when it is built, a kind without an evaluation, naming it.

use crate::definition::*;

mod build;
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
mod rain;
mod road;
mod texture;
mod utility;
mod vector;
mod water;
mod wet;

pub use field::{field_seed, period};
pub use force::{KERB_AND_PAVEMENT, KERB_HEIGHT, ROAD_HALF_WIDTH, ground_height};
pub use lens::{LENS_MERGE, LENS_OUTPUT, is_lens_effect};
pub use noise::{cellular, fbm, gradient_noise, value_noise};
pub use particle::random4;

type Definitions = fn() -> Vec<NodeDef>;
type Evaluations = fn(&str) -> Option<EvalFn>;

/// The category files, in library order.
const CATEGORIES: &[(&str, Definitions, Evaluations)] = &[
    ("input", input::definitions, input::eval),
    ("constant", constant::definitions, constant::eval),
    ("math", math::definitions, math::eval),
    ("vector", vector::definitions, vector::eval),
    ("noise", noise::definitions, noise::eval),
    ("road", road::definitions, road::eval),
    ("normal", normal::definitions, normal::eval),
    ("texture", texture::definitions, texture::eval),
    ("wet", wet::definitions, wet::eval),
    ("water", water::definitions, water::eval),
    ("particle", particle::definitions, particle::eval),
    ("force", force::definitions, force::eval),
    ("rain", rain::definitions, rain::eval),
    ("lens", lens::definitions, lens::eval),
    ("field", field::definitions, field::eval),
    ("function", function::definitions, function::eval),
    ("utility", utility::definitions, utility::eval),
    ("output", output::definitions, output::eval),
];

/// Every node definition, in library order (by category, then as listed),
/// each with its evaluation.
///
/// # Panics
/// On a kind without an evaluation in its file, naming both.
pub(crate) fn definitions() -> Vec<NodeDef> {
    let mut all = Vec::new();
    for (file, definitions, eval) in CATEGORIES {
        for mut d in definitions() {
            d.eval = eval(d.kind).unwrap_or_else(|| {
                panic!(
                    "node kind {} has no evaluation in graph/src/nodes/{file}.rs",
                    d.kind
                )
            });
            all.push(d);
        }
    }
    all.sort_by_key(|n| n.category);
    all
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_kind_lives_in_its_categorys_file_with_an_evaluation() {
        // building the library attaches every kind's evaluation, or panics
        // naming the kind and its file
        let lib = crate::library::library();
        let mut files = 0;
        for (file, definitions, _) in super::CATEGORIES {
            for d in definitions() {
                files += 1;
                assert_eq!(d.category.id(), *file, "{} is defined in {file}.rs", d.kind);
            }
        }
        assert_eq!(files, lib.defs().len());
    }
}
