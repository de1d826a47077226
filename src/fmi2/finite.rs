//! Is every number in a value finite? Over any `Serialize` type, so the layer can check a
//! model's state and outputs without knowing their fields (contract §7).
//!
//! [`all_finite`] is the hot-path test after every fmi2DoStep: a serde serializer that only
//! folds `acc + v·0` over the `f64` fields (`v·0` is NaN exactly for ±∞ and NaN), which the
//! derived `Serialize` of a plain struct inlines into a branch-free sum. [`first_non_finite`]
//! is the slow path that names the first offending field (`"int_err"`, `"exp_cache[1]"`).
//! Integers, Booleans and strings are always "finite".

use serde::ser::{self, Serialize};
use std::fmt;

/// True when every `f64`/`f32` inside `value` is finite.
#[inline]
pub fn all_finite<T: Serialize + ?Sized>(value: &T) -> bool {
    let mut fold = Fold { acc: 0.0 };
    // The serializer never fails.
    let _ = value.serialize(&mut fold);
    fold.acc == 0.0
}

/// The path and value of the first non-finite number inside `value`, if there is one.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<(String, f64)> {
    let mut find = Find {
        path: Vec::new(),
        index: Vec::new(),
        found: None,
    };
    let _ = value.serialize(&mut find);
    find.found
}

/// The serializers' error type: they never fail, but serde requires one.
#[derive(Debug)]
pub struct Never;

impl fmt::Display for Never {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("never")
    }
}
impl std::error::Error for Never {}
impl ser::Error for Never {
    fn custom<T: fmt::Display>(_: T) -> Self {
        Never
    }
}

struct Fold {
    acc: f64,
}

struct Find {
    /// Field names and sequence positions down to the value being visited.
    path: Vec<String>,
    /// The next element's position in each sequence being visited.
    index: Vec<usize>,
    found: Option<(String, f64)>,
}

impl Find {
    fn begin(&mut self) {
        self.index.push(0);
    }
    fn finish(&mut self) {
        self.index.pop();
    }
    fn number(&mut self, v: f64) {
        if self.found.is_none() && !v.is_finite() {
            let mut name = String::new();
            for part in &self.path {
                if !part.starts_with('[') && !name.is_empty() {
                    name.push('.');
                }
                name.push_str(part);
            }
            self.found = Some((name, v));
        }
    }
}

/// A `*_variant` opener of a compound: as the plain one, whatever the variant.
macro_rules! variant {
    ($name:ident => $plain:ident($($arg:expr),*)) => {
        #[inline(always)]
        fn $name(self, _: &'static str, _: u32, _: &'static str, n: usize) -> Result<Self, Never> {
            self.$plain($($arg,)* n)
        }
    };
}

/// A serializer over `$ty`, for both: `$num` is what a float does; the rest is skipped or
/// visited (compounds: the serializer itself, see `compounds!`).
macro_rules! serializer {
    ($ty:ty, $num:ident) => {
        impl ser::Serializer for &mut $ty {
            type Ok = ();
            type Error = Never;
            type SerializeSeq = Self;
            type SerializeTuple = Self;
            type SerializeTupleStruct = Self;
            type SerializeTupleVariant = Self;
            type SerializeMap = Self;
            type SerializeStruct = Self;
            type SerializeStructVariant = Self;
            #[inline(always)]
            fn serialize_f64(self, v: f64) -> Result<(), Never> {
                self.$num(v);
                Ok(())
            }
            #[inline(always)]
            fn serialize_f32(self, v: f32) -> Result<(), Never> {
                self.$num(f64::from(v));
                Ok(())
            }
            #[inline(always)]
            fn serialize_bool(self, _: bool) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_i8(self, _: i8) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_i16(self, _: i16) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_i32(self, _: i32) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_i64(self, _: i64) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_u8(self, _: u8) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_u16(self, _: u16) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_u32(self, _: u32) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_u64(self, _: u64) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_char(self, _: char) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_str(self, _: &str) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_bytes(self, _: &[u8]) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_none(self) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), Never> {
                v.serialize(self)
            }
            #[inline(always)]
            fn serialize_unit(self) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_unit_struct(self, _: &'static str) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_unit_variant(
                self,
                _: &'static str,
                _: u32,
                _: &'static str,
            ) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_newtype_struct<T: Serialize + ?Sized>(
                self,
                _: &'static str,
                v: &T,
            ) -> Result<(), Never> {
                v.serialize(self)
            }
            #[inline(always)]
            fn serialize_newtype_variant<T: Serialize + ?Sized>(
                self,
                _: &'static str,
                _: u32,
                _: &'static str,
                v: &T,
            ) -> Result<(), Never> {
                v.serialize(self)
            }
            #[inline(always)]
            fn serialize_seq(self, _: Option<usize>) -> Result<Self, Never> {
                self.begin();
                Ok(self)
            }
            #[inline(always)]
            fn serialize_tuple(self, _: usize) -> Result<Self, Never> {
                self.begin();
                Ok(self)
            }
            #[inline(always)]
            fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, Never> {
                self.begin();
                Ok(self)
            }
            variant!(serialize_tuple_variant => serialize_tuple());
            #[inline(always)]
            fn serialize_map(self, _: Option<usize>) -> Result<Self, Never> {
                Ok(self)
            }
            #[inline(always)]
            fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Never> {
                Ok(self)
            }
            variant!(serialize_struct_variant => serialize_struct(""));
        }
    };
}

impl Fold {
    #[inline(always)]
    fn fold(&mut self, v: f64) {
        self.acc += v * 0.0;
    }
    #[inline(always)]
    fn begin(&mut self) {}
    #[inline(always)]
    fn finish(&mut self) {}
}

serializer!(Fold, fold);
serializer!(Find, number);

/// One compound-type trait of a serializer: `$visit` (the trait's element or field method)
/// hands each value to `$elem` (sequences: `(serializer, value)`) or `$field` (structs:
/// `(serializer, key, value)`); a sequence's `end` closes it (`finish`).
macro_rules! compound {
    ($ty:ty, $trait:ident, $visit:ident, $elem:expr, seq) => {
        impl ser::$trait for &mut $ty {
            type Ok = ();
            type Error = Never;
            #[inline(always)]
            fn $visit<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Never> {
                ($elem)(&mut **self, v)
            }
            #[inline(always)]
            fn end(self) -> Result<(), Never> {
                self.finish();
                Ok(())
            }
        }
    };
    ($ty:ty, $trait:ident, $field:expr, fields) => {
        impl ser::$trait for &mut $ty {
            type Ok = ();
            type Error = Never;
            #[inline(always)]
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> Result<(), Never> {
                ($field)(&mut **self, key, v)
            }
            #[inline(always)]
            fn end(self) -> Result<(), Never> {
                Ok(())
            }
        }
    };
}

/// The compound-type traits: `Fold` visits elements in place; `Find` records where it is.
/// Map keys are skipped, their values visited as elements.
macro_rules! compounds {
    ($ty:ty, $elem:expr, $field:expr) => {
        compound!($ty, SerializeSeq, serialize_element, $elem, seq);
        compound!($ty, SerializeTuple, serialize_element, $elem, seq);
        compound!($ty, SerializeTupleStruct, serialize_field, $elem, seq);
        compound!($ty, SerializeTupleVariant, serialize_field, $elem, seq);
        compound!($ty, SerializeStruct, $field, fields);
        compound!($ty, SerializeStructVariant, $field, fields);
        impl ser::SerializeMap for &mut $ty {
            type Ok = ();
            type Error = Never;
            #[inline(always)]
            fn serialize_key<T: Serialize + ?Sized>(&mut self, _: &T) -> Result<(), Never> {
                Ok(())
            }
            #[inline(always)]
            fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Never> {
                ($elem)(&mut **self, v)
            }
            #[inline(always)]
            fn end(self) -> Result<(), Never> {
                Ok(())
            }
        }
    };
}

#[inline(always)]
fn fold_elem<T: Serialize + ?Sized>(f: &mut Fold, v: &T) -> Result<(), Never> {
    v.serialize(f)
}

#[inline(always)]
fn fold_field<T: Serialize + ?Sized>(f: &mut Fold, _: &'static str, v: &T) -> Result<(), Never> {
    v.serialize(f)
}

fn find_elem<T: Serialize + ?Sized>(f: &mut Find, v: &T) -> Result<(), Never> {
    let i = f.index.last().copied().unwrap_or(0);
    f.path.push(format!("[{i}]"));
    let r = v.serialize(&mut *f);
    f.path.pop();
    if let Some(n) = f.index.last_mut() {
        *n += 1;
    }
    r
}

fn find_field<T: Serialize + ?Sized>(f: &mut Find, key: &'static str, v: &T) -> Result<(), Never> {
    f.path.push(key.to_string());
    let r = v.serialize(&mut *f);
    f.path.pop();
    r
}

compounds!(Fold, fold_elem, fold_field);
compounds!(Find, find_elem, find_field);

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        a: f64,
        cache: [f64; 3],
        on: bool,
        n: u64,
    }

    #[derive(serde::Serialize)]
    struct Outer {
        x: f64,
        inner: Inner,
        last: f64,
    }

    fn outer(x: f64, c1: f64, last: f64) -> Outer {
        Outer {
            x,
            inner: Inner {
                a: 1.0,
                cache: [0.0, c1, 2.0],
                on: true,
                n: u64::MAX,
            },
            last,
        }
    }

    #[test]
    fn finite_values_pass() {
        let v = outer(1.0, -3.0, f64::MAX);
        assert!(all_finite(&v));
        assert_eq!(first_non_finite(&v), None);
    }

    #[test]
    fn every_kind_of_non_finite_is_found_and_named() {
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let v = outer(1.0, bad, 0.0);
            assert!(!all_finite(&v), "{bad}");
            let (path, value) = first_non_finite(&v).unwrap();
            assert_eq!(path, "inner.cache[1]");
            assert_eq!(value.to_bits(), bad.to_bits());
        }
        assert_eq!(
            first_non_finite(&outer(f64::NAN, 1.0, f64::INFINITY))
                .unwrap()
                .0,
            "x"
        );
        assert_eq!(
            first_non_finite(&outer(0.0, 1.0, f64::INFINITY)).unwrap().0,
            "last"
        );
    }
}
