//! The `simulation` block to [`Settings`]: known settings only, times and tolerances read by the
//! value seed (with units), the solver choices as their names; `stop` required; then
//! `Settings::check`, its error pointing at the setting at fault and those it depends on.

use std::fmt;

use kirchhoff_model::{ParamSpec, Value};
use serde::de::{DeserializeSeed, Deserializer, MapAccess, Visitor};

use crate::diagnostic::did_you_mean;
use crate::{LinearSolver, Settings};

use super::context::{Anchor, Ctx, Key};
use super::value::{Owner, ValueSeed};

pub(super) struct SettingsSeed<'c>(pub(super) &'c Ctx);

const SETTINGS_FIELDS: &[&str] = &[
    "start",
    "stop",
    "rtol",
    "atol",
    "output_step",
    "max_step",
    "linear_solver",
    "error_control",
    "negative_pressure",
];

impl<'de> DeserializeSeed<'de> for SettingsSeed<'_> {
    type Value = Settings;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Settings, D::Error> {
        d.deserialize_struct("Simulation", SETTINGS_FIELDS, self)
    }
}

static TIME: ParamSpec = ParamSpec::required("time", "s", kirchhoff_model::Check::Finite, "time");
static POS_TIME: ParamSpec =
    ParamSpec::required("time", "s", kirchhoff_model::Check::Positive, "time interval");
static TOL: ParamSpec = ParamSpec::required("tolerance", "1", kirchhoff_model::Check::Positive, "tolerance");

impl<'de> Visitor<'de> for SettingsSeed<'_> {
    type Value = Settings;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("simulation settings `(stop: 2, output_step: \"1 ms\", rtol: 1e-6)`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Settings, A::Error> {
        let ctx = self.0;
        let mut s = Settings::default();
        let mut stop = None;
        while let Some(Key(key)) = map.next_key::<Key>()? {
            let spec = match &*key {
                "start" | "stop" => &TIME,
                "output_step" | "max_step" => &POS_TIME,
                "rtol" | "atol" => &TOL,
                "error_control" => {
                    s.error_control = match map.next_value::<String>()?.as_str() {
                        "all" => crate::ErrorControl::All,
                        "states" => crate::ErrorControl::States,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!("`error_control` must be \"all\" or \"states\", not \"{other}\""),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                "negative_pressure" => {
                    s.allow_negative_pressure = match map.next_value::<String>()?.as_str() {
                        "error" => false,
                        "warn" => true,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!("`negative_pressure` must be \"error\" or \"warn\", not \"{other}\""),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                "linear_solver" => {
                    s.linear_solver = match map.next_value::<String>()?.as_str() {
                        "auto" => LinearSolver::Auto,
                        "dense" => LinearSolver::Dense,
                        "klu" => LinearSolver::Klu,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!(
                                    "`linear_solver` must be \"auto\", \"dense\" or \"klu\", not \"{other}\""
                                ),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                other => {
                    let help = did_you_mean(other, SETTINGS_FIELDS.iter().copied())
                        .map(|x| format!("did you mean `{x}`?"))
                        .unwrap_or_else(|| format!("the settings are {}", SETTINGS_FIELDS.join(", ")));
                    return Err(ctx.fail(
                        "kirchhoff::unknown_setting",
                        format!("unknown simulation setting `{other}`"),
                        Some(help),
                    ));
                }
            };
            let v = match map.next_value_seed(ValueSeed { ctx, spec, owner: Owner::Setting(&key) })? {
                Value::Scalar(v) => v,
                Value::List(_) => unreachable!("scalar spec"),
            };
            match &*key {
                "start" => s.start = v,
                "stop" => stop = Some(v),
                "output_step" => s.output_step = Some(v),
                "max_step" => s.max_step = Some(v),
                "rtol" => s.rtol = v,
                _ => s.atol = v,
            }
        }
        s.stop = stop.ok_or_else(|| {
            ctx.fail(
                "kirchhoff::missing_setting",
                "simulation settings need `stop`".into(),
                Some("e.g. `simulation: (stop: 2)`".into()),
            )
        })?;
        s.check().map_err(|b| {
            ctx.fail_at(
                "kirchhoff::bad_setting",
                format!("setting {}", b.message),
                None,
                Anchor::Setting { key: b.key, with: b.with },
            )
        })?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use crate::parse::testing::{at, error, labels, BASE};

    #[test]
    fn settings_errors_do_not_claim_a_component() {
        let text = BASE.replace("simulation: (stop: 1)", "simulation: (stop: -2, start: 0)");
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::bad_setting");
        let text = BASE.replace("simulation: (stop: 1)", r#"simulation: (stop: 1, output_step: "0 s")"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::non_physical");
        assert!(d.message.starts_with("setting `output_step` must be > 0"), "{}", d.message);
    }

    #[test]
    fn regression_setting_errors_name_the_setting() {
        // The shared spec of time intervals is called `time`; the message must say `max_step`.
        let text = BASE.replace("simulation: (stop: 1)", "simulation: (stop: 1, max_step: -1)");
        let d = error(&text);
        assert_eq!(d.message, "setting `max_step` must be > 0, got -1 [s]");
        assert_eq!(labels(&d)[0].0, at(&text, "-1)"));
    }
}
