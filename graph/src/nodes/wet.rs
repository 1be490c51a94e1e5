//! Wet surfaces: darkening and gloss, porosity, puddles, Fresnel.
//!
//! Each node's definition (ports, defaults, ranges, docs) in [`definitions`],
//! what it computes on the CPU in [`eval`], keyed by kind; its WGSL is in
//! `codegen/src/nodes/wet.rs`.

use super::build::*;

pub(super) fn definitions() -> Vec<NodeDef> {
    vec![
        node("wet.darken_gloss", "Wet darkening", Wet, "Wet surface of the thesis and Lagarde: albedo *= lerp(1, 0.3, wetness); smoothness = min(1, smoothness * lerp(1, 2.5, wetness)).")
            .color("albedo", vec3(0.5, 0.5, 0.5), "Dry albedo.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Dry roughness.")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness, 0 to 1.")
            .o("albedo", OV3, "Wet albedo.")
            .o("roughness", OF, "Wet roughness.").0,
        node("wet.porous", "Porous wet surface", Wet, "Lagarde's porosity variant: rough (porous) surfaces darken more, metals not at all. porosity = sat(((1 - gloss) - 0.5) / 0.4); factor = lerp(1, 0.2, (1 - metallic) * porosity); albedo *= lerp(1, factor, wet); gloss = lerp(1, gloss, lerp(1, factor, 0.5 wet)).")
            .color("albedo", vec3(0.5, 0.5, 0.5), "Dry albedo.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Dry roughness.")
            .r("metallic", F, f(0.0), (0.0, 1.0), "Metalness.")
            .r("wetness", F, f(0.0), (0.0, 1.0), "Wetness, 0 to 1.")
            .o("albedo", OV3, "Wet albedo.")
            .o("roughness", OF, "Wet roughness.").0,
        node("wet.film", "Water film", Wet, "A water film (n = 1.33) over the surface, darkening it as physics does (Lekner & Dorf 1988): the diffuse light under the film crosses it twice and is trapped by total internal reflection, so where the film meets a rough (porous) surface the albedo seen at normal incidence is 0.5175 a / (1 - 0.472 a) per channel (0.472: the share of diffuse light the water-air interface reflects back from inside); dark surfaces darken most (a = 0.1 to 0.055, a = 0.6 to 0.43). A smooth surface (paint, glass: its colour under its own coat) and a metal keep their albedo: porosity = sat((roughness - 0.5) / 0.4) (Lagarde's), albedo *= lerp(1, film, wetness * porosity * (1 - metallic)). The film smooths the surface: smoothness = min(1, smoothness * lerp(1, 2.5, wetness)). The reference renderer's film over a surface gives the same.")
            .color("albedo", vec3(0.5, 0.5, 0.5), "Dry albedo.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Dry roughness.")
            .r("metallic", F, f(0.0), (0.0, 1.0), "Metalness.")
            .r("wetness", F, f(0.0), (0.0, 1.0), "The share of the surface under the film, 0 to 1.")
            .o("albedo", OV3, "Wet albedo.")
            .o("roughness", OF, "Wet roughness.").0,
        node("wet.puddle_mask", "Puddle mask", Wet, "Thesis puddles: blends a large puddle map with the road height, then puddle = saturate((water_level - blended) / softness). Also gives water depth for the output.")
            .r("puddle_map", F, f(0.5), (0.0, 1.0), "Large-scale puddle map (noise), 0 high, 1 low.")
            .r("height", F, f(0.0), (-1.0, 1.0), "Road height (ruts, cracks): negative is low.")
            .r("water_level", F, f(0.0), (0.0, 1.0), "Water level, 0 to 1.")
            .r("height_weight", F, f(0.5), (0.0, 1.0), "Share of the road height in the blend.")
            .r("softness", F, f(0.05), (0.001, 1.0), "Width of the puddle edge.")
            .o("mask", OF, "1 inside a puddle, 0 outside.")
            .o("depth", OF, "Water above the surface, normalised (max(0, level - blended)).").0,
        node("wet.puddle_surface", "Puddle surface", Wet, "Applies standing water: albedo = lerp(albedo, 0.8 albedo, puddle); roughness -> water roughness; the normal flattens towards the water surface.")
            .color("albedo", vec3(0.5, 0.5, 0.5), "Albedo of the surface under the water.")
            .r("roughness", F, f(0.8), (0.0, 1.0), "Roughness of the surface.")
            .dir("normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal of the surface.")
            .r("puddle", F, f(0.0), (0.0, 1.0), "Puddle mask.")
            .dir("water_normal", vec3(0.0, 0.0, 1.0), "Tangent-space normal of the water (ripples, waves).")
            .r("water_roughness", F, f(0.02), (0.0, 1.0), "Roughness of the water surface.")
            .o("albedo", OV3, "Albedo.")
            .o("roughness", OF, "Roughness.")
            .o("normal", OV3, "Tangent-space normal.").0,
        node("wet.fresnel_schlick", "Fresnel (Schlick)", Wet, "Schlick's approximation F = f0 + (1 - f0)(1 - cos)^5; water has f0 = 0.02 (IOR 1.33), so reflections rise steeply at grazing angles.")
            .r("f0", F, f(0.02), (0.0, 1.0), "Reflectance at normal incidence.")
            .dir("normal", vec3(0.0, 1.0, 0.0), "World-space normal.")
            .dir("view_dir", vec3(0.0, 1.0, 0.0), "World-space direction to the viewer.")
            .o("fresnel", OF, "Reflectance.").0,
    ]
}

/// What each kind of this file computes.
pub(super) fn eval(kind: &str) -> Option<EvalFn> {
    let e: EvalFn = match kind {
        "wet.darken_gloss" => wet_darken_gloss,
        "wet.porous" => wet_porous,
        "wet.film" => wet_film,
        "wet.puddle_mask" => puddle_mask,
        "wet.puddle_surface" => puddle_surface,
        "wet.fresnel_schlick" => fresnel_schlick,
        _ => return None,
    };
    Some(e)
}

fn wet_darken_gloss(a: &Args) -> Vec<Value> {
    let (albedo, roughness, wetness) = (a.v3(0), a.f(1), a.f(2));
    let w = saturate(wetness);
    let smoothness = ((1.0 - roughness) * mix(1.0, 2.5, w)).min(1.0);
    vec![v3(scale3(albedo, mix(1.0, 0.3, w))), f(1.0 - smoothness)]
}

fn wet_porous(a: &Args) -> Vec<Value> {
    let (albedo, roughness, metallic, wetness) = (a.v3(0), a.f(1), a.f(2), a.f(3));
    let w = saturate(wetness);
    let gloss = 1.0 - roughness;
    let porosity = saturate(((1.0 - gloss) - 0.5) / 0.4);
    let factor = mix(1.0, 0.2, (1.0 - metallic) * porosity);
    let wet_gloss = mix(1.0, gloss, mix(1.0, factor, 0.5 * w));
    vec![v3(scale3(albedo, mix(1.0, factor, w))), f(1.0 - wet_gloss)]
}

fn wet_film(a: &Args) -> Vec<Value> {
    let (albedo, roughness, metallic, wetness) = (a.v3(0), a.f(1), a.f(2), a.f(3));
    let porosity = saturate((roughness - 0.5) / 0.4);
    let w = saturate(wetness) * porosity * (1.0 - saturate(metallic));
    let film = |c: f32| c * mix(1.0, 0.5175 / (1.0 - 0.472 * c.clamp(0.0, 1.0)), w);
    let smoothness = ((1.0 - roughness) * mix(1.0, 2.5, saturate(wetness))).min(1.0);
    vec![
        v3([film(albedo[0]), film(albedo[1]), film(albedo[2])]),
        f(1.0 - smoothness),
    ]
}

fn puddle_mask(a: &Args) -> Vec<Value> {
    let (puddle_map, height, water_level, height_weight, softness) =
        (a.f(0), a.f(1), a.f(2), a.f(3), a.f(4));
    let ground = mix(
        1.0 - puddle_map,
        saturate(1.0 + height),
        saturate(height_weight),
    );
    let depth = (water_level - ground).max(0.0);
    vec![f(saturate(depth / softness.max(k(1e-4)))), f(depth)]
}

fn puddle_surface(a: &Args) -> Vec<Value> {
    let (albedo, roughness, normal, puddle, water_normal, water_roughness) =
        (a.v3(0), a.f(1), a.v3(2), a.f(3), a.v3(4), a.f(5));
    let p = saturate(puddle);
    let m = |x: [f32; 3], y: [f32; 3]| [mix(x[0], y[0], p), mix(x[1], y[1], p), mix(x[2], y[2], p)];
    vec![
        v3(m(albedo, scale3(albedo, 0.8))),
        f(mix(roughness, water_roughness, p)),
        v3(safe_normalize(m(normal, water_normal))),
    ]
}

fn fresnel_schlick(a: &Args) -> Vec<Value> {
    let (f0, n, v) = (a.f(0), a.v3(1), a.v3(2));
    let c = saturate(dot(&n, &v));
    vec![f(f0 + (1.0 - f0) * (1.0 - c).powf(5.0))]
}
