//! The full system: every component and node sum of the model over the full unknowns (aliases
//! and constants already eliminated), with the current modes and the scratch its evaluations use.
//!
//! Contract: every method takes the full unknowns `z`, `ż` (the vector IDA integrates when
//! nothing is substituted, or the reduced form's expansion of it, see [`crate::form`]). Residual
//! rows are the compiler's rows (component equations, then node sums); Jacobian entries come
//! with their position in the full pattern. No method allocates.

use kirchhoff_model::{Direction, Dual, Eval};

use crate::dae::{CompiledComponent, NodeSum, TimeEvent};

/// The components and node sums of a compiled model, and its discrete state (the modes).
pub struct Full {
    /// Components, in the compiler's order.
    pub comps: Vec<CompiledComponent>,
    /// Node sums.
    pub node_sums: Vec<NodeSum>,
    /// Current discrete modes (component `c`'s are `modes[c.mode0..c.mode0 + c.nmodes]`).
    pub modes: Vec<i32>,
    /// Largest number of local slots of any component.
    pub(crate) max_slots: usize,
    /// Most equations of one component.
    pub(crate) max_eq: usize,
    x: Vec<f64>,
    dx: Vec<f64>,
    xd: Vec<Dual>,
    dxd: Vec<Dual>,
    rd: Vec<Dual>,
}

impl Full {
    pub(crate) fn new(comps: Vec<CompiledComponent>, node_sums: Vec<NodeSum>, modes: Vec<i32>) -> Self {
        let max_slots = comps.iter().map(|c| c.slots.len()).max().unwrap_or(0);
        let max_eq = comps.iter().map(|c| c.neq).max().unwrap_or(0);
        Full {
            comps,
            node_sums,
            modes,
            max_slots,
            max_eq,
            x: vec![0.0; max_slots],
            dx: vec![0.0; max_slots],
            xd: vec![Dual::default(); max_slots],
            dxd: vec![Dual::default(); max_slots],
            rd: vec![Dual::default(); max_eq],
        }
    }

    /// `r = F(t, z, ż)` over every row.
    pub(crate) fn residual(&mut self, t: f64, z: &[f64], zp: &[f64], r: &mut [f64]) {
        let (x, dx) = (&mut self.x, &mut self.dx);
        for c in &self.comps {
            c.gather(z, zp, x, dx);
            c.model.residuals_f64(&c.view(t, x, dx, &self.modes), &mut r[c.row0..c.row0 + c.neq]);
        }
        for s in &self.node_sums {
            r[s.row] = s.terms.iter().map(|&(i, sg)| sg * z[i as usize]).sum();
        }
    }

    /// Calls `put(row, col, value)` for every entry of `cy·∂F/∂z + cyp·∂F/∂ż` (IDA's iteration
    /// matrix with `cy = 1`, `cyp = cj`), with the sparse value index of the entry. Entries of one
    /// (row, col) may come in several parts: add them.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn jacobian_entries(
        &mut self,
        t: f64,
        cy: f64,
        cyp: f64,
        z: &[f64],
        zp: &[f64],
        mut put: impl FnMut(usize, usize, u32, f64),
    ) {
        let (xd, dxd, rd) = (&mut self.xd, &mut self.dxd, &mut self.rd);
        for c in &self.comps {
            let ns = c.slots.len();
            for (k, s) in c.slots.iter().enumerate() {
                xd[k] = Dual::new(s.value(z), 0.0);
                dxd[k] = Dual::new(s.derivative(zp), 0.0);
            }
            let modes = &self.modes[c.mode0..c.mode0 + c.nmodes];
            for seeds in c.seeds.chunk_by(|a, b| a.0 == b.0) {
                let ti = seeds[0].0 as usize;
                let u = c.touched[ti];
                for &(_, k, sg) in seeds {
                    xd[k as usize].d = cy * sg;
                    dxd[k as usize].d = cyp * sg;
                }
                let e = Eval::new(t, &xd[..ns], &dxd[..ns], &c.port_slot, c.var_base, modes);
                c.model.residuals_dual(&e, &mut rd[..c.neq]);
                for (j, r) in rd[..c.neq].iter().enumerate() {
                    let pos = c.jac_pos[ti * c.neq + j];
                    if pos != u32::MAX {
                        put(c.row0 + j, u as usize, pos, r.d);
                    }
                }
                for &(_, k, _) in seeds {
                    xd[k as usize].d = 0.0;
                    dxd[k as usize].d = 0.0;
                }
            }
        }
        for s in &self.node_sums {
            for (&(i, sg), &pos) in s.terms.iter().zip(&s.pos) {
                put(s.row, i as usize, pos, cy * sg);
            }
        }
    }

    /// Every component's surface values into `g`.
    pub(crate) fn surfaces(&mut self, t: f64, z: &[f64], zp: &[f64], g: &mut [f64]) {
        let (x, dx) = (&mut self.x, &mut self.dx);
        for c in self.comps.iter().filter(|c| c.nsurf > 0) {
            c.gather(z, zp, x, dx);
            c.model.surfaces_f64(&c.view(t, x, dx, &self.modes), &mut g[c.surf0..c.surf0 + c.nsurf]);
        }
    }

    /// Component `comp`'s reaction to a crossing of its surface `local`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn on_surface(
        &mut self,
        comp: usize,
        local: usize,
        dir: Direction,
        t: f64,
        z: &[f64],
        zp: &[f64],
    ) -> Option<&'static str> {
        let c = &self.comps[comp];
        let ns = c.slots.len();
        c.gather(z, zp, &mut self.x, &mut self.dx);
        let modes = &mut self.modes[c.mode0..c.mode0 + c.nmodes];
        let snapshot: Vec<i32> = modes.to_vec();
        let e = Eval::new(t, &self.x[..ns], &self.dx[..ns], &c.port_slot, c.var_base, &snapshot);
        c.model.on_surface(local, dir, &e, modes)
    }

    /// Every component chooses its modes from the values `z`, `ż` at `t`.
    pub(crate) fn init_modes(&mut self, t: f64, z: &[f64], zp: &[f64]) {
        for c in &self.comps {
            if c.nmodes == 0 {
                continue;
            }
            let ns = c.slots.len();
            c.gather(z, zp, &mut self.x, &mut self.dx);
            let snapshot: Vec<i32> = self.modes[c.mode0..c.mode0 + c.nmodes].to_vec();
            let e = Eval::new(t, &self.x[..ns], &self.dx[..ns], &c.port_slot, c.var_base, &snapshot);
            c.model.init_modes(&e, &mut self.modes[c.mode0..c.mode0 + c.nmodes]);
        }
    }

    /// Applies a time event.
    pub(crate) fn on_time_event(&mut self, ev: &TimeEvent) -> &'static str {
        let c = &self.comps[ev.comp];
        c.model.on_time_event(ev.local, &mut self.modes[c.mode0..c.mode0 + c.nmodes])
    }
}
