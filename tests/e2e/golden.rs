//! Golden WGSL for every example graph. The snapshots in `snapshots/` are
//! reviewed files: a change fails until it is reviewed and accepted
//! (`cargo insta review`); CI never writes them.

use crate::examples;

#[test]
fn every_example_matches_its_golden_wgsl() {
    let all = examples();
    assert!(
        all.len() >= 5,
        "the repository ships at least five example graphs"
    );
    for (name, graph) in all {
        let compiled = rainforge_codegen::compile(&graph).unwrap_or_else(|e| panic!("{name}: {e}"));
        insta::assert_snapshot!(format!("wgsl_{name}"), compiled.wgsl);
    }
}

#[test]
fn textured_graph_matches_its_golden_wgsl_and_interface() {
    let text = std::fs::read_to_string(crate::root().join("tests/data/textured.ron")).unwrap();
    let graph = rainforge_graph::Graph::from_ron(&text).unwrap();
    let compiled = rainforge_codegen::compile(&graph).unwrap();
    insta::assert_snapshot!("wgsl_textured", compiled.wgsl);
    insta::assert_snapshot!("interface_textured", compiled.interface.to_ron());
    assert_eq!(compiled.stats.texture_samples, 2);
}

/// The example set covers what the shipped looks need.
#[test]
fn examples_use_the_wet_surface_nodes() {
    let kinds: std::collections::BTreeSet<String> = examples()
        .into_iter()
        .flat_map(|(_, g)| g.nodes.into_iter().map(|n| n.kind))
        .collect();
    for k in [
        "wet.darken_gloss",
        "wet.porous",
        "wet.puddle_mask",
        "texture.sample",
        "noise.fbm",
        "noise.cellular",
        "water.ambient",
        "water.ripples",
        "water.waves",
    ] {
        assert!(kinds.contains(k), "no example uses {k}");
    }
}

/// Generated code against a hand-written WGSL of the same wet-asphalt
/// formula: the generator adds no more than 10 % naga expressions.
#[test]
fn wet_asphalt_expression_count_is_close_to_hand_written() {
    let graph = examples()
        .into_iter()
        .find(|(n, _)| n == "wet_asphalt")
        .unwrap()
        .1;
    let compiled = rainforge_codegen::compile(&graph).unwrap();
    let hand_fn =
        std::fs::read_to_string(crate::root().join("codegen/benches/wet_asphalt_hand.wgsl"))
            .unwrap();
    let hand = rainforge_codegen::replace_material(&compiled.wgsl, &hand_fn).unwrap();
    assert!(
        !hand.contains("rf_wet_darken_gloss(v"),
        "the generated material() was replaced"
    );
    rainforge_codegen::validate_wgsl(&hand).expect("the hand-written module is valid");
    let hand_count = rainforge_codegen::expression_count(&hand, "material").unwrap();
    let ratio = compiled.stats.naga_expressions as f64 / hand_count as f64;
    assert!(
        ratio <= 1.1,
        "generated {} vs hand-written {hand_count} expressions ({ratio:.3}x)",
        compiled.stats.naga_expressions
    );
}

/// Every back-end writes every example; the SPIR-V reads back into naga and
/// validates.
#[test]
fn every_example_compiles_to_every_target() {
    use rainforge_codegen::Target;
    for (name, graph) in examples() {
        let compiled = rainforge_codegen::compile(&graph).unwrap();
        let spv = compiled
            .emit(Target::SpirV)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            &spv[..4],
            &0x0723_0203u32.to_le_bytes(),
            "{name}: SPIR-V magic"
        );
        let module = naga::front::spv::parse_u8_slice(&spv, &naga::front::spv::Options::default())
            .unwrap_or_else(|e| panic!("{name}: SPIR-V does not read back: {e}"));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: SPIR-V read back is invalid: {e}"));
        for (target, marker) in [
            (Target::Glsl, "#version 450"),
            (Target::Hlsl, "fs_material"),
            (Target::Msl, "fragment"),
        ] {
            let text = String::from_utf8(
                compiled
                    .emit(target)
                    .unwrap_or_else(|e| panic!("{name} {target}: {e}")),
            )
            .unwrap();
            assert!(
                text.contains(marker),
                "{name}: {target} output lacks {marker:?}"
            );
        }
    }
}
