//! What a residual evaluation costs, part by part, and which model variables each of IDA's
//! unknowns stands for: the model's side of `simulate --profile`.
//!
//! Contract: [`Dae::residual_timed`] gives the same residual as [`crate::System::residual`] and adds the
//! wall time of each part of the evaluation to a [`ResidualCosts`]: each component's own
//! evaluation, the affine rows evaluated as dot products (one entry), the node sums, and the
//! substitutions between them. A clock read (about 20 ns) costs as much as a small component,
//! so the caller times only a sample of the evaluations, and in a timed evaluation each
//! component is evaluated [`REPEAT`] times in a row between two clock reads (its rows are a
//! function of the unknowns, so the repetitions write the same values). The other parts are
//! not repeatable (a substitution reads the unknown it assigns as zero); each run of them
//! between two components is timed once, which leaves them near the clock's resolution. The
//! clock's own cost (the fastest of many empty laps) is subtracted from every lap. A timed
//! evaluation that took more than [`SLOWER`] times the fastest one was interrupted (the thread
//! descheduled on a busy machine) and is dropped, as is the first (cold caches).

use std::time::Instant;

use kirchhoff_model::Causality;

use crate::form::Form;
use crate::full::Full;
use crate::reduced::{apply, Op, Parts, Reduced};
use crate::Dae;

/// Evaluations of a component between two clock reads in a timed residual.
pub const REPEAT: u32 = 8;

/// A timed evaluation slower than this many times the fastest is dropped.
pub const SLOWER: f64 = 4.0;

/// Accumulated wall time of the parts of the timed residual evaluations [s].
#[derive(Clone, Debug, Default)]
pub struct ResidualCosts {
    /// Each component's own evaluation (one, of the [`REPEAT`] timed), in [`Dae::components`] order.
    pub component: Vec<f64>,
    /// The affine rows evaluated as sparse dot products (gains, sums, Newton's law of a mass).
    pub affine: f64,
    /// How many rows are evaluated that way in one residual.
    pub affine_rows: usize,
    /// The node sums (through variables summing to zero).
    pub node_sums: f64,
    /// Copies between the parts: substituted unknowns read off their rows, merged states.
    pub substitutions: f64,
    /// Evaluations timed and kept.
    pub samples: u64,
    /// Evaluations timed and dropped (the first, and the interrupted ones).
    pub dropped: u64,
    /// One clock read, subtracted from every part.
    clock: f64,
    /// The parts of the evaluation being timed: the components, then affine, node sums,
    /// substitutions.
    current: Vec<f64>,
    /// The fastest timed evaluation so far.
    fastest: f64,
}

impl ResidualCosts {
    /// Empty accounts for `dae`, with the clock's cost measured (the fastest of 255 empty laps:
    /// a machine that is busy while they run makes no lap look free afterwards).
    pub fn new(dae: &Dae) -> Self {
        let n = dae.components().len();
        let mut c = ResidualCosts {
            component: vec![0.0; n],
            affine_rows: dae.form.affine_rows(),
            current: vec![0.0; n + 3],
            fastest: f64::INFINITY,
            ..Default::default()
        };
        let mut laps = [0.0; 255];
        let mut last = Instant::now();
        for l in &mut laps {
            *l = c.lap(&mut last);
        }
        c.clock = laps.iter().copied().fold(f64::INFINITY, f64::min);
        c
    }

    /// Time since `*last`, less one clock read; `*last` moves on.
    #[inline]
    fn lap(&self, last: &mut Instant) -> f64 {
        let now = Instant::now();
        let d = (now - *last).as_secs_f64() - self.clock;
        *last = now;
        d.max(0.0)
    }

    /// Adds `d` to part `b` of the evaluation being timed.
    fn add(&mut self, b: Bucket, d: f64) {
        let n = self.component.len();
        let k = match b {
            Bucket::Component(c) => c as usize,
            Bucket::Affine => n,
            Bucket::NodeSums => n + 1,
            Bucket::Substitutions => n + 2,
        };
        self.current[k] += d;
    }

    /// The evaluation being timed is done: kept, or dropped (the module documentation).
    fn close_sample(&mut self) {
        let total: f64 = self.current.iter().sum();
        let first = self.fastest.is_infinite();
        if !first && total <= SLOWER * self.fastest {
            let n = self.component.len();
            for (acc, &d) in self.component.iter_mut().zip(&self.current[..n]) {
                *acc += d;
            }
            self.affine += self.current[n];
            self.node_sums += self.current[n + 1];
            self.substitutions += self.current[n + 2];
            self.samples += 1;
        } else {
            self.dropped += 1;
        }
        self.fastest = self.fastest.min(total);
        self.current.fill(0.0);
    }
}

impl Dae {
    /// `r = F(t, y, ẏ)` as [`crate::System::residual`] computes it, with each part's wall time added to
    /// `costs` (see the module documentation).
    pub fn residual_timed(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
        costs: &mut ResidualCosts,
    ) {
        self.form.residual_timed(&mut self.full, t, y, yp, r, costs);
        costs.close_sample();
    }

    /// For each of IDA's unknowns, the variables that follow it as merged states (the
    /// positions of a mass, a cylinder and a sensor on one rod: one state, the others offsets of
    /// it), one path for each: the writer's (a signal's output, a component's own variable)
    /// rather than a reader's.
    pub fn merged_states(&self) -> Vec<Vec<String>> {
        let into: std::collections::HashMap<usize, usize> = self.form.merged().into_iter().collect();
        // Each merged full unknown's path so far, and whether a signal input reads it there.
        let mut best: std::collections::BTreeMap<usize, (String, bool)> = Default::default();
        for c in self.components() {
            let ports = c.model.ports();
            for (path, slot, _) in crate::variable_paths(c) {
                let crate::SlotRef::Var { idx, .. } = c.slots[slot] else { continue };
                if !into.contains_key(&(idx as usize)) {
                    continue;
                }
                let input =
                    ports.iter().any(|p| p.name == path && matches!(p.causality, Causality::Input { .. }));
                let path = format!("{}.{path}", c.name);
                let e = best.entry(idx as usize).or_insert_with(|| (path.clone(), input));
                if e.1 && !input {
                    *e = (path, input);
                }
            }
        }
        let mut out = vec![Vec::new(); self.n];
        for (u, (path, _)) in best {
            out[into[&u]].push(path);
        }
        out
    }
}

/// [`Form::residual_timed`] of the full form: each component, then the node sums.
pub(crate) fn full_residual_timed(
    full: &mut Full,
    t: f64,
    z: &[f64],
    zp: &[f64],
    r: &mut [f64],
    costs: &mut ResidualCosts,
) {
    let mut x = vec![0.0; full.max_slots];
    let mut dx = vec![0.0; full.max_slots];
    let mut last = Instant::now();
    for (k, c) in full.comps.iter().enumerate() {
        for _ in 0..REPEAT {
            c.gather(z, zp, &mut x, &mut dx);
            c.model.residuals_f64(&c.view(t, &x, &dx, &full.modes), &mut r[c.row0..c.row0 + c.neq]);
        }
        let d = costs.lap(&mut last) / f64::from(REPEAT);
        costs.add(Bucket::Component(k as u32), d);
    }
    for s in &full.node_sums {
        r[s.row] = s.terms.iter().map(|&(i, sg)| sg * z[i as usize]).sum();
    }
    let d = costs.lap(&mut last);
    costs.add(Bucket::NodeSums, d);
}

/// [`Form::residual_timed`] of the reduced form: its residual chain one operation at a time.
pub(crate) fn reduced_residual_timed(
    red: &mut Reduced,
    full: &Full,
    t: f64,
    y: &[f64],
    yp: &[f64],
    r: &mut [f64],
    costs: &mut ResidualCosts,
) {
    let mut last = Instant::now();
    for (i, &k) in red.keep.iter().enumerate() {
        red.wf.z[k as usize] = y[i];
        red.wf.zp[k as usize] = yp[i];
    }
    for &(u, v) in &red.all.init {
        red.wf.z[u as usize] = v;
    }
    let d = costs.lap(&mut last);
    costs.add(Bucket::Substitutions, d);
    let parts = Parts {
        comps: &full.comps,
        gathers: &red.gathers,
        lins: &red.lins,
        sums: &full.node_sums,
        modes: &full.modes,
    };
    // Consecutive operations of one part are timed together: fewer clock reads, less of their
    // rounding in the small parts. A component's evaluation is repeated (module documentation).
    let mut current = Bucket::Substitutions;
    for &op in &red.all.ops {
        let b = Bucket::of(op);
        if b != current {
            let d = costs.lap(&mut last);
            costs.add(current, d);
            current = b;
        }
        if let Bucket::Component(_) = b {
            for _ in 0..REPEAT {
                apply(op, &parts, t, &mut red.wf);
            }
            let d = costs.lap(&mut last) / f64::from(REPEAT);
            costs.add(b, d);
            current = Bucket::Substitutions;
            continue;
        }
        apply(op, &parts, t, &mut red.wf);
    }
    for (ri, &row) in red.kept_rows.iter().enumerate() {
        r[ri] = red.wf.rf[row as usize];
    }
    let d = costs.lap(&mut last);
    costs.add(current, d);
}

/// The part of a residual an operation's time goes to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Bucket {
    Component(u32),
    Affine,
    NodeSums,
    Substitutions,
}

impl Bucket {
    fn of(op: Op) -> Self {
        match op {
            Op::Eval(c) => Bucket::Component(c),
            Op::FromLin { .. } | Op::LinRow { .. } => Bucket::Affine,
            Op::FromNode { .. } | Op::NodeRow(_) => Bucket::NodeSums,
            Op::FromRow { .. } | Op::FromOffset { .. } => Bucket::Substitutions,
        }
    }
}

/// Rows of the reduced residual chain evaluated as dot products.
pub(crate) fn affine_rows(red: &Reduced) -> usize {
    red.all.ops.iter().filter(|o| matches!(o, Op::FromLin { .. } | Op::LinRow { .. })).count()
}

/// Every merged full unknown with the reduced index of the state it follows as an offset.
pub(crate) fn merged(red: &Reduced) -> Vec<(usize, usize)> {
    red.all
        .ops
        .iter()
        .filter_map(|o| match *o {
            Op::FromOffset { u, from, .. } => red.reduced_index(from as usize).map(|k| (u as usize, k)),
            _ => None,
        })
        .collect()
}
