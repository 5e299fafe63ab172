//! A strict reader of the part of RON that model files are written in, for correct files only.
//!
//! `ron` 0.8 is most of the time of reading a large model (it builds and drops an error value in
//! many of its look-aheads; a newer `ron` measured slower still). This reader drives the same
//! seeds over the same text, and reads exactly what `ron` reads where it succeeds. It *declines*
//! (returns [`Declined`], without a message) at anything it does not handle the way `ron` does,
//! and at every error, including a seed's own: the caller then parses the file with `ron` as
//! before, so that what a wrong file is told never depends on this reader.
//!
//! What it reads, each as `ron` 0.8 does (`ron/src/de/mod.rs`, `ron/src/parse.rs`):
//! - whitespace (space, tab, CR, LF) and `//` line comments; block comments decline;
//! - structs `( field: value, .. )` without a name, struct variants `Name( .. )`, unit variants
//!   `Name`; maps `{ key: value, .. }`; lists `[ .., .. ]`; trailing commas;
//! - strings `"…"` without escapes (a line break inside is kept, as `ron` keeps it); raw strings
//!   and escapes decline;
//! - numbers: `ron` takes the longest run of `[0-9+\-.eE_]`; an integer run (digits, one leading
//!   sign) is an integer for `deserialize_any`, a run matching `[+-]?d+(.d*)?([eE][+-]?d+)?` is
//!   Rust's `f64` of it, anything else (`_`, hexadecimal, `inf`, a run `ron` would reject)
//!   declines;
//! - `true`/`false` where any value is allowed; the other identifiers in a value position
//!   (`None`, `Some(..)`, unit structs) decline.

use std::fmt;

use serde::de::{self, DeserializeSeed, Visitor};

/// The reader declined; `ron` reads the file instead.
#[derive(Debug)]
pub(super) struct Declined;

impl fmt::Display for Declined {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("declined")
    }
}

impl std::error::Error for Declined {}

impl de::Error for Declined {
    fn custom<T: fmt::Display>(_: T) -> Self {
        Declined
    }
}

type Result<T> = std::result::Result<T, Declined>;

/// Nesting deeper than this declines (`ron`'s default limit is 128).
const MAX_DEPTH: u32 = 64;

/// `seed` over the whole of `text`, or [`Declined`].
pub(super) fn from_str_seed<'de, S: DeserializeSeed<'de>>(text: &'de str, seed: S) -> Result<S::Value> {
    let mut r = Reader { s: text.as_bytes(), text, pos: 0, depth: 0, in_value: false };
    r.skip_ws()?;
    let v = seed.deserialize(&mut r)?;
    r.skip_ws()?;
    if r.pos == r.s.len() {
        Ok(v)
    } else {
        Err(Declined)
    }
}

struct Reader<'de> {
    s: &'de [u8],
    text: &'de str,
    pos: usize,
    depth: u32,
    /// The next `deserialize_*` call reads a map or struct value, where `ron` reads an
    /// identifier as a quoted string (its `TagDeserializer`): declined.
    in_value: bool,
}

const fn is_ident_first(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

const fn is_ident_other(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// The characters of `ron`'s float runs.
const fn is_float_char(c: u8) -> bool {
    c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.' | b'e' | b'E' | b'_')
}

impl<'de> Reader<'de> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    fn skip_ws(&mut self) -> Result<()> {
        loop {
            while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
                self.pos += 1;
            }
            if self.peek() != Some(b'/') {
                return Ok(());
            }
            if self.s.get(self.pos + 1) != Some(&b'/') {
                return Err(Declined);
            }
            while !matches!(self.peek(), None | Some(b'\n')) {
                self.pos += 1;
            }
        }
    }

    /// Consumes `c` if it is next (no whitespace skipped).
    fn eat(&mut self, c: u8) -> bool {
        let yes = self.peek() == Some(c);
        self.pos += usize::from(yes);
        yes
    }

    /// Entry of every `deserialize_*`: whether it reads a value of a map or struct.
    fn begin(&mut self) -> bool {
        std::mem::replace(&mut self.in_value, false)
    }

    /// A bare identifier, as `ron`'s `identifier`: declines where `ron` would suggest a raw
    /// identifier (`a.b`, `a-b`) or where a raw string or raw identifier starts.
    fn identifier(&mut self) -> Result<&'de str> {
        let start = self.pos;
        if !self.peek().is_some_and(is_ident_first) {
            return Err(Declined);
        }
        if self.peek() == Some(b'r') && matches!(self.s.get(start + 1), Some(b'"' | b'#')) {
            return Err(Declined);
        }
        while self.peek().is_some_and(is_ident_other) {
            self.pos += 1;
        }
        if matches!(self.peek(), Some(b'.' | b'+' | b'-')) {
            return Err(Declined);
        }
        Ok(&self.text[start..self.pos])
    }

    /// A quoted string without escapes.
    fn string(&mut self) -> Result<&'de str> {
        if !self.eat(b'"') {
            return Err(Declined);
        }
        let start = self.pos;
        let len = self.s[start..].iter().position(|&b| b == b'"' || b == b'\\').ok_or(Declined)?;
        if self.s[start + len] == b'\\' {
            return Err(Declined);
        }
        self.pos = start + len + 1;
        Ok(&self.text[start..start + len])
    }

    /// The run of float characters at the cursor, consumed.
    fn number_run(&mut self) -> &'de str {
        let start = self.pos;
        while self.peek().is_some_and(is_float_char) {
            self.pos += 1;
        }
        &self.text[start..self.pos]
    }

    fn float(&mut self) -> Result<f64> {
        let run = self.number_run();
        if !is_decimal(run) {
            return Err(Declined);
        }
        run.parse().map_err(|_| Declined)
    }

    fn nest<T>(&mut self, f: impl FnOnce(&mut Self) -> Result<T>) -> Result<T> {
        if self.depth >= MAX_DEPTH {
            return Err(Declined);
        }
        self.depth += 1;
        let v = f(self);
        self.depth -= 1;
        v
    }

    /// `open … close` read as a map by `visitor`; `fields`: its keys are a struct's field
    /// names (identifiers) rather than a map's keys.
    fn map<V: Visitor<'de>>(&mut self, open: u8, close: u8, fields: bool, visitor: V) -> Result<V::Value> {
        if !self.eat(open) {
            return Err(Declined);
        }
        let v = self.nest(|r| visitor.visit_map(Entries { r, close, fields, first: true }))?;
        self.skip_ws()?;
        if self.eat(close) {
            Ok(v)
        } else {
            Err(Declined)
        }
    }

    /// After an element or a value: a `,`, or else the closing bracket next (not consumed).
    fn separator(&mut self, close: u8) -> Result<()> {
        self.skip_ws()?;
        if self.eat(b',') {
            self.skip_ws()
        } else if self.peek() == Some(close) {
            Ok(())
        } else {
            Err(Declined)
        }
    }

    /// `(` followed by `field:`: a struct where any value is allowed (`ron`'s
    /// `handle_any_struct`; a tuple declines).
    fn is_struct_ahead(&self) -> bool {
        let mut probe = Reader { in_value: false, ..*self };
        probe.pos += 1;
        probe.skip_ws().is_ok()
            && probe.identifier().is_ok()
            && probe.skip_ws().is_ok()
            && probe.peek() == Some(b':')
    }
}

/// `[+-]?d+(.d*)?([eE][+-]?d+)?`: what both `ron` and Rust read as this decimal.
fn is_decimal(run: &str) -> bool {
    let b = run.as_bytes();
    let mut i = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let digits = |i: &mut usize| {
        let s = *i;
        while b.get(*i).is_some_and(u8::is_ascii_digit) {
            *i += 1;
        }
        *i - s
    };
    if digits(&mut i) == 0 {
        return false;
    }
    if b.get(i) == Some(&b'.') {
        i += 1;
        digits(&mut i);
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        i += usize::from(matches!(b.get(i), Some(b'+' | b'-')));
        if digits(&mut i) == 0 {
            return false;
        }
    }
    i == b.len()
}

/// Declines every `deserialize_*` the seeds never call.
macro_rules! decline {
    ($($name:ident($($arg:ty),*)),* $(,)?) => {
        $(fn $name<V: Visitor<'de>>(self, $(_: $arg,)* _: V) -> Result<V::Value> {
            Err(Declined)
        })*
    };
}

impl<'de> de::Deserializer<'de> for &mut Reader<'de> {
    type Error = Declined;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        match self.peek().ok_or(Declined)? {
            b'"' => visitor.visit_borrowed_str(self.string()?),
            b'[' => self.deserialize_seq(visitor),
            b'{' => self.map(b'{', b'}', false, visitor),
            b'(' if self.is_struct_ahead() => self.map(b'(', b')', true, visitor),
            b'0'..=b'9' | b'+' | b'-' => {
                let run = self.number_run();
                let (sign, digits) = match run.as_bytes()[0] {
                    b'+' | b'-' => run.split_at(1),
                    _ => ("", run),
                };
                if !digits.is_empty() && digits.len() <= 18 && digits.bytes().all(|c| c.is_ascii_digit()) {
                    // An integer, as `ron`'s `any_num` reads it (visited as the smallest type,
                    // which serde widens to these).
                    let n: u64 = digits.parse().map_err(|_| Declined)?;
                    return match sign {
                        "" => visitor.visit_u64(n),
                        "-" => visitor.visit_i64(-(n as i64)),
                        _ => visitor.visit_i64(n as i64),
                    };
                }
                if !is_decimal(run) {
                    return Err(Declined);
                }
                visitor.visit_f64(run.parse().map_err(|_| Declined)?)
            }
            b't' | b'f' => match self.identifier()? {
                "true" => visitor.visit_bool(true),
                "false" => visitor.visit_bool(false),
                _ => Err(Declined),
            },
            _ => Err(Declined),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        visitor.visit_f64(self.float()?)
    }

    fn deserialize_u32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        let run = self.number_run();
        if run.is_empty() || run.len() > 9 || !run.bytes().all(|c| c.is_ascii_digit()) {
            return Err(Declined);
        }
        visitor.visit_u32(run.parse().map_err(|_| Declined)?)
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        visitor.visit_borrowed_str(self.string()?)
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.deserialize_str(visitor)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        if !self.eat(b'[') {
            return Err(Declined);
        }
        let v = self.nest(|r| visitor.visit_seq(Elements { r, first: true }))?;
        self.skip_ws()?;
        if self.eat(b']') {
            Ok(v)
        } else {
            Err(Declined)
        }
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.begin();
        self.map(b'{', b'}', false, visitor)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value> {
        self.begin();
        self.map(b'(', b')', true, visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value> {
        self.begin();
        self.nest(|r| visitor.visit_enum(Variant { r }))
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        if self.begin() {
            return Err(Declined);
        }
        visitor.visit_borrowed_str(self.identifier()?)
    }

    decline! {
        deserialize_bool(), deserialize_i8(), deserialize_i16(), deserialize_i32(),
        deserialize_i64(), deserialize_u8(), deserialize_u16(), deserialize_u64(),
        deserialize_f32(), deserialize_char(), deserialize_bytes(), deserialize_byte_buf(),
        deserialize_option(), deserialize_unit(), deserialize_unit_struct(&'static str),
        deserialize_newtype_struct(&'static str), deserialize_tuple(usize),
        deserialize_tuple_struct(&'static str, usize), deserialize_ignored_any(),
    }
}

/// The elements of a list.
struct Elements<'a, 'de> {
    r: &'a mut Reader<'de>,
    first: bool,
}

impl<'de> de::SeqAccess<'de> for Elements<'_, 'de> {
    type Error = Declined;
    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>> {
        if !std::mem::replace(&mut self.first, false) {
            self.r.separator(b']')?;
        }
        self.r.skip_ws()?;
        if self.r.peek() == Some(b']') {
            return Ok(None);
        }
        seed.deserialize(&mut *self.r).map(Some)
    }
}

/// The entries of a map or the fields of a struct.
struct Entries<'a, 'de> {
    r: &'a mut Reader<'de>,
    close: u8,
    /// Field names (identifiers, `ron`'s `IdDeserializer`) rather than map keys.
    fields: bool,
    first: bool,
}

impl<'de> de::MapAccess<'de> for Entries<'_, 'de> {
    type Error = Declined;
    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>> {
        if !std::mem::replace(&mut self.first, false) {
            self.r.separator(self.close)?;
        }
        self.r.skip_ws()?;
        if self.r.peek() == Some(self.close) {
            return Ok(None);
        }
        if self.fields {
            seed.deserialize(FieldName { r: &mut *self.r }).map(Some)
        } else {
            seed.deserialize(&mut *self.r).map(Some)
        }
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value> {
        self.r.skip_ws()?;
        if !self.r.eat(b':') {
            return Err(Declined);
        }
        self.r.skip_ws()?;
        self.r.in_value = true;
        let v = seed.deserialize(&mut *self.r);
        self.r.in_value = false;
        v
    }
}

/// A struct's field name: an identifier whatever the seed asks for (`ron`'s `IdDeserializer`
/// reads one for `str`, `identifier` and `any`, and fails for the rest).
struct FieldName<'a, 'de> {
    r: &'a mut Reader<'de>,
}

impl<'de> de::Deserializer<'de> for FieldName<'_, 'de> {
    type Error = Declined;
    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        visitor.visit_borrowed_str(self.r.identifier()?)
    }
    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.deserialize_identifier(visitor)
    }
    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value> {
        self.deserialize_identifier(visitor)
    }
    decline! {
        deserialize_bool(), deserialize_i8(), deserialize_i16(), deserialize_i32(),
        deserialize_i64(), deserialize_u8(), deserialize_u16(), deserialize_u32(),
        deserialize_u64(), deserialize_f32(), deserialize_f64(), deserialize_char(),
        deserialize_string(), deserialize_bytes(), deserialize_byte_buf(), deserialize_option(),
        deserialize_unit(), deserialize_unit_struct(&'static str),
        deserialize_newtype_struct(&'static str), deserialize_seq(), deserialize_tuple(usize),
        deserialize_tuple_struct(&'static str, usize), deserialize_map(),
        deserialize_struct(&'static str, &'static [&'static str]),
        deserialize_enum(&'static str, &'static [&'static str]), deserialize_ignored_any(),
    }
}

/// A component: `Type` or `Type( .. )`.
struct Variant<'a, 'de> {
    r: &'a mut Reader<'de>,
}

impl<'de, 'a> de::EnumAccess<'de> for Variant<'a, 'de> {
    type Error = Declined;
    type Variant = Self;
    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Self)> {
        self.r.skip_ws()?;
        let v = seed.deserialize(&mut *self.r)?;
        Ok((v, self))
    }
}

impl<'de> de::VariantAccess<'de> for Variant<'_, 'de> {
    type Error = Declined;
    fn unit_variant(self) -> Result<()> {
        Ok(())
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, _: T) -> Result<T::Value> {
        Err(Declined)
    }
    fn tuple_variant<V: Visitor<'de>>(self, _: usize, _: V) -> Result<V::Value> {
        Err(Declined)
    }
    fn struct_variant<V: Visitor<'de>>(self, _: &'static [&'static str], visitor: V) -> Result<V::Value> {
        self.r.skip_ws()?;
        self.r.map(b'(', b')', true, visitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_what_both_readers_agree_on() {
        for ok in ["1", "-2", "+3", "1.5", "1.", "1e5", "1e-9", "-2.5E+3", "0.000001"] {
            assert!(is_decimal(ok), "{ok}");
        }
        for no in ["", "-", ".5", "1e", "1e+", "1_000", "1.2.3", "1e5-3", "--1", "1ee5"] {
            assert!(!is_decimal(no), "{no}");
        }
    }
}
