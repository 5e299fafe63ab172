//! Linearization of a model at an operating point, from its exact Jacobians.
//!
//! The steps: the model with a perturbation point at each input ([`harness`]) is simulated with
//! its own settings to the operating time; the same model with the open inputs cut is compiled
//! (the same unknowns and rows), its modes set to those in force, and at the final state
//! `(t, y, ẏ)`, made consistent with the simulated model's equations (IDA's states kept, `ẏ`
//! and the algebraic unknowns solved from `F = 0`), the model API ([`crate::compiler::System`])
//! gives `∂F/∂y`, `∂F/∂ẏ` and the outputs' `∂o/∂y`, `∂o/∂ẏ` exactly; the input `k`'s column of
//! `∂F/∂u` is `−1` in its point's row `d − u_k = 0`. [`Linearized`] is that descriptor form;
//! `kirchhoff-linear` eliminates the algebraic unknowns and gives A, B, C, D, the modes and the
//! frequency response.

pub mod harness;
mod steady;

use std::collections::BTreeMap;

use crate::compiler::{self, System};
use crate::netlist::{Diagnostic, Netlist, OutputDecl};
use crate::solver::{self, Sink};
use harness::{harness, point_name, InputPoint};

/// Where to linearize.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum At {
    /// The state at this time [s], simulated from the model's start.
    Time(f64),
    /// The steady state with the inputs held, from the simulated state at the model's stop time.
    Steady,
}

/// What to linearize.
#[derive(Clone, Debug)]
pub struct Request {
    /// The operating point.
    pub at: At,
    /// The inputs, in order.
    pub inputs: Vec<InputPoint>,
    /// The outputs: names of the model's outputs or variable paths, in order.
    pub outputs: Vec<String>,
    /// A signal at which to open the loop for its loop gain (`--loop`).
    pub loop_at: Option<String>,
}

/// The linearizations of a [`Request`] at one operating point.
#[derive(Clone, Debug)]
pub struct Linearizations {
    /// From the inputs to the outputs.
    pub main: Linearized,
    /// From the loop's cut signal back to its driver (`−L(s)` of the `1 + L = 0` convention),
    /// with every other input closed.
    pub loop_gain: Option<Linearized>,
    /// The run to the operating point.
    pub summary: solver::Summary,
}

/// A sparse matrix as `(row, column, value)` entries, each (row, column) once.
pub type Triplets = Vec<(usize, usize, f64)>;

/// The linearized DAE `Fy·δy + Fyp·δẏ + Fu·δu = 0`, `δo = Hy·δy + Hyp·δẏ`, in the unknowns IDA
/// integrates, with the operating point.
#[derive(Clone, Debug)]
pub struct Linearized {
    /// Operating time [s].
    pub t: f64,
    /// IDA's unknowns: names, SI units, whether each is a state.
    pub unknowns: Vec<String>,
    /// Their units.
    pub units: Vec<String>,
    /// Which are states.
    pub differential: Vec<bool>,
    /// `∂F/∂y`.
    pub fy: Triplets,
    /// `∂F/∂ẏ`.
    pub fyp: Triplets,
    /// `∂F/∂u` (columns are the inputs).
    pub fu: Triplets,
    /// `∂o/∂y` (rows are the outputs).
    pub hy: Triplets,
    /// `∂o/∂ẏ`.
    pub hyp: Triplets,
    /// Input names (their signal paths) and units.
    pub inputs: Vec<(String, String)>,
    /// Output names and units.
    pub outputs: Vec<(String, String)>,
    /// The operating point: every unknown's value.
    pub y: Vec<f64>,
    /// The sign each unknown is named with (−1: its name's path is the unknown's negative, and
    /// every matrix column and value of it is flipped).
    pub signs: Vec<f64>,
    /// The inputs' signal values there.
    pub input_values: Vec<f64>,
    /// The outputs' values there.
    pub output_values: Vec<f64>,
    /// The modes in force, by component, in words where the component has them.
    pub modes: Vec<(String, String)>,
    /// What the user should know: surfaces at zero (a one-sided linearization), and the like.
    pub notes: Vec<String>,
}

impl Linearized {
    /// The derivative of IDA's unknown `j` at the state `fin`, with the sign of its name.
    fn differential_rate(&self, fin: &solver::FinalState, j: usize) -> f64 {
        self.signs[j] * fin.yp[j]
    }
}

/// Why a linearization failed.
#[derive(Debug)]
pub enum Error {
    /// The model or a request is wrong.
    Model(Box<Diagnostic>),
    /// The run to the operating point failed.
    Solve(Box<solver::Failure>),
}

impl From<Diagnostic> for Error {
    fn from(d: Diagnostic) -> Self {
        Error::Model(Box::new(d))
    }
}

/// Largest model whose operating point is projected onto its equations (see [`linearize`]).
pub const PROJECT_MAX: usize = 5000;

/// A sink that keeps nothing (the run only has to reach the operating point).
struct Discard;

impl Sink for Discard {
    fn header(&mut self, _names: &[String], _units: &[String]) -> std::io::Result<()> {
        Ok(())
    }
    fn row(&mut self, _t: f64, _values: &[f64]) -> std::io::Result<()> {
        Ok(())
    }
}

/// The outputs as declarations: a model output by its name, or a variable path named by itself.
fn output_decls(nl: &Netlist, outputs: &[String]) -> Vec<OutputDecl> {
    outputs
        .iter()
        .map(|o| match nl.outputs.iter().find(|d| &d.name == o) {
            Some(d) => d.clone(),
            None => OutputDecl { name: o.clone(), path: o.clone(), span: 0..0 },
        })
        .collect()
}

/// Linearizes `nl` as `req` asks, the run to the operating point with `opts` (whose stop time
/// is replaced by the operating time).
pub fn linearize(nl: &Netlist, req: &Request, opts: &solver::Options) -> Result<Linearizations, Error> {
    if req.outputs.is_empty() && req.loop_at.is_none() {
        return Err(Diagnostic::new(
            "kirchhoff::linearize_output",
            "no output: name at least one with --output",
        )
        .into());
    }
    let (nin, nout) = (req.inputs.len(), req.outputs.len());
    let mut points = req.inputs.clone();
    let mut outputs = output_decls(nl, &req.outputs);
    // An output that is an additive input's own signal is the perturbed signal, the one its
    // consumers read (the path itself names the driver, before the point).
    for o in &mut outputs {
        if let Some(k) = points.iter().position(|p| !p.open && p.path == o.path) {
            o.path = format!("{}.y", point_name(k));
        }
    }
    if let Some(path) = &req.loop_at {
        points.push(InputPoint { path: path.clone(), open: true });
        let driver = format!("{}.u", point_name(nin));
        outputs.push(OutputDecl { name: format!("loop at {path}"), path: driver, span: 0..0 });
    }
    // The model's own outputs after the requested ones, to name the states by (see `names`).
    let first_model_output = outputs.len();
    outputs.extend(nl.outputs.iter().enumerate().map(|(k, o)| OutputDecl {
        name: format!("__model_output{k}"),
        path: o.path.clone(),
        span: o.span.clone(),
    }));
    let with_outputs = |mut h: Netlist| {
        h.outputs = outputs.clone();
        h
    };
    let pass = with_outputs(harness(nl, &points, |_| false)?);
    let mut opts = opts.clone();
    if let At::Time(t) = req.at {
        opts.settings.stop = t;
    }
    let summary = solver::simulate(compiler::compile(&pass)?, &opts, &mut Discard).map_err(Error::Solve)?;
    let mut fin = summary.final_state.clone().expect("a completed run has a final state");
    // IDA's final point satisfies the equations only to its Newton tolerance: in the EHA its ẏ of
    // a chamber pressure was 16 % off the equations' (−169.5 against −146.7 Pa/s at t = 2 s, a
    // small difference of two large flows), and ∂F/∂y holds ẏ wherever a capacitance depends on
    // a state (the chamber volume V10 + A·x). The linearization is at the consistent point: the
    // states as IDA has them, ẏ and the algebraic unknowns solved from the simulated model's
    // equations (the cut variants' rows differ at the point, so it is projected on this one).
    let mut notes = Vec::new();
    if fin.y.len() <= PROJECT_MAX {
        let mut passing = compiler::compile(&pass)?;
        passing.set_modes(&fin.modes);
        if !solver::make_consistent(&mut passing, fin.t, &mut fin.y, &mut fin.yp) {
            notes.push(
                "the operating point could not be made consistent with the equations (the Newton iteration broke \
                 down or did not reach rounding): the linearization is at IDA's own point, whose ẏ is right only \
                 to its tolerance"
                    .to_string(),
            );
        }
    } else {
        notes.push(format!(
            "the operating point is IDA's, not projected onto the equations ({} unknowns, above {PROJECT_MAX}: the \
             projection's sparse LU fills in on a node shared by the whole model)",
            fin.y.len()
        ));
    }
    if req.at == At::Steady {
        let (state, note) = steady(&pass, &fin, &points, first_model_output, &opts.settings)?;
        fin = state;
        notes.push(note);
    }
    let main_model = with_outputs(harness(nl, &points, |k| k < nin && points[k].open)?);
    let ins: Vec<usize> = (0..nin).collect();
    let outs: Vec<usize> = (0..nout).collect();
    let mut main = at(&main_model, &fin, &points, &ins, &outs, first_model_output)?;
    notes.append(&mut main.notes);
    main.notes = notes;
    let loop_gain = match req.loop_at {
        Some(_) => {
            let loop_model = with_outputs(harness(nl, &points, |k| k == nin)?);
            Some(at(&loop_model, &fin, &points, &[nin], &[nout], first_model_output)?)
        }
        None => None,
    };
    Ok(Linearizations { main, loop_gain, summary })
}

/// The steady state from the simulated `fin` (see [`steady`]'s module), with a note on how it was
/// found, or `fin` itself with the reason it was kept.
fn steady(
    pass: &Netlist,
    fin: &solver::FinalState,
    points: &[InputPoint],
    first_model_output: usize,
    settings: &crate::netlist::Settings,
) -> Result<(solver::FinalState, String), Error> {
    use kirchhoff_linear::modal::modal_analysis;
    let kept = format!("the simulated state at t = {} s is kept", fin.t);
    // Unique only without a zero eigenvalue: linearize the model with every input closed.
    let probe = at(pass, fin, points, &[], &[], first_model_output)?;
    let law = kirchhoff_linear::state_space(&descriptor(&probe)).ok().and_then(|ss| {
        let modal = modal_analysis(&ss).ok()?;
        let law = modal.conserved.first()?;
        let terms: Vec<String> =
            law.states.iter().map(|&(k, w)| format!("{w:.6e}·{}", ss.states[k].name)).collect();
        // The law's rate wᵀ·ẋ with the inputs held: zero where it is conserved (a continuum of
        // steady states), not zero where the inputs feed it (an integrator of a constant: none).
        let (rate, size) = ss.state_index.iter().zip(&law.weights).fold((0.0, 0.0), |(r, m), (&j, &w)| {
            let term = w * probe.differential_rate(fin, j);
            (r + term, m + term.abs())
        });
        Some((terms.join(" + "), rate, size))
    });
    if let Some((law, rate, size)) = law {
        let note = if rate.abs() > 1e-3 * size && rate != 0.0 {
            format!(
                "there is no steady state with the inputs held: {law} changes at {rate:.3e} per second (a zero \
                 eigenvalue fed by the inputs); {kept}"
            )
        } else {
            format!(
                "the steady state is not unique: {law} is conserved (a zero eigenvalue), so there is one steady \
                 state for each of its values; {kept}"
            )
        };
        return Ok((fin.clone(), note));
    }
    Ok(match steady::newton(pass, fin, settings) {
        Ok((state, iterations)) => {
            let note = format!(
                "steady state found by Newton in {iterations} iterations from the simulated state at t = {} s",
                fin.t
            );
            (state, note)
        }
        Err(why) => (fin.clone(), format!("no steady state found: {why}; {kept}")),
    })
}

/// The linearization of the harness `model` at the run's final state `fin`, from the points
/// `ins` to the outputs `outs`.
fn at(
    model: &Netlist,
    fin: &solver::FinalState,
    points: &[InputPoint],
    ins: &[usize],
    outs: &[usize],
    first_model_output: usize,
) -> Result<Linearized, Error> {
    let mut dae = compiler::compile(model)?;
    assert_eq!(dae.n, fin.y.len(), "a cut model has the unknowns of the passing one");
    dae.set_modes(&fin.modes);
    let (t, y, yp) = (fin.t, fin.y.as_slice(), fin.yp.as_slice());
    let (mut fy, mut fyp) = (BTreeMap::new(), BTreeMap::new());
    dae.jacobian_parts(
        t,
        y,
        yp,
        |r, c, v| *fy.entry((r, c)).or_insert(0.0) += v,
        |r, c, v| *fyp.entry((r, c)).or_insert(0.0) += v,
    );
    let out_of: BTreeMap<usize, usize> = outs.iter().enumerate().map(|(k, &o)| (o, k)).collect();
    let (mut hy, mut hyp) = (BTreeMap::new(), BTreeMap::new());
    dae.outputs_jacobian(t, y, yp, |o, c, a, b| {
        if let Some(&k) = out_of.get(&o) {
            *hy.entry((k, c)).or_insert(0.0) += a;
            *hyp.entry((k, c)).or_insert(0.0) += b;
        }
    });
    // Each input's row `d − u = 0` in IDA's rows, and the slot of its signal: what the consumers
    // read for an additive input (y), the driver's value for a cut one (u). A point's slots are
    // u, y, d.
    let mut fu = Vec::new();
    let mut inputs = Vec::new();
    let mut slots = Vec::new();
    for (k, &p) in ins.iter().enumerate() {
        let name = point_name(p);
        let c = dae.components().iter().find(|c| c.name == name).expect("the point");
        let row = (0..dae.n).find(|&r| dae.full_row(r) == c.row0 + 1).expect("an opaque row is kept");
        fu.push((row, k, -1.0));
        let unit = c.signal_units.get(1).copied().filter(|u| !u.is_empty()).unwrap_or("1");
        inputs.push((points[p].path.clone(), unit.to_string()));
        slots.push(c.slots[if points[p].open { 0 } else { 1 }]);
    }
    let mut all_out = vec![0.0; dae.outputs.len()];
    dae.output_values(t, y, yp, &mut all_out);
    let output_values = outs.iter().map(|&o| all_out[o]).collect();
    let outputs =
        outs.iter().map(|&o| (dae.outputs[o].name.clone(), dae.outputs[o].unit.to_string())).collect();
    let mut g = vec![0.0; dae.surfaces.len()];
    dae.surface_values(t, y, yp, &mut g);
    let notes = kinks(&dae, &g);
    let modes = dae
        .components()
        .iter()
        .filter(|c| c.nmodes > 0)
        .map(|c| {
            let values = &dae.modes()[c.mode0..c.mode0 + c.nmodes];
            let text: Vec<String> = values
                .iter()
                .enumerate()
                .map(|(m, &v)| c.model.mode_text(m, v).unwrap_or_else(|| format!("mode {m} = {v}")))
                .collect();
            (c.name.clone(), text.join(", "))
        })
        .collect();
    let (z, _) = dae.full_values(t, y, yp);
    let input_values = slots.iter().map(|s| s.value(z)).collect();
    // Unknowns named by the negative of their path are flipped: column j of every matrix and
    // the value change sign.
    let (unknowns, signs): (Vec<String>, Vec<f64>) =
        names(&dae, first_model_output, model).into_iter().unzip();
    let triplets =
        |m: BTreeMap<(usize, usize), f64>| m.into_iter().map(|((r, c), v)| (r, c, signs[c] * v)).collect();
    let y: Vec<f64> = y.iter().zip(&signs).map(|(v, s)| v * s).collect();
    Ok(Linearized {
        t,
        unknowns,
        units: dae.units.iter().map(|u| u.to_string()).collect(),
        differential: dae.differential.clone(),
        fy: triplets(fy),
        fyp: triplets(fyp),
        fu,
        hy: triplets(hy),
        hyp: triplets(hyp),
        inputs,
        outputs,
        y,
        signs,
        input_values,
        output_values,
        modes,
        notes,
    })
}

/// A name for each of IDA's unknowns as the user thinks of it, among the paths of its alias class
/// (the compiler names a class by one of them): the path of one of the model's own outputs
/// (`cylinder.a.p` for `P1`), else a component's own variable (`m.v`, not `c.a.v`), else a
/// variable a component documents (a view), else a port's; in the file's order; never a path of
/// the linearizer's own points. The model's outputs are the compiled outputs from
/// `first_model_output` on. With each name its sign: `−1` where the path is the unknown's negative
/// (a motor's current is the negative of its source's), and the unknown is to be flipped.
fn names(dae: &compiler::Dae, first_model_output: usize, model: &Netlist) -> Vec<(String, f64)> {
    let comps = dae.components();
    // Per unknown: (rank: kind, a negative path, component), name, sign.
    type Best = Option<((u8, bool, usize), String, f64)>;
    let mut best: Vec<Best> = vec![None; dae.n];
    let mut offer = |slot: compiler::SlotRef, (kind, ci): (u8, usize), name: &dyn Fn() -> String| {
        let compiler::SlotRef::Var { idx, sign } = slot else { return };
        let Some(j) = dae.reduced_index(idx as usize) else { return };
        let rank = (kind, sign != 1.0 && kind > 0, ci);
        if best[j].as_ref().is_none_or(|(r, _, _)| rank < *r) {
            best[j] = Some((rank, name(), sign));
        }
    };
    for (o, d) in dae.outputs[first_model_output..].iter().zip(&model.outputs[first_model_output..]) {
        if o.times.is_some() {
            continue; // a power names no unknown
        }
        offer(o.slot, (0, 0), &|| d.path.clone());
    }
    // The file's order (the compiled components are in name order).
    let file_order: std::collections::HashMap<&str, usize> =
        model.components.iter().enumerate().map(|(k, d)| (d.name.as_str(), k)).collect();
    for c in comps.iter().filter(|c| !c.model.opaque()) {
        let ci = file_order.get(c.name.as_str()).copied().unwrap_or(usize::MAX);
        // Each port's paths: one for a signal, two (across, through) for a physical port. A
        // signal is named by its driver's output rather than by a consumer's input.
        let mut port_kind = Vec::new();
        for p in c.model.ports() {
            let kind = if matches!(p.causality, crate::model::Causality::Input { .. }) { 4 } else { 3 };
            port_kind.extend(std::iter::repeat_n(kind, if p.domain.through().is_some() { 2 } else { 1 }));
        }
        let own = port_kind.len() + c.model.variables().len();
        for (pi, (path, k, _)) in compiler::variable_paths(c).into_iter().enumerate() {
            let kind = if pi >= own {
                2
            } else if pi >= port_kind.len() {
                1
            } else {
                port_kind[pi]
            };
            offer(c.slots[k], (kind, ci), &|| format!("{}.{path}", c.name));
        }
    }
    best.into_iter()
        .zip(&dae.names)
        .map(|(b, n)| b.map_or_else(|| (n.clone(), 1.0), |(_, s, sign)| (s, sign)))
        .collect()
}

/// Notes on surfaces at zero at the operating point: the linearization is of the mode in force,
/// one-sided at such a kink.
fn kinks(dae: &compiler::Dae, g: &[f64]) -> Vec<String> {
    let comps = dae.components();
    dae.surfaces
        .iter()
        .zip(g)
        .filter(|(s, v)| s.limit.is_none() && v.abs() <= 1e-9)
        .map(|(s, v)| {
            format!(
                "surface `{}` of `{}` is at zero ({v:.3e}): the linearization is of the mode in force, one-sided at \
                 this kink",
                s.name, comps[s.comp].name
            )
        })
        .collect()
}

/// The descriptor form of a linearization, for `kirchhoff-linear`.
pub fn descriptor(l: &Linearized) -> kirchhoff_linear::Descriptor {
    use kirchhoff_linear::{Descriptor, Signal};
    let sig = |v: &[(String, String)]| v.iter().map(|(n, u)| Signal::new(n.clone(), u.clone())).collect();
    let unknowns = l.unknowns.iter().zip(&l.units).map(|(n, u)| Signal::new(n.clone(), u.clone())).collect();
    let mut d = Descriptor::new(unknowns, l.differential.clone(), sig(&l.inputs), sig(&l.outputs));
    d.fy.entries = l.fy.clone();
    d.fyp.entries = l.fyp.clone();
    d.fu.entries = l.fu.clone();
    d.hy.entries = l.hy.clone();
    d.hyp.entries = l.hyp.clone();
    d
}

/// The operating point of a linearization as the files show it.
pub fn operating_point(
    l: &Linearized,
    ss: &kirchhoff_linear::StateSpace,
) -> kirchhoff_linear::write::OperatingPoint {
    let named = |names: &[(String, String)], values: &[f64]| -> Vec<(String, f64)> {
        names.iter().zip(values).map(|((n, _), &v)| (n.clone(), v)).collect()
    };
    kirchhoff_linear::write::OperatingPoint {
        t: l.t,
        states: ss.states.iter().zip(&ss.state_index).map(|(s, &k)| (s.name.clone(), l.y[k])).collect(),
        inputs: named(&l.inputs, &l.input_values),
        outputs: named(&l.outputs, &l.output_values),
        modes: l.modes.clone(),
    }
}
