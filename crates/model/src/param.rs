//! Parameters: declared with a unit, a default where one is sensible and a validity check; given
//! in a model file as SI numbers or strings with units.

use crate::units::{Dimension, Unit};

/// What values a parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// Any finite value.
    Finite,
    /// `> 0`.
    Positive,
    /// `>= 0`.
    NonNegative,
    /// `lo <= v <= hi`.
    Range(f64, f64),
}

impl Check {
    /// `Err` with an explanation when `v` is not admissible.
    pub fn check(self, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("{v} is not a finite number"));
        }
        match self {
            Check::Finite => Ok(()),
            Check::Positive if v > 0.0 => Ok(()),
            Check::Positive => Err(format!("must be > 0, got {v}")),
            Check::NonNegative if v >= 0.0 => Ok(()),
            Check::NonNegative => Err(format!("must be >= 0, got {v}")),
            Check::Range(lo, hi) if (lo..=hi).contains(&v) => Ok(()),
            Check::Range(lo, hi) => Err(format!("must be in [{lo}, {hi}], got {v}")),
        }
    }
    /// Short text for documentation.
    pub fn describe(self) -> String {
        match self {
            Check::Finite => String::new(),
            Check::Positive => "> 0".into(),
            Check::NonNegative => ">= 0".into(),
            Check::Range(lo, hi) => format!("in [{lo}, {hi}]"),
        }
    }
}

/// Default of a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Default {
    /// Must be given.
    Required,
    /// A scalar default (SI).
    Scalar(f64),
    /// A list default (SI).
    List(&'static [f64]),
}

/// Scalar or list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One number.
    Scalar,
    /// A list of numbers (table breakpoints, polynomial coefficients, signs).
    List,
}

/// A parameter declaration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name as written in the model file.
    pub name: &'static str,
    /// Expected SI unit (`"m^3/rad"`, `"Pa"`, `"1"`), or `"any"` for signal values of any unit.
    pub unit: &'static str,
    /// Scalar or list.
    pub kind: Kind,
    /// Default.
    pub default: Default,
    /// Validity check applied to every value.
    pub check: Check,
    /// One line for the documentation.
    pub doc: &'static str,
}

impl ParamSpec {
    /// A required scalar.
    pub const fn required(name: &'static str, unit: &'static str, check: Check, doc: &'static str) -> Self {
        ParamSpec { name, unit, kind: Kind::Scalar, default: Default::Required, check, doc }
    }
    /// A scalar with a default.
    pub const fn with_default(
        name: &'static str,
        unit: &'static str,
        default: f64,
        check: Check,
        doc: &'static str,
    ) -> Self {
        ParamSpec { name, unit, kind: Kind::Scalar, default: Default::Scalar(default), check, doc }
    }
    /// A list, required or with a default.
    pub const fn list(
        name: &'static str,
        unit: &'static str,
        default: Option<&'static [f64]>,
        check: Check,
        doc: &'static str,
    ) -> Self {
        let default = match default {
            Some(d) => Default::List(d),
            None => Default::Required,
        };
        ParamSpec { name, unit, kind: Kind::List, default, check, doc }
    }
}

/// A resolved parameter value (SI).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// One number.
    Scalar(f64),
    /// A list.
    List(Vec<f64>),
}

/// The resolved parameters of one component instance, in the order of its type's specs.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    specs: &'static [ParamSpec],
    values: Vec<Value>,
    /// For parameters of unit `"any"` written with a unit somewhere: the parameter's index and
    /// the dimension of each of its values (`None` for a bare number, whose unit is not known).
    /// Empty (no allocation) for most components.
    dims: Vec<(usize, Box<[Option<Dimension>]>)>,
    /// Bit `i`: parameter `i` was written in the file (or set with `--set`), not defaulted.
    given: u64,
}

impl Params {
    /// Parameters from values in spec order (values of unit `"any"` of unknown dimension).
    pub fn new(specs: &'static [ParamSpec], values: Vec<Value>) -> Self {
        assert_eq!(specs.len(), values.len(), "one value per parameter spec");
        Params { specs, values, dims: Vec::new(), given: 0 }
    }
    /// Records that parameter `name` was written in the file rather than defaulted.
    pub fn mark_given(&mut self, name: &str) {
        self.mark_given_at(self.index(name));
    }
    /// [`Params::mark_given`] of the parameter at index `i` of the specs.
    pub fn mark_given_at(&mut self, i: usize) {
        if i < 64 {
            self.given |= 1 << i;
        }
    }
    /// The scalar values written in the file (or set), not defaulted.
    pub fn given_scalars(&self) -> impl Iterator<Item = f64> + '_ {
        self.values.iter().enumerate().filter(move |(i, _)| *i < 64 && self.given >> i & 1 == 1).filter_map(
            |(_, v)| match v {
                Value::Scalar(x) => Some(*x),
                Value::List(_) => None,
            },
        )
    }
    /// Records the dimensions a parameter of unit `"any"` was written with, one per value.
    pub fn set_dims(&mut self, name: &str, dims: Vec<Option<Dimension>>) {
        let i = self.index(name);
        self.dims.retain(|d| d.0 != i);
        if dims.iter().any(Option::is_some) {
            self.dims.push((i, dims.into_boxed_slice()));
        }
    }
    /// Dimensions of every value of parameter `name` (see [`Params::dim`]).
    pub fn dims(&self, name: &str) -> Vec<Option<Dimension>> {
        let n = match &self.values[self.index(name)] {
            Value::Scalar(_) => 1,
            Value::List(l) => l.len(),
        };
        (0..n).map(|k| self.dim(name, k)).collect()
    }
    /// Dimension of value `k` of parameter `name` as a multiplying factor (a gain, a weight): as
    /// [`Params::dim`], except that a bare `1` or `-1` is a pure sign and dimensionless.
    pub fn factor_dim(&self, name: &str, k: usize) -> Option<Dimension> {
        let i = self.index(name);
        let v = match &self.values[i] {
            Value::Scalar(v) => Some(*v),
            Value::List(l) => l.get(k).copied(),
        };
        self.dim(name, k).or_else(|| (v.map(f64::abs) == Some(1.0)).then_some(Dimension::NONE))
    }
    /// Dimension of value `k` of parameter `name`: the declared unit's, or for a parameter of
    /// unit `"any"` the one it was written with (`None`: a bare number, dimension unknown).
    pub fn dim(&self, name: &str, k: usize) -> Option<Dimension> {
        let i = self.index(name);
        match self.specs[i].unit {
            "any" => self.dims.iter().find(|d| d.0 == i).and_then(|d| d.1.get(k).copied().flatten()),
            u => Unit::parse(u).ok().map(|u| u.dim),
        }
    }
    /// All defaults; required scalars take a representative admissible value (used for docs).
    pub fn defaults_or_examples(specs: &'static [ParamSpec]) -> Self {
        let values = specs
            .iter()
            .map(|s| match (s.default, s.kind) {
                (Default::Scalar(v), _) => Value::Scalar(v),
                (Default::List(l), _) => Value::List(l.to_vec()),
                (Default::Required, Kind::Scalar) => Value::Scalar(1.0),
                (Default::Required, Kind::List) => Value::List(vec![0.0, 1.0]),
            })
            .collect();
        Params { specs, values, dims: Vec::new(), given: 0 }
    }
    fn index(&self, name: &str) -> usize {
        self.specs
            .iter()
            .position(|s| s.name == name)
            .unwrap_or_else(|| panic!("component asked for undeclared parameter `{name}`"))
    }
    /// Scalar parameter `name` (SI). Panics if the component asks for a name it did not declare:
    /// that is a library bug, not a user error.
    pub fn get(&self, name: &str) -> f64 {
        match &self.values[self.index(name)] {
            Value::Scalar(v) => *v,
            Value::List(l) => panic!("parameter `{name}` is a list of {} values", l.len()),
        }
    }
    /// [`Params::get`] for a parameter expected at index `i` of the specs (looked for by name
    /// when it is not there): one comparison instead of a search, for components built from
    /// their specs in order.
    pub fn get_at(&self, i: usize, name: &str) -> f64 {
        let i = match self.specs.get(i) {
            // The same literal is usually the same address: no string comparison then.
            Some(s) if std::ptr::eq(s.name, name) || s.name == name => i,
            _ => self.index(name),
        };
        match &self.values[i] {
            Value::Scalar(v) => *v,
            Value::List(l) => panic!("parameter `{name}` is a list of {} values", l.len()),
        }
    }
    /// List parameter `name` (SI).
    pub fn list(&self, name: &str) -> &[f64] {
        match &self.values[self.index(name)] {
            Value::List(l) => l,
            Value::Scalar(_) => panic!("parameter `{name}` is a scalar"),
        }
    }
    /// Replaces a scalar value (for `--set`), checking it.
    pub fn set(&mut self, name: &str, v: f64) -> Result<(), String> {
        let Some(i) = self.specs.iter().position(|s| s.name == name) else {
            return Err(format!("no parameter `{name}`"));
        };
        if self.specs[i].kind != Kind::Scalar {
            return Err(format!("parameter `{name}` is a list"));
        }
        self.specs[i].check.check(v).map_err(|e| format!("`{name}` {e}"))?;
        self.values[i] = Value::Scalar(v);
        self.mark_given(name);
        Ok(())
    }
    /// [`Params::set`] for a value written with dimension `dim` (`None`: a bare number).
    pub fn set_with_dim(&mut self, name: &str, v: f64, dim: Option<Dimension>) -> Result<(), String> {
        self.set(name, v)?;
        if self.specs[self.index(name)].unit == "any" {
            self.set_dims(name, vec![dim]);
        }
        Ok(())
    }
    /// The specs.
    pub fn specs(&self) -> &'static [ParamSpec] {
        self.specs
    }
}

/// A scalar [`ParamSpec`]: required with four arguments, defaulted with a fifth (used by
/// [`parameters!`](crate::parameters)).
#[doc(hidden)]
#[macro_export]
macro_rules! param_spec {
    ($name:expr, $unit:expr, $check:expr, $doc:expr) => {
        $crate::ParamSpec::required($name, $unit, $check, $doc)
    };
    ($name:expr, $unit:expr, $check:expr, $doc:expr, $default:expr) => {
        $crate::ParamSpec::with_default($name, $unit, $default, $check, $doc)
    };
}

/// Declares a component whose fields are its scalar parameters, once: the struct (each field
/// documented with its unit), `PARAMS` (the [`ParamSpec`]s for its [`crate::ComponentType`], field
/// names as parameter names, in declaration order), `from_params` (the struct from resolved
/// parameters) and `LAW` (its equations in words, for the `doc` of its type and appended to the
/// struct's documentation).
///
/// Each parameter is `name: "SI unit", check, "doc"`, with `, default value` when it has one.
///
/// ```
/// use kirchhoff_model::{Check, Params};
/// kirchhoff_model::parameters! {
///     /// Ideal capacitor.
///     law: "c·dv/dt = i; v(0) = v0";
///     pub struct Capacitor {
///         c: "F", Check::Positive, "capacitance";
///         v0: "V", Check::Finite, "initial voltage", default 0.0;
///     }
/// }
/// let p = Params::defaults_or_examples(Capacitor::PARAMS);
/// let c = Capacitor::from_params(&p);
/// assert_eq!((c.c, c.v0, Capacitor::PARAMS[1].name), (1.0, 0.0, "v0"));
/// ```
#[macro_export]
macro_rules! parameters {
    (
        $(#[$attr:meta])*
        law: $law:literal;
        $vis:vis struct $name:ident {
            $($field:ident : $unit:literal, $check:expr, $doc:literal $(, default $default:expr)?;)*
        }
    ) => {
        $(#[$attr])*
        ///
        #[doc = concat!("**Equations:** ", $law)]
        ///
        /// # Parameters
        $(#[doc = concat!("- `", stringify!($field), "` [", $unit, "]: ", $doc)])*
        $vis struct $name {
            $(
                #[doc = concat!($doc, " [", $unit, "]")]
                pub $field: f64,
            )*
        }

        impl $name {
            /// The equations in words.
            pub const LAW: &'static str = $law;
            /// The parameters, one per field.
            pub const PARAMS: &'static [$crate::ParamSpec] = &[
                $($crate::param_spec!(stringify!($field), $unit, $check, $doc $(, $default)?),)*
            ];
            /// The component from its resolved parameters.
            pub fn from_params(p: &$crate::Params) -> Self {
                // The fields are the specs in order: each is looked for at its own index first.
                let mut k = 0;
                let mut next = |name: &str| {
                    let v = p.get_at(k, name);
                    k += 1;
                    v
                };
                $name { $($field: next(stringify!($field)),)* }
            }
        }
    };
}

/// Declares a component struct whose fields are not simply its parameters (a band, a table, the
/// domain it serves) together with `LAW`, its equations in words: written once, for the `doc` of
/// its [`crate::ComponentType`] and appended to the struct's documentation, as
/// [`parameters!`](crate::parameters) does for a struct of scalar parameters.
///
/// ```
/// kirchhoff_model::with_law! {
///     /// Gain block.
///     law: "y = k·u";
///     pub struct Gain {
///         k: f64,
///     }
/// }
/// assert_eq!(Gain::LAW, "y = k·u");
/// ```
#[macro_export]
macro_rules! with_law {
    (
        $(#[$attr:meta])*
        law: $law:literal;
        $vis:vis struct $name:ident;
    ) => {
        $(#[$attr])*
        ///
        #[doc = concat!("**Equations:** ", $law)]
        $vis struct $name;

        impl $name {
            /// The equations in words.
            pub const LAW: &'static str = $law;
        }
    };
    (
        $(#[$attr:meta])*
        law: $law:literal;
        $vis:vis struct $name:ident { $($fields:tt)* }
    ) => {
        $(#[$attr])*
        ///
        #[doc = concat!("**Equations:** ", $law)]
        $vis struct $name { $($fields)* }

        impl $name {
            /// The equations in words.
            pub const LAW: &'static str = $law;
        }
    };
}
