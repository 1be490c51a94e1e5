//! The built-in preset library, embedded in the binary. Each preset is a
//! graph from `examples/` under a weather state; the same presets are kept
//! as files in `presets/library/` (a test keeps the two identical).

use crate::effects::EffectRef;
use crate::preset::Preset;
use crate::weather::{Sky, Sun, Weather};
use rainforge_graph::Graph;

struct Spec {
    name: &'static str,
    description: &'static str,
    graph: &'static str,
    weather: fn() -> Weather,
}

const DRY: &str = include_str!("../../examples/dry_asphalt.ron");
const WET: &str = include_str!("../../examples/wet_asphalt.ron");
const PUDDLES: &str = include_str!("../../examples/puddles.ron");

/// The base graphs the built-in presets are instances of, by the name a
/// preset's `parent` gives.
pub const BASE_GRAPHS: &[(&str, &str)] = &[
    ("dry_asphalt", DRY),
    ("wet_asphalt", WET),
    ("puddles", PUDDLES),
];

/// A built-in base graph by name.
pub fn base_graph(name: &str) -> Option<Graph> {
    BASE_GRAPHS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| Graph::from_ron(text).expect("built-in graphs parse"))
}

fn rain(rate: f32, time: f32) -> Weather {
    Weather::raining(rate, time)
}

const SPECS: &[Spec] = &[
    Spec {
        name: "dry-asphalt",
        description: "Dry two-lane asphalt on a clear day.",
        graph: DRY,
        weather: || rain(0.0, 0.0),
    },
    Spec {
        name: "damp-asphalt",
        description: "Ten minutes of drizzle (0.5 mm/h): the road darkens in patches, no standing water.",
        graph: WET,
        weather: || rain(0.5, 600.0),
    },
    Spec {
        name: "wet-asphalt",
        description: "Half an hour of moderate rain (5 mm/h) that stopped five minutes ago: a wet, glossy road, no rain in the air.",
        graph: WET,
        weather: || Weather {
            stopped_after: Some(1800.0),
            ..rain(5.0, 2100.0)
        },
    },
    Spec {
        name: "shallow-puddles",
        description: "Moderate rain (5 mm/h) for 30 minutes: the wheel ruts hold shallow water.",
        graph: PUDDLES,
        weather: || rain(5.0, 1800.0),
    },
    Spec {
        name: "deep-puddles",
        description: "An hour of very heavy rain (25 mm/h): ruts and low spots full of water.",
        graph: PUDDLES,
        weather: || rain(25.0, 3600.0),
    },
    Spec {
        name: "light-rain",
        description: "Light rain (2 mm/h) for 20 minutes: drops easily seen, the road wetting, puddles forming slowly.",
        graph: PUDDLES,
        weather: || rain(2.0, 1200.0),
    },
    Spec {
        name: "moderate-rain",
        description: "Moderate rain (5 mm/h) for 20 minutes: splashes noticeable, puddles forming fast.",
        graph: PUDDLES,
        weather: || rain(5.0, 1200.0),
    },
    Spec {
        name: "heavy-rain",
        description: "Heavy rain (10 mm/h) for 20 minutes: rain sheets, a drenched road, filling puddles.",
        graph: PUDDLES,
        weather: || Weather {
            sky: Sky::Overcast,
            ..rain(10.0, 1200.0)
        },
    },
    Spec {
        name: "cloudburst",
        description: "A cloudburst (100 mm/h) for 15 minutes under an overcast sky: visibility down to a few hundred metres.",
        graph: PUDDLES,
        weather: || Weather {
            sky: Sky::Overcast,
            cloudiness: 1.0,
            ..rain(100.0, 900.0)
        },
    },
    Spec {
        name: "wet-night-road",
        description: "Night, an hour into moderate rain (5 mm/h): a drenched road with puddles mirroring lamps and headlights, glows around them, splashes on the road and spray behind the cars.",
        graph: PUDDLES,
        weather: || Weather {
            sky: Sky::Night,
            sun: Sun {
                azimuth_deg: 0.0,
                altitude_deg: -20.0,
            },
            ..rain(5.0, 3600.0)
        },
    },
];

/// The rain's other effects, for the presets of heavy rain and of the wet
/// night: splashes, tyre spray and mist, glows around the lights.
const RAIN_EFFECTS: &[&str] = &["rain", "splash", "spray", "spray_mist", "glow"];

fn build(spec: &Spec) -> Preset {
    let graph = Graph::from_ron(spec.graph).expect("built-in graphs parse");
    let mut p = Preset::new(spec.name, graph, (spec.weather)());
    // an instance of its base graph: no copy of the graph in the file
    p.parent = BASE_GRAPHS
        .iter()
        .find(|(_, text)| *text == spec.graph)
        .map(|(name, _)| name.to_string());
    // the road graphs sample the built-in asphalt field
    p.fields = crate::fields::defaults_for(&p.graph);
    p.description = spec.description.into();
    p.seed = 1;
    match spec.name {
        "heavy-rain" | "wet-night-road" => {
            p.effects = RAIN_EFFECTS.iter().map(|e| EffectRef::builtin(e)).collect();
        }
        "cloudburst" => {
            p.effects = RAIN_EFFECTS.iter().map(|e| EffectRef::builtin(e)).collect();
            // a cloudburst's splashes are larger and its spray denser
            let set = |p: &mut Preset, effect: &str, name: &str, v: f32| {
                if let Some(e) = p.effects.iter_mut().find(|e| e.effect == effect) {
                    e.parameters
                        .insert(name.into(), rainforge_graph::Value::F32(v));
                }
            };
            set(&mut p, "splash", "droplets", 6.0);
            set(&mut p, "splash", "rise", 1.4);
            set(&mut p, "spray_mist", "density", 0.2);
        }
        _ => {}
    }
    if matches!(spec.name, "heavy-rain" | "cloudburst") {
        // traffic at motorway speed: tyres throw spray above about 48 km/h
        p.traffic.speed_kmh = 90.0;
    }
    p
}

/// Names of the built-in presets, in library order.
pub fn names() -> Vec<&'static str> {
    SPECS.iter().map(|s| s.name).collect()
}

/// A built-in preset by name.
pub fn get(name: &str) -> Option<Preset> {
    SPECS.iter().find(|s| s.name == name).map(build)
}

/// All built-in presets.
pub fn all() -> Vec<Preset> {
    SPECS.iter().map(build).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn file(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("library")
            .join(format!("{name}.ron"))
    }

    /// The files in `presets/library/` are the built-in presets, exactly.
    /// `RAINFORGE_BLESS=1` rewrites them (review the diff).
    #[test]
    fn library_files_match_the_embedded_presets() {
        assert_eq!(names().len(), 10);
        for p in all() {
            let text = p.to_ron();
            let path = file(&p.name);
            if std::env::var("RAINFORGE_BLESS").is_ok_and(|v| v == "1") {
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(&path, &text).unwrap();
            }
            let on_disk = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                on_disk,
                text,
                "{} differs from the embedded preset",
                path.display()
            );
            let loaded = Preset::from_ron(&on_disk).unwrap();
            assert!(
                loaded.migrations.is_empty() && loaded.notes.is_empty(),
                "{:?}",
                loaded.notes
            );
            assert_eq!(
                loaded.preset.to_ron(),
                text,
                "{}: save -> load -> save changes it",
                p.name
            );
        }
    }

    #[test]
    fn every_builtin_preset_compiles_and_has_a_description() {
        for p in all() {
            assert!(!p.description.is_empty(), "{}", p.name);
            assert!(p.check().is_empty(), "{}: {:?}", p.name, p.check());
            rainforge_codegen::compile(&p.graph_with_values())
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }

    #[test]
    fn the_library_spans_the_rain_states() {
        let d = |n: &str| get(n).unwrap().weather.derive();
        assert_eq!(d("dry-asphalt").wetness.value, 0.0);
        assert!(
            d("damp-asphalt").wetness.value > 0.05 && d("damp-asphalt").water_level.value == 0.0
        );
        assert!(d("wet-asphalt").wetness.value > 0.9 && !d("wet-asphalt").raining);
        assert!(d("shallow-puddles").water_level.value > 0.1);
        assert!(d("deep-puddles").water_level.value > d("shallow-puddles").water_level.value);
        let v = |n: &str| d(n).visibility_m.value;
        assert!(
            v("light-rain") > v("moderate-rain")
                && v("moderate-rain") > v("heavy-rain")
                && v("heavy-rain") > v("cloudburst")
        );
        assert_eq!(get("wet-night-road").unwrap().weather.sky, Sky::Night);
    }
}
