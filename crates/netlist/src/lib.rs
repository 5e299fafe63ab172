//! Kirchhoff's netlist format (RON, `version: 1`) and its parser.
//!
//! ```ron
//! (
//!     version: 1,
//!     components: {
//!         "src": VoltageSource(v: "10 V"),
//!         "r":   Resistor(r: "1 kOhm"),
//!         "c":   Capacitor(c: "1 mF"),
//!         "gnd": Ground,
//!     },
//!     connections: [
//!         ["src.p", "r.p"],
//!         ["r.n", "c.p"],
//!         ["c.n", "src.n", "gnd.p"],   // a list of ports forms one node
//!     ],
//!     outputs: { "v": "c.v" },
//!     simulation: (stop: 5, output_step: "10 ms", rtol: 1e-8),
//! )
//! ```
//!
//! Every error — syntax, unknown type or parameter, wrong unit, non-physical value, duplicate
//! name — is a [`Diagnostic`] pointing at the offending text.
#![warn(missing_docs)]

pub mod diagnostic;
mod parse;
pub mod tokens;

use std::sync::Arc;

pub use diagnostic::{did_you_mean, Diagnostic, SourceFile, Span};
use kirchhoff_model::{ComponentType, Params, Registry};

/// A parsed model file.
#[derive(Debug, Clone)]
pub struct Netlist {
    /// Format version (1).
    pub version: u32,
    /// Components in file order.
    pub components: Vec<ComponentDecl>,
    /// Connections in file order.
    pub connections: Vec<Connection>,
    /// Named outputs in file order.
    pub outputs: Vec<OutputDecl>,
    /// Signals driven from outside (`inputs`), in file order. Each is also a component of type
    /// `Input` named after it, among [`Netlist::components`] (after the file's), connected to its
    /// port among [`Netlist::connections`]: the compiler sees an ordinary component.
    pub inputs: Vec<InputDecl>,
    /// Parameters tunable from outside (`parameters`), in file order (`"all"`: components in
    /// file order, each one's scalar parameters in declaration order).
    pub parameters: Vec<ParamExport>,
    /// Named parameters (`parameters: { "name": ["component.parameter", ..] }`), each setting the
    /// parameters it lists: what a `Submodel` of this file may be given.
    pub parameter_groups: Vec<ParamGroup>,
    /// Ports declared for use as a sub-model (`ports: { "a": "cylinder.a" }`), in file order.
    pub ports: Vec<PortDecl>,
    /// The sub-models this file includes, in file order, each with its own.
    pub submodels: Vec<SubmodelInfo>,
    /// Simulation settings.
    pub simulation: Settings,
    /// The file, for diagnostics.
    pub source: Arc<SourceFile>,
}

/// One component instance.
#[derive(Debug, Clone)]
pub struct ComponentDecl {
    /// Instance name.
    pub name: String,
    /// Its type.
    pub ty: &'static ComponentType,
    /// Resolved parameters (SI).
    pub params: Params,
    /// Span of the name in the file.
    pub span: Span,
}

/// A reference to `component.port`.
#[derive(Debug, Clone, PartialEq)]
pub struct PortRef {
    /// Component name.
    pub component: String,
    /// Port name.
    pub port: String,
    /// Span of the string in the file.
    pub span: Span,
}

/// Ports joined into one node.
#[derive(Debug, Clone)]
pub struct Connection {
    /// The ports (at least two).
    pub ports: Vec<PortRef>,
}

/// A named result column.
#[derive(Debug, Clone)]
pub struct OutputDecl {
    /// Column name.
    pub name: String,
    /// Variable path: `component.variable` or `component.port.variable`.
    pub path: String,
    /// Span of the path string.
    pub span: Span,
}

/// A signal driven from outside the model: `inputs: { "U": "drive.v" }` or
/// `"U": (port: "drive.v", start: "12 V")`. Its value is that of component `name` (an `Input`,
/// whose parameter `start` holds the start value), connected to `port`.
#[derive(Debug, Clone, PartialEq)]
pub struct InputDecl {
    /// The input's name, which is also its component's.
    pub name: String,
    /// The signal input it drives, `component.port` (`"drive.v"`).
    pub port: String,
    /// Span of the name in the file.
    pub span: Span,
}

/// A parameter tunable from outside: `parameters: ["cylinder.bulk_modulus"]` or `"all"`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamExport {
    /// `component.parameter` (`"cylinder.bulk_modulus"`).
    pub path: String,
    /// Its value (SI), kept up to date by [`Netlist::set_parameter`].
    pub value: f64,
    /// Its SI unit as the compiler prints units (`"Pa"`, `"V/m"`), `"1"` when dimensionless or,
    /// for a value of any unit written as a bare number, unknown.
    pub unit: String,
    /// Span of its name (or of `"all"`) in the file.
    pub span: Span,
}

/// A named parameter of a model used as a sub-model: `"bulk_modulus": ["cylinder.bulk_modulus"]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamGroup {
    /// Its name, as a `Submodel(..)` gives it.
    pub name: String,
    /// The `component.parameter` paths it sets, all to the same value.
    pub sets: Vec<String>,
    /// Span of the name.
    pub span: Span,
}

/// A port of a model used as a sub-model: `ports: { "a": "cylinder.a" }`.
#[derive(Debug, Clone, PartialEq)]
pub struct PortDecl {
    /// The name the including model connects to (`plant.a`).
    pub name: String,
    /// The inner port, `component.port`.
    pub target: String,
}

/// One included sub-model, for `kirchhoff check`'s tree.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmodelInfo {
    /// Its flattened name (`plant`, `plant.pump_unit`).
    pub name: String,
    /// Its file as read.
    pub file: String,
    /// Its own sub-models.
    pub children: Vec<SubmodelInfo>,
}

/// Which linear solver IDA uses: `linear_solver` in a model's `simulation` block, `--linear-solver`
/// on the command line (with the feature `clap`, which derives its parser here), and in a run's
/// summary the one used (`Dense` or `Klu`, never `Auto`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// By size.
    ///
    /// Dense LU below the solver's size threshold, KLU from it on.
    Auto,
    /// Dense LU.
    ///
    /// With the exact dense Jacobian.
    Dense,
    /// Sparse KLU.
    ///
    /// KLU sparse LU with the exact sparse Jacobian.
    Klu,
}

/// The settings of a run: read from a model file's `simulation` block ([`parse`]), overridden by
/// the command line, checked by [`Settings::check`], and handed to the solver (which wraps them in
/// its options with what only a running process has: the interrupt flag, the chatter guard).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Start time [s].
    pub start: f64,
    /// Stop time [s].
    pub stop: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Output interval [s]; `None` writes every internal step.
    pub output_step: Option<f64>,
    /// Largest step IDA may take [s].
    pub max_step: Option<f64>,
    /// Linear solver.
    pub linear_solver: LinearSolver,
    /// Which unknowns IDA's local error test covers.
    pub error_control: ErrorControl,
    /// Whether an absolute pressure below zero is allowed (a warning, once per pressure) rather
    /// than the end of the run (`negative_pressure: "warn"`; default `"error"`).
    pub allow_negative_pressure: bool,
}

/// Which unknowns IDA's local error test covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorControl {
    /// Every unknown (safe default: interpolated outputs of algebraic variables stay accurate).
    All,
    /// Only the states (differential unknowns): larger steps when algebraic unknowns follow the
    /// states smoothly; their outputs between steps are interpolated without error control.
    States,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            start: 0.0,
            stop: 1.0,
            rtol: 1e-6,
            atol: 1e-8,
            output_step: None,
            max_step: None,
            linear_solver: LinearSolver::Auto,
            error_control: ErrorControl::All,
            allow_negative_pressure: false,
        }
    }
}

/// The most output rows a run may ask for, `(stop − start)/output_step`. A row holds the time and
/// every output, at least two fields of 13 to 19 characters: 10⁸ rows are several gigabytes of
/// CSV, and the solver stops at each. A smaller `output_step` is a typing error, not a wish.
pub const MAX_OUTPUT_ROWS: f64 = 1e8;

/// The most steps a `max_step` may force, `(stop − start)/max_step`. A step of the smallest model
/// (one unknown) takes about 2.6 µs here, so 10⁹ forced steps are about 45 minutes of solving
/// for nothing larger than a single RC circuit, and steps that small (below 10⁻⁹ of the run)
/// approach the resolution of the times themselves.
pub const MAX_FORCED_STEPS: f64 = 1e9;

/// A run setting that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct BadSetting {
    /// The setting at fault, as a model file writes it (`output_step`).
    pub key: &'static str,
    /// The other settings the condition involves (`stop` and `start` for a too-small output step).
    pub with: &'static [&'static str],
    /// What is wrong, naming the setting.
    pub message: String,
}

impl Settings {
    /// Checks that a run with these settings can be made: finite times with `stop` after `start`,
    /// finite positive tolerances, and output and maximal steps that are finite, positive and not
    /// so small against the run that it could not end ([`MAX_OUTPUT_ROWS`],
    /// [`MAX_FORCED_STEPS`]). The parser applies it to a model file's settings and the command
    /// line to the settings its options override, so that both refuse the same values.
    pub fn check(&self) -> Result<(), BadSetting> {
        let bad = |key, with, message| Err(BadSetting { key, with, message });
        for (key, v) in [("start", self.start), ("stop", self.stop)] {
            if !v.is_finite() {
                return bad(key, &[], format!("`{key}` must be a finite time, got {v}"));
            }
        }
        if self.stop <= self.start {
            return bad(
                "stop",
                &["start"],
                format!("`stop` ({} s) must be after `start` ({} s)", self.stop, self.start),
            );
        }
        for (key, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(key, &[], format!("`{key}` must be a finite number > 0, got {v}"));
            }
        }
        let length = self.stop - self.start;
        let steps = [
            ("output_step", self.output_step, MAX_OUTPUT_ROWS, "write", "rows"),
            ("max_step", self.max_step, MAX_FORCED_STEPS, "force", "steps"),
        ];
        for (key, step, most, verb, what) in steps {
            let Some(h) = step else { continue };
            if !(h > 0.0 && h.is_finite()) {
                return bad(key, &[], format!("`{key}` must be a finite time > 0, got {h}"));
            }
            if length / h > most {
                return bad(
                    key,
                    &["stop", "start"],
                    format!(
                        "`{key}` ({h:e} s) would {verb} {:.1e} {what} from {} s to {} s, more than the \
                         {most:e} a run may {verb}: it must be at least {:e} s",
                        length / h,
                        self.start,
                        self.stop,
                        length / most
                    ),
                );
            }
        }
        Ok(())
    }
}

/// Parses a model file's text. `name` is the path shown in diagnostics.
pub fn parse(name: &str, text: &str, registry: Registry) -> Result<Netlist, Diagnostic> {
    parse::parse(SourceFile::new(name, text), registry)
}

impl Netlist {
    /// The declaration of component `name`.
    pub fn component(&self, name: &str) -> Option<&ComponentDecl> {
        self.components.iter().find(|c| c.name == name)
    }

    /// Applies `--set component.parameter=value` (value: SI number or string with unit).
    pub fn set_parameter(&mut self, assignment: &str) -> Result<(), Diagnostic> {
        let (path, value) = assignment.split_once('=').ok_or_else(|| {
            bad_override(format!("`--set {assignment}`: expected component.parameter=value"))
        })?;
        let what = format!("`--set {assignment}`");
        let (k, param, spec) = self.scalar_parameter(path.trim(), &what)?;
        let (v, dim) =
            parse::scalar_from_text(value.trim(), spec).map_err(|m| bad_override(format!("{what}: {m}")))?;
        let decl = &mut self.components[k];
        // A bare number keeps the unit the file gave the value; one with a unit replaces it.
        let set = match dim {
            Some(_) => decl.params.set_with_dim(param, v, dim),
            None => decl.params.set(param, v),
        };
        set.map_err(|m| bad_override(format!("{what}: {m}")))?;
        self.refresh_export(k, param);
        Ok(())
    }

    /// Sets parameter `path` (`component.parameter`) to `value` in SI, checked like a value in
    /// the file; the unit the file gave the value is kept. For callers that hold numbers, not
    /// text (an FMU's `fmi2SetReal`, a sweep).
    pub fn set_parameter_si(&mut self, path: &str, value: f64) -> Result<(), Diagnostic> {
        let what = format!("`{path}` = {value}");
        let (k, param, _) = self.scalar_parameter(path, &what)?;
        self.components[k].params.set(param, value).map_err(|m| bad_override(format!("{what}: {m}")))?;
        self.refresh_export(k, param);
        Ok(())
    }

    /// The value (SI) of scalar parameter `path` (`component.parameter`), checked as
    /// [`Netlist::set_parameter_si`] checks a path: an unknown component or parameter, or a list
    /// parameter, is an error that says so.
    pub fn parameter_si(&self, path: &str) -> Result<f64, Diagnostic> {
        let what = format!("`{path}`");
        let (k, param, spec) = self.scalar_parameter(path, &what)?;
        if spec.kind != kirchhoff_model::Kind::Scalar {
            return Err(bad_override(format!("{what}: `{param}` is a list of values, not one number")));
        }
        Ok(self.components[k].params.get(param))
    }

    /// The component index, the parameter's name and its spec for `path`, or the error `what`
    /// (the assignment as the user wrote it) explains.
    fn scalar_parameter<'p>(
        &self,
        path: &'p str,
        what: &str,
    ) -> Result<(usize, &'p str, &'static kirchhoff_model::ParamSpec), Diagnostic> {
        let (comp, param) = path
            .rsplit_once('.')
            .ok_or_else(|| bad_override(format!("{what}: expected component.parameter=value")))?;
        let Some(k) = self.components.iter().position(|c| c.name == comp) else {
            let mut d = bad_override(format!("{what}: no component `{comp}` in the model"));
            if let Some(s) = did_you_mean(comp, self.components.iter().map(|c| c.name.as_str())) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            return Err(d);
        };
        let ty = self.components[k].ty;
        let Some(spec) = ty.params.iter().find(|s| s.name == param) else {
            let mut d = bad_override(format!("{what}: {} `{comp}` has no parameter `{param}`", ty.name));
            if let Some(s) = did_you_mean(param, ty.params.iter().map(|s| s.name)) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            return Err(d);
        };
        Ok((k, param, spec))
    }

    /// Brings the exported parameter of component `k` named `param`, if it is one, up to date.
    fn refresh_export(&mut self, k: usize, param: &str) {
        let decl = &self.components[k];
        for e in &mut self.parameters {
            if e.path.rsplit_once('.') == Some((decl.name.as_str(), param)) {
                (e.value, e.unit) = parse::exported_value(decl, param);
            }
        }
    }
}

fn bad_override(message: String) -> Diagnostic {
    Diagnostic::new("kirchhoff::bad_override", message)
}

#[cfg(test)]
mod tests {
    /// The bounds of `Settings::check`: exactly 10⁸ rows and 10⁹ forced steps are allowed, one
    /// more refused, each naming the setting and the ones it depends on.
    #[test]
    fn settings_check_bounds_rows_and_forced_steps() {
        let s = crate::Settings { start: 1.0, stop: 3.0, ..Default::default() };
        let with = |output_step, max_step| crate::Settings { output_step, max_step, ..s.clone() };
        assert_eq!(with(Some(2e-8), Some(2e-9)).check(), Ok(()));
        let rows = with(Some(2e-8 * (1.0 - 1e-9)), None).check().unwrap_err();
        assert_eq!((rows.key, rows.with), ("output_step", &["stop", "start"][..]));
        let steps = with(None, Some(2e-9 * (1.0 - 1e-9))).check().unwrap_err();
        assert_eq!(steps.key, "max_step");
        assert!(steps.message.contains("it must be at least 2e-9 s"), "{}", steps.message);
        let nan = crate::Settings { rtol: f64::NAN, ..s.clone() }.check().unwrap_err();
        assert_eq!(nan.key, "rtol");
        let back = crate::Settings { stop: 1.0, ..s.clone() }.check().unwrap_err();
        assert_eq!((back.key, back.with), ("stop", &["start"][..]));
    }
}
