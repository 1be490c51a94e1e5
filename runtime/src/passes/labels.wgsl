// ---- rainforge runtime: the frame's labels -----------------------------------
// Ids: what each pixel shows, drawn over the frame's own geometry at its
// levels of detail: a surface's class is its instance number; a car's id
// is its class with its place among the cars (from 1) above the low 8 bits.

struct Ids {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
}

@vertex
fn vs_surface_ids(@location(0) position: vec3<f32>, @builtin(instance_index) class_id: u32) -> Ids {
    var out: Ids;
    out.clip = frame.view_proj * vec4<f32>(position, 1.0);
    out.id = class_id;
    return out;
}

@vertex
fn vs_car_ids(@location(0) position: vec3<f32>, @builtin(vertex_index) vi: u32) -> Ids {
    var out: Ids;
    out.clip = frame.view_proj * vec4<f32>(position, 1.0);
    out.id = RF_CAR_CLASS | ((vi / RF_VERTICES_PER_CAR + 1u) << 8u);
    return out;
}

@fragment
fn fs_ids(v: Ids) -> @location(0) u32 {
    return v.id;
}
