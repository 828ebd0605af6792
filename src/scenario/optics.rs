//! `[camera] focus_distance_m`: a distance in metres or `"infinity"`.

use serde::{Deserialize, Serialize};

/// A focus distance: metres, or infinity (written `"infinity"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FocusDistance {
    /// Focused at this many metres.
    Metres(f64),
    /// Focused at infinity.
    Infinity,
}

/// The nearest focus accepted (m).
pub const MIN_FOCUS_M: f64 = 0.05;

impl std::str::FromStr for FocusDistance {
    type Err = String;
    /// `"infinity"` (or `"inf"`), or a number of metres (its range is [`MIN_FOCUS_M`]'s to check).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "infinity" | "inf" => Ok(Self::Infinity),
            t => t
                .parse::<f64>()
                .map(Self::Metres)
                .map_err(|_| format!("{t:?}: a focus distance is metres or \"infinity\"")),
        }
    }
}

impl FocusDistance {
    /// 1 / the distance (1/m): 0 at infinity.
    pub fn inverse_m(&self) -> f64 {
        match *self {
            Self::Metres(m) => 1.0 / m,
            Self::Infinity => 0.0,
        }
    }
}

impl std::fmt::Display for FocusDistance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Metres(m) => write!(f, "{m} m"),
            Self::Infinity => f.write_str("infinity"),
        }
    }
}

impl Serialize for FocusDistance {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            Self::Metres(m) => s.serialize_f64(m),
            Self::Infinity => s.serialize_str("infinity"),
        }
    }
}

impl<'de> Deserialize<'de> for FocusDistance {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = FocusDistance;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a distance in metres (a number above 0) or \"infinity\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(FocusDistance::Metres(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(FocusDistance::Metres(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(FocusDistance::Metres(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v.parse() {
                    Ok(FocusDistance::Infinity) => Ok(FocusDistance::Infinity),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}
