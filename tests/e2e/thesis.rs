//! The thesis's numbers are the specification: pinned here as numbers with
//! their source, at the ends of each table and between its rows, against
//! every copy of the code that uses them (the f64 physics, the node
//! library's f32 evaluation, the effects' graphs). A changed constant of
//! the code fails here whatever its own defaults say.

use rainforge_graph::rain;
use rainforge_presets::{physics, weather};

/// Thesis Table 4.1 (after Barani Technologies and Kelkar): light rain up
/// to 2.5 mm/h, moderate 2.6-7.5, heavy from 7.6.
#[test]
fn table_4_1_rain_intensity_classes() {
    for (rate, class) in [
        (0.9, "drizzle"),
        (1.0, "light"),
        (2.0, "light"),
        (2.5, "light"),
        (2.6, "moderate"),
        (5.0, "moderate"),
        (7.5, "moderate"),
        (7.6, "heavy"),
        (10.0, "heavy"),
    ] {
        assert_eq!(weather::intensity_class(rate), class, "{rate} mm/h");
    }
    // the named intensities sit in their classes
    for (name, class) in [
        ("light", "light"),
        ("moderate", "moderate"),
        ("heavy", "heavy"),
    ] {
        let r = weather::intensity_rate(name).unwrap();
        assert_eq!(weather::intensity_class(r), class, "{name}: {r} mm/h");
    }
}

/// Thesis Table 4.4: the rain container (40 x 15 x 80 units): raindrop
/// count, raindrop rate (1/s) and splash probability for light (2 mm/h),
/// moderate (5) and heavy (10) rain; between rows interpolated in log R, so
/// at the geometric means the values are the rows' means.
#[test]
fn table_4_4_rain_container_and_splash_probability() {
    let rows = [
        (2.0, 9.0, 50.0, 0.5),
        (5.0, 43.0, 70.0, 0.33),
        (10.0, 115.0, 90.0, 0.25),
    ];
    let between = [
        ((2.0f64 * 5.0).sqrt(), 26.0, 60.0, 0.415),
        ((5.0f64 * 10.0).sqrt(), 79.0, 80.0, 0.29),
    ];
    for (r, count, rate, splash) in rows.into_iter().chain(between) {
        let (c, s, p) = physics::container_figures(r);
        assert!(
            (c - count).abs() < 1e-9 && (s - rate).abs() < 1e-9,
            "R={r}: ({c}, {s}) for ({count}, {rate})"
        );
        assert!((p - splash).abs() < 1e-9, "R={r}: splash {p} for {splash}");
        assert!((physics::splash_fraction(r) - splash).abs() < 1e-9, "R={r}");
        assert!(
            (rain::splash_fraction(r as f32) as f64 - splash).abs() < 1e-6,
            "f32 R={r}"
        );
    }
    // outside the table the ends hold; without rain nothing splashes
    for (r, splash) in [(0.5, 0.5), (50.0, 0.25), (200.0, 0.25), (0.0, 0.0)] {
        assert_eq!(physics::splash_fraction(r), splash, "R={r}");
        assert_eq!(rain::splash_fraction(r as f32) as f64, splash, "f32 R={r}");
    }
}

/// Flintsch et al. (eq. 4.11): the water a tyre can throw is
/// M_w = v b WFD rho_w, and no measurable spray forms below 48 km/h
/// (Flintsch et al., Pilkington: 48 to 64 km/h).
#[test]
fn flintsch_water_available_and_the_spray_onset() {
    let def = rainforge_graph::library().get("spray.water").unwrap();
    let default = |name: &str| def.input(name).unwrap().default.components()[0];
    assert_eq!((default("onset_kmh"), default("full_kmh")), (48.0, 64.0));
    // the built-in spray and mist take the node's onset as it is
    for effect in ["spray", "spray_mist"] {
        let g = rainforge_presets::effects::builtin(effect).unwrap();
        for n in g.nodes.iter().filter(|n| n.kind == "spray.water") {
            for port in ["onset_kmh", "full_kmh"] {
                if let Some(v) = n.inputs.get(port) {
                    assert_eq!(v.components()[0], default(port), "{effect}: {port}");
                }
            }
        }
    }
    let throw =
        |kmh: f32, depth_mm: f32| rain::spray_water(kmh / 3.6, 0.2, depth_mm, 0.3, 1.0, 48.0, 64.0);
    // M_w: 20 m/s x 0.2 m x 1 mm of water x 1000 kg/m3 = 4 kg/s
    let at_72 = throw(72.0, 1.0);
    assert!((at_72[0] - 4.0).abs() < 1e-5, "{at_72:?}");
    // capillary adhesion first (0.3 mm), tread pickup up to 1 mm, then waves
    assert!(
        (at_72[1] - 1.2).abs() < 1e-5 && (at_72[2] - 2.8).abs() < 1e-5 && at_72[3].abs() < 1e-6,
        "{at_72:?}"
    );
    let deep = throw(72.0, 3.0);
    assert!(
        (deep[3] - 8.0).abs() < 1e-4,
        "waves take what is left: {deep:?}"
    );
    // nothing thrown below the onset, some between, all from 64 km/h
    assert_eq!(throw(47.9, 1.0)[1..], [0.0, 0.0, 0.0]);
    let mid = throw(56.0, 1.0);
    let full = throw(64.0, 1.0);
    assert!(
        mid[2] > 0.0 && mid[2] < full[2] * (56.0 / 64.0),
        "{mid:?} {full:?}"
    );
    assert!(
        (full[1] + full[2] + full[3] - full[0]).abs() < 1e-5,
        "{full:?}"
    );
}
