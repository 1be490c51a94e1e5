//! The built-in preset library, embedded in the binary. Each preset is a
//! graph from `examples/` under a weather state; the same presets are kept
//! as files in `presets/library/` (a test keeps the two identical).
//!
//! Reading a preset file (`Preset::from_ron`, `from_ron_in`) is here too:
//! an instance takes its graph from its parent, which may be one of the
//! built-ins ([`crate::base`] holds the base graphs).

pub use crate::base::{BASE_GRAPHS, base_graph};
use crate::base::{DRY, PUDDLES, WET};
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

// ---------------------------------------------------------------------------
// Reading presets: an instance takes its graph from its parent, which may be
// a built-in base graph or preset, so reading presets lives beside the
// built-ins.

use crate::preset::{
    Loaded, Peek, PresetError, PresetV1, SCHEMA_VERSION, graph_hash, is_preset_text, syntax,
    upgrade_1_to_2, upgrade_2_to_3, upgrade_3_to_4, upgrade_4_to_5,
};

impl Preset {
    /// Parses a preset of any supported schema version, upgrades it and
    /// checks its values.
    pub fn from_ron(text: &str) -> Result<Loaded, PresetError> {
        Preset::from_ron_in(text, None)
    }

    /// Like [`Preset::from_ron`], for a preset read from a file in `dir`:
    /// a parent named by path is read from there.
    pub fn from_ron_in(text: &str, dir: Option<&std::path::Path>) -> Result<Loaded, PresetError> {
        Preset::from_ron_within(text, dir, &mut Vec::new())
    }

    fn from_ron_within(
        text: &str,
        dir: Option<&std::path::Path>,
        parents: &mut Vec<String>,
    ) -> Result<Loaded, PresetError> {
        let peek: Peek = ron::from_str(text).map_err(syntax)?;
        let mut migrations = Vec::new();
        let upgrade = |p: Preset, from: u32, migrations: &mut Vec<String>| {
            let mut p = p;
            if from <= 2 {
                let (q, note) = upgrade_2_to_3(p);
                migrations.push(note);
                p = q;
            }
            if from <= 3 {
                let (q, note) = upgrade_3_to_4(p);
                migrations.push(note);
                p = q;
            }
            if from <= 4 {
                let (q, note) = upgrade_4_to_5(p);
                migrations.push(note);
                p = q;
            }
            p
        };
        let mut preset = match peek.schema_version {
            1 => {
                let v1: PresetV1 = ron::from_str(text).map_err(syntax)?;
                let (p, note) = upgrade_1_to_2(v1)?;
                migrations.push(note);
                upgrade(p, 2, &mut migrations)
            }
            2 => upgrade(ron::from_str(text).map_err(syntax)?, 2, &mut migrations),
            3 => upgrade(ron::from_str(text).map_err(syntax)?, 3, &mut migrations),
            4 => upgrade(ron::from_str(text).map_err(syntax)?, 4, &mut migrations),
            SCHEMA_VERSION => ron::from_str(text).map_err(syntax)?,
            found => return Err(PresetError::UnsupportedVersion { found }),
        };
        // schema 4 named parents first; an upgrade to 4 makes one of a
        // built-in base graph, whose graph it already holds
        if preset.parent.is_some() && peek.schema_version >= 4 {
            preset.graph = preset.parent_graph(dir, parents)?;
        }
        let problems = preset.check();
        if !problems.is_empty() {
            return Err(PresetError::Invalid(problems));
        }
        let mut notes = Vec::new();
        let hash = graph_hash(&preset.graph);
        if preset.metadata.graph_hash != hash {
            notes.push("the graph changed since the preset was saved (its content hash differs); saving updates it".into());
        }
        Ok(Loaded {
            preset,
            migrations,
            notes,
        })
    }

    /// The graph an instance takes from its parent: the parent's own (a
    /// preset parent's with its values as defaults).
    fn parent_graph(
        &self,
        dir: Option<&std::path::Path>,
        parents: &mut Vec<String>,
    ) -> Result<Graph, PresetError> {
        let name = self.parent.clone().unwrap_or_default();
        let bad = |m: String| PresetError::Invalid(vec![format!("parent: {m}")]);
        if parents.contains(&name) || parents.len() > 16 {
            let mut chain = parents.clone();
            chain.push(name.clone());
            return Err(bad(format!(
                "instances name each other in a loop: {}",
                chain.join(" -> ")
            )));
        }
        if let Some(g) = base_graph(&name) {
            return Ok(g);
        }
        if let Some(p) = get(&name) {
            return Ok(p.graph_with_values());
        }
        if !name.ends_with(".ron") {
            return Err(bad(format!(
                "{name:?} is no built-in base graph ({}), built-in preset or .ron file",
                BASE_GRAPHS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let Some(dir) = dir else {
            return Err(bad(format!(
                "{name:?} is a file: read the preset from its own file"
            )));
        };
        let path = dir.join(&name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?;
        if is_preset_text(&text) {
            parents.push(name.clone());
            let pdir = path.parent().map(std::path::Path::to_path_buf);
            let loaded = Preset::from_ron_within(&text, pdir.as_deref(), parents)
                .map_err(|e| bad(format!("{}: {e}", path.display())))?;
            parents.pop();
            Ok(loaded.preset.graph_with_values())
        } else {
            Graph::from_ron(&text).map_err(|e| bad(format!("{}:{e}", path.display())))
        }
    }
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
