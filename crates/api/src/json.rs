//! Outputs that hold finite numbers only: `serde_json` writes NaN and ±∞ as `null`, so a
//! value is walked before it is printed and a non-finite number is refused with the key
//! path where it sits ([`json_text`]); the CSVs go through
//! [`crate::table::check_table`] and [`crate::table::write_table`].

use std::fmt::Display;

use anyhow::Result;
use serde::ser::{self, Impossible, Serialize};

/// `value` as pretty JSON, refused (naming the key path, e.g. `normalised.peak_bound`)
/// when any number in it is NaN or infinite. Numbers already turned into JSON
/// (`serde_json::Value`) were checked when they were put there.
pub fn json_text(value: &impl Serialize) -> Result<String> {
    let mut path = Vec::new();
    if let Err(e) = value.serialize(Checker { path: &mut path }) {
        return Err(refused(e.0));
    }
    Ok(serde_json::to_string_pretty(value)?)
}

/// Refuses the first non-finite number of `values`, named by its key: for numbers put
/// into a `json!` object, where NaN would become `null`.
pub fn ensure_finite<'a>(values: impl IntoIterator<Item = (&'a str, f64)>) -> Result<()> {
    for (key, v) in values {
        if !v.is_finite() {
            return Err(refused(format!(
                "the output's {key} is not finite ({v}); no output was written"
            )));
        }
    }
    Ok(())
}

/// A refused output: a failed computation (exit 1, as an `io::Error` of kind
/// `InvalidData` in the chain), not a refused input.
pub fn refused(message: String) -> anyhow::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, message).into()
}

/// A non-finite number found, with the message naming where.
#[derive(Debug)]
struct NotFinite(String);

impl Display for NotFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotFinite {}

impl ser::Error for NotFinite {
    fn custom<T: Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// A serializer that writes nothing and fails at the first non-finite float.
struct Checker<'a> {
    path: &'a mut Vec<String>,
}

impl Checker<'_> {
    fn float(self, v: f64) -> Result<(), NotFinite> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(NotFinite(format!(
                "the output's {} is not finite ({v}); no output was written",
                if self.path.is_empty() {
                    "value".into()
                } else {
                    self.path.join(".")
                }
            )))
        }
    }

    fn inner<T: Serialize + ?Sized>(&mut self, key: String, v: &T) -> Result<(), NotFinite> {
        self.path.push(key);
        let r = v.serialize(Checker { path: self.path });
        self.path.pop();
        r
    }
}

/// The compound part of [`Checker`]: elements indexed, fields named.
struct Compound<'a> {
    path: &'a mut Vec<String>,
    index: usize,
    key: Option<String>,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        let i = self.index;
        self.index += 1;
        Checker { path: self.path }.inner(format!("[{i}]"), v)
    }

    fn field<T: Serialize + ?Sized>(&mut self, key: &str, v: &T) -> Result<(), NotFinite> {
        Checker { path: self.path }.inner(key.to_string(), v)
    }
}

macro_rules! ok {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _: $t) -> Result<(), NotFinite> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for Checker<'a> {
    type Ok = ();
    type Error = NotFinite;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ok!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> Result<(), NotFinite> {
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), NotFinite> {
        self.float(v)
    }
    fn serialize_none(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        mut self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        self.inner(variant.to_string(), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, NotFinite> {
        Ok(Compound {
            path: self.path,
            index: 0,
            key: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(len)
    }
    fn serialize_struct(self, _: &'static str, len: usize) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(Some(len))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, NotFinite> {
        self.serialize_seq(Some(len))
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        self.element(v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        self.element(v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        self.element(v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        self.element(v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), NotFinite> {
        self.key = Some(k.serialize(KeyName)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), NotFinite> {
        let key = self.key.take().unwrap_or_else(|| "?".into());
        self.field(&key, v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        self.field(key, v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), NotFinite> {
        self.field(key, v)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

/// A map key as text (keys are strings or numbers in JSON).
struct KeyName;

macro_rules! key_text {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, v: $t) -> Result<String, NotFinite> { Ok(v.to_string()) })*
    };
}

impl ser::Serializer for KeyName {
    type Ok = String;
    type Error = NotFinite;
    type SerializeSeq = Impossible<String, NotFinite>;
    type SerializeTuple = Impossible<String, NotFinite>;
    type SerializeTupleStruct = Impossible<String, NotFinite>;
    type SerializeTupleVariant = Impossible<String, NotFinite>;
    type SerializeMap = Impossible<String, NotFinite>;
    type SerializeStruct = Impossible<String, NotFinite>;
    type SerializeStructVariant = Impossible<String, NotFinite>;

    key_text!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_f32: f32, serialize_f64: f64, serialize_char: char,
        serialize_str: &str);

    fn serialize_bytes(self, _: &[u8]) -> Result<String, NotFinite> {
        Ok("?".into())
    }
    fn serialize_none(self) -> Result<String, NotFinite> {
        Ok("?".into())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<String, NotFinite> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<String, NotFinite> {
        Ok("?".into())
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<String, NotFinite> {
        Ok(name.into())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<String, NotFinite> {
        Ok(variant.into())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<String, NotFinite> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: &T,
    ) -> Result<String, NotFinite> {
        Ok(variant.into())
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, NotFinite> {
        Err(NotFinite("a map key is a sequence".into()))
    }
    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, NotFinite> {
        Err(NotFinite("a map key is a tuple".into()))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, NotFinite> {
        Err(NotFinite("a map key is a tuple".into()))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, NotFinite> {
        Err(NotFinite("a map key is a tuple".into()))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, NotFinite> {
        Err(NotFinite("a map key is a map".into()))
    }
    fn serialize_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStruct, NotFinite> {
        Err(NotFinite("a map key is a struct".into()))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, NotFinite> {
        Err(NotFinite("a map key is a struct".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        peak_bound: f64,
        list: Vec<f64>,
        maybe: Option<f64>,
    }

    #[derive(serde::Serialize)]
    struct Outer {
        normalised: Inner,
    }

    #[test]
    fn a_non_finite_number_is_refused_with_its_key_path() {
        let ok = Outer {
            normalised: Inner {
                peak_bound: 1.5,
                list: vec![1.0, 2.0],
                maybe: None,
            },
        };
        let text = json_text(&ok).unwrap();
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&text).unwrap()["normalised"]["peak_bound"],
            1.5
        );
        let bad = Outer {
            normalised: Inner {
                peak_bound: f64::INFINITY,
                ..ok.normalised
            },
        };
        let e = json_text(&bad).unwrap_err().to_string();
        assert!(
            e.starts_with("the output's normalised.peak_bound is not finite (inf)"),
            "{e}"
        );
        let bad = Inner {
            peak_bound: 1.0,
            list: vec![1.0, f64::NAN],
            maybe: None,
        };
        assert!(json_text(&bad)
            .unwrap_err()
            .to_string()
            .contains("list.[1] is not finite (NaN)"));
        let bad = Inner {
            peak_bound: 1.0,
            list: vec![],
            maybe: Some(f64::NEG_INFINITY),
        };
        assert!(json_text(&bad)
            .unwrap_err()
            .to_string()
            .contains("maybe is not finite"));
        let map: std::collections::BTreeMap<&str, f64> = [("a", 1.0), ("b", f64::NAN)].into();
        assert!(json_text(&map)
            .unwrap_err()
            .to_string()
            .contains("output's b is"));
        assert!(ensure_finite([("peak", 1.0), ("omega", f64::NAN)])
            .unwrap_err()
            .to_string()
            .starts_with("the output's omega is not finite"));
    }
}
