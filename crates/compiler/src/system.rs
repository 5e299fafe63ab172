//! The model API: what a compiled model offers the code that runs it.
//!
//! A compiled model is the implicit DAE `F(t, y, ẏ) = 0` in the unknowns IDA integrates (the
//! states and the algebraic unknowns that are not substituted), with discrete modes switched at
//! zero crossings of its surfaces and at time events. Whether some unknowns are substituted (the
//! reduced form) or not (the full form) is invisible here: the methods take IDA's `y`, `ẏ`, and
//! the full unknowns are reached through [`System::full_values`].
//!
//! Its three consumers use it so:
//! - **The IDA driver** (`kirchhoff-solver`): [`System::residual`] and the exact
//!   [`System::jacobian_sparse`] or [`System::jacobian_dense`] with IDA's `cj` in the Newton
//!   iterations; [`System::surface_values`] as IDA's root functions; at a located crossing
//!   [`System::on_surface`] (and [`System::on_time_event`] at a time event), then a consistent
//!   re-initialisation; [`System::init_modes`] before the first step; [`System::output_values`]
//!   at every output time.
//! - **A linearizer** (`src/linearize`): at an operating point `(t, y, ẏ)` with the modes in
//!   force, [`System::jacobian_parts`] gives `∂F/∂y` and `∂F/∂ẏ` exactly and
//!   [`System::outputs_jacobian`] the outputs' derivatives; [`System::differential`] says which
//!   unknowns are states; an input is the row `d − u = 0` of an opaque perturbation point
//!   ([`kirchhoff_model::Component::opaque`]) found with [`System::full_row`], so that `∂F/∂u`
//!   is −1 there.
//! - **An FMU runtime**: continuous states are the differential unknowns, derivatives come from
//!   solving `F = 0` for `ẏ` and the algebraic unknowns (the residual and Jacobian as above), the
//!   event indicators are `surface_values`, `on_surface`/`on_time_event` switch modes in
//!   `fmi2NewDiscreteStates`, and every variable's value by reference is read from
//!   `full_values`.

use kirchhoff_model::Direction;

use crate::dae::{Csc, Dae, SlotRef};
use crate::form::Need;
use crate::subsystems::Subsystems;

/// The model API (see the module documentation).
pub trait System {
    /// Number of unknowns (= rows) IDA integrates.
    fn dimension(&self) -> usize;
    /// Whether each unknown's derivative appears (a state) or not (an algebraic unknown).
    fn differential(&self) -> &[bool];
    /// The union sparsity pattern of `∂F/∂y + cj·∂F/∂ẏ` over every mode.
    fn pattern(&self) -> &Csc;
    /// `r = F(t, y, ẏ)`.
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]);
    /// `∂F/∂y + cj·∂F/∂ẏ` in [`System::pattern`] order, added into `values` (zeroed by the caller).
    fn jacobian_sparse(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], values: &mut [f64]);
    /// The same entry by entry: `set(row, col, value)`; parts of one entry are to be added.
    fn jacobian_dense(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], set: impl FnMut(usize, usize, f64));
    /// `∂F/∂y` and `∂F/∂ẏ` apart, exactly (each from its own seeds, not a difference): entry by
    /// entry into `dy(row, col, value)` and `dyp(row, col, value)`, parts of one entry to be added.
    fn jacobian_parts(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        dy: impl FnMut(usize, usize, f64),
        dyp: impl FnMut(usize, usize, f64),
    );
    /// Surface values `g`, one per surface.
    fn surface_values(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]);
    /// Applies component `comp`'s reaction to a crossing of its surface `local` in direction
    /// `dir`: what happened (`"open"`), or `None` when the modes do not change.
    #[allow(clippy::too_many_arguments)]
    fn on_surface(
        &mut self,
        comp: usize,
        local: usize,
        dir: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> Option<&'static str>;
    /// [`System::on_surface`] for several crossings at one point `(t, y, ẏ)`, in order:
    /// `offers[k] = (comp, local, dir)`, and what happened to each. The full values are expanded
    /// once, and again after each switch (the new modes may change what the substitutions
    /// compute), so that each offer sees what a call of `on_surface` of its own would see, at
    /// the cost of one expansion per switch instead of one per offer.
    fn on_surfaces(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        offers: &[(usize, usize, Direction)],
    ) -> Vec<Option<&'static str>>;
    /// Applies time event `k` (of the model's sorted time events); returns its name.
    fn on_time_event(&mut self, k: usize) -> &'static str;
    /// Sets every component's modes from the values `y`, `ẏ` at `t`. The derivatives matter: a
    /// substituted unknown may be computed from them (the current of a capacitor, `C·v̇`), so
    /// before the consistent initialisation they are guesses and the modes are chosen again from
    /// the consistent values.
    fn init_modes(&mut self, t: f64, y: &[f64], yp: &[f64]);
    /// The current modes.
    fn modes(&self) -> &[i32];
    /// Sets the modes (a saved set put back).
    fn set_modes(&mut self, modes: &[i32]);
    /// Values of the outputs at `(t, y, ẏ)`.
    fn output_values(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]);
    /// Whether the outputs depend on `ẏ` (substituted unknowns can).
    fn outputs_need_derivatives(&self) -> bool;
    /// Every unknown of the full system, values and derivatives, at `(t, y, ẏ)`.
    fn full_values<'a>(&'a mut self, t: f64, y: &'a [f64], yp: &'a [f64]) -> (&'a [f64], &'a [f64]);
    /// IDA's index of full unknown `u`, `None` where it is substituted.
    fn reduced_index(&self, u: usize) -> Option<usize>;
    /// The outputs' exact derivatives at `(t, y, ẏ)`: `put(output, col, ∂o/∂y_col, ∂o/∂ẏ_col)`
    /// for every nonzero pair (a linearizer's C and D, an FMU's output dependencies).
    fn outputs_jacobian(&mut self, t: f64, y: &[f64], yp: &[f64], put: impl FnMut(usize, usize, f64, f64));
    /// The full system's row (the compiler's row, see [`Dae::origins`]) of IDA's row `row`.
    fn full_row(&self, row: usize) -> usize;
    /// The model's independent subsystems (a fleet's machines), when one of them can be
    /// evaluated alone ([`crate::subsystems`]); `None` for the full form, where the methods
    /// below do nothing.
    fn subsystems(&self) -> Option<&Subsystems>;
    /// The residual's rows of subsystem `s` alone, into their entries of `r` (the others are
    /// left as they are): what [`System::residual`] gives there, at a cost in that subsystem's
    /// size only.
    fn residual_of(&mut self, s: usize, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]);
    /// Subsystem `s`'s block of the Jacobian of a consistent initialisation (the unknowns
    /// IDACalcIC solves for): `∂F/∂ẏ` in a state's column, `∂F/∂y` in an algebraic unknown's,
    /// exactly, as `set(row, col, value)` in IDA's indices (nonzero entries only).
    fn consistency_block(
        &mut self,
        s: usize,
        t: f64,
        y: &[f64],
        yp: &[f64],
        set: impl FnMut(usize, usize, f64),
    );
    /// The surfaces of subsystem `s` alone, into their entries of `g` (the others are left as
    /// they are).
    fn surface_values_of(&mut self, s: usize, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]);
}

impl Dae {
    /// The independent subsystem of component `comp`, when the form has them and the component
    /// belongs to one.
    fn subsystem_of(&self, comp: usize) -> Option<usize> {
        let l = *self.form.subsystems()?.of_component.get(comp)?;
        (l != Subsystems::NONE).then_some(l as usize)
    }
}

impl System for Dae {
    fn dimension(&self) -> usize {
        self.n
    }

    fn differential(&self) -> &[bool] {
        &self.differential
    }

    fn pattern(&self) -> &Csc {
        &self.pattern
    }

    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.form.residual(&mut self.full, t, y, yp, r);
    }

    fn jacobian_sparse(&mut self, t: f64, cj: f64, y: &[f64], yp: &[f64], values: &mut [f64]) {
        self.form.jacobian_sparse(&mut self.full, t, cj, y, yp, values);
    }

    fn jacobian_dense(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut set: impl FnMut(usize, usize, f64),
    ) {
        self.form.jacobian_dense(&mut self.full, t, 1.0, cj, y, yp, &mut set);
    }

    fn jacobian_parts(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        mut dy: impl FnMut(usize, usize, f64),
        mut dyp: impl FnMut(usize, usize, f64),
    ) {
        self.form.jacobian_dense(&mut self.full, t, 1.0, 0.0, y, yp, &mut dy);
        self.form.jacobian_dense(&mut self.full, t, 0.0, 1.0, y, yp, &mut dyp);
    }

    fn surface_values(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        self.form.surfaces(&mut self.full, t, y, yp, g);
    }

    fn on_surface(
        &mut self,
        comp: usize,
        local: usize,
        dir: Direction,
        t: f64,
        y: &[f64],
        yp: &[f64],
    ) -> Option<&'static str> {
        // The component reads only its own slots: in a model of independent subsystems its
        // subsystem's expansion is enough.
        let (z, zp) = match self.subsystem_of(comp) {
            Some(l) => self.form.expand_of(&self.full, l, t, y, yp),
            None => self.form.expand(&self.full, t, y, yp, Need::All),
        };
        self.full.on_surface(comp, local, dir, t, z, zp)
    }

    fn on_surfaces(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        offers: &[(usize, usize, Direction)],
    ) -> Vec<Option<&'static str>> {
        let mut out = Vec::with_capacity(offers.len());
        if offers.iter().all(|&(comp, _, _)| self.subsystem_of(comp).is_some()) {
            // Each offer needs its component's subsystem expanded, once until a switch changes
            // the modes (the subsystems' parts of the scratch are disjoint).
            let mut expanded: Vec<usize> = Vec::new();
            for &(comp, local, dir) in offers {
                let l = self.subsystem_of(comp).expect("checked above");
                if !expanded.contains(&l) {
                    self.form.expand_of(&self.full, l, t, y, yp);
                    expanded.push(l);
                }
                let (z, zp) = self.form.expanded().expect("a form with subsystems has its scratch");
                let what = self.full.on_surface(comp, local, dir, t, z, zp);
                out.push(what);
                if what.is_some() {
                    expanded.clear(); // the modes changed: expand again for the next offer
                }
            }
            return out;
        }
        while out.len() < offers.len() {
            let (z, zp) = self.form.expand(&self.full, t, y, yp, Need::All);
            while let Some(&(comp, local, dir)) = offers.get(out.len()) {
                let what = self.full.on_surface(comp, local, dir, t, z, zp);
                out.push(what);
                if what.is_some() {
                    break; // the modes changed: expand again for the next offer
                }
            }
        }
        out
    }

    fn on_time_event(&mut self, k: usize) -> &'static str {
        self.full.on_time_event(&self.time_events[k])
    }

    fn init_modes(&mut self, t: f64, y: &[f64], yp: &[f64]) {
        let (z, zp) = self.form.expand(&self.full, t, y, yp, Need::All);
        self.full.init_modes(t, z, zp);
    }

    fn modes(&self) -> &[i32] {
        &self.full.modes
    }

    fn set_modes(&mut self, modes: &[i32]) {
        self.full.modes.copy_from_slice(modes);
    }

    fn output_values(&mut self, t: f64, y: &[f64], yp: &[f64], out: &mut [f64]) {
        let (z, _) = self.form.expand(&self.full, t, y, yp, Need::Outputs);
        for (o, v) in self.outputs.iter().zip(out) {
            *v = o.value(z);
        }
    }

    fn outputs_need_derivatives(&self) -> bool {
        self.form.outputs_read_derivatives()
    }

    fn full_values<'a>(&'a mut self, t: f64, y: &'a [f64], yp: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        self.form.expand(&self.full, t, y, yp, Need::All)
    }

    fn reduced_index(&self, u: usize) -> Option<usize> {
        self.form.reduced_index(u)
    }

    fn full_row(&self, row: usize) -> usize {
        self.form.full_row(row)
    }

    fn subsystems(&self) -> Option<&Subsystems> {
        self.form.subsystems()
    }

    fn residual_of(&mut self, s: usize, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        self.form.residual_of(&mut self.full, s, t, y, yp, r);
    }

    fn consistency_block(
        &mut self,
        s: usize,
        t: f64,
        y: &[f64],
        yp: &[f64],
        mut set: impl FnMut(usize, usize, f64),
    ) {
        self.form.consistency_block(&mut self.full, s, t, y, yp, &self.differential, &mut set);
    }

    fn surface_values_of(&mut self, s: usize, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        self.form.surfaces_of(&mut self.full, s, t, y, yp, g);
    }

    fn outputs_jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        mut put: impl FnMut(usize, usize, f64, f64),
    ) {
        // A product output (a port's power) is a · b: its derivative b·da + a·db, the factors'
        // values at the point.
        let products = self.outputs.iter().any(|o| o.times.is_some());
        let z =
            if products { self.form.expand(&self.full, t, y, yp, Need::All).0.to_vec() } else { Vec::new() };
        let mut wanted = Vec::new();
        let mut of = Vec::new();
        for (o, out) in self.outputs.iter().enumerate() {
            let other = |s: Option<SlotRef>| s.map_or(1.0, |s| s.value(&z));
            if let SlotRef::Var { idx, sign } = out.slot {
                wanted.push(idx as usize);
                of.push((o, sign * other(out.times)));
            }
            if let Some(SlotRef::Var { idx, sign }) = out.times {
                wanted.push(idx as usize);
                of.push((o, sign * out.slot.value(&z)));
            }
        }
        self.form.outputs_jacobian(&self.full, t, y, yp, &wanted, &mut |k, c, a, b| {
            let (o, scale) = of[k];
            put(o, c, scale * a, scale * b);
        });
    }
}
