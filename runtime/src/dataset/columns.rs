//! A sample's metadata columns of fixed names and types.
//!
//! A dataset's `metadata.jsonl` is read as a table (Hugging Face
//! ImageFolder, pandas, Arrow): every row of every split must have the same
//! columns of the same types, whatever its preset, split or count, or the
//! loader refuses the folder. So the columns here hold no optional value
//! (no `null`, no field that one preset has and another lacks), and the
//! effects are the same set in every row: every effect of every preset the
//! spec names, zero where a sample's preset has none of it.

use crate::passes::effects::EffectStats;
use rainforge_presets::weather::{DERIVED, Derived, Sky, Weather};
use serde_json::{Value, json};

/// The weather of a sample at its time: the state the frame was drawn
/// under, flat, every field present.
pub fn weather_columns(w: &Weather, d: &Derived) -> Value {
    json!({
        "rain_rate_mm_h": d.rain_rate_mm_h,
        "event_rain_rate_mm_h": d.event_rain_rate_mm_h,
        "time_s": d.time_s,
        "raining": d.raining,
        "intensity": d.intensity,
        // the rain stopped (then `stopped_after_s` says when; 0 otherwise)
        "stopped": d.stopped_after_s.is_some(),
        "stopped_after_s": d.stopped_after_s.unwrap_or(0.0),
        // the keys of a storm timeline; 0 for a constant rate
        "timeline_keys": d.timeline_keys.unwrap_or(0) as u64,
        "wind_speed_m_s": w.wind.speed as f64,
        "wind_direction_deg": w.wind.direction_deg as f64,
        "sun_azimuth_deg": w.sun.azimuth_deg as f64,
        "sun_altitude_deg": w.sun.altitude_deg as f64,
        "sky": match w.sky {
            Sky::Day => "day",
            Sky::Overcast => "overcast",
            Sky::Night => "night",
        },
        "cloudiness": w.cloudiness as f64,
        "fog_extinction_per_m": w.fog_extinction as f64,
        "puddle_depth_mm": w.surface.puddle_depth_mm as f64,
    })
}

/// Every derived quantity's value by name (`derived`), and whether an
/// override pinned it (`pinned`): each a map of the same keys in every row.
pub fn derived_columns(d: &Derived) -> (Value, Value) {
    let all = serde_json::to_value(d).unwrap_or_default();
    let mut values = serde_json::Map::new();
    let mut pinned = serde_json::Map::new();
    for f in DERIVED.iter() {
        let q = &all[f.name];
        values.insert(f.name.into(), json!(q["value"].as_f64().unwrap_or(0.0)));
        pinned.insert(
            f.name.into(),
            json!(q["overridden"].as_bool().unwrap_or(false)),
        );
    }
    (Value::Object(values), Value::Object(pinned))
}

/// An effect's counts in a row; `None` (the sample's preset has no such
/// effect) gives the same keys at zero.
pub fn effect_columns(stats: Option<&EffectStats>) -> Value {
    let s = stats.copied().unwrap_or(EffectStats {
        live: 0,
        represented: 0,
        drawn: 0,
        spawned_per_s: 0.0,
        events: 0,
        spawned: 0,
        steps: 0,
        from_events_per_s: 0.0,
        layer_drops: 0.0,
        unseen_drops: 0.0,
        covered_fraction: None,
    });
    json!({
        "present": stats.is_some(),
        "live": s.live as u64,
        "represented": s.represented as u64,
        "drawn": s.drawn as u64,
        "layer_drops": s.layer_drops.round() as f64,
        "unseen_drops": s.unseen_drops.round() as f64,
        "spawned_per_s": s.spawned_per_s as f64,
        "from_events_per_s": s.from_events_per_s as f64,
    })
}

/// The effects of a row: one entry for each of `names` (every effect the
/// dataset's presets have, sorted), from the sample's `stats`.
pub fn effects_columns(names: &[String], stats: &[(String, EffectStats)]) -> Value {
    Value::Object(
        names
            .iter()
            .map(|n| {
                let s = stats.iter().find(|(m, _)| m == n).map(|(_, s)| s);
                (n.clone(), effect_columns(s))
            })
            .collect(),
    )
}

/// The type a table reader gives a JSON value, as Arrow's JSON reader
/// infers it: `null` for a null and for a list with nothing in it, a
/// number `int` or `float` by how it is written, a struct of its fields'.
/// Two rows may share a table where [`unify`] finds a type for both.
pub fn table_type(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(_) => "bool".into(),
        Value::Number(n) if n.is_f64() => "float".into(),
        Value::Number(_) => "int".into(),
        Value::String(_) => "string".into(),
        Value::Array(items) => {
            let t = items
                .iter()
                .map(table_type)
                .try_fold("null".to_string(), |a, b| unify(&a, &b))
                .unwrap_or_else(|| "mixed".into());
            format!("list<{t}>")
        }
        Value::Object(m) => {
            let fields: Vec<String> = m
                .iter()
                .map(|(k, v)| format!("{k}: {}", table_type(v)))
                .collect();
            format!("struct<{}>", fields.join(", "))
        }
    }
}

/// The type of a column holding values of types `a` and `b` (a null goes
/// with anything, an int with a float), or none where they cannot share
/// one. Structs unify only with the same fields, which this compares as
/// text: enough for rows written by one function.
pub fn unify(a: &str, b: &str) -> Option<String> {
    match (a, b) {
        _ if a == b => Some(a.into()),
        ("null", t) | (t, "null") => Some(t.into()),
        ("int", "float") | ("float", "int") => Some("float".into()),
        _ => match (a.strip_prefix("list<"), b.strip_prefix("list<")) {
            (Some(x), Some(y)) => {
                unify(x.strip_suffix('>')?, y.strip_suffix('>')?).map(|t| format!("list<{t}>"))
            }
            _ => None,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_different_weathers_have_the_same_columns() {
        let (a, da) = {
            let w = Weather::raining(25.0, 1800.0);
            let d = w.derive();
            (w, d)
        };
        let (b, db) = {
            let mut w = Weather::raining(0.0, 0.0);
            w.stopped_after = Some(0.0);
            w.overrides.wetness = Some(0.5);
            let d = w.derive();
            (w, d)
        };
        let ty = |w: &Weather, d: &Derived| {
            let (v, p) = derived_columns(d);
            table_type(&json!({"w": weather_columns(w, d), "d": v, "p": p}))
        };
        assert_eq!(ty(&a, &da), ty(&b, &db));
        let (_, pinned) = derived_columns(&db);
        assert_eq!(pinned["wetness"], true);
        assert_eq!(pinned["water_level"], false);
    }

    #[test]
    fn an_absent_effect_has_the_columns_of_a_present_one() {
        let s = EffectStats {
            live: 12,
            represented: 20,
            drawn: 9,
            spawned_per_s: 3.5,
            events: 0,
            spawned: 40,
            steps: 9,
            from_events_per_s: 0.0,
            layer_drops: 7.2,
            unseen_drops: 1.0,
            covered_fraction: None,
        };
        let names = vec!["rain".to_string(), "splash".to_string()];
        let with = effects_columns(&names, &[("rain".into(), s), ("splash".into(), s)]);
        let without = effects_columns(&names, &[("rain".into(), s)]);
        assert_eq!(table_type(&with), table_type(&without));
        assert_eq!(without["splash"]["present"], false);
        assert_eq!(without["splash"]["live"], 0);
        assert_eq!(with["splash"]["live"], 12);
    }

    #[test]
    fn table_types_unify_as_a_reader_does() {
        assert_eq!(table_type(&json!([1, 2.5])), "list<float>");
        assert_eq!(table_type(&json!([])), "list<null>");
        assert_eq!(
            unify("list<null>", "list<int>").as_deref(),
            Some("list<int>")
        );
        assert_eq!(unify("struct<a: int>", "struct<b: int>"), None);
        assert_eq!(unify("string", "float"), None);
    }
}
