// ---- rainforge runtime: scene surfaces shaded forward (the planar reflection)
// The mirrored image is half resolution and blurred by the road's
// roughness: surfaces are shaded here from their own material's factors
// (not their graphs), wet by the porous model of props.wgsl.
struct SurfaceBlock {
    base_color: vec4<f32>,
    pbr: vec4<f32>,
    emission: vec4<f32>,
}

@group(3) @binding(0) var<uniform> surface_block: SurfaceBlock;

struct SurfaceIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
}

@vertex
fn vs_surface(v: SurfaceIn) -> PropOut {
    var o: PropOut;
    o.clip_position = frame.view_proj * vec4<f32>(v.position, 1.0);
    o.world_position = v.position;
    o.normal = v.normal;
    o.albedo_roughness = vec4<f32>(surface_block.base_color.rgb, surface_block.pbr.y);
    o.emission = vec4<f32>(surface_block.emission.rgb, surface_block.pbr.x);
    return o;
}
