//! A flow-through two-port: two physical ports of one domain, declared first (`a` then `b`, or
//! the pins `p` then `n`); what enters at `a` leaves at `b`, so the through variable of `b` is an
//! alias of minus that of `a` and costs the solver nothing.

use kirchhoff_model::{Alias, Domain, Eval, PhysicalPort, Port, Scalar};

/// The first port (`a`, or the pin `p`).
pub const A: PhysicalPort = PhysicalPort::at(0, 0);
/// The second port (`b`, or the pin `n`).
pub const B: PhysicalPort = PhysicalPort::at(2, 1);

/// The two ports, named and documented.
pub fn ports(domain: Domain, a: (&'static str, &'static str), b: (&'static str, &'static str)) -> Vec<Port> {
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
