//! Electrical components. Pins carry voltage `v` [V] and current `i` [A], positive into the pin.

pub mod capacitor;
pub mod ground;
pub mod inductor;
pub mod motor;
pub mod resistor;
pub mod signal_voltage;
pub mod sources;
pub mod switching;

pub use capacitor::{Capacitor, CAPACITOR};
pub use ground::{Ground, GROUND};
pub use inductor::{Inductor, INDUCTOR};
pub use resistor::{Resistor, RESISTOR};
pub use sources::{CurrentSource, VoltageSource, CURRENT_SOURCE, VOLTAGE_SOURCE};

use crate::partial::two_port::{self, A as P};
use kirchhoff_model::{Domain, Port, View};

/// The two pins `p` and `n` of a two-pin component ([`two_port`]).
fn two_pins() -> Vec<Port> {
    two_port::ports(Domain::Electrical, ("p", "positive pin"), ("n", "negative pin"))
}

/// `i`, the current from `p` to `n` through a two-pin component: another name for `p.i`.
fn current_view() -> View {
    View::new("i", "A", "current from p to n through the component (= p.i = −n.i)", P.through())
}

/// The two-pin plumbing (the electrical `OnePort`): pins `p` and `n`, the current entering `p`
/// leaves through `n`, and `i` names it.
macro_rules! two_pin {
    () => {
        fn ports(&self) -> Vec<kirchhoff_model::Port> {
            $crate::electrical::two_pins()
        }
        fn aliases(&self) -> Vec<kirchhoff_model::Alias> {
            vec![$crate::partial::two_port::flow_through()]
        }
        fn views(&self) -> Vec<kirchhoff_model::View> {
            vec![$crate::electrical::current_view()]
        }
    };
}
pub(crate) use two_pin;
