//! The shader contract between generated effects and the runtime.
//!
//! An effect graph compiles to one module with a function per context
//! (`effect_spawn`, `effect_initialize`, `effect_update`, `effect_output`)
//! and the entry points below, which run them:
//!
//! | entry point      | stage    | runs                                             |
//! |------------------|----------|--------------------------------------------------|
//! | `cs_spawn`       | compute  | once per step: births this step (rate x step + burst + carry, once per source of the emitter: each wheel or lit light in the frame uniform; plus per_event per event of the source effect, spread evenly over them); the runtime then copies `state.dispatch` into its indirect-dispatch buffer |
//! | `cs_initialize`  | compute  | per birth (indirect dispatch): the new particle   |
//! | `cs_update`      | compute  | per slot: forces, kill, integration, live count per workgroup |
//! | `cs_scan`        | compute  | once per frame: workgroup offsets, live count, draw arguments |
//! | `cs_event_scan`, `cs_event_compact` | compute | per step, where update raises events: the events of the step, in slot order |
//! | `cs_compact`     | compute  | per slot: the output context of each live particle, in slot order |
//! | `vs_effect`, `fs_effect` | render | three vertices per live particle (one indirect, non-instanced draw): a triangle around a camera-facing quad, a streak or a soft blob (`RF_SHAPE`) |
//!
//! Particles live in a ring of `capacity` slots: birth number `id` goes to
//! slot `id % capacity`, so where a particle lives depends only on the order
//! of births, never on thread timing, and the image is the same on every
//! run. Live particles are drawn in slot order.
//!
//! Bind groups: [`FRAME_GROUP`] binding 0 is the runtime's [`EffectFrame`
//! uniform](FRAME_STRUCT), and since version 2 bindings 6 and 7 the
//! rain-occlusion map (its projection and depth, declared by the
//! `rf_rain_map` helper in modules whose `Collision` reads it); [`PARAMS_GROUP`] binding 0 the effect's exposed
//! parameters; [`STORAGE_GROUP`] the particle storage written by the compute
//! entry points (bindings 0 particles, 1 state, 2 indirect arguments, 3
//! workgroup counts, 4 draw items, 6 events; for an effect spawning on
//! another's events, 7 and 8 that effect's events and state, read-only); for the render entry points the same
//! group index holds only [`DRAW_BINDING`], the draw items read-only. The fragment stage writes
//! premultiplied radiance (location 0), which the runtime blends over the
//! lit scene's linear radiance before it tone maps the frame.

use serde::{Deserialize, Serialize};

/// Version of this contract; the runtime reads every version up to this
/// one (a version 1 module collides with the built-in street's ground).
pub const CONTRACT_VERSION: u32 = 2;
pub const FRAME_GROUP: u32 = 0;
pub const PARAMS_GROUP: u32 = 1;
pub const STORAGE_GROUP: u32 = 2;
/// The render entry points' group: the storage group's index, with only
/// [`DRAW_BINDING`] (the compute entry points use bindings 0 to 4).
pub const DRAW_GROUP: u32 = 2;
pub const DRAW_BINDING: u32 = 5;
/// Invocations per workgroup of the per-slot entry points.
pub const WORKGROUP: u32 = 64;
/// Bytes per particle (the WGSL `Particle`).
pub const PARTICLE_STRIDE: u32 = 80;
/// Bytes per drawn particle (the WGSL `DrawItem`).
pub const DRAW_ITEM_STRIDE: u32 = 80;
/// Bytes of the WGSL `EffectState`.
pub const STATE_SIZE: u32 = 592;
/// Byte offset of `EffectState::dispatch` (then `update_dispatch`): the
/// runtime copies both into an indirect-dispatch buffer between `cs_spawn`
/// and `cs_initialize` (a buffer bound for storage cannot be an indirect
/// argument in the same dispatch).
pub const STATE_DISPATCH_OFFSET: u64 = 32;
/// u32 words of the indirect buffer (its words 4 to 7 are the draw).
pub const INDIRECT_WORDS: u32 = 8;
/// Byte offset of the draw arguments in the indirect buffer.
pub const DRAW_ARGS_OFFSET: u64 = 16;
pub const MAX_LIGHTS: usize = 12;
pub const MAX_CARS: usize = 16;
/// Most wheels, and most glows (lit lights), an effect frame carries.
pub const MAX_SOURCES: usize = 64;
/// Name of the frame uniform struct.
pub const FRAME_STRUCT: &str = "EffectFrame";

pub const SPAWN_ENTRY: &str = "cs_spawn";
pub const INITIALIZE_ENTRY: &str = "cs_initialize";
pub const UPDATE_ENTRY: &str = "cs_update";
pub const SCAN_ENTRY: &str = "cs_scan";
pub const EVENT_SCAN_ENTRY: &str = "cs_event_scan";
pub const EVENT_COMPACT_ENTRY: &str = "cs_event_compact";
/// Bytes per event (the WGSL `EventRecord`).
pub const EVENT_STRIDE: u32 = 48;
/// Storage bindings of an effect spawning on another's events: the
/// source's events and state, read-only.
pub const SOURCE_EVENTS_BINDING: u32 = 7;
pub const SOURCE_STATE_BINDING: u32 = 8;
pub const COMPACT_ENTRY: &str = "cs_compact";
pub const VERTEX_ENTRY: &str = "vs_effect";
pub const FRAGMENT_ENTRY: &str = "fs_effect";

/// What the runtime needs to know of an effect module, besides its
/// parameter block.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EffectInterface {
    /// The node that set the budget (for messages).
    pub spawn_node: u32,
    /// Most live particles.
    pub capacity: u32,
    /// Fixed simulation steps per second.
    pub step_hz: u32,
    /// Simulated before the first frame, ms.
    pub prewarm_ms: u32,
    pub workgroup: u32,
    /// Workgroups of the per-slot entry points: capacity / workgroup, rounded up.
    pub groups: u32,
    pub particle_stride: u32,
    /// Compute entry points in the order a step runs them, then the
    /// per-frame ones.
    pub compute: Vec<String>,
    /// Whether the update context raises events (its `event` input is
    /// connected or set): the runtime then gathers them each step.
    #[serde(default)]
    pub raises_events: bool,
    /// What spawn runs for (spawn's `emitter`): "none", "wheels" or
    /// "lights"; the runtime fills the frame's sources only where an
    /// effect reads them.
    #[serde(default = "no_emitter")]
    pub emitter: String,
    /// The effect whose events spawn particles here (spawn's `events_of`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub events_of: Option<String>,
    /// Whether the events are drops landing that strike the rain-ripple
    /// simulation (update's `landings`: `ripples`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub landings: bool,
    pub vertex: String,
    pub fragment: String,
}

fn no_emitter() -> String {
    "none".into()
}

/// Types, the frame uniform and the storage every effect module starts with.
pub const PRELUDE: &str = r#"// ---- rainforge effect contract v1 -------------------------------------------
struct Weather {
    rain_rate: f32,     // mm/h
    wetness: f32,       // 0 dry .. 1 drenched
    water_level: f32,   // 0 none .. 1 full puddles
    wind: vec2<f32>,    // m/s over the ground (x, z)
    drop_scale: f32,    // drops relative to the rate's (a pinned streak density; 1 unpinned)
    splash_probability: f32, // share of landing drops that splash
}

struct Camera {
    position: vec3<f32>,
    forward: vec3<f32>,  // horizontal, unit
    right: vec3<f32>,    // horizontal, unit
    velocity: vec3<f32>, // m/s
    exposure: f32,       // s
}

// A source a spawn context may run for (spawn's `emitter`): a wheel of a
// car or a light.
struct Source {
    position: vec4<f32>,  // xyz: a wheel's road contact or a light's position, w: wheel radius m
    velocity: vec4<f32>,  // xyz: m/s, w: speed m/s
    direction: vec4<f32>, // xyz: a wheel's travel direction or a spot's axis (zero: omni), w: tyre width m
    outward: vec4<f32>,   // xyz: horizontal unit vector from the car's centre line out past the wheel, w: index
    water: vec4<f32>,     // under a wheel, mm: x total depth, y puddle, z film above the texture, w held in the texture
    light: vec4<f32>,     // rgb: radiant intensity, w: spot cone cosine (-2: omni)
}

// Frame and step uniforms, owned by the runtime.
struct EffectFrame {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,      // xyz: position, w: exposure time s
    camera_forward: vec4<f32>,  // xyz: horizontal forward, w: tan(vertical fov / 2)
    camera_right: vec4<f32>,    // xyz: horizontal right, w: viewport height px
    camera_velocity: vec4<f32>, // xyz: m/s, w: viewport width px
    time: vec4<f32>,            // x: time of the step s, y: step s, z: frame time - step time s
    weather: vec4<f32>,         // rain rate mm/h, wetness, water level, tone-map exposure
    wind: vec4<f32>,            // xy: wind (x, z) m/s, z: lights, w: cars
    rain: vec4<f32>,            // x: drop scale, y: splash probability
    ambient: vec4<f32>,         // rgb: mean sky light around the camera
    counters: vec4<u32>,        // x: step number
    lights_pos: array<vec4<f32>, 12>,   // xyz position, w range m
    lights_color: array<vec4<f32>, 12>, // rgb radiant intensity, w: cosine of the spot cone (-2 omni)
    lights_dir: array<vec4<f32>, 12>,   // xyz spot direction
    cars: array<vec4<f32>, 16>,         // xy: the car's ground centre (world x, z), z: its heading (radians from +z towards +x), w: its ground's height
    surface: vec4<f32>,         // x: extinction 1/m (rain and fog), y: water film above the road texture mm, z: water held in the texture mm, w: puddle depth at a full water level mm
    sources: vec4<u32>,         // x: wheels, y: glows (lit lights)
    wheels: array<Source, 64>,  // the wheels of the cars nearest the camera
    glows: array<Source, 64>,   // the lit lamps, headlights and tail lights nearest the camera
}

@group(0) @binding(0) var<uniform> fx: EffectFrame;

// One particle: 80 bytes.
struct Particle {
    position: vec3<f32>,
    age: f32,
    velocity: vec3<f32>,
    lifetime: f32,
    color: vec3<f32>,
    size: f32,
    custom: vec4<f32>,
    id: u32,     // birth number
    alive: u32,
    raised: u32, // 1 + the step it raised an event at, 0 for none
    pad1: u32,
}

// An event a particle raised (update's `event`): what a particle born from
// it (an effect spawning on this one's events) sees as `Particle event`.
struct EventRecord {
    position: vec3<f32>,
    size: f32,
    velocity: vec3<f32>,
    from_event: f32,
    custom: vec4<f32>,
}

// What every context function receives.
struct EffectInput {
    time: f32,
    dt: f32,
    step: u32,
    weather: Weather,
    camera: Camera,
    particle: Particle,
    event: EventRecord, // the event the particle was born from (initialize)
    source: Source,     // the source spawn runs for, the source a particle was born from (initialize)
}

struct SpawnOutput {
    rate: f32,
    per_event: f32,
    burst: f32,
}

struct InitializeOutput {
    position: vec3<f32>,
    velocity: vec3<f32>,
    lifetime: f32,
    size: f32,
    color: vec3<f32>,
    custom: vec4<f32>,
}

struct UpdateOutput {
    velocity: vec3<f32>,
    size: f32,
    color: vec3<f32>,
    custom: vec4<f32>,
    kill: f32,
    event: f32,
}

struct DrawOutput {
    color: vec3<f32>,
    alpha: f32,
    width: f32,
    streak: vec3<f32>,
}

// A live particle as drawn this frame (the output context's result).
// Its quad in clip space, worked out once per particle by the compute
// stage: corners (start, -1), (start, +1), (end, -1), (end, +1), and its
// radiance and opacity.
struct DrawItem {
    corners: array<vec4<f32>, 4>,
    color: vec4<f32>, // rgb: radiance, a: opacity at the centre line
}

struct EffectState {
    spawned: u32,     // births so far: the next birth number
    spawn_base: u32,  // first birth number of this step
    spawn_count: u32, // births this step
    live: u32,        // live particles at the last scan
    carry: f32,       // fraction of a birth carried to the next step
    rate: f32,        // spawn rate of the last step, per s
    events: u32,      // events raised at the last step (compacted in `events`)
    event_births: u32, // births this step from the source effect's events
    dispatch: vec4<u32>, // workgroups of this step's initialize (xyz), copied to the indirect dispatch buffer
    update_dispatch: vec4<u32>, // workgroups of its update: the slots births have reached (xyz), copied beside it
    event_carry: f32,   // fraction of a birth from events carried to the next step
    sources_used: u32,  // sources spawn ran for this step
    pad0: u32,
    pad1: u32,
    source_carry: array<f32, 64>, // per source: fraction of a birth carried
    source_end: array<u32, 64>,   // per source: births of this step's rate up to and including it
}

@group(2) @binding(0) var<storage, read_write> particles: array<Particle>;
@group(2) @binding(1) var<storage, read_write> state: EffectState;
@group(2) @binding(2) var<storage, read_write> indirect: array<u32, 8>;
@group(2) @binding(3) var<storage, read_write> groups: array<u32>; // live per workgroup, then their offsets
@group(2) @binding(4) var<storage, read_write> draws: array<DrawItem>;
@group(2) @binding(6) var<storage, read_write> events: array<EventRecord>;
@group(2) @binding(5) var<storage, read> draw_items: array<DrawItem>;

fn rf_no_event() -> EventRecord {
    return EventRecord(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec4<f32>(0.0));
}

fn rf_no_source() -> Source {
    return Source(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0, 0.0, 0.0, -2.0));
}

fn rf_effect_input(p: Particle) -> EffectInput {
    return rf_effect_input_of(p, rf_no_event(), rf_no_source());
}

fn rf_effect_input_of(p: Particle, ev: EventRecord, src: Source) -> EffectInput {
    return EffectInput(
        fx.time.x,
        fx.time.y,
        fx.counters.x,
        Weather(fx.weather.x, fx.weather.y, fx.weather.z, fx.wind.xy, fx.rain.x, fx.rain.y),
        Camera(fx.camera_pos.xyz, fx.camera_forward.xyz, fx.camera_right.xyz, fx.camera_velocity.xyz, fx.camera_pos.w),
        p,
        ev,
        src,
    );
}

fn rf_no_particle() -> Particle {
    return Particle(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec4<f32>(0.0), 0u, 0u, 0u, 0u);
}

// A rate or count as spawn may use it: NaN and negative give none.
fn rf_count(r: f32) -> f32 {
    return select(0.0, min(r, 1e9), r > 0.0);
}

fn rf_finite3(v: vec3<f32>) -> bool {
    // NaN fails every comparison; infinity fails the bound
    return all(abs(v) < vec3<f32>(1e30));
}
"#;

/// The entry points every effect module ends with. `RF_CAPACITY` and
/// `RF_GROUPS` are declared just before.
pub const EPILOGUE: &str = r#"
// ---- rainforge effect contract v1: entry points ---------------------------
@compute @workgroup_size(1)
fn cs_spawn() {
    let dt = fx.time.y;
    var births = 0u;
    var rate_sum = 0.0;
    var per_event = 0.0;
    var ns = 0u;
    if RF_EMITTER == 0u {
        let out = effect_spawn(rf_effect_input(rf_no_particle()));
        let rate = rf_count(out.rate);
        let total = state.carry + rate * dt + floor(rf_count(out.burst));
        let n = min(floor(total), f32(RF_CAPACITY));
        state.carry = clamp(total - n, 0.0, 1.0);
        births = u32(n);
        rate_sum = rate;
        per_event = rf_count(out.per_event);
    } else {
        // once per source: each source keeps its own carry
        ns = rf_source_count();
        for (var s = 0u; s < ns; s = s + 1u) {
            let out = effect_spawn(rf_effect_input_of(rf_no_particle(), rf_no_event(), rf_source(s)));
            let rate = rf_count(out.rate);
            let total = state.source_carry[s] + rate * dt + floor(rf_count(out.burst));
            let n = min(floor(total), f32(RF_CAPACITY));
            state.source_carry[s] = clamp(total - n, 0.0, 1.0);
            births = min(births + u32(n), RF_CAPACITY);
            state.source_end[s] = births;
            rate_sum = rate_sum + rate;
        }
    }
    state.sources_used = ns;
    // births from the source effect's events: per_event each, spread
    // evenly over the step's events (0.25: one event in four)
    let events = min(rf_event_count(), RF_CAPACITY);
    let ev_total = state.event_carry + f32(events) * per_event;
    let ev_n = min(floor(ev_total), f32(RF_CAPACITY));
    state.event_carry = clamp(ev_total - ev_n, 0.0, 1.0);
    var from_events = u32(ev_n);
    if events == 0u {
        from_events = 0u;
    }
    state.event_births = from_events;
    let count = min(births + from_events, RF_CAPACITY);
    state.spawn_base = state.spawned;
    state.spawn_count = count;
    state.spawned = state.spawned + count;
    state.rate = rate_sum;
    state.dispatch = vec4<u32>((count + 63u) / 64u, 1u, 1u, 0u);
    // only slots a birth has reached can hold a particle: a ring not yet
    // filled (a prewarm, a dry sky) updates only those
    var used = RF_CAPACITY;
    if state.spawned < RF_CAPACITY && state.spawned >= count {
        used = state.spawned;
    }
    state.update_dispatch = vec4<u32>((used + 63u) / 64u, 1u, 1u, 0u);
}

fn rf_source_count() -> u32 {
    if RF_EMITTER == 1u {
        return min(fx.sources.x, 64u);
    }
    if RF_EMITTER == 2u {
        return min(fx.sources.y, 64u);
    }
    return 0u;
}

fn rf_source(s: u32) -> Source {
    if RF_EMITTER == 1u {
        return fx.wheels[min(s, 63u)];
    }
    return fx.glows[min(s, 63u)];
}

@compute @workgroup_size(64)
fn cs_initialize(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= state.spawn_count {
        return;
    }
    var p = rf_no_particle();
    p.id = state.spawn_base + i;
    p.alive = 1u;
    var ev = rf_no_event();
    var src = rf_no_source();
    let events = rf_event_count();
    if i < state.event_births && events > 0u {
        // the births spread evenly over the events
        let k = min(u32((f32(i) + 0.5) * f32(events) / f32(state.event_births)), events - 1u);
        ev = rf_source_event(k);
        ev.from_event = 1.0;
    } else if RF_EMITTER != 0u && state.sources_used > 0u {
        let j = i - state.event_births;
        var s = 0u;
        while s + 1u < state.sources_used && state.source_end[s] <= j {
            s = s + 1u;
        }
        src = rf_source(s);
    }
    let o = effect_initialize(rf_effect_input_of(p, ev, src));
    p.position = o.position;
    p.velocity = o.velocity;
    p.lifetime = o.lifetime;
    p.size = o.size;
    p.color = o.color;
    p.custom = o.custom;
    particles[p.id % RF_CAPACITY] = p;
}

var<workgroup> rf_live: atomic<u32>;
var<workgroup> rf_raised: atomic<u32>;

@compute @workgroup_size(64)
fn cs_update(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    if li == 0u {
        atomicStore(&rf_live, 0u);
        atomicStore(&rf_raised, 0u);
    }
    workgroupBarrier();
    let slot = gid.x;
    if slot < RF_CAPACITY && particles[slot].alive != 0u {
        var p = particles[slot];
        let o = effect_update(rf_effect_input(p));
        // an event where it is now, before the step moves it
        p.raised = 0u;
        if o.event > 0.5 {
            p.raised = fx.counters.x + 1u;
            atomicAdd(&rf_raised, 1u);
        }
        p.velocity = o.velocity;
        p.size = o.size;
        p.color = o.color;
        p.custom = o.custom;
        p.position = p.position + p.velocity * fx.time.y;
        p.age = p.age + fx.time.y;
        if o.kill > 0.5 || !(p.age < p.lifetime) || !rf_finite3(p.position) || !rf_finite3(p.velocity) {
            p.alive = 0u;
        }
        particles[slot] = p;
        if p.alive != 0u {
            atomicAdd(&rf_live, 1u);
        }
    }
    workgroupBarrier();
    if li == 0u {
        groups[wid.x] = atomicLoad(&rf_live);
        groups[2u * RF_GROUPS + wid.x] = atomicLoad(&rf_raised);
    }
}

var<workgroup> rf_sums: array<u32, 256>;

// The exclusive prefix sums of the workgroup counts at groups[base ..
// base + RF_GROUPS], written after them; returns the total (to invocation 0).
fn rf_scan(li: u32, base: u32) -> u32 {
    let per = (RF_GROUPS + 255u) / 256u;
    let begin = min(li * per, RF_GROUPS);
    let end = min(begin + per, RF_GROUPS);
    var sum = 0u;
    for (var i = begin; i < end; i = i + 1u) {
        sum = sum + groups[base + i];
    }
    rf_sums[li] = sum;
    workgroupBarrier();
    var total = 0u;
    if li == 0u {
        var acc = 0u;
        for (var i = 0u; i < 256u; i = i + 1u) {
            let v = rf_sums[i];
            rf_sums[i] = acc;
            acc = acc + v;
        }
        total = acc;
    }
    workgroupBarrier();
    // offsets after the counts: the counts stay for the next scan of a
    // frame without a step
    var offset = rf_sums[li];
    for (var i = begin; i < end; i = i + 1u) {
        groups[base + RF_GROUPS + i] = offset;
        offset = offset + groups[base + i];
    }
    return total;
}

@compute @workgroup_size(256)
fn cs_scan(@builtin(local_invocation_index) li: u32) {
    let total = rf_scan(li, 0u);
    if li == 0u {
        state.live = total;
        indirect[4] = 3u * total;
        indirect[5] = 1u;
        indirect[6] = 0u;
        indirect[7] = 0u;
    }
}

@compute @workgroup_size(256)
fn cs_event_scan(@builtin(local_invocation_index) li: u32) {
    let total = rf_scan(li, 2u * RF_GROUPS);
    if li == 0u {
        state.events = total;
    }
}

var<workgroup> rf_flags: array<u32, 64>;

// How many invocations before `li` of this workgroup set their flag, after
// every invocation set `rf_flags[li]` to 0 or 1: a rank in slot order.
fn rf_rank(li: u32, flag: u32) -> u32 {
    rf_flags[li] = flag;
    workgroupBarrier();
    var before = 0u;
    for (var i = 0u; i < li; i = i + 1u) {
        before = before + rf_flags[i];
    }
    return before;
}

// The events raised at this step, in slot order.
@compute @workgroup_size(64)
fn cs_event_compact(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    let slot = gid.x;
    var raised = 0u;
    if slot < RF_CAPACITY && particles[slot].raised == fx.counters.x + 1u {
        raised = 1u;
    }
    let before = rf_rank(li, raised);
    if raised == 1u {
        let p = particles[slot];
        // where it was when it raised the event: one step back
        let at = p.position - p.velocity * fx.time.y;
        events[groups[3u * RF_GROUPS + wid.x] + before] = EventRecord(at, p.size, p.velocity, 0.0, p.custom);
    }
}

// The live particles in slot order, each with its output context evaluated
// where the particle is at the frame's time (between two steps).
@compute @workgroup_size(64)
fn cs_compact(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wid: vec3<u32>) {
    let slot = gid.x;
    var live = 0u;
    if slot < RF_CAPACITY && particles[slot].alive != 0u {
        live = 1u;
    }
    let before = rf_rank(li, live);
    if live == 1u {
        var p = particles[slot];
        p.position = p.position + p.velocity * fx.time.z;
        let o = effect_output(rf_effect_input(p));
        draws[groups[RF_GROUPS + wid.x] + before] = rf_draw_item(p.position, o);
    }
}

// A camera-facing quad from the particle's head back along its streak;
// thinner than a pixel, it is drawn a pixel wide with its opacity scaled by
// its coverage, so that it keeps its weight.
fn rf_draw_item(head: vec3<f32>, o: DrawOutput) -> DrawItem {
    let centre = head - 0.5 * o.streak;
    let to_camera = fx.camera_pos.xyz - centre;
    let dist = max(length(to_camera), 1e-3);
    let view = to_camera / dist;
    // a pixel's size at the particle's distance
    let pixel = 2.0 * dist * fx.camera_forward.w / max(fx.camera_right.w, 1.0);
    let width = max(o.width, 0.0);
    let drawn = max(width, pixel);
    var axis = o.streak;
    let len = length(axis);
    var side = fx.camera_right.xyz;
    if len > 1e-6 {
        let s = cross(axis / len, view);
        if length(s) > 1e-4 {
            side = normalize(s);
        }
    }
    if len < drawn {
        // shorter than it is wide: a square around the centre
        axis = normalize(cross(view, side)) * drawn;
    }
    let start = centre + 0.5 * axis;
    let end = centre - 0.5 * axis;
    let half = side * (0.5 * drawn);
    let alpha = saturate(o.alpha) * width / drawn;
    let color = max(o.color, vec3<f32>(0.0));
    let c0 = fx.view_proj * vec4<f32>(start - half, 1.0);
    let c1 = fx.view_proj * vec4<f32>(start + half, 1.0);
    let c2 = fx.view_proj * vec4<f32>(end - half, 1.0);
    let c3 = fx.view_proj * vec4<f32>(end + half, 1.0);
    // a quad wholly beyond one side of the view (or behind the camera), or
    // of no weight, becomes a point outside it, which the rasteriser drops
    // at once
    if rf_outside(c0, c1, c2, c3) || (alpha <= 0.0 && all(color <= vec3<f32>(0.0))) {
        let away = vec4<f32>(2.0, 2.0, 0.5, 1.0);
        return DrawItem(array<vec4<f32>, 4>(away, away, away, away), vec4<f32>(0.0));
    }
    return DrawItem(array<vec4<f32>, 4>(c0, c1, c2, c3), vec4<f32>(color, saturate(alpha)));
}

// Whether four clip-space points lie beyond one plane of the view volume.
fn rf_outside(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>) -> bool {
    let left = a.x < -a.w && b.x < -b.w && c.x < -c.w && d.x < -d.w;
    let right = a.x > a.w && b.x > b.w && c.x > c.w && d.x > d.w;
    let below = a.y < -a.w && b.y < -b.w && c.y < -c.w && d.y < -d.w;
    let above = a.y > a.w && b.y > b.w && c.y > c.w && d.y > d.w;
    let behind = a.z < 0.0 && b.z < 0.0 && c.z < 0.0 && d.z < 0.0;
    return left || right || below || above || behind;
}

struct EffectVertex {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>, // rgb: radiance, a: opacity at the centre line
    @location(1) across: f32,      // -1 .. 1 across the quad
    @location(2) along: f32,       // -1 .. 1 along it, head to tail
}

// One draw of three vertices per particle (no instancing: software
// rasterisers run an instanced draw instance by instance): one triangle
// that holds the particle's quad, whose fragments keep to the quad (a
// software rasteriser pays more per triangle than per pixel).
@vertex
fn vs_effect(@builtin(vertex_index) vi: u32) -> EffectVertex {
    let item = vi / 3u;
    // the quad's corners (along, across): 0 (-1, -1), 1 (-1, 1), 2 (1, -1), 3 (1, 1)
    let c0 = draw_items[item].corners[0];
    let c1 = draw_items[item].corners[1];
    let c2 = draw_items[item].corners[2];
    let c3 = draw_items[item].corners[3];
    let centre = 0.25 * (c0 + c1 + c2 + c3);
    let along = 0.25 * (c2 + c3 - c0 - c1);
    let across = 0.25 * (c1 + c3 - c0 - c2);
    // a triangle around the square (a streak) or around the disc (a blob),
    // in the quad's coordinates
    var q = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0))[vi % 3u];
    if RF_SHAPE == 1u {
        q = array<vec2<f32>, 3>(vec2<f32>(0.0, 2.0), vec2<f32>(-1.7320508, -1.0), vec2<f32>(1.7320508, -1.0))[vi % 3u];
    }
    var out: EffectVertex;
    // the quad is planar: perspective-correct varyings give its coordinates
    out.clip = centre + q.x * along + q.y * across;
    out.color = draw_items[item].color;
    out.along = q.x;
    out.across = q.y;
    return out;
}

@fragment
fn fs_effect(v: EffectVertex) -> @location(0) vec4<f32> {
    if abs(v.along) > 1.0 || abs(v.across) > 1.0 {
        discard;
    }
    if RF_SHAPE == 1u {
        // soft: a round blob whose mean over the disc is 1; the colour is
        // radiance it adds, the opacity how much of what is behind it hides
        let r2 = v.across * v.across + v.along * v.along;
        let f = max(1.0 - r2, 0.0);
        let w = 3.0 * f * f;
        return vec4<f32>(v.color.rgb * w, saturate(v.color.a * w));
    }
    // a streak: a soft profile across the quad whose mean is the opacity
    let a = saturate(v.color.a * 1.5 * (1.0 - v.across * v.across));
    // premultiplied radiance, blended over the lit scene's radiance
    return vec4<f32>(v.color.rgb * a, a);
}
"#;
