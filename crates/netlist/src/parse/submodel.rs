//! `Submodel(file: "parts/plant.ron", name: value, ..)` in `components`: a model file used as
//! one component. The seed reads the file's path and the values given to the parameters it
//! declares; `flatten` reads the file and puts its components in the including netlist.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, Visitor};

use super::context::{Ctx, Feed, Key};

/// The type name that marks a sub-model.
pub(super) const SUBMODEL: &str = "Submodel";

/// A sub-model as written: its file (relative to the including file) and the values given to
/// the parameters it declares, as text (`"7e8 Pa"`, or a number written out).
#[derive(Debug)]
pub(super) struct RawSub {
    pub(super) file: String,
    pub(super) args: Vec<(String, String)>,
}

pub(super) struct SubSeed<'c> {
    pub(super) ctx: &'c Ctx,
    pub(super) name: &'c str,
}

impl<'de> Visitor<'de> for SubSeed<'_> {
    type Value = RawSub;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a sub-model `Submodel(file: \"parts/plant.ron\", ..)`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawSub, A::Error> {
        let ctx = self.ctx;
        let mut file = None;
        let mut args: Vec<(String, String)> = Vec::new();
        while let Some(Key(key)) = map.next_key::<Key>()? {
            // Keep the outline's value hints in step with the values read.
            ctx.values.borrow_mut().as_mut().and_then(Feed::next);
            let ArgText(v) = map.next_value()?;
            if key == "file" {
                file = Some(v);
            } else if args.iter().any(|(k, _)| *k == key) {
                return Err(ctx.fail(
                    "kirchhoff::duplicate_parameter",
                    format!("parameter `{key}` is given twice"),
                    None,
                ));
            } else {
                args.push((key.into_owned(), v));
            }
        }
        let file = file.ok_or_else(|| {
            ctx.fail(
                "kirchhoff::missing_parameter",
                format!("sub-model `{}` needs `file: \"path.ron\"`", self.name),
                Some("the path is relative to this file".into()),
            )
        })?;
        Ok(RawSub { file, args })
    }
}

/// A string or a number, as text.
struct ArgText(String);

impl<'de> serde::Deserialize<'de> for ArgText {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<ArgText, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ArgText;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a string with a unit or a number")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<ArgText, E> {
                Ok(ArgText(s.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ArgText, E> {
                Ok(ArgText(format!("{v:e}")))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ArgText, E> {
                Ok(ArgText(v.to_string()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ArgText, E> {
                Ok(ArgText(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}
