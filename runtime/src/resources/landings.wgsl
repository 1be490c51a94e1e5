// ---- rainforge runtime: landings of an effect's drops on the ripple tile -----
// cs_land runs after an effect's step and takes its events (drops that hit
// the road) inside the ripple tile ahead of the camera into the frame's
// list. Before the water steps, cs_plan_count and cs_plan_carry count the
// landings of each step and set how many seeded drops each step leaves out:
// as many as landed (carried over to later steps where a step has fewer
// seeded drops than landings), so that the tile is struck at the weather's
// flux whether the drops are drawn or not.

struct LandingList {
    count: atomic<u32>, // landings this frame (those past the list's end are dropped)
    surplus: u32,       // landings not yet set against seeded drops
    taken: u32,         // landings in the list at the last frame's plan
    first: i32,         // the last frame's first water step
    steps: i32,         // and its steps planned
    pad0: u32,
    pad1: u32,
    pad2: u32,
    records: array<Landing>,
}

struct LandingStep {
    window: vec4<f32>, // xy: corner (x, z) of the tile struck, m; z: its side, m; w: cells per side
    drop: vec4<f32>,   // x: push of a 2 mm drop at its terminal speed, mm; y: its d^3 v^2; z: cell side, mm; w: highest landing, m
    step: vec4<i32>,   // x: the water step the effect's step ends in
}

// The effect contract's EventRecord.
struct LandingEvent {
    position: vec3<f32>,
    size: f32,
    velocity: vec3<f32>,
    from_event: f32,
    custom: vec4<f32>,
}

// The effect state's word holding the events of its last step.
const EVENTS_WORD: u32 = 6u;
const LAND_THREADS: u32 = 1024u;

@group(0) @binding(0) var<uniform> landing_step: LandingStep;
@group(0) @binding(1) var<storage, read> events: array<LandingEvent>;
@group(0) @binding(2) var<storage, read> effect_state: array<u32>;
@group(0) @binding(3) var<storage, read_write> list: LandingList;
// per planned step: seeded drops left out, landings, seeded drops, 0
@group(0) @binding(4) var<storage, read_write> plan: array<atomic<u32>>;
// per planned step: the workgroups of its landings' dispatch (x, y, z), 0
@group(0) @binding(5) var<storage, read_write> plan_args: array<u32>;
// x: the frame's first water step, y: steps planned
@group(0) @binding(6) var<uniform> plan_frame: vec4<i32>;

@compute @workgroup_size(64)
fn cs_land(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = effect_state[EVENTS_WORD];
    let w = landing_step.window;
    for (var i = id.x; i < n; i += LAND_THREADS) {
        let e = events[i];
        let rel = e.position.xz - w.xy;
        if e.position.y > landing_step.drop.w || any(rel < vec2<f32>(0.0)) || any(rel >= vec2<f32>(w.z)) {
            continue;
        }
        // the drop's diameter, mm
        let d = select(e.size * 1000.0, e.custom.x, e.custom.x > 0.0);
        if !(d > 0.0) {
            continue;
        }
        let push = landing_step.drop.x * sqrt(d * d * d * dot(e.velocity, e.velocity) / landing_step.drop.y);
        let slot = atomicAdd(&list.count, 1u);
        if slot < arrayLength(&list.records) {
            let hit = vec4<f32>(rel / w.z * w.w, push, max(3.0 * d / landing_step.drop.z, 1.6));
            let at = bitcast<vec2<i32>>(e.position.xz);
            list.records[slot] = Landing(hit, vec4<i32>(landing_step.step.x, at, 0));
        }
    }
}

// The landings of the frame: none where more landed than the list holds
// (which would be kept depends on the order threads ran in).
fn landings_taken() -> u32 {
    let n = atomicLoad(&list.count);
    return select(n, 0u, n > arrayLength(&list.records));
}

@compute @workgroup_size(64)
fn cs_plan_count(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = landings_taken();
    for (var i = id.x; i < n; i += 256u) {
        let j = landing_slot(list.records[i].step.x, plan_frame.x, plan_frame.y);
        if j >= 0 {
            atomicAdd(&plan[4u * u32(j) + 1u], 1u);
        }
    }
}

@compute @workgroup_size(1)
fn cs_plan_carry() {
    let groups = (landings_taken() + 63u) / 64u;
    var surplus = list.surplus;
    for (var j = 0; j < plan_frame.y; j++) {
        let b = 4u * u32(j);
        let here = atomicLoad(&plan[b + 1u]);
        surplus += here;
        let skip = min(surplus, atomicLoad(&plan[b + 2u]));
        surplus -= skip;
        atomicStore(&plan[b], skip);
        plan_args[b] = select(0u, groups, here > 0u);
        plan_args[b + 1u] = 1u;
        plan_args[b + 2u] = 1u;
    }
    list.surplus = surplus;
    list.taken = landings_taken();
    list.first = plan_frame.x;
    list.steps = plan_frame.y;
}
