//! The `components` block: unique, valid names, each mapped to a type of the registry with its
//! parameters (`Ground` or `Resistor(r: "1 kOhm")`). A parameter must be one of the type's, given
//! at most once, its value read by the value seed; missing ones take their defaults or fail;
//! the type's own check (`ComponentType::build`) runs on the result.

use rustc_hash::FxHashSet as HashSet;
use std::fmt;

use kirchhoff_model::units::Dimension;
use kirchhoff_model::{ComponentType, Params, Value};
use serde::de::{self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, VariantAccess, Visitor};

use crate::diagnostic::did_you_mean;

use super::context::{Anchor, Ctx, Feed, Key};
use super::submodel::{RawSub, SubSeed, SUBMODEL};
use super::value::{Owner, ValueSeed};

pub(super) struct ComponentsSeed<'c>(pub(super) &'c Ctx);

impl<'de> DeserializeSeed<'de> for ComponentsSeed<'_> {
    type Value = Vec<(String, Parsed)>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for ComponentsSeed<'_> {
    type Value = Vec<(String, Parsed)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of component names to components, `{ \"r1\": Resistor(r: \"1 kOhm\"), .. }`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let ctx = self.0;
        let mut out: Vec<(String, Parsed)> = Vec::new();
        // A set, not a scan of `out`: a scan made parsing quadratic (27 s for 100,000 components).
        let mut seen: HashSet<String> = HashSet::default();
        while let Some(name) = map.next_key::<String>()? {
            if !seen.insert(name.clone()) {
                return Err(ctx.fail_at(
                    "kirchhoff::duplicate_component",
                    format!("duplicate component name `{name}`"),
                    Some("component names must be unique; rename one of them".into()),
                    Anchor::FirstDefinition(name),
                ));
            }
            if name.is_empty() || name.contains('.') || name.chars().any(char::is_whitespace) {
                return Err(ctx.fail(
                    "kirchhoff::bad_name",
                    format!("`{name}` is not a valid component name"),
                    Some("use letters, digits and `_`, without dots or spaces".into()),
                ));
            }
            let parsed = map.next_value_seed(ComponentSeed { ctx, name: &name })?;
            out.push((name, parsed));
        }
        Ok(out)
    }
}

struct ComponentSeed<'c> {
    ctx: &'c Ctx,
    name: &'c str,
}

/// One entry of `components`: a component of the registry, or a sub-model.
pub(super) enum Parsed {
    /// A component type with its parameters.
    Leaf(&'static ComponentType, Params),
    /// `Submodel(file: .., ..)`.
    Sub(RawSub),
}

impl<'de> DeserializeSeed<'de> for ComponentSeed<'_> {
    type Value = Parsed;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_enum("Component", &[], self)
    }
}

impl<'de> Visitor<'de> for ComponentSeed<'_> {
    type Value = Parsed;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a component such as `Resistor(r: \"1 kOhm\")`")
    }
    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        let ctx = self.ctx;
        let (Key(type_name), variant): (Key, _) = data.variant()?;
        if type_name == SUBMODEL {
            ctx.parens.borrow_mut().as_mut().and_then(Feed::next);
            return Ok(Parsed::Sub(variant.struct_variant(&[], SubSeed { ctx, name: self.name })?));
        }
        let Some(ty) = ctx.types.get(&*type_name).copied() else {
            let help = match did_you_mean(&type_name, ctx.registry.iter().map(|t| t.name)) {
                Some(s) => format!("did you mean `{s}`? (`kirchhoff components` lists them all)"),
                None => "`kirchhoff components` lists the component types".into(),
            };
            return Err(ctx.fail(
                "kirchhoff::unknown_component_type",
                format!("unknown component type `{type_name}` for `{}`", self.name),
                Some(help),
            ));
        };
        let has_parens = ctx.parens.borrow_mut().as_mut().and_then(Feed::next).unwrap_or(true);
        let params = if has_parens {
            variant.struct_variant(&[], ParamsSeed { ctx, ty, name: self.name })?
        } else {
            variant.unit_variant()?;
            ParamsSeed { ctx, ty, name: self.name }.finish(vec![None; ty.params.len()])?
        };
        if let Err(m) = (ty.build)(&params) {
            return Err(ctx.fail(
                "kirchhoff::invalid_parameters",
                format!("{} `{}`: {m}", ty.name, self.name),
                None,
            ));
        }
        Ok(Parsed::Leaf(ty, params))
    }
}

struct ParamsSeed<'c> {
    ctx: &'c Ctx,
    ty: &'static ComponentType,
    name: &'c str,
}

impl<'de> Visitor<'de> for ParamsSeed<'_> {
    type Value = Params;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the parameters of {}", self.ty.name)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Params, A::Error> {
        let ctx = self.ctx;
        let specs = self.ty.params;
        let mut values: Vec<Option<Value>> = vec![None; specs.len()];
        let mut dims: Vec<(usize, Vec<Option<Dimension>>)> = Vec::new();
        while let Some(Key(key)) = map.next_key::<Key>()? {
            let Some(i) = specs.iter().position(|s| s.name == key) else {
                let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
                let help = match did_you_mean(&key, names.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`? {} takes: {}", self.ty.name, names.join(", ")),
                    None => format!("{} takes: {}", self.ty.name, names.join(", ")),
                };
                return Err(ctx.fail(
                    "kirchhoff::unknown_parameter",
                    format!("{} has no parameter `{key}` (in `{}`)", self.ty.name, self.name),
                    Some(help),
                ));
            };
            if values[i].is_some() {
                return Err(ctx.fail(
                    "kirchhoff::duplicate_parameter",
                    format!("parameter `{key}` is given twice"),
                    None,
                ));
            }
            let owner = Owner::Component(self.ty.name, self.name);
            ctx.dims.borrow_mut().clear();
            values[i] = Some(map.next_value_seed(ValueSeed { ctx, spec: &specs[i], owner })?);
            if specs[i].unit == "any" && ctx.dims.borrow().iter().any(Option::is_some) {
                dims.push((i, std::mem::take(&mut *ctx.dims.borrow_mut())));
            }
        }
        let mut params = self.finish(values)?;
        for (i, d) in dims {
            params.set_dims(specs[i].name, d);
        }
        Ok(params)
    }
}

impl ParamsSeed<'_> {
    /// Fills defaults; errors for missing required parameters.
    fn finish<E: de::Error>(&self, values: Vec<Option<Value>>) -> Result<Params, E> {
        let ctx = self.ctx;
        let specs = self.ty.params;
        let mut out = Vec::with_capacity(specs.len());
        // Which parameters the file gives, by index (only the first 64 are recorded).
        let given = values
            .iter()
            .take(64)
            .enumerate()
            .filter(|(_, v)| v.is_some())
            .fold(0u64, |m, (i, _)| m | 1 << i);
        for (spec, v) in specs.iter().zip(values) {
            let v = match (v, spec.default) {
                (Some(v), _) => v,
                (None, kirchhoff_model::param::Default::Scalar(d)) => Value::Scalar(d),
                (None, kirchhoff_model::param::Default::List(d)) => Value::List(d.to_vec()),
                (None, kirchhoff_model::param::Default::Required) => {
                    return Err(ctx.fail_at(
                        "kirchhoff::missing_parameter",
                        format!(
                            "{} `{}` needs parameter `{}` [{}]",
                            self.ty.name, self.name, spec.name, spec.unit
                        ),
                        Some(format!("add `{}: ..` [{}]: {}", spec.name, spec.unit, spec.doc)),
                        Anchor::TypeOf(self.name.to_string()),
                    ))
                }
            };
            out.push(v);
        }
        let mut params = Params::new(specs, out);
        for i in (0..specs.len().min(64)).filter(|&i| given >> i & 1 == 1) {
            params.mark_given_at(i);
        }
        Ok(params)
    }
}
