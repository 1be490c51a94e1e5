//! A material module: the material contract around one function over the
//! surface.

use super::emitter::*;
use super::functions::functions;

/// A material module: the contract prelude, parameters, textures, helpers,
/// `material()` and the G-buffer entry point.
pub(crate) fn material(graph: &Graph, lib: &Library, analysis: &Analysis) -> Generated {
    use crate::contract;
    let uniforms = parameter_block(graph, contract::MATERIAL_GROUP, "MaterialParams");
    let mut em = Emitter::new(graph, lib, analysis);
    let called = functions(graph, lib, &mut em);
    let output = analysis.output.expect("an analysed material has an output");
    let body = em.body(
        Stage::Surface,
        output,
        &|args| format!("return MaterialOutput({});", args.join(", ")),
        &|_| None,
    );

    let mut wgsl = String::new();
    header(&mut wgsl, graph);
    wgsl.push_str(contract::PRELUDE);
    if let Some(block) = &uniforms {
        write_parameter_block(&mut wgsl, block);
    }
    let texture_bindings = texture_bindings(&mut wgsl, &em.textures);
    write_helpers(&mut wgsl, &em.helpers_used);
    if !called.is_empty() {
        wgsl.push_str("\n// ---- functions ----------------------------------------------------------------\n");
        wgsl.push_str(&called);
    }
    let _ = write!(
        wgsl,
        "\n// ---- material -----------------------------------------------------------------\nfn {}({}: MaterialInput) -> MaterialOutput {{\n",
        contract::MATERIAL_FUNCTION,
        emit::SURFACE
    );
    let mut spans = Vec::new();
    place(body.spans, wgsl.len(), &mut spans);
    wgsl.push_str(&body.text);
    wgsl.push_str("}\n");
    wgsl.push_str(contract::EPILOGUE);

    Generated::new(
        wgsl,
        Interface {
            contract_version: if em.helpers_used.contains("rf_surface") {
                contract::CONTRACT_VERSION
            } else {
                contract::CONTRACT_VERSION_WITHOUT_SURFACE
            },
            entry_point: contract::FRAGMENT_ENTRY.into(),
            gbuffer_targets: contract::GBUFFER_TARGETS,
            uniforms,
            sampler: (!texture_bindings.is_empty())
                .then_some((contract::MATERIAL_GROUP, contract::SAMPLER_BINDING)),
            textures: texture_bindings,
            effect: None,
            field: None,
            simulations: crate::SIMULATIONS
                .iter()
                .filter(|(_, helper)| em.helpers_used.contains(helper))
                .map(|(name, _)| name.to_string())
                .collect(),
            surface: em.helpers_used.contains("rf_surface"),
        },
        analysis,
        em.values,
        spans,
    )
}
