//! The compiled system `F(t, y, ẏ) = 0` in a flat, allocation-free evaluation form.

use kirchhoff_model::{Direction, Dual, Eval, Model};

/// Where a component's local slot lives in the global unknown vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlotRef {
    /// `slot = sign · y[idx]`.
    Var {
        /// Unknown index.
        idx: u32,
        /// ±1.
        sign: f64,
    },
    /// A constant (ground, fixed point, pressure source, unconnected signal input).
    Const(f64),
}

impl SlotRef {
    /// Value of the slot for unknowns `y`.
    #[inline]
    pub fn value(self, y: &[f64]) -> f64 {
        match self {
            SlotRef::Var { idx, sign } => sign * y[idx as usize],
            SlotRef::Const(c) => c,
        }
    }
    /// Time derivative of the slot.
    #[inline]
    pub fn derivative(self, yp: &[f64]) -> f64 {
        match self {
            SlotRef::Var { idx, sign } => sign * yp[idx as usize],
            SlotRef::Const(_) => 0.0,
        }
    }
}

/// Where a residual row comes from, for diagnostics.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// Equation `eq` of component `comp`.
    Component {
        /// Component index.
        comp: usize,
        /// Equation description.
        what: &'static str,
    },
    /// The through sum of a node (`a.p + b.p + c.p`).
    Node {
        /// The ports of the node: component index and port index (named only in a message, so
        /// that a large model does not format a name for every node).
        ports: Box<[(u32, u16)]>,
    },
}

impl Origin {
    /// What the row is, in the model's words: ``Volume `v1` (mass balance)`` or ``the flow
    /// balance of node `v1.p`, `o1.a` ``.
    pub fn text(&self, comps: &[CompiledComponent]) -> String {
        match self {
            Origin::Component { comp, what } => {
                format!("{} `{}` ({what})", comps[*comp].type_name, comps[*comp].name)
            }
            Origin::Node { ports } => {
                let names: Vec<String> = ports
                    .iter()
                    .map(|&(c, p)| {
                        let c = &comps[c as usize];
                        let port = c.model.ports().get(p as usize).map_or("?", |p| p.name);
                        format!("`{}.{port}`", c.name)
                    })
                    .collect();
                format!("the flow balance of node {}", names.join(", "))
            }
        }
    }
}

/// A component inside the DAE.
pub struct CompiledComponent {
    /// Instance name.
    pub name: String,
    /// Type name.
    pub type_name: &'static str,
    /// The instance.
    pub model: Box<dyn Model>,
    /// Local slot → global.
    pub slots: Vec<SlotRef>,
    /// First slot of each port.
    pub port_slot: Vec<u16>,
    /// Unit of each signal port by port index, inferred from the blocks' unit rules (`"1"` when
    /// unknown or beyond the end: empty when no unit is known).
    pub signal_units: Vec<&'static str>,
    /// First slot of the own variables.
    pub var_base: usize,
    /// First residual row and count.
    pub row0: usize,
    /// Number of residual rows.
    pub neq: usize,
    /// First mode and count.
    pub mode0: usize,
    /// Number of modes.
    pub nmodes: usize,
    /// First surface and count.
    pub surf0: usize,
    /// Number of surfaces.
    pub nsurf: usize,
    /// The unknowns the surfaces read (their values or derivatives), over all modes.
    pub surface_reads: Vec<u32>,
    /// The local slots (of unknowns) the surfaces read.
    pub surface_slots: Vec<u16>,
    /// Distinct unknowns this component's equations depend on.
    pub touched: Vec<u32>,
    /// For each touched unknown, the local slots that map to it and their signs.
    pub seeds: Vec<Vec<(u16, f64)>>,
    /// For each touched unknown `ti` and equation `j`: position `ti * neq + j` holds the index in
    /// the sparse value array, or `u32::MAX` where structurally zero.
    pub jac_pos: Vec<u32>,
}

impl CompiledComponent {
    /// Local slot values and derivatives from the global unknowns.
    #[inline]
    pub(crate) fn gather(&self, y: &[f64], yp: &[f64], x: &mut [f64], dx: &mut [f64]) {
        for (k, s) in self.slots.iter().enumerate() {
            x[k] = s.value(y);
            dx[k] = s.derivative(yp);
        }
    }

    /// The evaluation view of gathered slots in the global `modes`.
    #[inline]
    pub(crate) fn view<'a, S: kirchhoff_model::Scalar>(
        &'a self,
        t: f64,
        x: &'a [S],
        dx: &'a [S],
        modes: &'a [i32],
    ) -> Eval<'a, S> {
        let ns = self.slots.len();
        Eval::new(
            t,
            &x[..ns],
            &dx[..ns],
            &self.port_slot,
            self.var_base,
            &modes[self.mode0..self.mode0 + self.nmodes],
        )
    }
}

/// A node's through-variable sum.
#[derive(Clone, Debug)]
pub struct NodeSum {
    /// Residual row.
    pub row: usize,
    /// `(unknown, sign)` terms.
    pub terms: Vec<(u32, f64)>,
    /// Sparse value index of each term.
    pub pos: Vec<u32>,
}

/// A zero-crossing surface.
#[derive(Clone, Debug)]
pub struct SurfaceInfo {
    /// Component index.
    pub comp: usize,
    /// Surface index within the component.
    pub local: usize,
    /// Name.
    pub name: &'static str,
    /// A limit of the component's physics ([`kirchhoff_model::Component::limit`]).
    pub limit: Option<kirchhoff_model::Limit>,
}

/// A time event.
#[derive(Clone, Debug)]
pub struct TimeEvent {
    /// When.
    pub t: f64,
    /// Component index.
    pub comp: usize,
    /// Event index within the component.
    pub local: usize,
}

/// A named result column.
#[derive(Clone, Debug)]
pub struct Output {
    /// Column name.
    pub name: String,
    /// Where its value comes from.
    pub slot: SlotRef,
    /// SI unit.
    pub unit: &'static str,
}

/// Compressed sparse column pattern of the Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Csc {
    /// Column starts, `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row of each entry, increasing within a column.
    pub row_idx: Vec<usize>,
}

/// The DAE handed to the solver.
pub struct Dae {
    /// Number of unknowns (= equations).
    pub n: usize,
    /// Name of each unknown (`c.v`, `r.p.i`).
    pub names: Vec<String>,
    /// SI unit of each unknown.
    pub units: Vec<&'static str>,
    /// Whether each unknown's derivative appears (IDA id 1) or not (0).
    pub differential: Vec<bool>,
    /// Initial values and guesses.
    pub y0: Vec<f64>,
    /// Whether `y0[i]` is a required initial condition.
    pub fixed: Vec<bool>,
    /// Components.
    pub comps: Vec<CompiledComponent>,
    /// Node sums.
    pub node_sums: Vec<NodeSum>,
    /// Origin of each residual row.
    pub origins: Vec<Origin>,
    /// Union sparsity pattern over all modes, for `∂F/∂y + c·∂F/∂ẏ`.
    pub pattern: Csc,
    /// Current discrete modes.
    pub modes: Vec<i32>,
    /// Surfaces.
    pub surfaces: Vec<SurfaceInfo>,
    /// Time events, sorted by time.
    pub time_events: Vec<TimeEvent>,
    /// Outputs.
    pub outputs: Vec<Output>,
    /// Counts for `check`.
    pub stats: StructureStats,
    /// What the compiler used differently from what the file says (an initial value that cannot
    /// be met), for the command line to print; the DAE is valid as it is.
    pub warnings: Vec<kirchhoff_netlist::Diagnostic>,
    /// Substitution of explicit equations, when the compiler applied it.
    pub(crate) elim: Option<Box<crate::reduce::Elimination>>,
    max_slots: usize,
    x: Vec<f64>,
    dx: Vec<f64>,
    xd: Vec<Dual>,
    dxd: Vec<Dual>,
    rd: Vec<Dual>,
}

/// Sizes before and after alias elimination.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StructureStats {
    /// Components.
    pub components: usize,
    /// Connection nodes.
    pub nodes: usize,
    /// All port and own variables before elimination.
    pub raw_unknowns: usize,
    /// All equations before elimination (component equations + aliases + node equations).
    pub raw_equations: usize,
    /// Aliases and constants eliminated.
    pub eliminated: usize,
    /// Differential unknowns.
    pub differential: usize,
    /// Algebraic unknowns.
    pub algebraic: usize,
    /// Surfaces.
    pub surfaces: usize,
    /// Modes.
    pub modes: usize,
    /// Time events.
    pub time_events: usize,
    /// Jacobian nonzeros.
    pub nnz: usize,
    /// Algebraic unknowns computed from explicit equations inside the residual (not seen by IDA).
    pub substituted: usize,
    /// Component evaluations per residual evaluation of the reduced system (the number of
    /// components with equations when nothing is substituted).
    pub evaluations: usize,
    /// States that follow another state integrating the same rate (counted in `substituted`).
    pub merged: usize,
}

impl Dae {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble(
        names: Vec<String>,
        units: Vec<&'static str>,
        differential: Vec<bool>,
        y0: Vec<f64>,
        fixed: Vec<bool>,
        comps: Vec<CompiledComponent>,
        node_sums: Vec<NodeSum>,
        origins: Vec<Origin>,
        pattern: Csc,
        modes: Vec<i32>,
        surfaces: Vec<SurfaceInfo>,
        time_events: Vec<TimeEvent>,
        outputs: Vec<Output>,
        stats: StructureStats,
    ) -> Dae {
        let max_slots = comps.iter().map(|c| c.slots.len()).max().unwrap_or(0);
        let max_eq = comps.iter().map(|c| c.neq).max().unwrap_or(0);
        Dae {
            n: names.len(),
            names,
            units,
            differential,
            y0,
            fixed,
            comps,
            node_sums,
            origins,
            pattern,
            modes,
            surfaces,
            time_events,
            outputs,
            stats,
            warnings: Vec::new(),
            elim: None,
            max_slots,
            x: vec![0.0; max_slots],
            dx: vec![0.0; max_slots],
            xd: vec![Dual::default(); max_slots],
            dxd: vec![Dual::default(); max_slots],
            rd: vec![Dual::default(); max_eq],
        }
    }

    /// Number of nonzeros of the Jacobian pattern.
    pub fn nnz(&self) -> usize {
        self.pattern.row_idx.len()
    }

    /// `r = F(t, y, ẏ)`.
    pub fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        if self.elim.is_some() {
            self.reduced_residual(t, y, yp, r);
            return;
        }
        let (x, dx) = (&mut self.x, &mut self.dx);
        for c in &self.comps {
            c.gather(y, yp, x, dx);
            c.model.residuals_f64(&c.view(t, x, dx, &self.modes), &mut r[c.row0..c.row0 + c.neq]);
        }
        for s in &self.node_sums {
            r[s.row] = s.terms.iter().map(|&(i, sg)| sg * y[i as usize]).sum();
        }
    }

    /// Calls `put(row, col, value)` for every entry of `∂F/∂y + cj·∂F/∂ẏ`, with the sparse value
    /// index of the entry. Entries of one (row, col) may come in several parts: add them.
    #[inline]
    fn jacobian_entries(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut put: impl FnMut(usize, usize, u32, f64),
    ) {
        let (xd, dxd, rd) = (&mut self.xd, &mut self.dxd, &mut self.rd);
        for c in &self.comps {
            let ns = c.slots.len();
            for (k, s) in c.slots.iter().enumerate() {
                xd[k] = Dual::new(s.value(y), 0.0);
                dxd[k] = Dual::new(s.derivative(yp), 0.0);
            }
            let modes = &self.modes[c.mode0..c.mode0 + c.nmodes];
            for (ti, (&u, seeds)) in c.touched.iter().zip(&c.seeds).enumerate() {
                for &(k, sg) in seeds {
                    xd[k as usize].d = sg;
                    dxd[k as usize].d = cj * sg;
                }
                let e = Eval::new(t, &xd[..ns], &dxd[..ns], &c.port_slot, c.var_base, modes);
                c.model.residuals_dual(&e, &mut rd[..c.neq]);
                for (j, r) in rd[..c.neq].iter().enumerate() {
                    let pos = c.jac_pos[ti * c.neq + j];
                    if pos != u32::MAX {
                        put(c.row0 + j, u as usize, pos, r.d);
                    }
                }
                for &(k, _) in seeds {
                    xd[k as usize].d = 0.0;
                    dxd[k as usize].d = 0.0;
                }
            }
        }
        for s in &self.node_sums {
            for (&(i, sg), &pos) in s.terms.iter().zip(&s.pos) {
                put(s.row, i as usize, pos, sg);
            }
        }
    }

    /// Dense Jacobian, column-major `n × n`, added into `jac` (which the caller zeroes).
    pub fn jacobian_dense(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut set: impl FnMut(usize, usize, f64),
    ) {
        if self.elim.is_some() {
            self.reduced_jacobian(t, cj, y, yp, |r, c, _, v| set(r, c, v));
            return;
        }
        self.jacobian_entries(t, cj, y, yp, |r, c, _, v| set(r, c, v));
    }

    /// Sparse Jacobian values in [`Dae::pattern`] order, added into `values` (zeroed by the caller).
    pub fn jacobian_sparse(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], values: &mut [f64]) {
        if self.elim.is_some() {
            self.reduced_jacobian(t, cj, y, yp, |_, _, pos, v| values[pos as usize] += v);
            return;
        }
        self.jacobian_entries(t, cj, y, yp, |_, _, pos, v| values[pos as usize] += v);
    }

    /// Surface values `g` (one per [`Dae::surfaces`]).
    pub fn surface_values(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        if self.elim.is_some() {
            self.reduced_surfaces(t, y, yp, g);
            return;
        }
        if let Some((z, zp)) = self.take_full(t, y, yp, crate::reduce::Need::Surfaces) {
            self.surface_values_full(t, &z, &zp, g);
            self.put_back(z, zp);
        } else {
            self.surface_values_full(t, y, yp, g);
        }
    }

    fn surface_values_full(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        let (x, dx) = (&mut self.x, &mut self.dx);
        for c in self.comps.iter().filter(|c| c.nsurf > 0) {
            c.gather(y, yp, x, dx);
            c.model.surfaces_f64(&c.view(t, x, dx, &self.modes), &mut g[c.surf0..c.surf0 + c.nsurf]);
        }
    }

    /// Applies component `comp`'s reaction to a crossing of its surface `local`.
    pub fn on_surface(
        &mut self,
        comp: usize,
        local: usize,
        dir: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> Option<&'static str> {
        if let Some((z, zp)) = self.take_full(t, y, yp, crate::reduce::Need::All) {
            let what = self.on_surface_full(comp, local, dir, t, &z, &zp);
            self.put_back(z, zp);
            return what;
        }
        self.on_surface_full(comp, local, dir, t, y, yp)
    }

    fn on_surface_full(
        &mut self,
        comp: usize,
        local: usize,
        dir: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> Option<&'static str> {
        let c = &self.comps[comp];
        let ns = c.slots.len();
        c.gather(y, yp, &mut self.x, &mut self.dx);
        let modes = &mut self.modes[c.mode0..c.mode0 + c.nmodes];
        let snapshot: Vec<i32> = modes.to_vec();
        let e = Eval::new(t, &self.x[..ns], &self.dx[..ns], &c.port_slot, c.var_base, &snapshot);
        c.model.on_surface(local, dir, &e, modes)
    }

    /// Applies time event `k` of [`Dae::time_events`].
    pub fn on_time_event(&mut self, k: usize) -> &'static str {
        let ev = &self.time_events[k];
        let c = &self.comps[ev.comp];
        c.model.on_time_event(ev.local, &mut self.modes[c.mode0..c.mode0 + c.nmodes])
    }

    /// Sets every component's modes from the values `y`, `yp` at time `t` (before the first
    /// step). The derivatives matter: a substituted unknown may be computed from them (the
    /// current of a capacitor, `C·v̇`, and from it the voltage across a resistor in series), so
    /// before the consistent initialisation they are guesses and the modes are chosen again
    /// from the consistent values.
    pub fn init_modes(&mut self, t: f64, y: &[f64], yp: &[f64]) {
        if let Some((z, zp)) = self.take_full(t, y, yp, crate::reduce::Need::All) {
            self.init_modes_full(t, &z, &zp);
            self.put_back(z, zp);
        } else {
            self.init_modes_full(t, y, yp);
        }
    }

    fn init_modes_full(&mut self, t: f64, y: &[f64], yp: &[f64]) {
        for c in &self.comps {
            if c.nmodes == 0 {
                continue;
            }
            let ns = c.slots.len();
            for (k, s) in c.slots.iter().enumerate() {
                self.x[k] = s.value(y);
                self.dx[k] = s.derivative(yp);
            }
            let snapshot: Vec<i32> = self.modes[c.mode0..c.mode0 + c.nmodes].to_vec();
            let e = Eval::new(t, &self.x[..ns], &self.dx[..ns], &c.port_slot, c.var_base, &snapshot);
            c.model.init_modes(&e, &mut self.modes[c.mode0..c.mode0 + c.nmodes]);
        }
    }

    /// Values of the outputs for unknowns `y` (and `yp`, which substituted unknowns may need) at `t`.
    pub fn output_values(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) {
        if let Some((z, zp)) = self.take_full(t, y, yp, crate::reduce::Need::Outputs) {
            for (o, v) in self.outputs.iter().zip(out) {
                *v = o.slot.value(&z);
            }
            self.put_back(z, zp);
        } else {
            for (o, v) in self.outputs.iter().zip(out) {
                *v = o.slot.value(y);
            }
        }
    }

    /// Whether the outputs depend on `yp` (substituted unknowns can).
    pub fn outputs_need_derivatives(&self) -> bool {
        self.elim.as_ref().is_some_and(|e| e.outputs_read_derivatives())
    }

    /// The component that residual row `row` belongs to, in words.
    pub fn describe_row(&self, row: usize) -> String {
        self.origin_text(self.full_row(row))
    }

    /// Largest number of local slots of any component (scratch size).
    pub fn max_slots(&self) -> usize {
        self.max_slots
    }
}
