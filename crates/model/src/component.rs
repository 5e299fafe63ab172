//! The component contract: what every library component declares and computes.
//!
//! A component has *local slots*, numbered in this order: for each port in declaration order, a
//! physical port takes two slots (across, then through), a signal port one slot (its value); then
//! the component's own variables. A component names its slots with the typed handles of
//! [`crate::handle`] (declared with [`crate::slots!`]), which are the slot indices themselves, fixed
//! at compile time: its residuals read them through an [`Eval`] with no lookup in the hot path.

use crate::handle::{OwnVar, PhysicalPort, SignalPort, Slot};
use crate::param::Params;
use crate::scalar::{Dual, DualV, Pattern, Scalar};
use crate::units::{Dimension, Unit};

/// A physical domain, or causal signals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// Voltage [V] / current [A].
    Electrical,
    /// Angular velocity [rad/s] / torque [N·m].
    Rotational,
    /// Velocity [m/s] / force [N].
    Translational,
    /// Absolute pressure [Pa] / volume flow [m³/s].
    Hydraulic,
    /// A causal real value: one writer, any number of readers.
    Signal,
}

impl Domain {
    /// Lower-case name as used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Electrical => "electrical",
            Domain::Rotational => "rotational",
            Domain::Translational => "translational",
            Domain::Hydraulic => "hydraulic",
            Domain::Signal => "signal",
        }
    }
    /// Name and SI unit of the across variable.
    pub fn across(self) -> (&'static str, &'static str) {
        match self {
            Domain::Electrical => ("v", "V"),
            Domain::Rotational => ("w", "rad/s"),
            Domain::Translational => ("v", "m/s"),
            Domain::Hydraulic => ("p", "Pa"),
            Domain::Signal => ("value", "1"),
        }
    }
    /// Name and SI unit of the through variable (positive into the component).
    pub fn through(self) -> Option<(&'static str, &'static str)> {
        match self {
            Domain::Electrical => Some(("i", "A")),
            Domain::Rotational => Some(("tau", "N*m")),
            Domain::Translational => Some(("f", "N")),
            Domain::Hydraulic => Some(("q", "m^3/s")),
            Domain::Signal => None,
        }
    }
}

/// Direction of a signal port; physical ports are acausal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Causality {
    /// Physical port: across and through variables.
    Acausal,
    /// Signal read by the component. `default` is used when the port is left unconnected.
    Input {
        /// Value of an unconnected input; `None` makes the connection mandatory.
        default: Option<f64>,
    },
    /// Signal written by the component (one of its equations defines it).
    Output,
}

/// A port declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Port {
    /// Name, unique within the component (`p`, `n`, `shaft`, `a`).
    pub name: &'static str,
    /// Domain.
    pub domain: Domain,
    /// Signal direction, or acausal.
    pub causality: Causality,
    /// One line for the documentation.
    pub doc: &'static str,
}

impl Port {
    /// A physical port.
    pub fn physical(name: &'static str, domain: Domain, doc: &'static str) -> Self {
        Port { name, domain, causality: Causality::Acausal, doc }
    }
    /// A signal input that must be connected.
    pub fn input(name: &'static str, doc: &'static str) -> Self {
        Port { name, domain: Domain::Signal, causality: Causality::Input { default: None }, doc }
    }
    /// A signal input with a value used when unconnected.
    pub fn input_or(name: &'static str, default: f64, doc: &'static str) -> Self {
        Port { name, domain: Domain::Signal, causality: Causality::Input { default: Some(default) }, doc }
    }
    /// A signal output.
    pub fn output(name: &'static str, doc: &'static str) -> Self {
        Port { name, domain: Domain::Signal, causality: Causality::Output, doc }
    }
    /// Number of local slots the port takes.
    pub fn slots(&self) -> usize {
        if self.domain == Domain::Signal {
            1
        } else {
            2
        }
    }
}

/// A component's own variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// Name (`x`, `v`, `i`, `p`).
    pub name: &'static str,
    /// SI unit, for output headers and documentation.
    pub unit: &'static str,
    /// One line for the documentation.
    pub doc: &'static str,
}

impl Var {
    /// Declares a variable.
    pub fn new(name: &'static str, unit: &'static str, doc: &'static str) -> Self {
        Var { name, unit, doc }
    }
}

/// Another name for one of the component's local slots (`i` for the inductor's `p.i`): documented
/// and addressable as an output like a variable, but not an unknown of its own, so it costs the
/// solver nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// Name, unique among the component's ports and variables.
    pub name: &'static str,
    /// SI unit, for output headers and documentation.
    pub unit: &'static str,
    /// One line for the documentation, saying which slot it names.
    pub doc: &'static str,
    /// The local slot it names.
    pub slot: usize,
}

impl View {
    /// Names local slot `slot`.
    pub fn new(name: &'static str, unit: &'static str, doc: &'static str, slot: impl Into<Slot>) -> Self {
        View { name, unit, doc, slot: slot.into().index() }
    }
}

/// Initial value of a slot: `fixed` values are initial conditions (for differential unknowns),
/// others are guesses for the consistent-initialisation solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// Local slot.
    pub slot: usize,
    /// Value (SI).
    pub value: f64,
    /// Whether this is a required initial condition rather than a guess.
    pub fixed: bool,
}

impl Start {
    /// The initial condition `slot(t0) = value`.
    pub fn fixed(slot: impl Into<Slot>, value: f64) -> Self {
        Start { slot: slot.into().index(), value, fixed: true }
    }
    /// A guess `value` for `slot`, for the consistent-initialisation solve.
    pub fn guess(slot: impl Into<Slot>, value: f64) -> Self {
        Start { slot: slot.into().index(), value, fixed: false }
    }
}

/// An equation the compiler eliminates instead of solving: `slot = sign·other` or `slot = value`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Alias {
    /// `a = sign · b` for two local slots.
    Slots {
        /// Left slot.
        a: usize,
        /// Right slot.
        b: usize,
        /// +1 or −1.
        sign: f64,
    },
    /// `a = value`.
    Const {
        /// Slot.
        a: usize,
        /// Constant value.
        value: f64,
    },
}

impl Alias {
    /// `a = b`.
    pub fn equal(a: impl Into<Slot>, b: impl Into<Slot>) -> Self {
        Alias::Slots { a: a.into().index(), b: b.into().index(), sign: 1.0 }
    }
    /// `a = −b`.
    pub fn opposite(a: impl Into<Slot>, b: impl Into<Slot>) -> Self {
        Alias::Slots { a: a.into().index(), b: b.into().index(), sign: -1.0 }
    }
    /// `a = value`.
    pub fn constant(a: impl Into<Slot>, value: f64) -> Self {
        Alias::Const { a: a.into().index(), value }
    }
}

/// Read access to a component's local slots during residual evaluation, through the handles of
/// [`crate::handle`]: each handle is a local slot index, so a read is one indexed load.
pub struct Eval<'a, S> {
    /// Time [s].
    pub t: f64,
    x: &'a [S],
    dx: &'a [S],
    port_slot: &'a [u16],
    var_base: usize,
    modes: &'a [i32],
}

impl<'a, S: Scalar> Eval<'a, S> {
    /// Builds an evaluation view. `port_slot[k]` is the first slot of port `k`; variables start at
    /// `var_base`.
    pub fn new(
        t: f64,
        x: &'a [S],
        dx: &'a [S],
        port_slot: &'a [u16],
        var_base: usize,
        modes: &'a [i32],
    ) -> Self {
        Eval { t, x, dx, port_slot, var_base, modes }
    }
    /// Value of local slot `s`.
    #[inline]
    pub fn value(&self, s: Slot) -> S {
        self.x[s.index()]
    }
    /// Time derivative of local slot `s`.
    #[inline]
    pub fn rate(&self, s: Slot) -> S {
        self.dx[s.index()]
    }
    /// Across variable of physical port `p`.
    #[inline]
    pub fn across(&self, p: PhysicalPort) -> S {
        debug_assert_eq!(
            self.port_slot[p.port()] as usize,
            p.across().index(),
            "handle of port {}",
            p.port()
        );
        self.x[p.across().index()]
    }
    /// Time derivative of the across variable of port `p`.
    #[inline]
    pub fn der_across(&self, p: PhysicalPort) -> S {
        self.dx[p.across().index()]
    }
    /// Through variable of physical port `p`, positive into the component.
    #[inline]
    pub fn through(&self, p: PhysicalPort) -> S {
        self.x[p.through().index()]
    }
    /// Time derivative of the through variable of port `p`.
    #[inline]
    pub fn der_through(&self, p: PhysicalPort) -> S {
        self.dx[p.through().index()]
    }
    /// Value of signal port `p` (input or output).
    #[inline]
    pub fn signal(&self, p: SignalPort) -> S {
        debug_assert_eq!(self.port_slot[p.port()] as usize, p.slot().index(), "handle of port {}", p.port());
        self.x[p.slot().index()]
    }
    /// Time derivative of signal port `p` (for a block whose output is a state).
    #[inline]
    pub fn dsignal(&self, p: SignalPort) -> S {
        self.dx[p.slot().index()]
    }
    /// Own variable `v`.
    #[inline]
    pub fn var(&self, v: OwnVar) -> S {
        debug_assert!(v.slot().index() >= self.var_base, "handle of an own variable in a port slot");
        self.x[v.slot().index()]
    }
    /// Time derivative of own variable `v`.
    #[inline]
    pub fn der(&self, v: OwnVar) -> S {
        self.dx[v.slot().index()]
    }
    /// Discrete mode `k` (set by events).
    #[inline]
    pub fn mode(&self, k: usize) -> i32 {
        self.modes[k]
    }
}

/// A relation between the dimensions of a component's signal ports, from which the compiler
/// infers the unit of every signal (for output headers and plots) and finds signals whose units
/// contradict each other: `Σ power·dim(port) = dim`, dimensions multiplied as exponent vectors.
/// Ports are indices into [`Component::ports`].
#[derive(Clone, Debug, PartialEq)]
pub struct UnitRule {
    /// `(port, power)` terms.
    pub terms: Vec<(usize, i8)>,
    /// Their product's dimension.
    pub dim: Dimension,
}

impl UnitRule {
    /// `port` has dimension `dim`.
    pub fn is(port: usize, dim: Dimension) -> Self {
        UnitRule { terms: vec![(port, 1)], dim }
    }
    /// `dim(y) = factor · dim(u)`; no rule when the factor's dimension is unknown.
    pub fn scaled(y: usize, u: usize, factor: Option<Dimension>) -> Option<Self> {
        factor.map(|dim| UnitRule { terms: vec![(y, 1), (u, -1)], dim })
    }
    /// `dim(y) = dim(u)`.
    pub fn same(y: usize, u: usize) -> Self {
        UnitRule { terms: vec![(y, 1), (u, -1)], dim: Dimension::NONE }
    }
    /// `port` has the unit of the values of parameters `names` written with one (a source's
    /// levels, a table's values).
    pub fn values_of(port: usize, params: &Params, names: &[&str]) -> Vec<Self> {
        names.iter().flat_map(|n| params.dims(n)).flatten().map(|d| UnitRule::is(port, d)).collect()
    }
    /// The dimension of an SI unit string known to the library (`"V"`, `"m^3/s"`).
    pub fn dim_of(unit: &str) -> Dimension {
        Unit::parse(unit).map_or(Dimension::NONE, |u| u.dim)
    }
}

/// What kind of limit of a component's physics a surface is ([`Component::limit`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    /// Beyond it the component's law means nothing (a chamber or gas volume reaching zero, the
    /// base of a fractional power going negative): always an error.
    Hard,
    /// An absolute pressure going negative: an error unless the run allows negative pressures
    /// (then a warning, once per surface).
    Pressure,
}

/// Which way a surface crossed zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From negative to positive.
    Rising,
    /// From positive to negative.
    Falling,
}

impl Direction {
    /// `+1` or `-1`.
    pub fn sign(self) -> i32 {
        match self {
            Direction::Rising => 1,
            Direction::Falling => -1,
        }
    }
}

/// The contract every component fulfils. All methods but the residual are called at compile time
/// or at events; [`Component::residuals`] is the hot path and is generic over the scalar so the
/// same code gives values, exact Jacobian columns and sparsity.
///
/// Residuals and surfaces switch only on modes (and time), never by branching on the values of
/// their slots: within a mode they are smooth. The compiler relies on it when it reads their
/// structure from one evaluation per mode combination, and when it recognises rows that are
/// affine with constant coefficients (checked at random points and times in every mode) and
/// evaluates those as dot products.
pub trait Component: Send + Sync {
    /// Ports, in slot order.
    fn ports(&self) -> Vec<Port>;
    /// Own variables, in slot order after the ports.
    fn variables(&self) -> Vec<Var> {
        Vec::new()
    }
    /// Other names for some of the local slots (see [`View`]), addressable like variables.
    fn views(&self) -> Vec<View> {
        Vec::new()
    }
    /// One short description per residual equation, in order (used in diagnostics).
    fn equations(&self) -> Vec<&'static str>;
    /// Equations eliminated by the compiler rather than solved.
    fn aliases(&self) -> Vec<Alias> {
        Vec::new()
    }
    /// Initial values and guesses.
    fn starts(&self) -> Vec<Start> {
        Vec::new()
    }
    /// How the units of the signal ports relate (given the instance's parameters, which carry
    /// the units they were written with). Default: nothing is known.
    fn unit_rules(&self, _params: &Params) -> Vec<UnitRule> {
        Vec::new()
    }
    /// Residuals `r[k] = 0`, one per entry of [`Component::equations`].
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S])
    where
        Self: Sized;

    /// Number of discrete modes (each an `i32`).
    fn n_modes(&self) -> usize {
        0
    }
    /// Every value each mode can take, for the union sparsity pattern (default `{0, 1}`).
    fn mode_values(&self, _mode: usize) -> Vec<i32> {
        vec![0, 1]
    }
    /// Modes at the start, from the initial guesses (time events at or before `t` already applied).
    fn init_modes(&self, _e: &Eval<f64>, _modes: &mut [i32]) {}
    /// Names of the zero-crossing surfaces.
    fn surfaces(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// Surface values (smooth within the current modes). Generic like [`Component::residuals`],
    /// so that the compiler can find which slots the surfaces read.
    fn surface_values<S: Scalar>(&self, _e: &Eval<S>, _g: &mut [S])
    where
        Self: Sized,
    {
    }
    /// A surface crossed zero: update the modes. Returns a short name of what happened (`"open"`),
    /// or `None` if the crossing changes nothing in the current modes.
    ///
    /// Unless [`Component::modes_follow_sides`] says otherwise, the solver also calls it after
    /// every re-initialisation with the side each surface is on (`Rising` for a positive value,
    /// `Falling` for a negative one), to choose the modes from the consistent values: a component
    /// whose mode already agrees with that side must return `None`, one whose mode disagrees
    /// switches (a step that jumps across a whole band).
    fn on_surface(
        &self,
        _surface: usize,
        _dir: Direction,
        _e: &Eval<f64>,
        _modes: &mut [i32],
    ) -> Option<&'static str> {
        None
    }
    /// Whether the modes are a function of the sides the surfaces are on, so that the solver may
    /// choose them from the values (after a restart, and to check a switch one step later; see
    /// [`Component::on_surface`]). Not so for a component whose modes remember how they were
    /// entered (an end stop: contact begins when the penetration rises through zero and ends when
    /// the contact force falls through zero, so just after release the penetration is still
    /// positive): such a component switches only at crossings. Default: true.
    fn modes_follow_sides(&self) -> bool {
        true
    }
    /// Whether surface `surface` is a limit of the component's physics rather than a mode switch
    /// (a chamber's volume, an absolute pressure, the base of a fractional power): it must stay
    /// positive, and the run stops with an error naming the component and the surface where it
    /// falls through zero (or at the start, where it is negative). Its component is never asked
    /// to switch on it. Default: no surface is a limit.
    fn limit(&self, _surface: usize) -> Option<Limit> {
        None
    }
    /// Mode `mode` at value `value` in words, for reports of the modes in force (`"open"`,
    /// `"at max"`, `"before the step"`). Default: none (the value is shown).
    fn mode_text(&self, _mode: usize, _value: i32) -> Option<String> {
        None
    }
    /// Whether the compiler must leave the component's rows to IDA as they are: never substitute
    /// an unknown from them, never merge or fold them into dot products or constants. For
    /// components that stand for something outside the model — an input that a linearizer
    /// perturbs or an FMU importer sets — whose values must stay visible in IDA's unknowns and
    /// rows. Default: false.
    fn opaque(&self) -> bool {
        false
    }
    /// For an input whose value an FMU importer or a caller sets between steps (the netlist's
    /// `inputs`): takes the new value (SI) and returns true. Returns false, changing nothing,
    /// for every other component. Such a component is [`Component::opaque`], so that its row
    /// stays in IDA's system and the new value is seen at the next evaluation. Default: false.
    fn set_input(&mut self, _value: f64) -> bool {
        false
    }
    /// Times at which the component switches by itself (steps, table breakpoints), sorted.
    fn time_events(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Time event `k` of [`Component::time_events`] is reached: update the modes. Returns a name.
    fn on_time_event(&self, _k: usize, _modes: &mut [i32]) -> &'static str {
        "time"
    }
}

/// Object-safe residual entry points, implemented for every [`Component`].
pub trait Residuals {
    /// Values.
    fn residuals_f64(&self, e: &Eval<f64>, r: &mut [f64]);
    /// Directional derivatives.
    fn residuals_dual(&self, e: &Eval<Dual>, r: &mut [Dual]);
    /// Several directional derivatives at once.
    fn residuals_dualv(&self, e: &Eval<DualV>, r: &mut [DualV]);
    /// Structure.
    fn residuals_pattern(&self, e: &Eval<Pattern>, r: &mut [Pattern]);
    /// Surface values.
    fn surfaces_f64(&self, e: &Eval<f64>, g: &mut [f64]);
    /// Which slots the surfaces read.
    fn surfaces_pattern(&self, e: &Eval<Pattern>, g: &mut [Pattern]);
}

impl<T: Component> Residuals for T {
    fn residuals_f64(&self, e: &Eval<f64>, r: &mut [f64]) {
        self.residuals(e, r)
    }
    fn residuals_dual(&self, e: &Eval<Dual>, r: &mut [Dual]) {
        self.residuals(e, r)
    }
    fn residuals_dualv(&self, e: &Eval<DualV>, r: &mut [DualV]) {
        self.residuals(e, r)
    }
    fn residuals_pattern(&self, e: &Eval<Pattern>, r: &mut [Pattern]) {
        self.residuals(e, r)
    }
    fn surfaces_f64(&self, e: &Eval<f64>, g: &mut [f64]) {
        self.surface_values(e, g)
    }
    fn surfaces_pattern(&self, e: &Eval<Pattern>, g: &mut [Pattern]) {
        self.surface_values(e, g)
    }
}

/// A component instance as the compiler holds it.
pub trait Model: Component + Residuals {}
impl<T: Component + Residuals> Model for T {}
