//! The compiled system `F(t, y, ẏ) = 0` in a flat, allocation-free evaluation form.

use kirchhoff_model::{Eval, Model};

use crate::form::{Form, Identity};
use crate::full::Full;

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
    pub slots: Box<[SlotRef]>,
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
    pub surface_reads: Box<[u32]>,
    /// The local slots (of unknowns) the surfaces read.
    pub surface_slots: Box<[u16]>,
    /// Distinct unknowns this component's equations depend on.
    pub touched: Box<[u32]>,
    /// The local slots that map to each touched unknown and their signs: `(ti, slot, sign)`,
    /// grouped by the index `ti` into [`CompiledComponent::touched`] in increasing order, every
    /// touched unknown with at least one entry (one allocation per component, not one per
    /// touched unknown).
    pub seeds: Box<[(u16, u16, f64)]>,
    /// For each touched unknown `ti` and equation `j`: position `ti * neq + j` holds the index in
    /// the sparse value array, or `u32::MAX` where structurally zero.
    pub jac_pos: Box<[u32]>,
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
    /// For a product of two slots (a port's power, `port.power` = across × through, positive
    /// into the component): the second factor.
    pub times: Option<SlotRef>,
}

impl Output {
    /// The output's value from the full unknowns `z`.
    pub fn value(&self, z: &[f64]) -> f64 {
        match self.times {
            None => self.slot.value(z),
            Some(b) => self.slot.value(z) * b.value(z),
        }
    }
}

/// Compressed sparse column pattern of the Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Csc {
    /// Column starts, `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row of each entry, increasing within a column.
    pub row_idx: Vec<usize>,
}

/// The compiled model: the description of the system IDA integrates (its unknowns, rows,
/// pattern, surfaces, events and outputs) and its evaluation, the [`Full`] system behind one of
/// two [`Form`]s. Its API is [`crate::System`].
pub struct Dae {
    /// Number of unknowns (= equations) IDA integrates.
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
    /// Origin of each row of the full system.
    pub origins: Vec<Origin>,
    /// Union sparsity pattern over all modes, for `∂F/∂y + c·∂F/∂ẏ`.
    pub pattern: Csc,
    /// Surfaces.
    pub surfaces: Vec<SurfaceInfo>,
    /// Time events, sorted by time.
    pub time_events: Vec<TimeEvent>,
    /// Outputs (slots of the full unknowns).
    pub outputs: Vec<Output>,
    /// Counts for `check`.
    pub stats: StructureStats,
    /// What the compiler used differently from what the file says (an initial value that cannot
    /// be met), for the command line to print; the DAE is valid as it is.
    pub warnings: Vec<kirchhoff_netlist::Diagnostic>,
    /// The components, node sums and modes over the full unknowns.
    pub(crate) full: Full,
    /// How IDA's unknowns map to the full system.
    pub(crate) form: Box<dyn Form>,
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
        Dae {
            n: names.len(),
            names,
            units,
            differential,
            y0,
            fixed,
            origins,
            pattern,
            surfaces,
            time_events,
            outputs,
            stats,
            warnings: Vec::new(),
            full: Full::new(comps, node_sums, modes),
            form: Box::new(Identity),
        }
    }

    /// Number of nonzeros of the Jacobian pattern.
    pub fn nnz(&self) -> usize {
        self.pattern.row_idx.len()
    }

    /// The components, in the compiler's order.
    pub fn components(&self) -> &[CompiledComponent] {
        &self.full.comps
    }

    /// Sets the value of input `comp` (an index into [`Dae::components`]; an `Input`, as the
    /// netlist's `inputs` declare) to `value` (SI), seen from the next evaluation of the residual
    /// on. Returns false, changing nothing, when `comp` is not an input or out of range. The
    /// caller restarts the integration when the value jumps (a time event).
    pub fn set_input(&mut self, comp: usize, value: f64) -> bool {
        self.full.comps.get_mut(comp).is_some_and(|c| c.model.set_input(value))
    }

    /// The components' node sums.
    pub fn node_sums(&self) -> &[NodeSum] {
        &self.full.node_sums
    }

    /// The component that residual row `row` (of IDA's rows) belongs to, in words.
    pub fn describe_row(&self, row: usize) -> String {
        self.origins[self.form.full_row(row)].text(&self.full.comps)
    }

    /// Largest number of local slots of any component (scratch size).
    pub fn max_slots(&self) -> usize {
        self.full.max_slots
    }
}
