//! The one encoding of non-finite floats in text formats: JSON has no infinities or NaN, so
//! a non-finite f64 is written as the string `"inf"`, `"-inf"` or `"NaN"`, and read back
//! from either form. Binary formats (CBOR checkpoints) keep the f64 itself, bit for bit.
//!
//! The error of an estimate from one sample is infinite, and a mean of no samples is NaN:
//! both must survive a JSON round trip instead of turning into `null` or failing.

use serde::de::{Error as _, Visitor};
use serde::{Deserializer, Serializer};

/// Serialises `x` as a number, or in a human-readable format a non-finite one as a string.
pub(crate) fn serialize<S: Serializer>(x: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() || !serializer.is_human_readable() {
        serializer.serialize_f64(*x)
    } else if x.is_nan() {
        serializer.serialize_str("NaN")
    } else if *x > 0.0 {
        serializer.serialize_str("inf")
    } else {
        serializer.serialize_str("-inf")
    }
}

/// Reads a number, or one of the strings `"inf"`, `"-inf"` and `"NaN"`.
pub(crate) fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
    struct FloatOrText;
    impl Visitor<'_> for FloatOrText {
        type Value = f64;
        fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            f.write_str("a number, or \"inf\", \"-inf\" or \"NaN\"")
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<f64, E> {
            match v {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "NaN" => Ok(f64::NAN),
                other => Err(E::custom(format!(
                    "'{other}' is not a number, \"inf\", \"-inf\" or \"NaN\""
                ))),
            }
        }
    }
    if deserializer.is_human_readable() {
        deserializer.deserialize_any(FloatOrText)
    } else {
        deserializer
            .deserialize_f64(FloatOrText)
            .map_err(D::Error::custom)
    }
}
