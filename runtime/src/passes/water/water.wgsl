// ---- rainforge runtime: water simulations ------------------------------------
// The 2D wave equation by finite differences (thesis eq. 4.10) on a square
// grid of heights (mm), double buffered:
//   z(t+1) = a [c (z_E + z_W + z_N + z_S) + (2 - 4c) z - z(t-1) + pushes],
// c = s^2 dt^2 / h^2 (checked <= 1/2 before anything runs), a the damping,
// times the water mask (no waves where no water stands).

struct Step {
    grid: vec4<u32>,   // x: cells per side, y: impacts of the step, z: its first impact, w: wheels
    params: vec4<f32>, // x: c, y: damping, z: cell side m, w: 1 tiles (wraps), 0 walled
    origin: vec4<f32>, // xy: the grid's corner (x, z), m
    plan: vec4<i32>,   // x: the step in the frame's plan of landings (-1: none), y: the frame's first step, z: steps planned
    wheels: array<vec4<f32>, 128>, // per wheel: (a.x, a.z, b.x, b.z), (radius m, push mm, 0, 0)
}

@group(0) @binding(0) var<uniform> grid_step: Step;
@group(0) @binding(1) var<storage, read> cur: array<f32>;
// the state before, overwritten with the next one
@group(0) @binding(2) var<storage, read_write> next_state: array<f32>;
// pushes of the step's impacts, 1/65536 mm, per cell; then the impacts
// struck since the frame began: all, and those of drawn drops that landed
@group(0) @binding(3) var<storage, read_write> impulse: array<atomic<i32>>;
// per impact: cell x, cell y, push mm, radius in cells
@group(0) @binding(4) var<storage, read> impacts: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> water_mask: array<f32>;
@group(0) @binding(6) var packed: texture_storage_2d<rgba16float, write>;

// The drops an effect drew that landed on the tile this frame (see
// landings.wgsl), and per planned step: seeded drops left out, landings,
// seeded drops, 0.
struct LandingRecords {
    count: u32,
    surplus: u32,
    taken: u32,
    first: i32,
    steps: i32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    records: array<Landing>,
}
@group(0) @binding(7) var<storage, read> landings: LandingRecords;
@group(0) @binding(8) var<storage, read> plan: array<u32>;

const IMPULSE_SCALE: f32 = 65536.0;

// Where the impulses' counters of impacts struck begin (after the cells).
fn struck_slot() -> u32 {
    return grid_step.grid.x * grid_step.grid.x;
}

fn cell_index(x: i32, y: i32) -> u32 {
    let n = i32(grid_step.grid.x);
    return u32((y & (n - 1)) * n + (x & (n - 1)));
}

// The height at a cell: tiles wrap around, walled grids are flat outside.
fn height_at(x: i32, y: i32) -> f32 {
    let n = i32(grid_step.grid.x);
    let inside = x >= 0 && y >= 0 && x < n && y < n;
    if grid_step.params.w < 0.5 && !inside {
        return 0.0;
    }
    return cur[cell_index(x, y)];
}

// The shape of an impact at distance d (in radii): a crater inside half the
// radius, a rim around it (zero volume in the continuum).
fn impact_shape(d: f32) -> f32 {
    let u = d * d;
    return select(0.0, (1.0 - 4.0 * u) * (1.0 - u) * (1.0 - u), u < 1.0);
}

// An impact pushes a crater and its rim into the next state. The rim is
// scaled so that the cells' pushes add up to nothing: water moves, none is
// made (an undamped tile would otherwise drift away from its level).
fn push_impact(m: vec4<f32>) {
    let r = max(m.w, 0.5);
    let reach = i32(ceil(r));
    let c = vec2<i32>(floor(m.xy));
    var crater = 0.0;
    var rim = 0.0;
    for (var dy = -reach; dy <= reach; dy++) {
        for (var dx = -reach; dx <= reach; dx++) {
            let w = impact_shape(length(vec2<f32>(c + vec2<i32>(dx, dy)) + 0.5 - m.xy) / r);
            crater += max(w, 0.0);
            rim -= min(w, 0.0);
        }
    }
    let balance = select(0.0, crater / rim, rim > 0.0);
    for (var dy = -reach; dy <= reach; dy++) {
        for (var dx = -reach; dx <= reach; dx++) {
            let cell = c + vec2<i32>(dx, dy);
            var w = impact_shape(length(vec2<f32>(cell) + 0.5 - m.xy) / r);
            if w < 0.0 {
                w *= balance;
            }
            if w != 0.0 {
                atomicAdd(&impulse[cell_index(cell.x, cell.y)], i32(round(-m.z * w * IMPULSE_SCALE)));
            }
        }
    }
}

// The step's seeded impacts, less the first ones that drawn drops landing
// stand in for.
@compute @workgroup_size(64)
fn cs_impacts(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= grid_step.grid.y {
        return;
    }
    if grid_step.plan.x >= 0 && id.x < plan[4u * u32(grid_step.plan.x)] {
        return;
    }
    push_impact(impacts[grid_step.grid.z + id.x]);
    atomicAdd(&impulse[struck_slot()], 1);
}

// The drawn drops that landed in the step.
@compute @workgroup_size(64)
fn cs_land_impacts(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = landings.taken;
    if id.x >= n || grid_step.plan.x < 0 {
        return;
    }
    let r = landings.records[id.x];
    if landing_slot(r.step.x, grid_step.plan.y, grid_step.plan.z) == grid_step.plan.x {
        push_impact(r.hit);
        atomicAdd(&impulse[struck_slot()], 1);
        atomicAdd(&impulse[struck_slot() + 1u], 1);
    }
}

fn segment_distance(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let ab = b - a;
    let t = clamp(dot(p - a, ab) / max(dot(ab, ab), 1e-12), 0.0, 1.0);
    return length(p - (a + ab * t));
}

@compute @workgroup_size(8, 8)
fn cs_step(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = grid_step.grid.x;
    if id.x >= n || id.y >= n {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let i = cell_index(x, y);
    let c = grid_step.params.x;
    let around = height_at(x + 1, y) + height_at(x - 1, y) + height_at(x, y + 1) + height_at(x, y - 1);
    var z = c * around + (2.0 - 4.0 * c) * cur[i] - next_state[i];
    z += f32(atomicExchange(&impulse[i], 0)) / IMPULSE_SCALE;
    // the wheels rolling through the cell during the step, each a moving
    // depression along its path from the last step (a continuous wake)
    let p = grid_step.origin.xy + (vec2<f32>(f32(x), f32(y)) + 0.5) * grid_step.params.z;
    for (var k = 0u; k < grid_step.grid.w; k++) {
        let seg = grid_step.wheels[2u * k];
        let tyre = grid_step.wheels[2u * k + 1u];
        // a cell outside the box around the wheel's path and tyre is
        // further than the tyre from it: untouched
        let lo = min(seg.xy, seg.zw) - tyre.x;
        let hi = max(seg.xy, seg.zw) + tyre.x;
        if any(p < lo) || any(p > hi) {
            continue;
        }
        let d = segment_distance(p, seg.xy, seg.zw) / max(tyre.x, 1e-4);
        if d < 1.0 {
            z -= tyre.y * (1.0 - d * d) * (1.0 - d * d);
        }
    }
    next_state[i] = z * grid_step.params.y * water_mask[i];
}

// The latest heights and their slopes, into the map materials sample.
@compute @workgroup_size(8, 8)
fn cs_pack(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = grid_step.grid.x;
    if id.x >= n || id.y >= n {
        return;
    }
    let x = i32(id.x);
    let y = i32(id.y);
    let per_m = 1.0 / (2.0 * grid_step.params.z * 1000.0);
    let sx = (height_at(x + 1, y) - height_at(x - 1, y)) * per_m;
    let sz = (height_at(x, y + 1) - height_at(x, y - 1)) * per_m;
    textureStore(packed, vec2<i32>(x, y), vec4<f32>(cur[cell_index(x, y)], sx, sz, 0.0));
}
