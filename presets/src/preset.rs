//! The preset document: a graph, values for its exposed parameters, the
//! weather, a seed, texture references and metadata, saved as RON.
//!
//! # Schema versions
//! - **1**: weather as a named intensity (`intensity: "moderate"`), minutes
//!   since the rain began (`minutes_since_start`) and a bare `wind_speed`; no
//!   metadata.
//! - **2**: weather as a rain rate in mm/h, seconds since the start,
//!   when the rain stopped, wind, sun, sky, fog, surface model and overrides;
//!   metadata with the tool version and the graph's content hash.
//! - **3** (current): the effects the preset runs (`effects`, built-in
//!   names or effect graph files, with parameter values). Upgrading from 2
//!   adds the built-in rain, which falls at the weather's rain rate (and not
//!   at all when it is dry).
//!
//! Loading applies the upgrade steps from the file's version to the current
//! one, in order, and reports each step it applied.

pub use crate::common::{TOOL_VERSION, graph_hash, hex, is_safe_relative_path};
pub use crate::effects::EffectRef;
use crate::weather::{self, Weather, Wind};
use rainforge_graph::{Graph, Value};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub const SCHEMA_VERSION: u32 = 5;

/// Whether a RON text is a preset (it has a `schema_version` field) rather
/// than a graph (`format_version`), judged from the text so that a preset
/// with a syntax error still gets the preset's error message.
pub fn is_preset_text(text: &str) -> bool {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .any(|l| {
            l.trim_start()
                .trim_start_matches('(')
                .trim_start()
                .starts_with("schema_version")
        })
}

/// The placeholder an instance writes instead of its parent's graph.
fn is_unsaved_graph(g: &Graph) -> bool {
    g.format_version == 0
}

/// A graph that is not saved (an instance's).
fn unsaved_graph() -> Graph {
    Graph {
        format_version: 0,
        ..Graph::new()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PresetKind {
    /// A surface material (road, pavement).
    Material,
    /// A particle-shading effect (streaks, splashes, spray).
    Effect,
    /// A field baked to textures (asphalt albedo, height, puddle map).
    Field,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metadata {
    pub tool_version: String,
    /// SHA-256 of the graph's semantic content (layout excluded).
    pub graph_hash: String,
}

/// A preset, schema version [`SCHEMA_VERSION`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    pub schema_version: u32,
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub kind: PresetKind,
    /// What the preset is an instance of: a built-in base graph
    /// (`dry_asphalt`, `wet_asphalt`, `puddles`), a built-in preset, or a
    /// preset or graph file (`.ron`, relative to the preset's file). An
    /// instance saves no graph: it takes its parent's, and `parameters`
    /// override the parent's values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// The graph (for an instance, its parent's, read when it is loaded).
    #[serde(default, skip_serializing_if = "is_unsaved_graph")]
    pub graph: Graph,
    /// Values of the graph's exposed parameters; missing ones take the
    /// declared default.
    #[serde(default)]
    pub parameters: BTreeMap<String, Value>,
    pub weather: Weather,
    #[serde(default)]
    pub seed: u64,
    /// Texture binding name -> path relative to the preset file.
    #[serde(default)]
    pub textures: BTreeMap<String, String>,
    /// The cars that drive through the scene (the thesis's five at 45 km/h
    /// unless the preset says otherwise).
    #[serde(default, skip_serializing_if = "Traffic::is_default")]
    pub traffic: Traffic,
    /// The scene the preset is drawn on instead of the built-in street: a
    /// glTF file (`.gltf`, `.glb`) or a scene binding (`.ron`), relative to
    /// the preset's file; `--scene` takes its place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// The camera's keyframes for sequences, as `render --camera-path`
    /// reads them (`"T:X,Y,Z>TX,TY,TZ[,FOV];..."`); `--camera` or
    /// `--camera-path` take their place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_path: Option<String>,
    /// The effects the preset runs, in the order they are drawn.
    #[serde(default)]
    pub effects: Vec<EffectRef>,
    /// Field graphs baked for the material's textures (each binding comes
    /// from a file in `textures` or from a field here, not both).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fields: Vec<crate::fields::FieldRef>,
    /// The water simulations: rain ripples and the waves wheels push
    /// through puddles, which material nodes sample.
    #[serde(default, skip_serializing_if = "crate::water::WaterSim::is_default")]
    pub water: crate::water::WaterSim,
    pub metadata: Metadata,
}

/// How many cars drive and how fast.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traffic {
    #[serde(default = "Traffic::default_cars")]
    pub cars: u32,
    #[serde(default = "Traffic::default_speed")]
    pub speed_kmh: f32,
}

impl Traffic {
    /// Most cars a preset may ask for.
    pub const MAX_CARS: u32 = 64;
    /// Fastest speed a preset may ask for, km/h.
    pub const MAX_SPEED_KMH: f32 = 250.0;
    fn default_cars() -> u32 {
        5
    }
    fn default_speed() -> f32 {
        45.0
    }
    pub fn is_default(&self) -> bool {
        *self == Traffic::default()
    }
    /// Why the values cannot be used, if they cannot.
    pub fn check(&self) -> Option<String> {
        if self.cars > Self::MAX_CARS {
            return Some(format!(
                "traffic.cars {} is above {}",
                self.cars,
                Self::MAX_CARS
            ));
        }
        if !(self.speed_kmh.is_finite() && (0.0..=Self::MAX_SPEED_KMH).contains(&self.speed_kmh)) {
            return Some(format!(
                "traffic.speed_kmh {} is outside 0 to {}",
                self.speed_kmh,
                Self::MAX_SPEED_KMH
            ));
        }
        None
    }
}

impl Default for Traffic {
    fn default() -> Self {
        Traffic {
            cars: Self::default_cars(),
            speed_kmh: Self::default_speed(),
        }
    }
}

/// Schema 1, kept to read old files.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PresetV1 {
    #[allow(dead_code)]
    schema_version: u32,
    name: String,
    #[serde(default)]
    description: String,
    kind: PresetKind,
    graph: Graph,
    #[serde(default)]
    parameters: BTreeMap<String, Value>,
    weather: WeatherV1,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    textures: BTreeMap<String, String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeatherV1 {
    intensity: String,
    #[serde(default)]
    minutes_since_start: f32,
    #[serde(default)]
    wind_speed: f32,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresetError {
    #[error("{line}:{column}: {message}")]
    Syntax {
        line: usize,
        column: usize,
        message: String,
    },
    #[error(
        "schema version {found} is not supported (this rainforge reads versions 1 to {SCHEMA_VERSION})"
    )]
    UnsupportedVersion { found: u32 },
    #[error("upgrading from schema version {from}: {message}")]
    Migration { from: u32, message: String },
    #[error("{}", .0.join("; "))]
    Invalid(Vec<String>),
}

/// A loaded preset and what loading did to it.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub preset: Preset,
    /// The upgrade steps applied, e.g. "schema 1 -> 2: ...".
    pub migrations: Vec<String>,
    /// Things worth telling the user that are not errors.
    pub notes: Vec<String>,
}

pub(crate) fn syntax(e: ron::error::SpannedError) -> PresetError {
    PresetError::Syntax {
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    }
}

#[derive(Deserialize)]
pub(crate) struct Peek {
    pub(crate) schema_version: u32,
}

/// Upgrade step 1 -> 2.
pub(crate) fn upgrade_1_to_2(v1: PresetV1) -> Result<(Preset, String), PresetError> {
    let rate =
        weather::intensity_rate(&v1.weather.intensity).ok_or_else(|| PresetError::Migration {
            from: 1,
            message: format!(
                "unknown intensity {:?} (known: {})",
                v1.weather.intensity,
                weather::INTENSITIES
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
    let mut weather = Weather::raining(rate, v1.weather.minutes_since_start * 60.0);
    weather.wind = Wind {
        speed: v1.weather.wind_speed,
        direction_deg: 0.0,
    };
    let note = format!(
        "schema 1 -> 2: intensity {:?} became rain_rate {rate} mm/h, minutes_since_start {} became time {} s, metadata added",
        v1.weather.intensity, v1.weather.minutes_since_start, weather.time
    );
    let metadata = Metadata {
        tool_version: TOOL_VERSION.into(),
        graph_hash: graph_hash(&v1.graph),
    };
    Ok((
        Preset {
            schema_version: 2,
            name: v1.name,
            description: v1.description,
            kind: v1.kind,
            parent: None,
            graph: v1.graph,
            parameters: v1.parameters,
            weather,
            seed: v1.seed,
            textures: v1.textures,
            traffic: Traffic::default(),
            scene: None,
            camera_path: None,
            effects: Vec::new(),
            fields: Vec::new(),
            water: Default::default(),
            metadata,
        },
        note,
    ))
}

/// Schema 2 had no effects: the rain the weather describes was not drawn.
/// Schema 4 adds instances: a preset whose graph is one of the built-in
/// base graphs becomes an instance of it (its parameter values kept as
/// overrides where they differ).
pub(crate) fn upgrade_3_to_4(mut p: Preset) -> (Preset, String) {
    p.schema_version = 4;
    let hash = graph_hash(&p.graph);
    let base = crate::base::BASE_GRAPHS
        .iter()
        .find(|(name, _)| crate::base::base_graph(name).is_some_and(|g| graph_hash(&g) == hash));
    let former = crate::base::FORMER_BASE_GRAPHS
        .iter()
        .find(|(_, h, _)| *h == hash);
    match (base, former) {
        (Some((name, _)), _) => {
            p.parent = Some(name.to_string());
            (
                p,
                format!(
                    "schema 3 -> 4: the graph is the built-in {name:?}: the preset is an instance of it (parent: {name:?})"
                ),
            )
        }
        (None, Some((name, _, changed))) => {
            p.parent = Some(name.to_string());
            p.graph = crate::base::base_graph(name).expect("a former base is a base");
            p.metadata.graph_hash = graph_hash(&p.graph);
            (
                p,
                format!(
                    "schema 3 -> 4: the graph is the built-in {name:?} as it was: the preset is an instance of it (parent: {name:?}), whose look has changed since: {changed}"
                ),
            )
        }
        (None, None) => (
            p,
            "schema 3 -> 4: no field changed (a preset may now name a parent)".into(),
        ),
    }
}

/// Schema 5 adds storm timelines (`weather.rain_timeline`); a constant
/// rate (`rain_rate`, `stopped_after`) stays as their shorthand.
pub(crate) fn upgrade_4_to_5(mut p: Preset) -> (Preset, String) {
    p.schema_version = 5;
    (
        p,
        "schema 4 -> 5: no field changed (the rain may now be a storm timeline: weather.rain_timeline)".into(),
    )
}

pub(crate) fn upgrade_2_to_3(mut p: Preset) -> (Preset, String) {
    p.schema_version = 3;
    p.effects = vec![EffectRef::builtin(crate::effects::RAIN)];
    (
        p,
        "schema 2 -> 3: the built-in rain effect added (effects: [rain]); it falls at the weather's rain rate".into(),
    )
}

impl Preset {
    /// A new preset of the current schema around a graph.
    pub fn new(name: &str, graph: Graph, weather: Weather) -> Preset {
        let metadata = Metadata {
            tool_version: TOOL_VERSION.into(),
            graph_hash: graph_hash(&graph),
        };
        Preset {
            schema_version: SCHEMA_VERSION,
            name: name.into(),
            description: String::new(),
            kind: PresetKind::Material,
            parent: None,
            graph,
            parameters: BTreeMap::new(),
            weather,
            seed: 0,
            textures: BTreeMap::new(),
            traffic: Traffic::default(),
            scene: None,
            camera_path: None,
            effects: vec![EffectRef::builtin(crate::effects::RAIN)],
            fields: Vec::new(),
            water: Default::default(),
            metadata,
        }
    }

    /// Problems with the values, each naming the field.
    pub fn check(&self) -> Vec<String> {
        let mut bad = self.weather.check();
        bad.extend(self.traffic.check());
        bad.extend(self.water.check());
        if self.name.trim().is_empty() {
            bad.push("name is empty".into());
        }
        if let Some(scene) = &self.scene {
            let ext = std::path::Path::new(scene)
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase());
            if !matches!(ext.as_deref(), Some("gltf" | "glb" | "ron")) {
                bad.push(format!(
                    "scene {scene:?}: a scene is a .gltf, .glb or .ron (scene binding) file"
                ));
            }
        }
        for (name, v) in &self.parameters {
            match self.graph.parameter(name) {
                None => bad.push(format!(
                    "parameters.{name}: the graph declares no such parameter"
                )),
                Some(p) if p.ty != v.ty() => bad.push(format!(
                    "parameters.{name}: a {} but the parameter is a {}",
                    v.ty(),
                    p.ty
                )),
                Some(_) if !v.is_finite() => {
                    bad.push(format!("parameters.{name}: not a finite value"))
                }
                Some(_) => {}
            }
        }
        for (i, e) in self.effects.iter().enumerate() {
            let a_file = is_safe_relative_path(&e.effect) && e.effect.ends_with(".ron");
            if !(e.is_builtin() || a_file) {
                bad.push(format!(
                    "effects[{i}]: {:?} is neither a built-in effect ({}) nor a relative path to an effect graph (.ron) inside the preset's folder",
                    e.effect,
                    crate::effects::BUILTIN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ));
            }
            for (name, v) in &e.parameters {
                if !v.is_finite() {
                    bad.push(format!(
                        "effects[{i}].parameters.{name}: not a finite value"
                    ));
                }
            }
            if e.is_builtin()
                && let Err(m) = crate::effects::resolve(e, std::path::Path::new("."))
            {
                bad.push(format!("effects[{i}]: {m}"));
            }
        }
        for (i, f) in self.fields.iter().enumerate() {
            for (name, v) in &f.parameters {
                if !v.is_finite() {
                    bad.push(format!("fields[{i}].parameters.{name}: not a finite value"));
                }
            }
            for binding in f.textures.keys() {
                if !rainforge_graph::document::is_identifier(binding) {
                    bad.push(format!(
                        "fields[{i}].textures.{binding}: the name is not an identifier"
                    ));
                }
                if self.textures.contains_key(binding) {
                    bad.push(format!(
                        "fields[{i}].textures.{binding}: the binding also has a file in textures; give it one source"
                    ));
                }
                if let Some(j) = self.fields[..i]
                    .iter()
                    .position(|o| o.textures.contains_key(binding))
                {
                    bad.push(format!(
                        "fields[{i}].textures.{binding}: fields[{j}] already feeds the binding"
                    ));
                }
            }
            if crate::fields::builtin(&f.field).is_some()
                && let Err(m) = crate::fields::resolve(f, std::path::Path::new("."))
            {
                bad.push(format!("fields[{i}]: {m}"));
            }
        }
        for (name, path) in &self.textures {
            if !rainforge_graph::document::is_identifier(name) {
                bad.push(format!("textures.{name}: the name is not an identifier"));
            }
            if !is_safe_relative_path(path) {
                bad.push(format!(
                    "textures.{name}: {path:?} must be a relative path inside the preset's folder (no absolute paths, no '..')"
                ));
            }
        }
        bad
    }

    /// Writes the preset as RON (deterministic), refreshing its metadata.
    pub fn to_ron(&self) -> String {
        let mut p = self.clone();
        p.schema_version = SCHEMA_VERSION;
        p.metadata = Metadata {
            tool_version: TOOL_VERSION.into(),
            graph_hash: graph_hash(&p.graph),
        };
        // an instance saves no copy of its parent's graph
        if p.parent.is_some() {
            p.graph = unsaved_graph();
        }
        let config = ron::ser::PrettyConfig::new()
            .depth_limit(3)
            .indentor("    ".to_string())
            .struct_names(false);
        let mut s = ron::ser::to_string_pretty(&p, config).expect("a preset always serialises");
        s.push('\n');
        s
    }

    /// The graph with the preset's parameter values as defaults, which is
    /// what a compiled preset starts with.
    pub fn graph_with_values(&self) -> Graph {
        let mut g = self.graph.clone();
        for p in &mut g.parameters {
            if let Some(v) = self.parameters.get(&p.name) {
                p.default = *v;
            }
        }
        g
    }

    /// The graph with the preset's parameter values and the functions it
    /// calls, read from `base_dir` unless they were read with it.
    pub fn graph_with_functions(
        &self,
        base_dir: &std::path::Path,
    ) -> Result<Graph, rainforge_graph::function::FunctionError> {
        let mut graph = self.graph_with_values();
        if rainforge_graph::function::has_calls(&graph) && graph.functions.is_empty() {
            rainforge_graph::function::load(&mut graph, base_dir, None)?;
        }
        Ok(graph)
    }
}
