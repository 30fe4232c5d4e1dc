//! Where the length prefixes of a value's CDR encoding sit.
//!
//! A serde serializer that writes nothing: it follows `cdr_encoding`'s layout (primitives
//! aligned to their size relative to the payload start, a `u32` before every string, byte block,
//! sequence and map, nothing before structs, tuples and fixed arrays, a `u32` tag before enum
//! variants and options) and records the offset of each length prefix. `add` checks the result
//! against the real encoding: the total length must match and the bytes at every recorded offset
//! must hold the recorded length.

use std::fmt;

use serde::ser::{self, Serialize};

/// What a length prefix counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PrefixKind {
    /// A string: bytes including the terminating NUL.
    Str,
    /// A byte block (`serde_bytes`): bytes.
    Bytes,
    /// A sequence (or map): elements.
    Seq,
}

/// One length prefix of an encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prefix {
    /// Offset of the `u32` in the whole message, the 4-byte encapsulation header included.
    pub offset: usize,
    /// The length it holds.
    pub len: u32,
    pub kind: PrefixKind,
}

/// The length prefixes of `value`'s encoding, in order, and the length of the whole message
/// (header included).
pub fn length_prefixes<T: Serialize>(value: &T) -> Result<(Vec<Prefix>, usize), TraceError> {
    let mut tracer = Tracer::default();
    value.serialize(&mut tracer)?;
    Ok((tracer.prefixes, 4 + tracer.pos))
}

#[derive(Debug)]
pub struct TraceError(String);

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TraceError {}

impl ser::Error for TraceError {
    fn custom<M: fmt::Display>(msg: M) -> Self {
        TraceError(msg.to_string())
    }
}

#[derive(Default)]
struct Tracer {
    /// Payload bytes so far (alignment is relative to the payload start).
    pos: usize,
    prefixes: Vec<Prefix>,
}

impl Tracer {
    fn primitive(&mut self, size: usize) {
        self.pos = self.pos.next_multiple_of(size) + size;
    }

    fn prefix(&mut self, len: usize, kind: PrefixKind) -> Result<(), TraceError> {
        self.pos = self.pos.next_multiple_of(4);
        let len = u32::try_from(len).map_err(|_| TraceError(format!("length {len}")))?;
        self.prefixes.push(Prefix {
            offset: 4 + self.pos,
            len,
            kind,
        });
        self.pos += 4;
        Ok(())
    }
}

type Res = Result<(), TraceError>;

impl ser::Serializer for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_bool(self, _: bool) -> Res {
        self.primitive(1);
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Res {
        self.primitive(1);
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Res {
        self.primitive(1);
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Res {
        self.primitive(2);
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Res {
        self.primitive(2);
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_f32(self, _: f32) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_char(self, _: char) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Res {
        self.primitive(8);
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Res {
        self.primitive(8);
        Ok(())
    }
    fn serialize_f64(self, _: f64) -> Res {
        self.primitive(8);
        Ok(())
    }
    fn serialize_i128(self, _: i128) -> Res {
        self.primitive(16);
        Ok(())
    }
    fn serialize_u128(self, _: u128) -> Res {
        self.primitive(16);
        Ok(())
    }
    fn serialize_str(self, v: &str) -> Res {
        self.prefix(v.len() + 1, PrefixKind::Str)?;
        self.pos += v.len() + 1;
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> Res {
        self.prefix(v.len(), PrefixKind::Bytes)?;
        self.pos += v.len();
        Ok(())
    }
    fn serialize_none(self) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Res {
        self.primitive(4);
        value.serialize(self)
    }
    fn serialize_unit(self) -> Res {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Res {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Res {
        self.primitive(4);
        Ok(())
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, value: &T) -> Res {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        value: &T,
    ) -> Res {
        self.primitive(4);
        value.serialize(self)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self, TraceError> {
        let len = len.ok_or_else(|| TraceError("a sequence of unknown length".into()))?;
        self.prefix(len, PrefixKind::Seq)?;
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, TraceError> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, TraceError> {
        Ok(self)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, TraceError> {
        self.primitive(4);
        Ok(self)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self, TraceError> {
        let len = len.ok_or_else(|| TraceError("a map of unknown length".into()))?;
        self.prefix(len, PrefixKind::Seq)?;
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, TraceError> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self, TraceError> {
        self.primitive(4);
        Ok(self)
    }
    fn is_human_readable(&self) -> bool {
        false
    }
}

impl ser::SerializeSeq for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeTuple for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeMap for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, key: &T) -> Res {
        key.serialize(&mut **self)
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeStruct for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, _: &'static str, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}

impl ser::SerializeStructVariant for &mut Tracer {
    type Ok = ();
    type Error = TraceError;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, _: &'static str, value: &T) -> Res {
        value.serialize(&mut **self)
    }
    fn end(self) -> Res {
        Ok(())
    }
}
