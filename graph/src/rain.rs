//! The rain physics the node library computes, in the f32 arithmetic the
//! generated WGSL uses: the f32 copy of [`rainforge_physics`], whose
//! constants (Marshall-Palmer's N0 and Λ, the Gunn-Kinzer table, the splash
//! table, the bins of the integrals) it takes; a test checks each function
//! against the f64 one over 0-200 mm/h and 0.1-6 mm. The code generator
//! writes the same constants into its WGSL helpers.

pub use rainforge_physics::{BINS, GUNN_KINZER};

/// Marshall-Palmer intercept, m⁻³ mm⁻¹.
pub const N0: f32 = rainforge_physics::N0 as f32;
const LAMBDA_A: f32 = rainforge_physics::LAMBDA_A as f32;
const LAMBDA_B: f32 = rainforge_physics::LAMBDA_B as f32;
const LAMBDA_MIN_RATE: f32 = rainforge_physics::LAMBDA_MIN_RATE as f32;

/// Λ of the Marshall-Palmer distribution, mm⁻¹ (rain rate clamped at
/// 0.001 mm/h so that it stays finite).
pub fn lambda(rain_rate: f32) -> f32 {
    LAMBDA_A * rain_rate.max(LAMBDA_MIN_RATE).powf(LAMBDA_B)
}

/// Fall speed, m/s, of a drop of diameter `d` mm: the Gunn-Kinzer table,
/// linear between its points, Stokes' D² law below its first point, its
/// last value above.
pub fn terminal_velocity(d: f32) -> f32 {
    let v = |i: usize| GUNN_KINZER[i].1 as f32;
    if d <= 0.1 {
        let x = d.max(0.0) / 0.1;
        return v(0) * x * x;
    }
    if d >= 5.8 {
        return v(33);
    }
    // the table's index as a number: tenths up to 1 mm, fifths above
    let x = if d < 1.0 {
        (d - 0.1) / 0.1
    } else {
        9.0 + (d - 1.0) / 0.2
    };
    let i = (x.floor() as i32).clamp(0, 32) as usize;
    let t = x - i as f32;
    v(i) + (v(i + 1) - v(i)) * t
}

/// Drops per m³ with diameters in [lo, hi] mm at `rain_rate` mm/h (0 when
/// dry).
pub fn drop_density(rain_rate: f32, lo: f32, hi: f32) -> f32 {
    if rain_rate <= 0.0 || hi <= lo {
        return 0.0;
    }
    let l = lambda(rain_rate);
    N0 / l * ((-l * lo).exp() - (-l * hi).exp())
}

/// The exponential e^(-l D) over [a, a + w] mm integrated exactly, and the
/// diameter at its centroid: a bin of the integrals over drop size, whose
/// fall speed is taken at that centroid (exact where the speed is linear in
/// the bin). As the WGSL `rf_exp_bin`.
pub fn exp_bin(l: f32, a: f32, w: f32) -> (f32, f32) {
    let x = l * w;
    // (1 - e^-x) / x and the centroid's offset in bins, 1/x - 1/(e^x - 1):
    // their series where the direct forms cancel
    let (mass, offset) = if x < 0.1 {
        (
            1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0)),
            0.5 - x * (1.0 / 12.0 - x * x / 720.0),
        )
    } else {
        let e = (-x).exp();
        ((1.0 - e) / x, 1.0 / x - e / (1.0 - e))
    };
    ((-l * a).exp() * w * mass, a + w * offset)
}

/// Drops through a horizontal m² per second with diameters in [lo, hi] mm:
/// ∫ N(D) v(D) dD over [`BINS`] bins, each [`exp_bin`].
pub fn drop_flux(rain_rate: f32, lo: f32, hi: f32) -> f32 {
    if rain_rate <= 0.0 || hi <= lo {
        return 0.0;
    }
    let l = lambda(rain_rate);
    let w = (hi - lo) / BINS as f32;
    let mut s = 0.0;
    for i in 0..BINS {
        let (mass, d) = exp_bin(l, lo + i as f32 * w, w);
        s += N0 * mass * terminal_velocity(d);
    }
    s
}

/// A drop diameter in [lo, hi] mm for a uniform number `u` in [0, 1):
/// distributed as N(D) (`flux` false: the drops in a volume) or as
/// N(D) v(D) (`flux` true: the drops crossing a plane in a time, which is
/// how drops spawned at the top of a volume must be drawn for the volume to
/// hold N(D)).
pub fn drop_diameter(u: f32, rain_rate: f32, lo: f32, hi: f32, flux: bool) -> f32 {
    let hi = hi.max(lo);
    let l = lambda(rain_rate);
    let u = u.clamp(0.0, 0.999_999);
    // inverse of the truncated exponential over [a, b]
    let inv = |u: f32, a: f32, b: f32| {
        let span = 1.0 - (-l * (b - a)).exp();
        a - (1.0 - u * span).ln() / l
    };
    if !flux {
        return inv(u, lo, hi).clamp(lo, hi);
    }
    let w = (hi - lo) / BINS as f32;
    let weight = |i: u32| {
        let (mass, d) = exp_bin(l, i as f32 * w, w);
        mass * terminal_velocity(lo + d)
    };
    let mut total = 0.0;
    for i in 0..BINS {
        total += weight(i);
    }
    let target = u * total;
    let mut acc = 0.0;
    for i in 0..BINS {
        let wi = weight(i);
        if acc + wi > target || i == BINS - 1 {
            let a = lo + i as f32 * w;
            let t = ((target - acc) / wi.max(1e-30)).clamp(0.0, 0.999_999);
            return inv(t, a, a + w).clamp(lo, hi);
        }
        acc += wi;
    }
    hi
}

/// Fraction of the drops landing that splash, after the thesis (Table 4.4,
/// [`rainforge_physics::SPLASH`]): 0.5 for light rain (2 mm/h and below),
/// 0.33 for moderate (5 mm/h), 0.25 for heavy (10 mm/h and above),
/// interpolated in log R between; 0 without rain. The WGSL
/// `rf_splash_fraction` is the same function.
pub fn splash_fraction(rain_rate: f32) -> f32 {
    let t = rainforge_physics::SPLASH.map(|(r, f)| (r as f32, f as f32));
    let mix = |a: f32, b: f32, t: f32| a + (b - a) * t;
    if rain_rate <= 0.0 {
        0.0
    } else if rain_rate <= t[0].0 {
        t[0].1
    } else if rain_rate <= t[1].0 {
        mix(
            t[0].1,
            t[1].1,
            (rain_rate / t[0].0).ln() / (t[1].0 / t[0].0).ln(),
        )
    } else if rain_rate <= t[2].0 {
        mix(
            t[1].1,
            t[2].1,
            (rain_rate / t[1].0).ln() / (t[2].0 / t[1].0).ln(),
        )
    } else {
        t[2].1
    }
}

/// Water a tyre can throw (Flintsch et al.), kg/s: (available, mist, tread
/// pickup, waves), as the WGSL `rf_spray_water`.
pub fn spray_water(
    speed: f32,
    width: f32,
    depth_mm: f32,
    capillary: f32,
    tread: f32,
    onset_kmh: f32,
    full_kmh: f32,
) -> [f32; 4] {
    let speed = speed.max(0.0);
    let per_mm = speed * width.max(0.0);
    let d = depth_mm.max(0.0);
    let kmh = speed * 3.6;
    let mut thrown = if kmh >= full_kmh { 1.0 } else { 0.0 };
    if full_kmh > onset_kmh {
        let t = ((kmh - onset_kmh) / (full_kmh - onset_kmh)).clamp(0.0, 1.0);
        thrown = t * t * (3.0 - 2.0 * t);
    }
    if kmh <= onset_kmh {
        thrown = 0.0;
    }
    let c = d.min(capillary.max(0.0));
    let t = d.min(tread.max(c)) - c;
    let w = d - c - t;
    [
        per_mm * d,
        per_mm * c * thrown,
        per_mm * t * thrown,
        per_mm * w * thrown,
    ]
}

/// Glow of a point light in rain (after Sun et al. 2005), as the WGSL
/// `rf_glow`: (halo radius at the light m, mean radiance over it).
pub fn glow(
    p: [f32; 3],
    intensity: [f32; 3],
    axis: [f32; 3],
    cone: f32,
    beta: f32,
    spread: f32,
    eye: [f32; 3],
) -> (f32, [f32; 3]) {
    let to = [eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]];
    let len = (to[0] * to[0] + to[1] * to[1] + to[2] * to[2]).sqrt();
    let d = len.max(0.5);
    let t = beta.max(0.0) * d;
    let mut facing = 1.0;
    let a2 = axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2];
    if cone > -1.5 && a2 > 1e-6 {
        let al = a2.sqrt();
        let c = (axis[0] * to[0] + axis[1] * to[1] + axis[2] * to[2]) / (al * d);
        let e1 = cone + (1.0 - cone) * 0.3;
        let x = ((c - cone) / (e1 - cone)).clamp(0.0, 1.0);
        facing = 0.05 + 0.95 * x * x * (3.0 - 2.0 * x);
    }
    let theta = (spread.max(0.0) * (0.02 + 0.6 * t.sqrt())).min(0.6);
    let solid = std::f32::consts::PI * theta * theta;
    let k = facing / (d * d) * t * (-t).exp();
    let radiance = if solid > 1e-8 {
        intensity.map(|i| i.max(0.0) * k / solid)
    } else {
        [0.0; 3]
    };
    (d * theta.tan(), radiance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds_follow_the_table() {
        for (d, v) in GUNN_KINZER {
            assert!((terminal_velocity(d as f32) - v as f32).abs() < 1e-3, "{d}");
        }
        assert!((terminal_velocity(1.1) - (4.03 + 4.64) / 2.0).abs() < 1e-3);
        assert_eq!(terminal_velocity(9.0), 9.17);
        assert!(terminal_velocity(0.05) < 0.1);
    }

    #[test]
    fn sampled_diameters_follow_their_distribution() {
        let (r, lo, hi) = (10.0, 0.5, 6.0);
        let n = 20_000;
        for flux in [false, true] {
            let mut mean = 0.0;
            for i in 0..n {
                let d = drop_diameter((i as f32 + 0.5) / n as f32, r, lo, hi, flux);
                assert!((lo..=hi).contains(&d));
                mean += d as f64 / n as f64;
            }
            // the mean of the distribution, numerically
            let l = lambda(r) as f64;
            let (mut s, mut sw) = (0.0, 0.0);
            for k in 0..20_000 {
                let d = lo as f64 + (k as f64 + 0.5) * (hi - lo) as f64 / 20_000.0;
                let w = (-l * d).exp()
                    * if flux {
                        terminal_velocity(d as f32) as f64
                    } else {
                        1.0
                    };
                s += w * d;
                sw += w;
            }
            assert!(
                (mean - s / sw).abs() < 0.01,
                "flux {flux}: {mean} vs {}",
                s / sw
            );
        }
    }

    /// Rates over 0-200 mm/h, denser where the functions bend most.
    fn rates() -> Vec<f32> {
        let mut v = vec![0.0, 0.0005, 0.001, 0.01];
        let mut r = 0.05f32;
        while r <= 200.0 {
            v.push(r);
            r *= 1.07;
        }
        v.extend([2.0, 5.0, 10.0, 200.0]);
        v
    }

    fn close(a: f32, b: f64, rel: f64, what: &str) {
        let tol = rel * b.abs().max(1e-30) + 1e-30;
        assert!(((a as f64) - b).abs() <= tol, "{what}: f32 {a} vs f64 {b}");
    }

    /// The f32 copy computes what `rainforge_physics` does, within f32
    /// precision (and, for the flux, within 0.1 % of the f64 Simpson
    /// integral: its bins integrate the exponential exactly; a midpoint
    /// rule over the same 32 bins was 9 % off in drizzle).
    #[test]
    fn the_f32_physics_is_the_f64_physics() {
        use rainforge_physics as p;
        for r in rates() {
            if r > 0.0 {
                let r64 = (r as f64).max(p::LAMBDA_MIN_RATE);
                close(lambda(r), p::lambda(r64), 1e-6, &format!("lambda({r})"));
            }
            close(
                splash_fraction(r),
                p::splash_fraction(r as f64),
                1e-6,
                &format!("splash({r})"),
            );
            for (lo, hi) in [(0.1, 6.0), (0.5, 6.0), (0.1, 1.0), (1.0, 3.0)] {
                let what = format!("R={r} [{lo}, {hi}]");
                if r >= 0.01 {
                    close(
                        drop_density(r, lo, hi),
                        p::drops_between(r as f64, lo as f64, hi as f64),
                        1e-5,
                        &format!("density {what}"),
                    );
                    close(
                        drop_flux(r, lo, hi),
                        p::drop_flux_between(r as f64, lo as f64, hi as f64),
                        1e-3,
                        &format!("flux {what}"),
                    );
                } else if r == 0.0 {
                    assert_eq!((drop_density(r, lo, hi), drop_flux(r, lo, hi)), (0.0, 0.0));
                }
            }
        }
        let mut d = 0.0f32;
        while d <= 6.5 {
            close(
                terminal_velocity(d),
                p::terminal_velocity(d as f64),
                1e-5,
                &format!("v({d})"),
            );
            d += 0.01;
        }
    }
}

/// Furthest the rain's level of detail puts the start of its layer, m
/// (full detail, or a view without a known pixel size).
pub const LOD_FAR: f32 = 1.0e4;

/// What [`lod`] reads: the whole rain box, the drop it is worked out for,
/// the frame's pixel size and view.
#[derive(Debug, Clone, Copy)]
pub struct LodInput {
    pub near: f32,
    pub depth: f32,
    pub far_density: f32,
    /// mm.
    pub diameter: f32,
    pub pixels: f32,
    pub band: f32,
    /// The whole box's width across the view and its top, m.
    pub width: f32,
    pub top: f32,
    /// The smallest drop of the box, mm (the slowest: the longest drift).
    pub min_diameter: f32,
    /// The view's height per pixel at 1 m.
    pub pixel_angle: f32,
    pub full_detail: bool,
}

/// What the view adds to [`LodInput`] for the part of the box it sees:
/// the camera, the directions of its four corner rays (all zero: not
/// known, the whole box), the drops' motion relative to the box (the wind
/// less the camera's velocity, m/s), the exposure and the step, s.
#[derive(Debug, Clone, Copy, Default)]
pub struct LodView {
    pub position: [f32; 3],
    pub forward: [f32; 3],
    pub right: [f32; 3],
    pub corners: [[f32; 3]; 4],
    pub drift: [f32; 2],
    pub exposure: f32,
    pub dt: f32,
    /// The camera's velocity, m/s.
    pub velocity: [f32; 3],
}

/// What [`lod`] gives: where the layer starts, the box of the drops nearer
/// than start + band (from the whole box's near end), the part of it the
/// view holds (a box of its own: near end, depth, width, offset across,
/// top, its density at its near end relative to the whole box's and its
/// far density relative to that), and a particle's weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lod {
    pub start: f32,
    pub box_depth: f32,
    pub box_far_density: f32,
    pub weight: f32,
    pub view_near: f32,
    pub view_depth: f32,
    pub view_width: f32,
    pub view_across: f32,
    pub view_top: f32,
    pub view_density: f32,
    pub view_far_density: f32,
    pub born_inside: f32,
    /// 1 if the drop comes near enough the view's pyramid to be seen
    /// before it falls below it, else 0.
    pub in_view: f32,
}

/// A particle's level of detail (`particle.lod`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleLod {
    /// 1 if the particle is born, else 0.
    pub born: f32,
    /// What a particle born stands for: 1 / fraction.
    pub weight: f32,
    /// The share of the particles born at its distance.
    pub fraction: f32,
}

/// The view a particle's level of detail is worked out for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PixelView {
    pub camera_position: [f32; 3],
    /// The view's height per pixel at 1 m (0: unknown).
    pub pixel_angle: f32,
    pub full_detail: bool,
}

/// Fewer, heavier particles where what they draw is small in the view
/// (`particle.lod`): at `position`, a `width` (m) narrower than `pixels`
/// pixels is born with the probability width / (pixels' width there), at
/// least 1 / max_weight, and a particle born stands for 1 / that. Every
/// particle is born, each for one, at full detail or where the pixel's
/// size is not known.
pub fn particle_lod(
    position: [f32; 3],
    width: f32,
    pixels: f32,
    max_weight: f32,
    random: f32,
    e: &PixelView,
) -> ParticleLod {
    let to: [f32; 3] = std::array::from_fn(|i| position[i] - e.camera_position[i]);
    let dist = dot3(to, to).sqrt().max(1e-3);
    let resolved = e.pixel_angle * dist * pixels.max(0.01);
    let fraction = if e.full_detail || resolved <= 1e-9 {
        1.0
    } else {
        (width.max(0.0) / resolved).clamp(1.0 / max_weight.clamp(1.0, 1024.0), 1.0)
    };
    ParticleLod {
        born: if random < fraction { 1.0 } else { 0.0 },
        weight: 1.0 / fraction,
        fraction,
    }
}

fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The rain's level of detail (`rain.lod`): where a drop of the diameter
/// is `pixels` wide (the layer's start, m), the box of particles that ends
/// at start + band (its depth, and its far density so that it keeps the
/// whole box's density profile), the part of that box the view can see
/// (the view's pyramid to start + band, widened upwind by the drift of the
/// slowest drop as it falls from the top and by a margin for a streak and
/// a step), and the weight of a particle at `offset` from the camera (1
/// before the start, 0 past start + band).
pub fn lod(i: LodInput, offset: [f32; 3], v: &LodView, velocity: [f32; 3]) -> Lod {
    let resolved = i.pixel_angle * i.pixels;
    let start = if i.full_detail || resolved <= 1e-9 {
        LOD_FAR
    } else {
        (i.diameter * 0.001 / resolved).min(LOD_FAR)
    };
    let band = i.band.max(0.0);
    let whole = i.depth.max(0.1);
    let depth = (start + band - i.near).clamp(0.1, whole);
    let far_in = i.far_density.clamp(0.01, 1.0);
    let far = 1.0 + (far_in - 1.0) * depth / whole;
    let z = dot3(offset, v.forward);
    let e1 = start + band.max(1e-3);
    let t = ((z - start) / (e1 - start)).clamp(0.0, 1.0);
    let weight = 1.0 - t * t * (3.0 - 2.0 * t);
    // where a drop at the offset left the whole box's top, from the camera
    // then (the box follows it)
    let fall = -velocity[1];
    let born_inside = if fall > 1e-3 {
        let age = (i.top - (v.position[1] + offset[1])).max(0.0) / fall;
        let rel = [
            (velocity[0] - v.velocity[0]) * age,
            0.0,
            (velocity[2] - v.velocity[2]) * age,
        ];
        let born = [offset[0] - rel[0], offset[1], offset[2] - rel[2]];
        let (bx, bz) = (dot3(born, v.right), dot3(born, v.forward));
        let ok = bx.abs() <= 0.5 * i.width.max(0.0)
            && bz >= i.near - 1e-4
            && bz <= i.near + whole + 1e-4;
        if ok { 1.0 } else { 0.0 }
    } else {
        1.0
    };
    // the whole box nearer than start + band, unless the view says less
    let mut out = Lod {
        start,
        box_depth: depth,
        box_far_density: far,
        weight,
        view_near: i.near,
        view_depth: depth,
        view_width: i.width.max(0.0),
        view_across: 0.0,
        view_top: i.top,
        view_density: 1.0,
        view_far_density: far,
        born_inside,
        in_view: 1.0,
    };
    let end = i.near + depth;
    // the view's pyramid from the camera to the plane at `end` along the
    // view, bounded in the box's axes (from the camera)
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for c in v.corners {
        let along = dot3(c, v.forward);
        if along.is_nan() || along <= 1e-4 || start >= LOD_FAR {
            return out;
        }
        let k = end.max(0.0) / along;
        let x = dot3(c, v.right) * k;
        let y = c[1] * k;
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let top = i.top;
    let fastest = terminal_velocity(8.0);
    let slowest = terminal_velocity(i.min_diameter.max(0.05)).max(0.05);
    let drift = [v.drift[0], 0.0, v.drift[1]];
    let (dx, dz) = (dot3(drift, v.right), dot3(drift, v.forward));
    // above: a streak's length and a step's fall, and a little more; on
    // the sides, the drift over them (the streaks are as wide as a drop)
    let span = v.exposure.max(0.0) + v.dt.max(0.0);
    let margin = 0.1 + (fastest + (dx * dx + dz * dz).sqrt()) * span;
    let side = 0.1 + (dx * dx + dz * dz).sqrt() * span;
    out.in_view = in_view(offset, velocity, v, end, margin, y0 - margin);
    let view_top = (v.position[1] + y1 + margin).min(top);
    // a drop seen at height y was born at the top (y_top - y) / v ago, the
    // drift carrying it since: the box reaches upwind that far
    let age = (view_top - (v.position[1] + y0 - margin)).max(0.0) / slowest;
    let (ax, az) = (-dx * age, -dz * age);
    let hw = 0.5 * i.width.max(0.0);
    let lo_x = (x0 + ax.min(0.0) - side).max(-hw);
    let hi_x = (x1 + ax.max(0.0) + side).min(hw);
    let near = (az.min(0.0) - side).max(i.near);
    let far_z = (end + az.max(0.0)).min(i.near + whole);
    let density = |z: f32| 1.0 + (far_in - 1.0) * ((z - i.near) / whole).clamp(0.0, 1.0);
    if hi_x <= lo_x || far_z <= near {
        return out;
    }
    out.view_near = near;
    out.view_depth = far_z - near;
    out.view_width = hi_x - lo_x;
    out.view_across = 0.5 * (lo_x + hi_x);
    out.view_top = view_top;
    out.view_density = density(near);
    out.view_far_density = density(far_z) / density(near);
    out
}

/// Whether a drop at `offset` from the camera, moving at `velocity`,
/// comes within `margin` of the view's pyramid to `end` along the view
/// (the pyramid's planes moved out by it) before it falls `low` below the
/// camera, as low as the pyramid reaches: 1 if it does, 0 if it is never
/// seen. Its path relative to the camera is clipped by the planes.
fn in_view(
    offset: [f32; 3],
    velocity: [f32; 3],
    v: &LodView,
    end: f32,
    margin: f32,
    low: f32,
) -> f32 {
    let d: [f32; 3] = std::array::from_fn(|i| velocity[i] - v.velocity[i]);
    let fall = -d[1];
    let t_end = if fall > 1e-3 {
        ((offset[1] - low) / fall).max(0.0)
    } else {
        0.0
    };
    let c = v.corners;
    let centre: [f32; 3] = std::array::from_fn(|i| c[0][i] + c[1][i] + c[2][i] + c[3][i]);
    let mut planes: Vec<([f32; 3], f32)> = Vec::with_capacity(6);
    for (a, b) in [(0, 1), (1, 3), (3, 2), (2, 0)] {
        let (p, q) = (c[a], c[b]);
        let n = [
            p[1] * q[2] - p[2] * q[1],
            p[2] * q[0] - p[0] * q[2],
            p[0] * q[1] - p[1] * q[0],
        ];
        let len = dot3(n, n).sqrt();
        if len < 1e-9 {
            continue;
        }
        let s = if dot3(n, centre) < 0.0 { -1.0 } else { 1.0 } / len;
        planes.push((n.map(|x| x * s), margin));
    }
    planes.push((v.forward.map(|x| -x), end + margin));
    planes.push((v.forward, margin));
    let (mut t0, mut t1) = (0.0f32, t_end);
    for (n, off) in planes {
        // n . (offset + t d) + off >= 0
        let a = dot3(n, offset) + off;
        let b = dot3(n, d);
        if b.abs() < 1e-9 {
            if a < 0.0 {
                return 0.0;
            }
            continue;
        }
        let t = -a / b;
        if b > 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
    }
    if t0 <= t1 { 1.0 } else { 0.0 }
}

#[cfg(test)]
mod lod_tests {
    use super::*;

    #[test]
    fn a_particle_small_in_the_view_is_born_as_often_as_it_is_resolved_and_stands_for_the_rest() {
        // a 1 mm drop, resolved at a tenth of a pixel, at 1080 lines
        let e = PixelView {
            pixel_angle: 2.0 * 27.5f32.to_radians().tan() / 1080.0,
            camera_position: [0.0, 1.25, 0.0],
            ..Default::default()
        };
        let at =
            |z: f32, u: f32, e: &PixelView| particle_lod([0.0, 1.25, z], 0.001, 0.1, 4.0, u, e);
        // near: every particle, each for one
        let near = at(0.5, 0.999, &e);
        assert_eq!((near.born, near.weight, near.fraction), (1.0, 1.0, 1.0));
        // where a tenth of a pixel is 2 mm: half of them, each for two
        let z = 0.001 / (0.1 * e.pixel_angle) * 2.0;
        let half = at(z, 0.25, &e);
        assert!(
            (half.fraction - 0.5).abs() < 1e-4 && (half.weight - 2.0).abs() < 1e-3,
            "{half:?}"
        );
        assert_eq!((half.born, at(z, 0.75, &e).born), (1.0, 0.0));
        // far: one in max_weight, for four
        let far = at(500.0, 0.2, &e);
        assert_eq!((far.born, far.weight, far.fraction), (1.0, 4.0, 0.25));
        assert_eq!(at(500.0, 0.3, &e).born, 0.0);
        // over many random numbers the particles born stand for all of them
        let n = 10_000;
        let stood: f32 = (0..n)
            .map(|i| {
                let l = at(z, (i as f32 + 0.5) / n as f32, &e);
                l.born * l.weight
            })
            .sum();
        assert!((stood / n as f32 - 1.0).abs() < 1e-3, "{stood}");
        // full detail, or a pixel of no known size: every particle, for one
        for e in [
            PixelView {
                full_detail: true,
                ..e
            },
            PixelView {
                pixel_angle: 0.0,
                ..e
            },
        ] {
            let l = at(500.0, 0.999, &e);
            assert_eq!((l.born, l.weight), (1.0, 1.0));
        }
    }

    /// A driver's view: 1.25 m up, looking along +z, 55 degrees high,
    /// 16:9, at 1080 lines.
    fn driver() -> (LodInput, LodView) {
        let (ty, tx) = (
            27.5f32.to_radians().tan(),
            27.5f32.to_radians().tan() * 16.0 / 9.0,
        );
        let corners = [
            [-tx, -ty, 1.0],
            [tx, -ty, 1.0],
            [-tx, ty, 1.0],
            [tx, ty, 1.0],
        ];
        (
            LodInput {
                near: -1.0,
                depth: 10.0,
                far_density: 0.25,
                diameter: 1.5,
                pixels: 1.0,
                band: 1.0,
                width: 8.0,
                top: 6.0,
                min_diameter: 0.5,
                pixel_angle: 2.0 * ty / 1080.0,
                full_detail: false,
            },
            LodView {
                position: [0.0, 1.25, 0.0],
                forward: [0.0, 0.0, 1.0],
                right: [1.0, 0.0, 0.0],
                corners,
                drift: [0.0, 0.0],
                exposure: 1.0 / 60.0,
                dt: 1.0 / 30.0,
                velocity: [0.0; 3],
            },
        )
    }

    /// Whether a point (from the camera) lies in the view box.
    fn in_box(l: &Lod, v: &LodView, p: [f32; 3]) -> bool {
        let x = dot3(p, v.right) - l.view_across;
        let z = dot3(p, v.forward);
        x.abs() <= 0.5 * l.view_width + 1e-4
            && z >= l.view_near - 1e-4
            && z <= l.view_near + l.view_depth + 1e-4
            && v.position[1] + p[1] <= l.view_top + 1e-4
    }

    /// Points of the view's pyramid to `end` along the view.
    fn pyramid(v: &LodView, end: f32) -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        for i in 0..=10 {
            for j in 0..=10 {
                for k in 1..=10 {
                    let (a, b) = (i as f32 / 10.0, j as f32 / 10.0);
                    let c = |n: usize| v.corners[n];
                    let d: [f32; 3] = std::array::from_fn(|m| {
                        (1.0 - a) * (1.0 - b) * c(0)[m]
                            + a * (1.0 - b) * c(1)[m]
                            + (1.0 - a) * b * c(2)[m]
                            + a * b * c(3)[m]
                    });
                    let t = end * k as f32 / 10.0 / dot3(d, v.forward);
                    out.push(d.map(|x| x * t));
                }
            }
        }
        out
    }

    #[test]
    fn the_view_box_holds_what_the_view_sees_and_far_less_than_the_whole_box() {
        let (i, v) = driver();
        let l = lod(i, [0.0; 3], &v, [0.0; 3]);
        let end = l.start + i.band;
        // a 1.5 mm drop is a pixel wide there
        assert!((l.start * i.pixel_angle - 1.5e-3).abs() < 1e-6, "{l:?}");
        for p in pyramid(&v, end) {
            assert!(in_box(&l, &v, p), "{p:?} outside {l:?}");
        }
        // inside the whole box's part, and much smaller
        assert!(l.view_near >= i.near && l.view_near + l.view_depth <= i.near + l.box_depth + 1e-4);
        assert!(l.view_width <= i.width && l.view_top < 0.6 * i.top, "{l:?}");
        let whole = i.width * i.top * l.box_depth;
        let view = l.view_width * (l.view_top) * l.view_depth;
        assert!(view < 0.35 * whole, "{view} of {whole}: {l:?}");
        // its density where it starts is the whole box's there
        let rho = 1.0 + (i.far_density - 1.0) * (l.view_near - i.near) / i.depth;
        assert!((l.view_density - rho).abs() < 1e-5, "{l:?}");
    }

    #[test]
    fn a_crosswind_widens_the_view_box_upwind_and_a_drop_blown_in_from_outside_is_not_born_inside()
    {
        let (i, mut v) = driver();
        let still = lod(i, [0.0; 3], &v, [0.0; 3]);
        v.drift = [2.0, 0.0]; // to the right: the drops come from the left
        let windy = lod(i, [0.0; 3], &v, [0.0; 3]);
        let left = |l: &Lod| l.view_across - 0.5 * l.view_width;
        let right = |l: &Lod| l.view_across + 0.5 * l.view_width;
        assert!(left(&windy) < left(&still) - 0.5, "{still:?} {windy:?}");
        assert!(right(&windy) >= right(&still) - 1e-3 && right(&windy) <= right(&still) + 0.2);
        for p in pyramid(&v, windy.start + i.band) {
            assert!(in_box(&windy, &v, p), "{p:?} outside {windy:?}");
        }
        // a drop on the view box's top: where it left the whole box's top
        let top = windy.view_top - v.position[1];
        let fall = [2.0, -4.0, 0.0];
        let at = |x: f32| lod(i, [x, top, 1.0], &v, fall).born_inside;
        // (6 - view top) / 4 s ago it was 2 m/s x that further left
        let back = 2.0 * (i.top - windy.view_top) / 4.0;
        assert_eq!(at(0.0), 1.0);
        assert_eq!(at(-4.0 + back + 0.05), 1.0);
        assert_eq!(at(-4.0 + back - 0.05), 0.0);
        // no velocity given: inside
        assert_eq!(lod(i, [-3.9, top, 1.0], &v, [0.0; 3]).born_inside, 1.0);
    }

    /// Whether a point (from the camera) is in the view's pyramid to
    /// `end` along the view (no margin).
    fn in_pyramid(v: &LodView, end: f32, p: [f32; 3]) -> bool {
        let z = dot3(p, v.forward);
        if z <= 1e-4 || z > end {
            return false;
        }
        // the point's direction, as a mix of the corner rays at depth z
        let c = v.corners;
        let at = |k: usize| c[k].map(|x| x * z / dot3(c[k], v.forward));
        let (x0, x1) = (dot3(at(0), v.right), dot3(at(1), v.right));
        let (y0, y1) = (at(0)[1], at(2)[1]);
        let (x, y) = (dot3(p, v.right), p[1]);
        x >= x0 && x <= x1 && y >= y0 && y <= y1
    }

    #[test]
    fn a_drop_the_view_never_sees_is_not_in_view_and_one_blown_into_it_is() {
        let (i, mut v) = driver();
        for (drift, camera) in [([0.0, 0.0], 0.0), ([2.0, 0.0], 0.0), ([0.0, 0.0], 2.0)] {
            v.drift = [drift[0], drift[1] - camera];
            v.velocity = [0.0, 0.0, camera];
            let l = lod(i, [0.0; 3], &v, [0.0; 3]);
            let end = l.start + i.band;
            // drops on the view box's top, over a grid of it, falling at
            // 4 m/s with the wind
            let (mut killed, mut kept, mut entering) = (0, 0, 0);
            for a in 0..40 {
                for b in 0..40 {
                    let x = l.view_across + (a as f32 / 39.0 - 0.5) * l.view_width;
                    let z = l.view_near + b as f32 / 39.0 * l.view_depth;
                    let p = [x, l.view_top - v.position[1], z];
                    let vel = [drift[0], -4.0, drift[1]];
                    let seen = lod(i, p, &v, vel).in_view;
                    let rel = [vel[0], vel[1], vel[2] - camera];
                    // its path relative to the camera, down to the road
                    let mut enters = false;
                    for k in 0..=400 {
                        let t = k as f32 / 400.0 * (p[1] + v.position[1]) / 4.0;
                        let q = [p[0] + rel[0] * t, p[1] + rel[1] * t, p[2] + rel[2] * t];
                        enters |= in_pyramid(&v, end, q);
                    }
                    entering += enters as u32;
                    if seen == 0.0 {
                        killed += 1;
                        assert!(
                            !enters,
                            "a drop at {p:?} enters the view, yet is not in view"
                        );
                    } else {
                        kept += 1;
                    }
                }
            }
            // most of the box is out of the pyramid, and some of it in
            assert!(
                killed > 400 && kept > 100 && entering > 50,
                "{killed} out of view, {kept} in it, {entering} entering it ({drift:?}, {camera} m/s)"
            );
        }
        // a drop left of the view, blown right into it as it falls
        v.drift = [3.0, 0.0];
        v.velocity = [0.0; 3];
        let l = lod(i, [0.0; 3], &v, [0.0; 3]);
        let top = l.view_top - v.position[1];
        let z = 0.8 * (l.start + i.band);
        let edge = z * 27.5f32.to_radians().tan() * 16.0 / 9.0;
        let still = lod(i, [-edge - 1.0, top, z], &v, [0.0, -4.0, 0.0]).in_view;
        let blown = lod(i, [-edge - 1.0, top, z], &v, [3.0, -4.0, 0.0]).in_view;
        assert_eq!((still, blown), (0.0, 1.0));
        // at full detail every drop is
        let full = LodInput {
            full_detail: true,
            ..i
        };
        assert_eq!(
            lod(full, [-edge - 1.0, top, z], &v, [0.0, -4.0, 0.0]).in_view,
            1.0
        );
    }

    #[test]
    fn without_a_view_or_at_full_detail_the_view_box_is_the_whole_part() {
        let (i, mut v) = driver();
        let check = |l: Lod| {
            assert_eq!(l.view_near, i.near);
            assert_eq!(l.view_depth, l.box_depth);
            assert_eq!(l.view_width, i.width);
            assert_eq!(l.view_across, 0.0);
            assert_eq!(l.view_top, i.top);
            assert_eq!(l.view_density, 1.0);
            assert_eq!(l.view_far_density, l.box_far_density);
        };
        check(lod(
            LodInput {
                full_detail: true,
                ..i
            },
            [0.0; 3],
            &v,
            [0.0; 3],
        ));
        // looking straight down: no end along the view
        v.corners = [
            [-0.5, -1.0, -0.5],
            [0.5, -1.0, -0.5],
            [-0.5, -1.0, 0.5],
            [0.5, -1.0, 0.5],
        ];
        check(lod(i, [0.0; 3], &v, [0.0; 3]));
        v.corners = [[0.0; 3]; 4];
        check(lod(i, [0.0; 3], &v, [0.0; 3]));
    }
}
