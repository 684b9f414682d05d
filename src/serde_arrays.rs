//! Serde for arrays of a const-generic length `[T; D]`, which serde implements only for
//! fixed lengths: as a tuple of `D` elements, the form serde gives `[T; 2]` and `[T; 3]`, so
//! the same bytes come out whichever way an array is declared. [`array`] and [`array_vec`]
//! are `#[serde(with = ...)]` modules for a field `[T; D]` and `Vec<[T; D]>`.

use core::fmt;
use core::marker::PhantomData;

use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Serialises the array it borrows as a tuple.
pub(crate) struct Ref<'a, T, const N: usize>(pub(crate) &'a [T; N]);

impl<T: Serialize, const N: usize> Serialize for Ref<'_, T, N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(N)?;
        for element in self.0 {
            tuple.serialize_element(element)?;
        }
        tuple.end()
    }
}

/// Deserialises an array from a tuple of exactly `N` elements.
pub(crate) struct Owned<T, const N: usize>(pub(crate) [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Owned<T, N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
            type Value = Owned<T, N>;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "an array of {N} elements")
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut elements = Vec::with_capacity(N);
                while let Some(element) = seq.next_element()? {
                    if elements.len() == N {
                        return Err(A::Error::invalid_length(N + 1, &self));
                    }
                    elements.push(element);
                }
                let found = elements.len();
                elements
                    .try_into()
                    .map(Owned)
                    .map_err(|_| A::Error::invalid_length(found, &self))
            }
        }

        deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
    }
}

/// `#[serde(with = "crate::serde_arrays::array")]` for a field `[T; N]`.
pub(crate) mod array {
    use super::*;

    /// Writes the array as a tuple.
    pub(crate) fn serialize<S: Serializer, T: Serialize, const N: usize>(
        value: &[T; N],
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        Ref(value).serialize(serializer)
    }

    /// Reads a tuple of exactly `N` elements.
    pub(crate) fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        deserializer: D,
    ) -> Result<[T; N], D::Error> {
        Owned::deserialize(deserializer).map(|a| a.0)
    }
}

/// `#[serde(with = "crate::serde_arrays::array_vec")]` for a field `Vec<[T; N]>`.
pub(crate) mod array_vec {
    use super::*;

    /// Writes a sequence of tuples.
    pub(crate) fn serialize<S: Serializer, T: Serialize, const N: usize>(
        value: &[[T; N]],
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(value.iter().map(Ref))
    }

    /// Reads a sequence of tuples of exactly `N` elements.
    pub(crate) fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        deserializer: D,
    ) -> Result<Vec<[T; N]>, D::Error> {
        let arrays = Vec::<Owned<T, N>>::deserialize(deserializer)?;
        Ok(arrays.into_iter().map(|a| a.0).collect())
    }
}
