//! The top level of a model file, `(version: 1, components: {..}, connections: [..], inputs:
//! {..}, outputs: {..}, parameters: [..], simulation: (..))`: each field at most once, `version` required and 1, the others
//! empty or default when absent; each block read by its seed.

use rustc_hash::FxHashSet as HashSet;
use std::fmt;

use serde::de::{DeserializeSeed, Deserializer, MapAccess, Visitor};

use crate::diagnostic::did_you_mean;

use super::components::ComponentsSeed;
use super::context::{Ctx, Key};
use super::inputs::InputsSeed;
use super::outputs::OutputsSeed;
use super::parameters::ParametersSeed;
use super::settings::SettingsSeed;
use super::Raw;

pub(super) struct NetlistSeed<'c>(pub(super) &'c Ctx);

const TOP_FIELDS: &[&str] =
    &["version", "components", "connections", "ports", "inputs", "outputs", "parameters", "simulation"];

impl<'de> DeserializeSeed<'de> for NetlistSeed<'_> {
    type Value = Raw;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Raw, D::Error> {
        d.deserialize_struct("Netlist", TOP_FIELDS, self)
    }
}

impl<'de> Visitor<'de> for NetlistSeed<'_> {
    type Value = Raw;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a netlist `(version: 1, components: {..}, connections: [..], ..)`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Raw, A::Error> {
        let ctx = self.0;
        let mut version = None;
        let mut components = None;
        let mut connections = None;
        let mut outputs = None;
        let mut ports = None;
        let mut inputs = None;
        let mut parameters = None;
        let mut simulation = None;
        let mut seen = HashSet::default();
        while let Some(Key(key)) = map.next_key::<Key>()? {
            if !seen.insert(key.clone()) {
                return Err(ctx.fail("kirchhoff::duplicate_field", format!("`{key}` is given twice"), None));
            }
            match &*key {
                "version" => {
                    let v: u32 = map.next_value()?;
                    if v != 1 {
                        return Err(ctx.fail(
                            "kirchhoff::version",
                            format!("netlist version {v} is not supported"),
                            Some("this Kirchhoff reads `version: 1`".into()),
                        ));
                    }
                    version = Some(v);
                }
                "components" => components = Some(map.next_value_seed(ComponentsSeed(ctx))?),
                "connections" => connections = Some(map.next_value::<Vec<Vec<String>>>()?),
                "outputs" => outputs = Some(map.next_value_seed(OutputsSeed(ctx))?),
                "ports" => ports = Some(map.next_value_seed(OutputsSeed(ctx))?),
                "inputs" => inputs = Some(map.next_value_seed(InputsSeed(ctx))?),
                "parameters" => parameters = Some(map.next_value_seed(ParametersSeed(ctx))?),
                "simulation" => simulation = Some(map.next_value_seed(SettingsSeed(ctx))?),
                other => {
                    let help = did_you_mean(other, TOP_FIELDS.iter().copied())
                        .map(|s| format!("did you mean `{s}`?"))
                        .unwrap_or_else(|| format!("the fields are {}", TOP_FIELDS.join(", ")));
                    return Err(ctx.fail(
                        "kirchhoff::unknown_field",
                        format!("unknown field `{other}`"),
                        Some(help),
                    ));
                }
            }
        }
        let version = version.ok_or_else(|| {
            ctx.fail(
                "kirchhoff::version",
                "missing `version: 1`".into(),
                Some("add `version: 1,` at the top".into()),
            )
        })?;
        Ok(Raw {
            version,
            components: components.unwrap_or_default(),
            connections: connections.unwrap_or_default(),
            outputs: outputs.unwrap_or_default(),
            ports: ports.unwrap_or_default(),
            inputs: inputs.unwrap_or_default(),
            parameters: parameters.unwrap_or_default(),
            simulation: simulation.unwrap_or_default(),
        })
    }
}
