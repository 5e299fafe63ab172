//! Kirchhoff models as FMI 2.0 FMUs (Model Exchange and Co-Simulation).
//!
//! | module | what it holds |
//! |---|---|
//! | `variables` | the FMU's variables and value references, from the netlist's interface and the compiled states |
//! | `structure` | the outputs' and derivatives' dependencies, from the compiler's pattern |
//! | `description` | `modelDescription.xml`, the GUID |
//! | `archive` | the `.fmu` zip file |
//! | `instance` | one instance behind the C functions: FMI's state machine, Co-Simulation |
//! | `me` | Model Exchange: derivatives from the states, the event iteration |
//!
//! The C functions themselves (`fmi2Instantiate` and the rest) are in `kirchhoff-fmi`, the
//! shared object every FMU carries; this crate has no `unsafe`.
#![warn(missing_docs)]

mod archive;
mod description;
mod instance;
mod me;
mod structure;
mod variables;

pub use archive::{export, model_identifier, Exported};
pub use description::{escape, guid, model_description, Header, Kinds};
pub use instance::{EventInfo, Instance, Interface, Message, Phase, MODEL_FILE, WRONG_STATE};
pub use structure::{dependencies, Dependencies};
pub use variables::{Role, Variable, Variables};
