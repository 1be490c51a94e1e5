//! Value types carried by ports, literal values, and the implicit conversions
//! applied where a value flows into a port.
//!
//! # Conversion rules
//! A value of type `from` may flow into a port of type `to` when:
//! - the types are equal;
//! - `from` is `f32` and `to` is a vector: the scalar is **splatted** to every
//!   component (`0.5` into a `vec3` input becomes `vec3(0.5, 0.5, 0.5)`);
//! - `from` is a vector and `to` is a narrower vector: the value is
//!   **truncated** to its leading components (`vec4` into `vec3` keeps
//!   `.xyz`, `vec3` into `vec2` keeps `.xy`).
//!
//! Everything else is refused: a vector never narrows to `f32` implicitly (use
//! a *Split* node to choose the component) and nothing widens (`vec2` into a
//! `vec3` port would have to invent a component; use *Combine*).

use serde::{Deserialize, Serialize};
use std::fmt;

/// The type of a value flowing along a link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ValueType {
    F32,
    Vec2,
    Vec3,
    Vec4,
}

/// How a value of one type reaches a port of another type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Conversion {
    /// Same type, nothing to do.
    Identity,
    /// Scalar copied into every component.
    Splat,
    /// Vector cut down to its leading components.
    Truncate,
}

impl ValueType {
    pub const ALL: [ValueType; 4] = [
        ValueType::F32,
        ValueType::Vec2,
        ValueType::Vec3,
        ValueType::Vec4,
    ];

    /// Number of f32 components.
    pub fn components(self) -> usize {
        match self {
            ValueType::F32 => 1,
            ValueType::Vec2 => 2,
            ValueType::Vec3 => 3,
            ValueType::Vec4 => 4,
        }
    }

    pub fn from_components(n: usize) -> Option<ValueType> {
        match n {
            1 => Some(ValueType::F32),
            2 => Some(ValueType::Vec2),
            3 => Some(ValueType::Vec3),
            4 => Some(ValueType::Vec4),
            _ => None,
        }
    }

    /// The WGSL spelling of the type.
    pub fn wgsl(self) -> &'static str {
        match self {
            ValueType::F32 => "f32",
            ValueType::Vec2 => "vec2<f32>",
            ValueType::Vec3 => "vec3<f32>",
            ValueType::Vec4 => "vec4<f32>",
        }
    }

    /// The conversion applied when a value of type `self` flows into a port
    /// of type `to`, or `None` when the two are not convertible.
    pub fn conversion_to(self, to: ValueType) -> Option<Conversion> {
        use std::cmp::Ordering::*;
        match (self, to) {
            (a, b) if a == b => Some(Conversion::Identity),
            (ValueType::F32, _) => Some(Conversion::Splat),
            (_, ValueType::F32) => None,
            (a, b) => match a.components().cmp(&b.components()) {
                Greater => Some(Conversion::Truncate),
                _ => None,
            },
        }
    }

    pub fn converts_to(self, to: ValueType) -> bool {
        self.conversion_to(to).is_some()
    }

    /// The byte alignment of the type in a WGSL uniform buffer.
    pub fn align(self) -> u32 {
        match self {
            ValueType::F32 => 4,
            ValueType::Vec2 => 8,
            ValueType::Vec3 | ValueType::Vec4 => 16,
        }
    }

    /// The byte size of the type in a WGSL uniform buffer.
    pub fn size(self) -> u32 {
        4 * self.components() as u32
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ValueType::F32 => "f32",
            ValueType::Vec2 => "vec2",
            ValueType::Vec3 => "vec3",
            ValueType::Vec4 => "vec4",
        })
    }
}

/// A literal value: the value of an unconnected input, a parameter default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Value {
    F32(f32),
    Vec2([f32; 2]),
    Vec3([f32; 3]),
    Vec4([f32; 4]),
}

impl Value {
    pub fn ty(&self) -> ValueType {
        match self {
            Value::F32(_) => ValueType::F32,
            Value::Vec2(_) => ValueType::Vec2,
            Value::Vec3(_) => ValueType::Vec3,
            Value::Vec4(_) => ValueType::Vec4,
        }
    }

    pub fn components(&self) -> &[f32] {
        match self {
            Value::F32(v) => std::slice::from_ref(v),
            Value::Vec2(v) => v,
            Value::Vec3(v) => v,
            Value::Vec4(v) => v,
        }
    }

    pub fn is_finite(&self) -> bool {
        self.components().iter().all(|c| c.is_finite())
    }

    /// A value of type `ty` with every component equal to `x`.
    pub fn splat(ty: ValueType, x: f32) -> Value {
        match ty {
            ValueType::F32 => Value::F32(x),
            ValueType::Vec2 => Value::Vec2([x; 2]),
            ValueType::Vec3 => Value::Vec3([x; 3]),
            ValueType::Vec4 => Value::Vec4([x; 4]),
        }
    }

    /// Applies the implicit conversion rules to a literal.
    pub fn convert(&self, to: ValueType) -> Option<Value> {
        let c = self.components();
        match self.ty().conversion_to(to)? {
            Conversion::Identity => Some(*self),
            Conversion::Splat => Some(Value::splat(to, c[0])),
            Conversion::Truncate => Some(match to {
                ValueType::F32 => Value::F32(c[0]),
                ValueType::Vec2 => Value::Vec2([c[0], c[1]]),
                ValueType::Vec3 => Value::Vec3([c[0], c[1], c[2]]),
                ValueType::Vec4 => unreachable!("nothing truncates to vec4"),
            }),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::F32(v) => write!(f, "{v}"),
            _ => {
                write!(f, "{}(", self.ty())?;
                for (i, c) in self.components().iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{c}")?;
                }
                f.write_str(")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_table() {
        use ValueType::*;
        assert_eq!(F32.conversion_to(Vec3), Some(Conversion::Splat));
        assert_eq!(Vec4.conversion_to(Vec3), Some(Conversion::Truncate));
        assert_eq!(Vec3.conversion_to(Vec2), Some(Conversion::Truncate));
        assert_eq!(Vec2.conversion_to(Vec3), None);
        assert_eq!(Vec3.conversion_to(F32), None);
        for t in ValueType::ALL {
            assert_eq!(t.conversion_to(t), Some(Conversion::Identity));
        }
    }

    #[test]
    fn literal_conversion() {
        assert_eq!(
            Value::F32(0.5).convert(ValueType::Vec3),
            Some(Value::Vec3([0.5; 3]))
        );
        assert_eq!(
            Value::Vec4([1.0, 2.0, 3.0, 4.0]).convert(ValueType::Vec2),
            Some(Value::Vec2([1.0, 2.0]))
        );
        assert_eq!(Value::Vec2([1.0, 2.0]).convert(ValueType::Vec4), None);
    }
}
