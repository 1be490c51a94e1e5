//! Rain physics: everything that follows from a rain rate R in mm/h, in
//! f64, the one copy of its numbers and formulas. The node library's f32
//! evaluation (`rainforge_graph::rain`) and the WGSL helpers the code
//! generator writes take their constants from here and are tested against
//! these functions; the weather model (`rainforge-presets`) calls them.
//!
//! - Drop-size distribution, Marshall & Palmer (1948):
//!   N(D) = N0 exp(-Λ D) drops per m³ per mm of diameter, N0 = 8000 m⁻³ mm⁻¹,
//!   Λ = 4.1 R^-0.21 mm⁻¹, D the drop **diameter** in mm.
//! - Drops per m³: N0 / Λ. Median volume diameter D0 = 3.67 / Λ.
//! - Liquid water content W = ρw π/6 ∫ D³ N(D) dD = ρw π N0 / Λ⁴.
//! - Terminal velocity: Gunn & Kinzer (1949) table, linear between its
//!   points, Stokes' D² law below 0.1 mm, constant above 5.8 mm; an optional
//!   air-density correction after Beard (1985): v (ρ0/ρ)^(0.375 + 0.025 D).
//! - Drop flux through a horizontal m² per s: ∫ N(D) v(D) dD; the water it
//!   carries, ∫ N v (π/6) D³ dD, recovers the rate R (a consistency check).
//! - Extinction (large spheres, efficiency 2): β = 2 ∫ (π D²/4) N dD
//!   = π N0 / Λ³; visibility V = 3.912 / β (2 % contrast) or 2.996 / β (5 %,
//!   WMO meteorological optical range).
//! - Water film depth on the pavement, Gallaway et al. (1979).
//!
//! All functions are continuous in R and give the dry values at R = 0.

/// Marshall-Palmer intercept, m⁻³ mm⁻¹.
pub const N0: f64 = 8000.0;
/// Density of water, g per mm³.
const RHO_WATER_G_PER_MM3: f64 = 1e-3;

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

/// Largest drop diameter integrated over, mm (larger drops break up).
pub const D_MAX: f64 = 8.0;

/// Λ = [`LAMBDA_A`] R^[`LAMBDA_B`] of the Marshall-Palmer distribution.
pub const LAMBDA_A: f64 = 4.1;
pub const LAMBDA_B: f64 = -0.21;
/// The rate the f32 copies (the CPU reference evaluator and the WGSL) clamp
/// Λ's rate at, mm/h, so that it stays finite in f32.
pub const LAMBDA_MIN_RATE: f64 = 0.001;

/// Bins of the midpoint integrals over drop diameter that the f32 copies
/// (the node library's evaluation and its WGSL) compute: flux, the
/// flux-weighted size distribution.
pub const BINS: u32 = 32;

/// Λ of the Marshall-Palmer distribution, mm⁻¹; infinite when dry.
pub fn lambda(rain_rate: f64) -> f64 {
    if rain_rate <= 0.0 {
        f64::INFINITY
    } else {
        LAMBDA_A * rain_rate.powf(LAMBDA_B)
    }
}

/// N(D): drops per m³ per mm of diameter at diameter `d` mm.
pub fn drop_density(rain_rate: f64, d: f64) -> f64 {
    let l = lambda(rain_rate);
    if l.is_infinite() {
        0.0
    } else {
        N0 * (-l * d).exp()
    }
}

/// Drops per m³ with a diameter of at least `d_min` mm.
pub fn drops_per_m3_above(rain_rate: f64, d_min: f64) -> f64 {
    let l = lambda(rain_rate);
    if l.is_infinite() {
        0.0
    } else {
        N0 / l * (-l * d_min).exp()
    }
}

/// Terminal velocity in m/s of a drop of diameter `d` mm, still air at sea
/// level.
pub fn terminal_velocity(d: f64) -> f64 {
    let (d0, v0) = GUNN_KINZER[0];
    if d <= d0 {
        // Stokes: v grows with D², matched to the table's first point
        return v0 * (d.max(0.0) / d0).powi(2);
    }
    for w in GUNN_KINZER.windows(2) {
        let ((da, va), (db, vb)) = (w[0], w[1]);
        if d <= db {
            return va + (vb - va) * (d - da) / (db - da);
        }
    }
    GUNN_KINZER[GUNN_KINZER.len() - 1].1
}

/// Terminal velocity with Beard's density correction for air of density
/// `rho` relative to sea level (`rho_ratio` = ρ / ρ0, e.g. 0.82 at 2 km).
pub fn terminal_velocity_at(d: f64, rho_ratio: f64) -> f64 {
    terminal_velocity(d) * (1.0 / rho_ratio.max(1e-3)).powf(0.375 + 0.025 * d)
}

/// The Atlas, Srivastava & Sekhon (1973) fit, for comparison:
/// v = 9.65 - 10.3 exp(-0.6 D), clamped at 0.
pub fn atlas_velocity(d: f64) -> f64 {
    (9.65 - 10.3 * (-0.6 * d).exp()).max(0.0)
}

/// Simpson's rule over [a, b] with `n` (even) intervals.
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        let x = a + h * i as f64;
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    s * h / 3.0
}

/// Drops hitting a horizontal m² per second with diameter ≥ `d_min` mm.
pub fn drop_flux_above(rain_rate: f64, d_min: f64) -> f64 {
    drop_flux_between(rain_rate, d_min, D_MAX)
}

/// The rain rate (mm/h) carried by the distribution's drop flux.
pub fn flux_rain_rate(rain_rate: f64) -> f64 {
    if rain_rate <= 0.0 {
        return 0.0;
    }
    // N [m⁻³ mm⁻¹] v [m/s] D³ [mm³] dD [mm] -> mm³ m⁻² s⁻¹ = 1e-6 mm/s
    let per_s = integrate(
        |d| {
            drop_density(rain_rate, d) * terminal_velocity(d) * std::f64::consts::PI / 6.0
                * d.powi(3)
        },
        0.0,
        D_MAX,
        800,
    );
    per_s * 1e-6 * 3600.0
}

/// Liquid water content, g/m³.
pub fn liquid_water_content(rain_rate: f64) -> f64 {
    let l = lambda(rain_rate);
    if l.is_infinite() {
        0.0
    } else {
        RHO_WATER_G_PER_MM3 * std::f64::consts::PI * N0 / l.powi(4)
    }
}

/// Extinction coefficient of the rain, m⁻¹.
pub fn extinction(rain_rate: f64) -> f64 {
    let l = lambda(rain_rate);
    // mm² m⁻³ -> 1e-6 m⁻¹
    if l.is_infinite() {
        0.0
    } else {
        std::f64::consts::PI * N0 / l.powi(3) * 1e-6
    }
}

/// Water film depth on the pavement in mm, Gallaway et al. (1979), from the
/// imperial form d = 0.00338 T^0.11 L^0.43 I^0.59 S^-0.42 - T (inches, feet,
/// in/h). `texture_mm`: mean texture depth; `drainage_m`: drainage path
/// length; `cross_slope`: m/m. Zero while the water stays inside the texture.
pub fn water_film_depth(rain_rate: f64, texture_mm: f64, drainage_m: f64, cross_slope: f64) -> f64 {
    if rain_rate <= 0.0 {
        return 0.0;
    }
    let t = texture_mm / 25.4;
    let l = drainage_m / 0.3048;
    let i = rain_rate / 25.4;
    let d =
        0.00338 * t.powf(0.11) * l.powf(0.43) * i.powf(0.59) * cross_slope.max(1e-4).powf(-0.42)
            - t;
    (d * 25.4).max(0.0)
}

/// Drops per m³ with diameters in [lo, hi] mm (0 when dry).
pub fn drops_between(rain_rate: f64, lo: f64, hi: f64) -> f64 {
    if hi <= lo {
        return 0.0;
    }
    drops_per_m3_above(rain_rate, lo) - drops_per_m3_above(rain_rate, hi)
}

/// Drops through a horizontal m² per second with diameters in [lo, hi] mm.
pub fn drop_flux_between(rain_rate: f64, lo: f64, hi: f64) -> f64 {
    if rain_rate <= 0.0 || hi <= lo {
        return 0.0;
    }
    integrate(
        |d| drop_density(rain_rate, d) * terminal_velocity(d),
        lo,
        hi,
        800,
    )
}

/// Thesis Table 4.4's splash probabilities: (rain rate mm/h, fraction of the
/// drops landing that splash) for light, moderate and heavy rain.
pub const SPLASH: [(f64, f64); 3] = [(2.0, 0.5), (5.0, 0.33), (10.0, 0.25)];

/// Fraction of the drops landing that splash: [`SPLASH`]'s light value at
/// its rate and below, its heavy value at its rate and above, interpolated
/// in log R between; 0 without rain.
pub fn splash_fraction(rain_rate: f64) -> f64 {
    if rain_rate <= 0.0 {
        return 0.0;
    }
    let (first, last) = (SPLASH[0], SPLASH[SPLASH.len() - 1]);
    if rain_rate <= first.0 {
        return first.1;
    }
    for w in SPLASH.windows(2) {
        let ((ra, fa), (rb, fb)) = (w[0], w[1]);
        if rain_rate <= rb {
            return fa + (fb - fa) * (rain_rate / ra).ln() / (rb / ra).ln();
        }
    }
    last.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gunn_kinzer_points_of_the_reference() {
        for (d, v) in [
            (0.5, 2.06),
            (1.0, 4.03),
            (2.0, 6.49),
            (3.0, 8.06),
            (4.0, 8.83),
            (5.0, 9.09),
            (5.8, 9.17),
        ] {
            assert!((terminal_velocity(d) - v).abs() < 1e-9, "{d}");
        }
        assert!(terminal_velocity(0.05) < terminal_velocity(0.1));
        assert_eq!(terminal_velocity(0.0), 0.0);
        assert_eq!(terminal_velocity(7.0), 9.17);
    }
}
