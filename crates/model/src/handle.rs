//! Typed handles to a component's local slots, so that a component names what it reads
//! (`e.across(A)`, `e.through(ROD)`, `e.der(X)`, `Alias::equal(V, ROD.across())`) instead of
//! numbering slots by hand.
//!
//! A component's local slots follow its declarations (see [`crate::component`]): each physical
//! port takes two slots (across, then through), each signal port one, then the own variables.
//! [`slots!`](crate::slots) declares the handles in that same order as constants, so every handle
//! is the slot index itself, fixed when the library is compiled: reading through a handle is one
//! indexed load, with no lookup in the hot loop.
//!
//! ```
//! kirchhoff_model::slots! {
//!     physical A, B, ROD;
//!     var X, V;
//! }
//! assert_eq!((A.across().index(), B.through().index(), ROD.across().index()), (0, 3, 4));
//! assert_eq!((X.slot().index(), V.slot().index()), (6, 7));
//! assert_eq!(ROD.port(), 2);
//! ```

/// One local slot of a component: an across or through variable of a physical port, the value of
/// a signal port, or an own variable. What [`crate::Alias`], [`crate::Start`] and [`crate::View`]
/// refer to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Slot(usize);

impl Slot {
    /// Local slot `index`.
    pub const fn at(index: usize) -> Slot {
        Slot(index)
    }
    /// Its index among the component's local slots.
    pub const fn index(self) -> usize {
        self.0
    }
}

/// A physical port: its across variable in slot `slot`, its through variable (positive into the
/// component) in the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhysicalPort {
    slot: usize,
    port: usize,
}

impl PhysicalPort {
    /// Port number `port` in declaration order, whose first slot is `slot`.
    pub const fn at(slot: usize, port: usize) -> Self {
        PhysicalPort { slot, port }
    }
    /// The across variable (voltage, velocity, angular velocity, pressure).
    pub const fn across(self) -> Slot {
        Slot(self.slot)
    }
    /// The through variable (current, force, torque, volume flow), positive into the component.
    pub const fn through(self) -> Slot {
        Slot(self.slot + 1)
    }
    /// The first slot after this port's (for [`slots!`](crate::slots)' `after`).
    pub const fn next_slot(self) -> usize {
        self.slot + 2
    }
    /// The number of the next port (for [`slots!`](crate::slots)' `after`).
    pub const fn next_port(self) -> usize {
        self.port + 1
    }
    /// Index of the port in [`crate::Component::ports`].
    pub const fn port(self) -> usize {
        self.port
    }
}

/// A signal port (input or output): its value in one slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignalPort {
    slot: usize,
    port: usize,
}

impl SignalPort {
    /// Port number `port` in declaration order, in slot `slot`.
    pub const fn at(slot: usize, port: usize) -> Self {
        SignalPort { slot, port }
    }
    /// The `k`-th signal port after this one, for a row of signal ports declared one after the
    /// other (a sum's inputs `u1 … un`).
    pub const fn offset(self, k: usize) -> Self {
        SignalPort { slot: self.slot + k, port: self.port + k }
    }
    /// Its slot.
    pub const fn slot(self) -> Slot {
        Slot(self.slot)
    }
    /// The first slot after this port's (for [`slots!`](crate::slots)' `after`).
    pub const fn next_slot(self) -> usize {
        self.slot + 1
    }
    /// The number of the next port (for [`slots!`](crate::slots)' `after`).
    pub const fn next_port(self) -> usize {
        self.port + 1
    }
    /// Index of the port in [`crate::Component::ports`] (for [`crate::UnitRule`]).
    pub const fn port(self) -> usize {
        self.port
    }
}

/// One of the component's own variables ([`crate::Component::variables`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OwnVar {
    slot: usize,
}

impl OwnVar {
    /// The variable in slot `slot` (after all port slots).
    pub const fn at(slot: usize) -> Self {
        OwnVar { slot }
    }
    /// The `k`-th variable after this one, for a row of variables (a transfer function's states).
    pub const fn offset(self, k: usize) -> Self {
        OwnVar { slot: self.slot + k }
    }
    /// Its slot.
    pub const fn slot(self) -> Slot {
        Slot(self.slot)
    }
}

impl From<SignalPort> for Slot {
    fn from(s: SignalPort) -> Slot {
        s.slot()
    }
}

impl From<OwnVar> for Slot {
    fn from(v: OwnVar) -> Slot {
        v.slot()
    }
}

/// Declares a component's slot handles as constants, in the order of its declarations: groups of
/// `physical NAME, …;`, `signal NAME, …;` and `var NAME, …;`, the ports exactly as
/// [`crate::Component::ports`] lists them, then the own variables as
/// [`crate::Component::variables`] lists them. `after B;` first continues after port handle `B`
/// declared elsewhere (a partial model's ports).
///
/// ```
/// // SignalVoltageSource: pins p and n, the input v.
/// kirchhoff_model::slots! {
///     physical P, N;
///     signal V;
/// }
/// assert_eq!((N.through().index(), V.slot().index(), V.port()), (3, 4, 2));
/// ```
#[macro_export]
macro_rules! slots {
    (@at ($s:expr, $p:expr);) => {};
    (@at ($s:expr, $p:expr); $kind:ident ; $($rest:tt)*) => {
        $crate::slots!(@at ($s, $p); $($rest)*);
    };
    (@at ($s:expr, $p:expr); physical $name:ident $(, $more:ident)* ; $($rest:tt)*) => {
        const $name: $crate::PhysicalPort = $crate::PhysicalPort::at($s, $p);
        $crate::slots!(@at ($s + 2, $p + 1); physical $($more),* ; $($rest)*);
    };
    (@at ($s:expr, $p:expr); signal $name:ident $(, $more:ident)* ; $($rest:tt)*) => {
        const $name: $crate::SignalPort = $crate::SignalPort::at($s, $p);
        $crate::slots!(@at ($s + 1, $p + 1); signal $($more),* ; $($rest)*);
    };
    (@at ($s:expr, $p:expr); var $name:ident $(, $more:ident)* ; $($rest:tt)*) => {
        const $name: $crate::OwnVar = $crate::OwnVar::at($s);
        $crate::slots!(@at ($s + 1, $p); var $($more),* ; $($rest)*);
    };
    (@at $($bad:tt)*) => {
        compile_error!("slots!: expected groups `physical A, B;`, `signal U;`, `var X;`");
    };
    (after $last:ident; $($decl:tt)*) => {
        $crate::slots!(@at ($last.next_slot(), $last.next_port()); $($decl)*);
    };
    ($($decl:tt)*) => {
        $crate::slots!(@at (0usize, 0usize); $($decl)*);
    };
}
