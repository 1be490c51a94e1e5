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
/// Every example graph of every kind (materials, effects, fields), read
/// from `examples/` and its folders as a user names them.
fn every_example_graph() -> Vec<(String, rainforge_graph::Graph)> {
    let mut all: Vec<_> = examples();
    for folder in ["effects", "fields"] {
        let dir = crate::root().join("examples").join(folder);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .collect();
        files.sort();
        for p in files {
            let g = rainforge_graph::Graph::from_ron(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            all.push((
                format!("{folder}/{}", p.file_stem().unwrap().to_string_lossy()),
                g,
            ));
        }
    }
    all
}

#[test]
fn every_example_compiles_to_every_target() {
    use rainforge_codegen::Target;
    let spirv_val = std::process::Command::new("spirv-val")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let kinds: std::collections::BTreeSet<String> = every_example_graph()
        .iter()
        .map(|(_, g)| format!("{:?}", g.kind))
        .collect();
    assert_eq!(kinds.len(), 3, "materials, effects and fields: {kinds:?}");
    for (name, graph) in every_example_graph() {
        let compiled = rainforge_codegen::compile(&graph).unwrap_or_else(|e| panic!("{name}: {e}"));
        let entries = compiled.entry_points();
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
        if spirv_val {
            // the SPIR-V tools' validator (the test command installs it)
            let file = tempfile::NamedTempFile::new().unwrap();
            std::fs::write(file.path(), &spv).unwrap();
            let out = std::process::Command::new("spirv-val")
                .arg(file.path())
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{name}: spirv-val: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        } else if graph.kind != rainforge_graph::document::GraphKind::Field {
            // naga's own validation of what it reads back (its SPIR-V
            // reader does not follow a field's compute passes, which
            // spirv-val accepts)
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: SPIR-V read back is invalid: {e}"));
        }
        // a material's one fragment stage, or every entry point
        let material = entries.iter().any(|(n, _)| n == "fs_material");
        let wanted: Vec<&str> = if material {
            vec!["fs_material"]
        } else {
            entries.iter().map(|(n, _)| n.as_str()).collect()
        };
        for (target, marker) in [(Target::Hlsl, ""), (Target::Msl, "#include <metal_stdlib>")] {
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
            for entry in &wanted {
                assert!(
                    text.contains(entry),
                    "{name}: {target} lacks entry point {entry}"
                );
            }
        }
        // GLSL holds one entry point a file: each of them
        for (entry, _) in &entries {
            let text = String::from_utf8(
                compiled
                    .emit_entry(Target::Glsl, Some(entry))
                    .unwrap_or_else(|e| panic!("{name} glsl {entry}: {e}")),
            )
            .unwrap();
            assert!(text.contains("#version 450"), "{name}: glsl {entry}");
        }
    }
}
