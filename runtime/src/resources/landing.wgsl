// ---- rainforge runtime: drops landing on the ripple tile ---------------------
// A drop an effect drew that landed on the ripple tile: where and how hard
// it strikes, and the water step it lands in.
struct Landing {
    hit: vec4<f32>,  // cell x, cell y, push mm, radius in cells
    step: vec4<i32>, // x: the water step; yz: where it landed (x, z, m; f32 bits)
}

// The step of a frame's plan (0 .. steps - 1 from the frame's first water
// step `first`) a landing at water step k strikes: a landing a rounding
// away from the frame's steps is moved into them; an older one (an effect's
// prewarm before the water's) strikes none (-1).
fn landing_slot(k: i32, first: i32, steps: i32) -> i32 {
    if steps <= 0 || k < first - 2 || k > first + steps + 1 {
        return -1;
    }
    return clamp(k - first, 0, steps - 1);
}
