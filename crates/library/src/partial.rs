//! Partial models: what many components repeat, written once, the way the Modelica Standard
//! Library's `OnePort` and `PartialTwoFlange` serve every two-pin and two-flange element. A
//! component then adds only its law.

use kirchhoff_model::{Alias, Direction, Domain, Eval, PhysicalPort, Port, Scalar};

/// A flow-through two-port: two physical ports of one domain, declared first (`a` then `b`, or
/// the pins `p` then `n`); what enters at `a` leaves at `b`, so the through variable of `b` is an
/// alias of minus that of `a` and costs the solver nothing.
pub mod two_port {
    use super::*;

    /// The first port (`a`, or the pin `p`).
    pub const A: PhysicalPort = PhysicalPort::at(0, 0);
    /// The second port (`b`, or the pin `n`).
    pub const B: PhysicalPort = PhysicalPort::at(2, 1);

    /// The two ports, named and documented.
    pub fn ports(
        domain: Domain,
        a: (&'static str, &'static str),
        b: (&'static str, &'static str),
    ) -> Vec<Port> {
        vec![Port::physical(a.0, domain, a.1), Port::physical(b.0, domain, b.1)]
    }
    /// `b.through = −a.through`: the flow entering at `a` leaves at `b`.
    pub fn flow_through() -> Alias {
        Alias::opposite(B.through(), A.through())
    }
    /// The across drop `a − b` (the voltage `p.v − n.v`, the pressure drop `a.p − b.p`).
    pub fn drop<S: Scalar>(e: &Eval<S>) -> S {
        e.across(A) - e.across(B)
    }
}

/// A mode with two values switched by one surface: crossing it upwards (`Rising`) sets one value,
/// downwards (`Falling`) the other, each transition with its name (a check valve's open/close,
/// an end stop's contact/release, a maximum's choice of input).
#[derive(Clone, Copy, Debug)]
pub struct Toggle {
    /// Mode set, and the event's name, when the surface rises through zero.
    pub rising: (i32, &'static str),
    /// Mode set, and the event's name, when it falls through zero.
    pub falling: (i32, &'static str),
}

impl Toggle {
    /// Mode 1 (`on`) above the surface, mode 0 (`off`) below.
    pub const fn on_off(on: &'static str, off: &'static str) -> Self {
        Toggle { rising: (1, on), falling: (0, off) }
    }
    /// The mode for a surface value `g`: the rising side's for `g > 0`, the other's otherwise.
    pub fn mode_of(&self, g: f64) -> i32 {
        if g > 0.0 {
            self.rising.0
        } else {
            self.falling.0
        }
    }
    /// The surface crossed in direction `dir`: switch `mode` if it is on the other side, and say
    /// what happened; `None` if the mode already agrees ([`kirchhoff_model::Component::on_surface`]).
    pub fn switch(&self, dir: Direction, mode: &mut i32) -> Option<&'static str> {
        let (from, (to, name)) = match dir {
            Direction::Rising => (self.falling.0, self.rising),
            Direction::Falling => (self.rising.0, self.falling),
        };
        (*mode == from).then(|| {
            *mode = to;
            name
        })
    }
}
