//! Values that must hold before the code runs: the WGSL specification's
//! rules on constant arguments, a spawn's rates, and the values of
//! settings.

use super::pass::*;
use crate::document::{Node, Setting, is_identifier};
use crate::library::{ConstRule, PortType, SettingKind};
use crate::types::Value;

/// A spawn context's literal rates are not negative, and it runs for an
/// emitter or on events, not both.
pub(super) fn spawn(cx: &mut Pass, n: &Node, def: &NodeDef) {
    if def.kind == "effect.spawn" {
        for (port, what) in [
            ("rate", "a spawn rate"),
            ("per_event", "births per event"),
            ("burst", "a burst"),
        ] {
            if let Some(v) = n.inputs.get(port)
                && v.components().iter().any(|r| *r < 0.0)
            {
                cx.errors.push(GraphError::ConstantArgument {
                    node: n.id,
                    port: port.into(),
                    message: format!("{what} must not be negative"),
                });
            }
        }
        let setting = |name: &str| match n.settings.get(name) {
            Some(crate::document::Setting::Text(t)) => t.clone(),
            _ => String::new(),
        };
        let emitter = setting("emitter");
        if !setting("events_of").is_empty() && !emitter.is_empty() && emitter != "none" {
            cx.errors.push(GraphError::ConstantArgument {
                node: n.id,
                port: "emitter".into(),
                message: format!(
                    "spawn runs for the {emitter} and on events of {:?}: an effect takes one of the two",
                    setting("events_of")
                ),
            });
        }
    }
}

/// The rules of the WGSL specification on constant arguments: the node's
/// [`ConstRule`]s on its literal inputs, and a finite value for a node whose
/// code is a constant expression because every input is a literal.
pub(super) fn check(
    node: &crate::document::Node,
    def: &NodeDef,
    generic: ValueType,
    inc: Option<&BTreeMap<&str, &PortRef>>,
    errors: &mut Vec<GraphError>,
) {
    let literal = |name: &str| -> Option<Value> {
        if inc.is_some_and(|m| m.contains_key(name)) {
            return None;
        }
        let input = def.input(name)?;
        let to = match input.ty {
            PortType::Fixed(t) => t,
            PortType::Generic => generic,
        };
        node.inputs.get(name).unwrap_or(&input.default).convert(to)
    };
    let mut refuse = |port: &str, message: String| {
        errors.push(GraphError::ConstantArgument {
            node: node.id,
            port: port.to_string(),
            message,
        })
    };
    for rule in &def.rules {
        match *rule {
            ConstRule::NotAbove { lo, hi } | ConstRule::Below { lo, hi } => {
                let (Some(l), Some(h)) = (literal(lo), literal(hi)) else {
                    continue;
                };
                let strict = matches!(rule, ConstRule::Below { .. });
                let bad = l
                    .components()
                    .iter()
                    .zip(h.components())
                    .any(|(l, h)| if strict { l >= h } else { l > h });
                if bad {
                    let (op, what) = if strict {
                        ("below", "the two edges must differ and be in order")
                    } else {
                        ("at most", "swap them or link one")
                    };
                    refuse(
                        hi,
                        format!(
                            "{lo} ({l}) must be {op} {hi} ({h}) when both are literals; WGSL refuses the shader otherwise ({what})"
                        ),
                    );
                }
            }
            ConstRule::FiniteProduct { a: x, b: y } => {
                let (Some(p), Some(q)) = (literal(x), literal(y)) else {
                    continue;
                };
                let s = q.components()[0];
                if p.components().iter().any(|c| !(c * s).is_finite()) {
                    refuse(
                        y,
                        format!(
                            "{x} ({p}) times {y} ({s}) is beyond the f32 range; WGSL refuses such a constant"
                        ),
                    );
                }
            }
        }
    }
    if def.const_expr
        && !def.inputs.is_empty()
        && def.inputs.iter().all(|i| literal(i.name).is_some())
    {
        let inputs: Vec<Value> = def.inputs.iter().filter_map(|i| literal(i.name)).collect();
        let zero: Vec<Value> = inputs.iter().map(|v| Value::splat(v.ty(), 0.0)).collect();
        let args = crate::definition::Args {
            def,
            node,
            t: generic,
            inputs: &inputs,
            ddx: &zero,
            ddy: &zero,
            surface: &crate::definition::Surface::default(),
            parameters: &|_| None,
            textures: &crate::definition::NoTextures,
        };
        if let Some((o, v)) = def
            .outputs
            .iter()
            .zip((def.eval)(&args))
            .find(|(_, v)| !v.is_finite())
        {
            let port = def.inputs.first().map(|i| i.name).unwrap_or("");
            refuse(
                port,
                format!(
                    "every input is a literal, and output {:?} evaluates to {v}, which is not a finite number; WGSL refuses such a constant (link an input or change the values)",
                    o.name
                ),
            );
        }
    }
}

pub(super) fn setting(kind: &SettingKind, value: &Setting) -> Option<String> {
    match (kind, value) {
        (SettingKind::Int { min, max }, Setting::Int(i)) => {
            (i < min || i > max).then(|| format!("{i} is outside {min}..={max}"))
        }
        (SettingKind::ParameterName | SettingKind::TextureName, Setting::Text(s)) => {
            (!is_identifier(s)).then(|| {
                format!(
                    "{s:?} is not an identifier (letters, digits, _; not starting with a digit)"
                )
            })
        }
        (SettingKind::EffectName, Setting::Text(s)) => (s.chars().count() > 64
            || s.chars().any(char::is_control))
        .then(|| {
            format!("{s:?} is not an effect name (at most 64 characters, no control characters)")
        }),
        (SettingKind::OutputName, Setting::Text(s)) => (s.is_empty()
            || s.len() > 64
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        .then(|| format!("{s:?} is not an output name (1 to 64 letters, digits, _ and -)")),
        (SettingKind::Identifier, Setting::Text(s)) => (!is_identifier(s)).then(|| {
            format!("{s:?} is not an identifier (letters, digits, _; not starting with a digit)")
        }),
        (SettingKind::FunctionPath, Setting::Text(s)) => (!s.ends_with(".ron")
            || s.chars().any(char::is_control))
        .then(|| format!("{s:?} is not the path of a function graph file (.ron)")),
        (SettingKind::ImagePath, Setting::Text(s)) => {
            let lower = s.to_ascii_lowercase();
            (!(lower.ends_with(".png") || lower.ends_with(".exr"))
                || s.chars().any(char::is_control))
            .then(|| format!("{s:?} is not the path of an image file (.png or .exr)"))
        }
        (SettingKind::Choice(options), Setting::Text(s)) => (!options.contains(&s.as_str()))
            .then(|| format!("{s:?} is not one of {}", options.join(", "))),
        (SettingKind::Int { .. }, _) => Some("expects an integer, e.g. Int(3)".into()),
        _ => Some("expects text, e.g. Text(\"name\")".into()),
    }
}
