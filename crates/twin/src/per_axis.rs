//! A setting that may differ between the x and y axes: a scene writes one number for both
//! (`lag_s = 0.02`) or one per axis (`lag_s = [0.02, 0.04]`, order [x, y]). It is written back
//! the same way: one number when both axes agree, so existing scenes read as before.

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::borrow::Cow;
use std::fmt;

/// Values [x, y] of one setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerAxis(pub [f64; 2]);

impl PerAxis {
    /// The same value on both axes.
    pub const fn both(v: f64) -> Self {
        Self([v, v])
    }

    /// The value of `axis` (0 = x, 1 = y).
    pub fn of(&self, axis: usize) -> f64 {
        self.0[axis]
    }
}

/// One number or two: the field's bounds (`minimum`, `maximum`, …, written beside this) hold
/// for each axis; the schema copies them into both forms (see `ballplate_lab::schema`).
impl JsonSchema for PerAxis {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> Cow<'static, str> {
        "PerAxis".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "x-per-axis": true,
            "anyOf": [
                { "type": "number" },
                { "type": "array", "items": { "type": "number" }, "minItems": 2, "maxItems": 2 }
            ]
        })
    }
}

impl Serialize for PerAxis {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0[0] == self.0[1] {
            s.serialize_f64(self.0[0])
        } else {
            self.0.serialize(s)
        }
    }
}

struct PerAxisVisitor;

impl<'de> Visitor<'de> for PerAxisVisitor {
    type Value = PerAxis;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number (both axes) or an array [x, y] of two numbers")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<PerAxis, E> {
        Ok(PerAxis::both(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<PerAxis, E> {
        Ok(PerAxis::both(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<PerAxis, E> {
        Ok(PerAxis::both(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
        let x: f64 = seq
            .next_element()?
            .ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let y: f64 = seq
            .next_element()?
            .ok_or_else(|| de::Error::invalid_length(1, &self))?;
        if seq.next_element::<f64>()?.is_some() {
            return Err(de::Error::invalid_length(3, &self));
        }
        Ok(PerAxis([x, y]))
    }
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(PerAxisVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, Serialize, PartialEq)]
    struct T {
        v: PerAxis,
    }

    #[test]
    fn a_number_means_both_axes_and_an_array_one_each() {
        let t: T = toml::from_str("v = 0.5").unwrap();
        assert_eq!(t.v, PerAxis([0.5, 0.5]));
        let t: T = toml::from_str("v = 5").unwrap();
        assert_eq!(t.v, PerAxis([5.0, 5.0]));
        let t: T = toml::from_str("v = [0.1, 0.2]").unwrap();
        assert_eq!(t.v, PerAxis([0.1, 0.2]));
        assert!(toml::from_str::<T>("v = [0.1]").is_err());
        assert!(toml::from_str::<T>("v = [0.1, 0.2, 0.3]").is_err());
        let e = toml::from_str::<T>("v = \"fast\"").unwrap_err().to_string();
        assert!(e.contains("two numbers"), "{e}");
    }

    #[test]
    fn written_back_as_read() {
        for text in ["v = 0.5\n", "v = [0.1, 0.2]\n"] {
            let t: T = toml::from_str(text).unwrap();
            assert_eq!(toml::to_string(&t).unwrap(), text);
        }
    }
}
