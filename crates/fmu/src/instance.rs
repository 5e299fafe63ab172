//! One FMU instance behind the C functions: the FMI 2.0 state machine, the parameters and
//! inputs set from outside, and the model run as Model Exchange or Co-Simulation.
//!
//! Every method checks that it is called in a state where FMI 2.0 allows it and returns an
//! error in words otherwise; the C boundary logs it and returns `fmi2Error`. Nothing here is
//! `unsafe`.
//!
//! - **Co-Simulation** runs [`kirchhoff_solver::Session`]: IDA inside, events located within
//!   the step exactly as `simulate` locates them; an input that changed at a communication point
//!   restarts the run there, as a time event does.
//! - **Model Exchange** gives the importer's integrator the states IDA would integrate (the
//!   differential unknowns); the derivatives and the algebraic unknowns are solved from
//!   `F(t, y, ẏ) = 0` at every call ([`kirchhoff_solver::Consistency`]); the event indicators are
//!   the switching surfaces; `fmi2NewDiscreteStates` switches the modes of the surfaces that
//!   changed sign since the last completed step, and applies the time events due.

use std::path::Path;

use kirchhoff_compiler::Dae;
use kirchhoff_netlist::Netlist;
use kirchhoff_solver::{Options, Session};

use crate::description::{guid, Kinds};
use crate::me::{crossing, Me};
use crate::variables::{Role, Variables};

/// Which interface an instance runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// Model Exchange.
    ModelExchange,
    /// Co-Simulation.
    CoSimulation,
}

/// Where the instance is in FMI 2.0's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` (or `fmi2Reset`).
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Model Exchange: event mode.
    Event,
    /// Model Exchange: continuous-time mode.
    Continuous,
    /// Co-Simulation: stepping.
    Stepping,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an error: only `fmi2Terminate`, `fmi2Reset`, `fmi2FreeInstance` and getters remain.
    Error,
}

/// What `fmi2NewDiscreteStates` reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    /// Another event iteration is needed.
    pub new_discrete_states_needed: bool,
    /// The model asks to end the simulation.
    pub terminate_simulation: bool,
    /// The states' values jumped (never: a mode switch keeps the states).
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if there is one.
    pub next_event_time: Option<f64>,
}

/// A message for the importer's logger: its category and text.
pub type Message = (&'static str, String);

/// The running model.
enum Core {
    Cs(Box<Session>),
    Me(Box<Me>),
}

/// One instance (see the module documentation).
pub struct Instance {
    /// The name the importer gave it.
    pub name: String,
    interface: Interface,
    base: Netlist,
    /// The variables, in value-reference order.
    pub vars: Variables,
    params: Vec<f64>,
    inputs: Vec<f64>,
    /// Inputs set since the last step (Co-Simulation).
    inputs_changed: bool,
    phase: Phase,
    start: f64,
    stop: Option<f64>,
    tolerance: Option<f64>,
    core: Option<Core>,
    /// Parameters or inputs changed since the core was built (initialisation mode).
    dirty: bool,
    /// Messages for the importer's logger, taken by the C boundary after each call.
    pub messages: Vec<Message>,
}

/// The words of every error for a call in a state where FMI 2.0 does not allow it: such a call
/// leaves the instance's state as it was (any other error puts it in its error state).
pub const WRONG_STATE: &str = "is not allowed in state";

/// The file an FMU carries its model in, under `resources/`.
pub const MODEL_FILE: &str = "model.ron";

impl Instance {
    /// Instantiates the model in `resources` (the FMU's unpacked `resources/` folder), checking
    /// that `guid` is the one the archive's description gives.
    pub fn new(
        name: &str,
        interface: Interface,
        guid_asked: &str,
        resources: &Path,
    ) -> Result<Instance, String> {
        let file = resources.join(MODEL_FILE);
        let text =
            std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        let kinds = [Kinds::Both, Kinds::ModelExchange, Kinds::CoSimulation];
        if !kinds.iter().any(|&k| guid(&text, k) == guid_asked) {
            return Err(format!(
                "GUID {guid_asked} is not this FMU's: its model file {} was changed or belongs to another FMU",
                file.display()
            ));
        }
        let base = kirchhoff_netlist::parse(&file.display().to_string(), &text, kirchhoff_library::REGISTRY)
            .map_err(|d| d.to_string())?;
        let dae = kirchhoff_compiler::compile(&base).map_err(|d| d.to_string())?;
        let vars = Variables::new(&base, &dae)?;
        let params = base.parameters.iter().map(|p| p.value).collect();
        let inputs = vars
            .all
            .iter()
            .filter(|v| matches!(v.role, Role::Input { .. }))
            .map(|v| v.start.unwrap_or(0.0))
            .collect();
        Ok(Instance {
            name: name.to_string(),
            interface,
            start: base.simulation.start,
            base,
            vars,
            params,
            inputs,
            inputs_changed: false,
            phase: Phase::Instantiated,
            stop: None,
            tolerance: None,
            core: None,
            dirty: true,
            messages: Vec::new(),
        })
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The interface it runs.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    fn expect(&self, allowed: &[Phase], what: &str) -> Result<(), String> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!("{what} {WRONG_STATE} {:?}", self.phase))
        }
    }

    fn expect_interface(&self, interface: Interface, what: &str) -> Result<(), String> {
        if self.interface == interface {
            Ok(())
        } else {
            Err(format!("{what} is a {interface:?} function; this instance is {:?}", self.interface))
        }
    }

    /// An error ends what the instance can do.
    pub fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2SetupExperiment")?;
        if !start.is_finite() || stop.is_some_and(|s| s.is_nan() || s < start) {
            return Err(format!("start time {start} and stop time {stop:?} do not make an interval"));
        }
        if tolerance.is_some_and(|t| t.is_nan() || t <= 0.0 || t >= 1.0) {
            return Err(format!("tolerance {tolerance:?} is not in (0, 1)"));
        }
        self.tolerance = tolerance;
        self.start = start;
        self.stop = stop;
        self.dirty = true;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Initialization], "fmi2ExitInitializationMode")?;
        self.ensure_core()?;
        self.phase = match self.interface {
            Interface::ModelExchange => Phase::Event,
            Interface::CoSimulation => Phase::Stepping,
        };
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.expect(
            &[Phase::Event, Phase::Continuous, Phase::Stepping, Phase::Error, Phase::Initialization],
            "fmi2Terminate",
        )?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to just after instantiation, the start values restored.
    pub fn reset(&mut self) {
        self.params = self.base.parameters.iter().map(|p| p.value).collect();
        self.inputs = self
            .vars
            .all
            .iter()
            .filter(|v| matches!(v.role, Role::Input { .. }))
            .map(|v| v.start.unwrap_or(0.0))
            .collect();
        self.core = None;
        self.dirty = true;
        self.inputs_changed = false;
        self.phase = Phase::Instantiated;
        self.start = self.base.simulation.start;
        self.stop = None;
        self.tolerance = None;
    }

    /// `fmi2SetReal`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.expect(
            &[Phase::Instantiated, Phase::Initialization, Phase::Event, Phase::Continuous, Phase::Stepping],
            "fmi2SetReal",
        )?;
        for (&vr, &v) in vrs.iter().zip(values) {
            let var = self.vars.get(vr).ok_or_else(|| format!("no variable has value reference {vr}"))?;
            match var.role {
                Role::Parameter(k) => {
                    if !matches!(self.phase, Phase::Instantiated | Phase::Initialization) {
                        return Err(format!("parameter `{}` is fixed after initialisation", var.name));
                    }
                    if !v.is_finite() {
                        return Err(format!("parameter `{}` set to {v}", var.name));
                    }
                    self.params[k] = v;
                    self.dirty = true;
                }
                Role::Input { k, comp } => {
                    if !v.is_finite() {
                        return Err(format!("input `{}` set to {v}", var.name));
                    }
                    if self.inputs[k] != v {
                        self.inputs[k] = v;
                        self.inputs_changed = true;
                        self.set_input_now(comp, v);
                    }
                }
                _ => return Err(format!("`{}` ({}) cannot be set", var.name, var.causality())),
            }
        }
        Ok(())
    }

    /// An input's new value reaches the running model: at once in Model Exchange (the next
    /// derivatives see it), at the next step in Co-Simulation (where it restarts the run).
    fn set_input_now(&mut self, comp: usize, v: f64) {
        match self.core.as_mut() {
            Some(Core::Me(me)) => {
                me.dae.set_input(comp, v);
                me.valid = false;
            }
            Some(Core::Cs(_)) => {}
            None => {}
        }
        if self.phase == Phase::Initialization {
            self.dirty = true;
        }
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.expect(
            &[
                Phase::Initialization,
                Phase::Event,
                Phase::Continuous,
                Phase::Stepping,
                Phase::Terminated,
                Phase::Error,
            ],
            "fmi2GetReal",
        )?;
        let needs_model = vrs.iter().any(|&vr| {
            self.vars.get(vr).is_some_and(|v| !matches!(v.role, Role::Parameter(_) | Role::Input { .. }))
        });
        if needs_model {
            if self.phase == Phase::Initialization {
                self.ensure_core()?;
            }
            if let Some(Core::Me(me)) = self.core.as_mut() {
                me.solve()?;
            }
        }
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let var = self.vars.get(vr).ok_or_else(|| format!("no variable has value reference {vr}"))?;
            *o = match (&var.role, self.core.as_ref()) {
                (Role::Parameter(k), _) => self.params[*k],
                (Role::Input { k, .. }, _) => self.inputs[*k],
                (Role::Output(k), Some(Core::Cs(s))) => s.outputs()[*k],
                (Role::State { ida, .. }, Some(Core::Cs(s))) => s.state().0[*ida],
                (Role::Derivative { ida, .. }, Some(Core::Cs(s))) => s.state().1[*ida],
                (Role::Output(k), Some(Core::Me(me))) => me.out[*k],
                (Role::State { ida, .. }, Some(Core::Me(me))) => me.y[*ida],
                (Role::Derivative { ida, .. }, Some(Core::Me(me))) => me.yp[*ida],
                (_, None) => return Err(format!("`{}` has no value before initialisation", var.name)),
            };
        }
        Ok(())
    }

    /// Builds the running model from the parameters and inputs set so far, if they changed.
    fn ensure_core(&mut self) -> Result<(), String> {
        if !self.dirty && self.core.is_some() {
            return Ok(());
        }
        let mut nl = self.base.clone();
        for (p, &v) in self.base.parameters.iter().zip(&self.params) {
            if v != p.value {
                nl.set_parameter(&format!("{}={v:?}", p.path)).map_err(|d| d.to_string())?;
            }
        }
        let mut settings = nl.simulation.clone();
        settings.start = self.start;
        settings.stop =
            self.stop.unwrap_or(settings.stop).max(self.start + f64::EPSILON.max(1e-9 * self.start.abs()));
        if let Some(tol) = self.tolerance {
            settings.rtol = tol;
        }
        let opts = Options::new(settings);
        let mut dae = kirchhoff_compiler::compile(&nl).map_err(|d| d.to_string())?;
        let vars = Variables::new(&nl, &dae)?;
        let names =
            |v: &Variables| -> Vec<String> { v.states.iter().map(|&i| dae.names[i].clone()).collect() };
        if vars.states != self.vars.states || names(&vars) != names(&self.vars) {
            return Err("the parameters set change the model's structure (its continuous states); an FMU keeps the structure it was exported with: export it with these values".into());
        }
        self.apply_inputs(&mut dae);
        let inputs = self.vars.n_inputs > 0;
        let session = Session::start(dae, opts, inputs).map_err(|f| f.error.to_string())?;
        self.core = Some(match self.interface {
            Interface::CoSimulation => Core::Cs(Box::new(session)),
            Interface::ModelExchange => {
                let mut dae = kirchhoff_compiler::compile(&nl).map_err(|d| d.to_string())?;
                self.apply_inputs(&mut dae);
                Core::Me(Box::new(Me::new(dae, &session)?))
            }
        });
        self.dirty = false;
        self.inputs_changed = false;
        Ok(())
    }

    fn apply_inputs(&self, dae: &mut Dae) {
        for v in &self.vars.all {
            if let Role::Input { k, comp } = v.role {
                dae.set_input(comp, self.inputs[k]);
            }
        }
    }

    fn me(&mut self, what: &str) -> Result<&mut Me, String> {
        self.expect_interface(Interface::ModelExchange, what)?;
        match self.core.as_mut() {
            Some(Core::Me(me)) => Ok(me),
            _ => Err(format!("{what} before initialisation")),
        }
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        self.expect(&[Phase::Event, Phase::Continuous], "fmi2SetTime")?;
        if !t.is_finite() {
            return Err(format!("time set to {t}"));
        }
        let me = self.me("fmi2SetTime")?;
        if me.t != t {
            me.t = t;
            me.valid = false;
        }
        Ok(())
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        self.expect(&[Phase::Continuous, Phase::Event], "fmi2SetContinuousStates")?;
        let states = self.vars.states.clone();
        if x.len() != states.len() {
            return Err(format!("{} states given, the model has {}", x.len(), states.len()));
        }
        let me = self.me("fmi2SetContinuousStates")?;
        for (&i, &v) in states.iter().zip(x) {
            if me.y[i] != v {
                me.y[i] = v;
                me.valid = false;
            }
        }
        Ok(())
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), String> {
        let states = self.vars.states.clone();
        if x.len() != states.len() {
            return Err(format!("{} states asked for, the model has {}", x.len(), states.len()));
        }
        let me = self.me("fmi2GetContinuousStates")?;
        for (&i, v) in states.iter().zip(x.iter_mut()) {
            *v = me.y[i];
        }
        Ok(())
    }

    /// `fmi2GetDerivatives`.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        let states = self.vars.states.clone();
        if dx.len() != states.len() {
            return Err(format!("{} derivatives asked for, the model has {}", dx.len(), states.len()));
        }
        let me = self.me("fmi2GetDerivatives")?;
        me.solve()?;
        for (&i, v) in states.iter().zip(dx.iter_mut()) {
            *v = me.yp[i];
        }
        Ok(())
    }

    /// `fmi2GetEventIndicators`.
    pub fn get_event_indicators(&mut self, g: &mut [f64]) -> Result<(), String> {
        let me = self.me("fmi2GetEventIndicators")?;
        if g.len() != me.g.len() {
            return Err(format!("{} event indicators asked for, the model has {}", g.len(), me.g.len()));
        }
        me.solve()?;
        g.copy_from_slice(&me.g);
        Ok(())
    }

    /// `fmi2CompletedIntegratorStep`: returns whether the importer must enter event mode (a
    /// surface changed sign in the step: an importer without root finding sees it here).
    pub fn completed_integrator_step(&mut self) -> Result<bool, String> {
        self.expect(&[Phase::Continuous], "fmi2CompletedIntegratorStep")?;
        let me = self.me("fmi2CompletedIntegratorStep")?;
        me.solve()?;
        let mut crossed = false;
        for (p, &g) in me.g_prev.iter_mut().zip(&me.g) {
            if crossing(*p, g).is_some() {
                // Kept for the event: the sign before the crossing tells its direction.
                crossed = true;
            } else {
                *p = g;
            }
        }
        Ok(crossed)
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Continuous, Phase::Event], "fmi2EnterEventMode")?;
        self.me("fmi2EnterEventMode")?;
        self.phase = Phase::Event;
        Ok(())
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Event], "fmi2EnterContinuousTimeMode")?;
        self.me("fmi2EnterContinuousTimeMode")?;
        self.phase = Phase::Continuous;
        Ok(())
    }

    /// `fmi2NewDiscreteStates`.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, String> {
        self.expect(&[Phase::Event], "fmi2NewDiscreteStates")?;
        let me = self.me("fmi2NewDiscreteStates")?;
        let events = me.events()?;
        let next = me.dae.time_events.get(me.next_te).map(|e| e.t);
        self.messages.extend(events.into_iter().map(|e| ("event", e)));
        Ok(EventInfo { next_event_time: next, ..EventInfo::default() })
    }

    /// `fmi2GetNominalsOfContinuousStates`: 1 for every state (IDA's tolerances are absolute
    /// and relative on the unknowns as they are).
    pub fn nominals(&mut self, x: &mut [f64]) -> Result<(), String> {
        if x.len() != self.vars.states.len() {
            return Err(format!("{} nominals asked for, the model has {}", x.len(), self.vars.states.len()));
        }
        x.iter_mut().for_each(|v| *v = 1.0);
        Ok(())
    }

    /// `fmi2DoStep` from `t` over `h`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.expect(&[Phase::Stepping], "fmi2DoStep")?;
        self.expect_interface(Interface::CoSimulation, "fmi2DoStep")?;
        if h.is_nan() || h <= 0.0 || !t.is_finite() {
            return Err(format!("a step of {h} s from t = {t} s"));
        }
        let changed = std::mem::take(&mut self.inputs_changed);
        let inputs: Vec<(usize, f64)> = self
            .vars
            .all
            .iter()
            .filter_map(|v| match v.role {
                Role::Input { k, comp } => Some((comp, self.inputs[k])),
                _ => None,
            })
            .collect();
        let Some(Core::Cs(s)) = self.core.as_mut() else {
            return Err("fmi2DoStep before initialisation".into());
        };
        let reached = s.time();
        if (t - reached).abs() > 1e-9 * reached.abs().max(1.0) {
            return Err(format!("the step starts at t = {t} s, but the FMU stands at t = {reached} s"));
        }
        let events = s.events().len();
        if changed {
            for (comp, v) in inputs {
                s.dae_mut().set_input(comp, v);
            }
            s.input_changed().map_err(|f| f.error.to_string())?;
        }
        s.advance(reached + h).map_err(|f| f.error.to_string())?;
        let new: Vec<String> = s.events()[events..]
            .iter()
            .map(|e| format!("t = {:.9} s: {} {}", e.t, e.component, e.event))
            .collect();
        self.messages.extend(new.into_iter().map(|e| ("event", e)));
        Ok(())
    }

    /// The time the Co-Simulation has reached (`fmi2GetRealStatus(fmi2LastSuccessfulTime)`).
    pub fn last_successful_time(&self) -> Option<f64> {
        match self.core.as_ref() {
            Some(Core::Cs(s)) => Some(s.time()),
            _ => None,
        }
    }
}
