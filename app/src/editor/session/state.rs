//! The session's state that its commands keep: where a function being
//! edited is used, a preset's state but its graph, and a step of the one
//! undo history. Below the session and its commands (documents, edits).

use rainforge_graph::{Graph, Value};
use rainforge_presets::Preset;
use std::collections::BTreeMap;

/// Where a function being edited is used: the graph the editor entered it
/// from (with its functions), and the path of calls down to this one.
#[derive(Debug, Clone)]
pub struct FunctionContext {
    pub root: Graph,
    pub chain: Vec<String>,
}

impl FunctionContext {
    /// The root graph with the function at the end of the chain replaced by
    /// `function`.
    pub fn with(&self, function: &Graph) -> Graph {
        let mut root = self.root.clone();
        let mut at = &mut root;
        for key in &self.chain {
            match at.functions.get_mut(key) {
                Some(f) => at = f,
                None => return root,
            }
        }
        *at = function.clone();
        root
    }
}

/// Everything of a preset but its graph: what the weather, traffic, water
/// and texture controls edit, and what one of their undo steps restores.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub weather: rainforge_presets::weather::Weather,
    pub seed: u64,
    pub textures: BTreeMap<String, String>,
    pub traffic: rainforge_presets::preset::Traffic,
    pub effects: Vec<rainforge_presets::effects::EffectRef>,
    pub fields: Vec<rainforge_presets::fields::FieldRef>,
    pub water: rainforge_presets::water::WaterSim,
    pub parameters: BTreeMap<String, Value>,
}

impl Scene {
    pub fn of(p: &Preset) -> Scene {
        Scene {
            weather: p.weather.clone(),
            seed: p.seed,
            textures: p.textures.clone(),
            traffic: p.traffic,
            effects: p.effects.clone(),
            fields: p.fields.clone(),
            water: p.water,
            parameters: p.parameters.clone(),
        }
    }

    pub(super) fn put(self, p: &mut Preset) {
        p.weather = self.weather;
        p.seed = self.seed;
        p.textures = self.textures;
        p.traffic = self.traffic;
        p.effects = self.effects;
        p.fields = self.fields;
        p.water = self.water;
        p.parameters = self.parameters;
    }
}

/// One step of the session's history: a step of the graph's own history,
/// or the preset-level state before (for undo) or after (for redo) an edit.
pub(super) enum Step {
    Graph,
    Scene(Box<Scene>),
    /// A step of the graph's history and the preset-level state from
    /// before it, undone together: the file's version taken from disk.
    Reload(Box<Scene>),
}
