//! The library as a model file sees it: component types by name, each with its documentation,
//! its parameters and a constructor. Depends on [`crate::component`] and [`crate::param`]; neither
//! depends on it.

use crate::component::Model;
use crate::param::{Default, Kind, ParamSpec, Params};

/// A component type in the library: its documentation, parameters and constructor.
pub struct ComponentType {
    /// Type name as written in model files (`Resistor`).
    pub name: &'static str,
    /// Domain folder in the library (`electrical`).
    pub domain: &'static str,
    /// One line.
    pub summary: &'static str,
    /// Equations in words.
    pub doc: &'static str,
    /// Parameters.
    pub params: &'static [ParamSpec],
    /// Builds an instance; `Err` explains a violated cross-parameter condition.
    pub build: fn(&Params) -> Result<Box<dyn Model>, String>,
}

impl ComponentType {
    /// An instance for the documentation: the defaults, and an example for each required value
    /// ([`Params::defaults_or_examples`]; where the component needs them ordered, as a
    /// saturation's `min < max`, the required scalars descending in declaration order instead).
    pub fn example(&self) -> Result<Box<dyn Model>, String> {
        (self.build)(&Params::defaults_or_examples(self.params)).or_else(|e| {
            let mut p = Params::defaults_or_examples(self.params);
            let required =
                self.params.iter().filter(|s| s.default == Default::Required && s.kind == Kind::Scalar);
            let n = required.clone().count();
            for (k, s) in required.enumerate() {
                p.set(s.name, (n - k) as f64)?;
            }
            (self.build)(&p).map_err(|_| e)
        })
    }
}

impl std::fmt::Debug for ComponentType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComponentType").field("name", &self.name).finish()
    }
}

/// The set of component types a model file may use.
pub type Registry = &'static [&'static ComponentType];
