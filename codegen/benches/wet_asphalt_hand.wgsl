// Hand-written wet asphalt: the same formula as examples/wet_asphalt.ron,
// written directly against the shader contract. It replaces the generated
// material() in the generated module (same prelude, bindings, helpers and
// entry point), so the two are compared function for function.
fn material(surface: MaterialInput) -> MaterialOutput {
    let uv = surface.uv * (1.0 / 7.0);
    let paint = rf_lane_markings(surface.uv, 7.0, 0.15, 0.3, 3.0, 9.0);
    let albedo = mix(textureSample(tex_albedo, material_sampler, uv).rgb, vec3<f32>(0.75, 0.75, 0.72), paint);
    let roughness = mix(textureSample(tex_roughness, material_sampler, uv).r, 0.55, paint);
    let wetness = surface.weather.wetness;
    let mapped = mix(textureSample(tex_normal, material_sampler, uv).rgb * 2.0 - 1.0, vec3<f32>(0.0, 0.0, 1.0), paint);
    let normal = rf_normal_strength(mapped, 1.0 - 0.8 * wetness);
    let w = saturate(wetness);
    let smoothness = min(1.0, (1.0 - roughness) * mix(1.0, 2.5, w));
    return MaterialOutput(albedo * mix(1.0, 0.3, w), 1.0 - smoothness, 0.0, normal, vec3<f32>(0.0), wetness, 0.0);
}
