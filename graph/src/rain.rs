//! The rain physics the node library computes: Marshall-Palmer drop sizes
//! and Gunn-Kinzer fall speeds, in the f32 arithmetic the generated WGSL
//! uses. The tables here are the one source of the numbers: the weather
//! model (`rainforge-presets`) integrates them in f64, the code generator
//! writes them into its WGSL helpers.

/// Marshall-Palmer intercept, m⁻³ mm⁻¹.
pub const N0: f32 = 8000.0;

/// Gunn & Kinzer (1949) terminal velocity of water drops in still air at sea
/// level: (diameter mm, velocity m/s). Steps of 0.1 mm up to 1 mm, then of
/// 0.2 mm.
pub const GUNN_KINZER: [(f64, f64); 34] = [
    (0.1, 0.27),
    (0.2, 0.72),
    (0.3, 1.17),
    (0.4, 1.62),
    (0.5, 2.06),
    (0.6, 2.47),
    (0.7, 2.87),
    (0.8, 3.27),
    (0.9, 3.67),
    (1.0, 4.03),
    (1.2, 4.64),
    (1.4, 5.17),
    (1.6, 5.65),
    (1.8, 6.09),
    (2.0, 6.49),
    (2.2, 6.90),
    (2.4, 7.27),
    (2.6, 7.57),
    (2.8, 7.82),
    (3.0, 8.06),
    (3.2, 8.26),
    (3.4, 8.44),
    (3.6, 8.60),
    (3.8, 8.72),
    (4.0, 8.83),
    (4.2, 8.92),
    (4.4, 8.98),
    (4.6, 9.03),
    (4.8, 9.07),
    (5.0, 9.09),
    (5.2, 9.12),
    (5.4, 9.14),
    (5.6, 9.16),
    (5.8, 9.17),
];

/// Bins of the numerical integrals over drop diameter (flux, the
/// flux-weighted size distribution).
pub const BINS: u32 = 32;

/// Λ of the Marshall-Palmer distribution, mm⁻¹ (rain rate clamped at
/// 0.001 mm/h so that it stays finite).
pub fn lambda(rain_rate: f32) -> f32 {
    4.1 * rain_rate.max(0.001).powf(-0.21)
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

/// Drops through a horizontal m² per second with diameters in [lo, hi] mm:
/// ∫ N(D) v(D) dD by the midpoint rule over [`BINS`] bins.
pub fn drop_flux(rain_rate: f32, lo: f32, hi: f32) -> f32 {
    if rain_rate <= 0.0 || hi <= lo {
        return 0.0;
    }
    let l = lambda(rain_rate);
    let w = (hi - lo) / BINS as f32;
    let mut s = 0.0;
    for i in 0..BINS {
        let d = lo + (i as f32 + 0.5) * w;
        s += N0 * (-l * d).exp() * terminal_velocity(d) * w;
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
        let d = lo + (i as f32 + 0.5) * w;
        (-l * (d - lo)).exp() * terminal_velocity(d)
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

/// Fraction of the drops landing that splash, after the thesis (Table 4.4):
/// 0.5 for light rain (2 mm/h and below), 0.33 for moderate (5 mm/h), 0.25
/// for heavy (10 mm/h and above), interpolated in log R between; 0 without
/// rain. The WGSL `rf_splash_fraction` is the same function.
pub fn splash_fraction(rain_rate: f32) -> f32 {
    let mix = |a: f32, b: f32, t: f32| a + (b - a) * t;
    if rain_rate <= 0.0 {
        0.0
    } else if rain_rate <= 2.0 {
        0.5
    } else if rain_rate <= 5.0 {
        mix(0.5, 0.33, (rain_rate / 2.0).ln() / 2.5f32.ln())
    } else if rain_rate <= 10.0 {
        mix(0.33, 0.25, (rain_rate / 5.0).ln() / 2.0f32.ln())
    } else {
        0.25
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
}
