//! The rain physics of the weather model: [`rainforge_physics`], and the
//! figures of the thesis built on it (the drop-size histogram of Table 4.2,
//! the rain container of Table 4.4).

pub use rainforge_physics::*;
use serde::Serialize;

/// One bin of a drop-size histogram.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SizeBin {
    /// Bin centre, mm.
    pub diameter_mm: f64,
    /// N(D) at the centre, drops per m³ per mm (the values of thesis Table 4.2).
    pub density_per_m3_mm: f64,
    /// Drops per m³ inside the bin (N integrated over its width).
    pub drops_per_m3: f64,
    /// Terminal velocity at the centre, m/s.
    pub velocity_m_s: f64,
}

/// Drop-size histogram: bins centred at 0.5, 1.0, ... 3.0 mm (thesis Table
/// 4.2), each 0.5 mm wide.
pub fn size_histogram(rain_rate: f64) -> Vec<SizeBin> {
    (1..=6)
        .map(|i| {
            let d = 0.5 * i as f64;
            let (a, b) = (d - 0.25, d + 0.25);
            SizeBin {
                diameter_mm: d,
                density_per_m3_mm: drop_density(rain_rate, d),
                drops_per_m3: drops_per_m3_above(rain_rate, a) - drops_per_m3_above(rain_rate, b),
                velocity_m_s: terminal_velocity(d),
            }
        })
        .collect()
}

/// The thesis's rain-container figures (Table 4.4, for a 40 x 15 x 80 box)
/// at rates light 2, moderate 5, heavy 10 mm/h, interpolated in log R and
/// held outside: (raindrop count, spawn rate per s, splash probability,
/// which is [`splash_fraction`]).
pub fn container_figures(rain_rate: f64) -> (f64, f64, f64) {
    const TABLE: [(f64, f64, f64, f64); 3] = [
        (2.0, 9.0, 50.0, 0.5),
        (5.0, 43.0, 70.0, 0.33),
        (10.0, 115.0, 90.0, 0.25),
    ];
    if rain_rate <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let splash = splash_fraction(rain_rate);
    if rain_rate <= TABLE[0].0 {
        // fade in linearly from no rain
        let k = rain_rate / TABLE[0].0;
        return (TABLE[0].1 * k, TABLE[0].2 * k, splash);
    }
    let x = rain_rate.ln();
    for w in TABLE.windows(2) {
        let (a, b) = (w[0], w[1]);
        if rain_rate <= b.0 {
            let t = (x - a.0.ln()) / (b.0.ln() - a.0.ln());
            return (a.1 + (b.1 - a.1) * t, a.2 + (b.2 - a.2) * t, splash);
        }
    }
    // above heavy: count grows with the drop density, the rest holds
    let last = TABLE[2];
    let k = drops_per_m3_above(rain_rate, 0.5) / drops_per_m3_above(last.0, 0.5);
    (last.1 * k, last.2, splash)
}

#[cfg(test)]
mod published {
    use super::*;

    /// Thesis Table 4.2: N(D) in m⁻³ mm⁻¹ for R = 2, 5, 10 mm/h at
    /// D = 0.5 .. 3.0 mm, rounded to whole drops.
    const TABLE_4_2: [(f64, [f64; 6]); 3] = [
        (2.0, [1360.0, 231.0, 40.0, 7.0, 1.0, 0.0]),
        (5.0, [1854.0, 429.0, 99.0, 23.0, 5.0, 1.0]),
        (10.0, [2260.0, 638.0, 180.0, 50.0, 14.0, 4.0]),
    ];

    #[test]
    fn marshall_palmer_reproduces_thesis_table_4_2() {
        for (r, row) in TABLE_4_2 {
            let hist = size_histogram(r);
            for (bin, &published) in hist.iter().zip(&row) {
                let ours = bin.density_per_m3_mm;
                // within 1 %, or within one drop (the table's resolution):
                // the R = 2, D = 1.5 cell reads 40 where eq. 3.1 gives
                // 39.26, a rounding slip in the table
                let ok = (ours - published).abs() <= (0.01 * published).max(1.0);
                assert!(
                    ok,
                    "R={r} D={}: {ours:.2} vs published {published}",
                    bin.diameter_mm
                );
            }
        }
    }

    #[test]
    fn terminal_velocity_within_3_percent_of_gunn_kinzer() {
        // independent check of the table against the Atlas fit where that
        // fit is good (0.5 - 5.8 mm), and against the reference points
        for (d, v) in GUNN_KINZER.iter().filter(|(d, _)| *d >= 0.5) {
            let atlas = atlas_velocity(*d);
            assert!(
                (atlas - v).abs() / v <= 0.03,
                "D={d}: table {v}, Atlas {atlas:.3}"
            );
        }
        // between the table's points the interpolation stays within 3 % of
        // the Atlas fit too
        let mut d = 0.5;
        while d <= 5.8 {
            let (ours, atlas) = (terminal_velocity(d), atlas_velocity(d));
            assert!(
                (ours - atlas).abs() / atlas <= 0.03,
                "D={d:.2}: {ours:.3} vs {atlas:.3}"
            );
            d += 0.05;
        }
        // altitude: thinner air, faster drops
        assert!(terminal_velocity_at(2.0, 0.8) > terminal_velocity(2.0));
        assert!((terminal_velocity_at(2.0, 1.0) - terminal_velocity(2.0)).abs() < 1e-12);
    }

    #[test]
    fn flux_integration_is_exact_where_the_integral_is_known() {
        // With the Atlas fit v = 9.65 - 10.3 exp(-0.6 D) the water flux of a
        // Marshall-Palmer distribution has a closed form:
        // pi/6 N0 (9.65 * 3! / L^4 - 10.3 * 3! / (L + 0.6)^4) mm^3 m^-2 s^-1.
        for r in [1.0, 2.0, 10.0, 25.0, 100.0] {
            let l = lambda(r);
            let exact = std::f64::consts::PI / 6.0
                * N0
                * (9.65 * 6.0 / l.powi(4) - 10.3 * 6.0 / (l + 0.6).powi(4));
            let numeric = integrate(
                |d| {
                    drop_density(r, d) * (9.65 - 10.3 * (-0.6 * d).exp()) * std::f64::consts::PI
                        / 6.0
                        * d.powi(3)
                },
                0.0,
                60.0,
                4000,
            );
            assert!(
                (numeric - exact).abs() / exact < 1e-6,
                "R={r}: {numeric} vs {exact}"
            );
        }
    }

    #[test]
    fn flux_integration_recovers_the_rain_rate() {
        // Marshall-Palmer with Gunn-Kinzer speeds, cut at D_MAX, carries a
        // little more water than R: +18 % at 1 mm/h falling to +5 % at
        // 100 mm/h (the fit was made for moderate rain), always more, and
        // closer to R as the rate grows.
        let mut last = f64::INFINITY;
        for r in [1.0, 2.0, 5.0, 10.0, 25.0, 50.0, 100.0] {
            let ratio = flux_rain_rate(r) / r;
            assert!(
                (1.03..1.2).contains(&ratio),
                "R={r}: the drop flux carries {ratio:.3} R"
            );
            assert!(r < 3.0 || ratio < last, "R={r}: {ratio:.3} after {last:.3}");
            last = ratio;
        }
    }

    #[test]
    fn visibility_falls_monotonically_with_rain_rate() {
        let mut last = f64::INFINITY;
        let mut r = 0.1;
        while r <= 200.0 {
            let v = 3.912 / extinction(r);
            assert!(v < last, "R={r}: visibility {v} not below {last}");
            last = v;
            r *= 1.1;
        }
        // heavy rain: a few km; cloudburst: well under a km
        let v10 = 3.912 / extinction(10.0);
        let v100 = 3.912 / extinction(100.0);
        assert!((1000.0..6000.0).contains(&v10), "{v10}");
        assert!(v100 < 1000.0, "{v100}");
    }

    #[test]
    fn derived_quantities_are_continuous_in_rain_rate() {
        type Named = (&'static str, fn(f64) -> f64);
        let fs: [Named; 6] = [
            ("drops", |r| drops_per_m3_above(r, 0.0)),
            ("lwc", liquid_water_content),
            ("extinction", extinction),
            ("flux", |r| drop_flux_above(r, 0.0)),
            ("film", |r| water_film_depth(r, 1.0, 3.5, 0.02)),
            ("container", |r| container_figures(r).0),
        ];
        for (name, f) in fs {
            // a step discontinuity keeps its jump however small the step;
            // a continuous function's change shrinks with the step
            // (including R^0.21 at R -> 0 and the class boundaries)
            let scale = f(200.0).abs().max(1e-9);
            let mut r: f64 = 0.0;
            while r < 200.0 {
                let jump = |h: f64| (f(r + h) - f(r)).abs() / scale;
                let (coarse, fine) = (jump(1e-3), jump(1e-6));
                assert!(
                    fine <= 1e-9 || fine < 0.5 * coarse,
                    "{name} jumps at R={r}: {coarse} then {fine}"
                );
                r += if r < 1.0 { 0.01 } else { 0.37 };
            }
            for edge in [2.0, 5.0, 10.0] {
                let (a, b) = (f(edge - 1e-7), f(edge + 1e-7));
                assert!((a - b).abs() / scale < 1e-5, "{name} jumps at R={edge}");
            }
        }
    }

    #[test]
    fn liquid_water_content_matches_the_empirical_fit() {
        // W = 0.089 R^0.84 g/m³ (the usual Marshall-Palmer fit), within 15 %
        for r in [1.0, 5.0, 10.0, 50.0] {
            let ours = liquid_water_content(r);
            let fit = 0.089 * r.powf(0.84);
            assert!((ours - fit).abs() / fit < 0.15, "R={r}: {ours} vs {fit}");
        }
    }
}
