//! The weather block: what the rain-control model gives every graph at a
//! point and time (rain rate, wetness, water level, wind, and what the
//! rain's pinned figures ask of it: the drops' scale and the splash
//! probability), declared once.
//!
//! [`FIELDS`] is the declaration: each value's name, type, unit, range and
//! doc. The `input.weather` node's outputs are made from it, the CPU
//! evaluator's surface and the runtime's frame state hold a
//! [`WeatherBlock`], and the runtime's frame uniforms and the editor's
//! previews pack one. The material and effect
//! contracts' WGSL `Weather` structs are checked against it by a test of the
//! code generator, so a copy that drifts fails.

use crate::types::{Value, ValueType};

/// One value of the weather block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    /// Its name in WGSL (`Weather.<name>`) and on the `input.weather` node.
    pub name: &'static str,
    pub ty: ValueType,
    pub unit: &'static str,
    /// The values the rain-control model gives it.
    pub range: (f32, f32),
    pub doc: &'static str,
}

/// The weather block, in the order of the contracts' `Weather` struct.
pub const FIELDS: [Field; 6] = [
    Field {
        name: "rain_rate",
        ty: ValueType::F32,
        unit: "mm/h",
        range: (0.0, 200.0),
        doc: "Rain rate in mm/h.",
    },
    Field {
        name: "wetness",
        ty: ValueType::F32,
        unit: "",
        range: (0.0, 1.0),
        doc: "Surface wetness, 0 dry to 1 drenched.",
    },
    Field {
        name: "water_level",
        ty: ValueType::F32,
        unit: "",
        range: (0.0, 1.0),
        doc: "Standing-water level, 0 none to 1 full puddles.",
    },
    Field {
        name: "wind",
        ty: ValueType::Vec2,
        unit: "m/s",
        range: (-60.0, 60.0),
        doc: "Wind velocity over the ground (x, z), m/s.",
    },
    Field {
        name: "drop_scale",
        ty: ValueType::F32,
        unit: "",
        range: (0.0, 1e6),
        doc: "Drops in the air relative to what the rain rate gives: a pinned streak density over the model's (1 unpinned). Rain effects multiply their spawn rate by it.",
    },
    Field {
        name: "splash_probability",
        ty: ValueType::F32,
        unit: "",
        range: (0.0, 1.0),
        doc: "Share of the drops landing that splash: the weather model's (thesis Table 4.4), or its pin.",
    },
];

/// The weather block's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeatherBlock {
    pub rain_rate: f32,
    pub wetness: f32,
    pub water_level: f32,
    /// Over the ground (x, z).
    pub wind: [f32; 2],
    pub drop_scale: f32,
    pub splash_probability: f32,
}

impl Default for WeatherBlock {
    /// Dry, still air: no rain, and drops at the rate's own density.
    fn default() -> Self {
        WeatherBlock {
            rain_rate: 0.0,
            wetness: 0.0,
            water_level: 0.0,
            wind: [0.0, 0.0],
            drop_scale: 1.0,
            splash_probability: 0.0,
        }
    }
}

impl WeatherBlock {
    /// The values in [`FIELDS`] order.
    pub fn values(&self) -> [Value; 6] {
        [
            Value::F32(self.rain_rate),
            Value::F32(self.wetness),
            Value::F32(self.water_level),
            Value::Vec2(self.wind),
            Value::F32(self.drop_scale),
            Value::F32(self.splash_probability),
        ]
    }

    /// As the contracts' frame uniforms carry it: `weather` (rain rate,
    /// wetness, water level, and `w`, a value of the contract's own),
    /// `wind` (x, z, then `rest`) and `rain` (drop scale, splash
    /// probability, two zeros).
    pub fn packed(&self, w: f32, rest: [f32; 2]) -> ([f32; 4], [f32; 4], [f32; 4]) {
        (
            [self.rain_rate, self.wetness, self.water_level, w],
            [self.wind[0], self.wind[1], rest[0], rest[1]],
            [self.drop_scale, self.splash_probability, 0.0, 0.0],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_values_follow_the_declaration() {
        let b = WeatherBlock {
            rain_rate: 1.0,
            wetness: 2.0,
            water_level: 3.0,
            wind: [4.0, 5.0],
            drop_scale: 6.0,
            splash_probability: 0.5,
        };
        for (f, v) in FIELDS.iter().zip(b.values()) {
            assert_eq!(v.ty(), f.ty, "{}", f.name);
        }
        assert_eq!(
            b.packed(9.0, [7.0, 8.0]),
            (
                [1.0, 2.0, 3.0, 9.0],
                [4.0, 5.0, 7.0, 8.0],
                [6.0, 0.5, 0.0, 0.0]
            )
        );
        // the input.weather node's outputs are the block's
        let def = crate::library().get("input.weather").expect("defined");
        let outs: Vec<_> = def.outputs.iter().map(|o| (o.name, o.doc)).collect();
        let want: Vec<_> = FIELDS.iter().map(|f| (f.name, f.doc)).collect();
        assert_eq!(outs, want);
    }
}
