//! The two forms a compiled model takes towards its solver: the full system itself
//! ([`Identity`]: IDA's unknowns are the full unknowns), or the reduced system of
//! [`crate::reduced::Reduced`] (explicit equations substituted, IDA's unknowns a subset).
//!
//! Contract: a form maps IDA's vector `y`, `ẏ` to the full unknowns ([`Form::expand`]) and gives
//! the residual, the exact Jacobian and the surfaces in IDA's unknowns and rows. Everything else
//! (events, modes, outputs) goes through the expansion to the [`Full`] system, so the model API
//! in [`crate::system`] has no branch on the form.

use crate::full::Full;

/// Which substituted unknowns a caller of [`Form::expand`] needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Need {
    /// Every one (residual, events).
    All,
    /// Those the surfaces read.
    Surfaces,
    /// Those the outputs read.
    Outputs,
}

/// How IDA's unknowns relate to the full system (see the module documentation).
pub(crate) trait Form: Send {
    /// The full unknowns `z`, `ż` for IDA's `y`, `ẏ` at `t`: `y`, `ẏ` themselves in the full
    /// form; in the reduced form its scratch, with the substituted unknowns that `need` names
    /// computed (the others keep whatever the last expansion left).
    fn expand<'a>(
        &'a mut self,
        full: &Full,
        t: f64,
        y: &'a [f64],
        yp: &'a [f64],
        need: Need,
    ) -> (&'a [f64], &'a [f64]);
    /// `r = F(t, y, ẏ)` in IDA's rows.
    fn residual(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]);
    /// `∂F/∂y + cj·∂F/∂ẏ` in the order of the form's pattern, added into `values`.
    #[allow(clippy::too_many_arguments)]
    fn jacobian_sparse(
        &mut self,
        full: &mut Full,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        values: &mut [f64],
    );
    /// `cy·∂F/∂y + cyp·∂F/∂ẏ` entry by entry: `set(row, col, value)`, parts of one entry to be
    /// added.
    #[allow(clippy::too_many_arguments)]
    fn jacobian_dense(
        &mut self,
        full: &mut Full,
        t: f64,
        cy: f64,
        cyp: f64,
        y: &[f64],
        yp: &[f64],
        set: &mut dyn FnMut(usize, usize, f64),
    );
    /// Every surface's value.
    fn surfaces(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]);
    /// The derivatives of full unknowns `wanted[k]` with respect to IDA's unknowns and their
    /// derivatives at `(t, y, ẏ)`, exactly: `put(k, col, ∂z/∂y_col, ∂z/∂ẏ_col)` for every
    /// nonzero pair. The unknowns must be ones the outputs read (the outputs' chain computes them).
    #[allow(clippy::too_many_arguments)]
    fn outputs_jacobian(
        &mut self,
        full: &Full,
        t: f64,
        y: &[f64],
        yp: &[f64],
        wanted: &[usize],
        put: &mut dyn FnMut(usize, usize, f64, f64),
    );
    /// The full system's row of IDA's row `row`.
    fn full_row(&self, row: usize) -> usize;
    /// IDA's index of full unknown `u`, `None` where it is substituted.
    fn reduced_index(&self, u: usize) -> Option<usize>;
    /// Whether the outputs read `ẏ` (substituted unknowns computed from derivatives can).
    fn outputs_read_derivatives(&self) -> bool;
    /// `r = F(t, y, ẏ)` as [`Form::residual`], each part's wall time added to `costs`
    /// ([`crate::profile`]).
    fn residual_timed(
        &mut self,
        full: &mut Full,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
        costs: &mut crate::profile::ResidualCosts,
    );
    /// The independent subsystems, when this form can evaluate one of them alone (the reduced
    /// form); the methods below are called only then.
    fn subsystems(&self) -> Option<&crate::subsystems::Subsystems> {
        None
    }
    /// [`Form::expand`] with [`Need::All`] for subsystem `s` alone: its full unknowns computed,
    /// the others' entries as the last expansion left them.
    fn expand_of<'a>(
        &'a mut self,
        full: &Full,
        _s: usize,
        t: f64,
        y: &'a [f64],
        yp: &'a [f64],
    ) -> (&'a [f64], &'a [f64]) {
        self.expand(full, t, y, yp, Need::All)
    }
    /// The full unknowns as the last expansions left them (the reduced form's scratch), `None`
    /// for the full form (whose full unknowns are IDA's own vectors).
    fn expanded(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    /// [`Form::residual`]'s rows of subsystem `s` alone, into their entries of `r`.
    fn residual_of(&mut self, _full: &mut Full, _s: usize, _t: f64, _y: &[f64], _yp: &[f64], _r: &mut [f64]) {
    }
    /// Subsystem `s`'s block of the Jacobian of a consistent initialisation: `∂F/∂ẏ` in the
    /// column of an unknown whose `rate` is set, `∂F/∂y` in the others: `set(row, col, value)`
    /// in IDA's indices, its nonzero entries only.
    #[allow(clippy::too_many_arguments)]
    fn consistency_block(
        &mut self,
        _full: &mut Full,
        _s: usize,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        _rate: &[bool],
        _set: &mut dyn FnMut(usize, usize, f64),
    ) {
    }
    /// [`Form::surfaces`] of subsystem `s` alone, into their entries of `g`.
    fn surfaces_of(&mut self, _full: &mut Full, _s: usize, _t: f64, _y: &[f64], _yp: &[f64], _g: &mut [f64]) {
    }
    /// Rows evaluated as dot products in one residual.
    fn affine_rows(&self) -> usize {
        0
    }
    /// Every full unknown that follows a state as a merged state, with IDA's index of that state.
    fn merged(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    /// The reduced form's internals, for the tests that check them.
    #[cfg(test)]
    fn as_reduced(&self) -> Option<&crate::reduced::Reduced> {
        None
    }
}

/// The full form: IDA integrates the full system.
pub(crate) struct Identity;

impl Form for Identity {
    fn expand<'a>(
        &'a mut self,
        _full: &Full,
        _t: f64,
        y: &'a [f64],
        yp: &'a [f64],
        _need: Need,
    ) -> (&'a [f64], &'a [f64]) {
        (y, yp)
    }

    fn residual(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        full.residual(t, y, yp, r);
    }

    fn jacobian_sparse(
        &mut self,
        full: &mut Full,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        values: &mut [f64],
    ) {
        full.jacobian_entries(t, 1.0, cj, y, yp, |_, _, pos, v| values[pos as usize] += v);
    }

    fn jacobian_dense(
        &mut self,
        full: &mut Full,
        t: f64,
        cy: f64,
        cyp: f64,
        y: &[f64],
        yp: &[f64],
        set: &mut dyn FnMut(usize, usize, f64),
    ) {
        full.jacobian_entries(t, cy, cyp, y, yp, |r, c, _, v| set(r, c, v));
    }

    fn surfaces(&mut self, full: &mut Full, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) {
        full.surfaces(t, y, yp, g);
    }

    fn outputs_jacobian(
        &mut self,
        _full: &Full,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        wanted: &[usize],
        put: &mut dyn FnMut(usize, usize, f64, f64),
    ) {
        for (k, &u) in wanted.iter().enumerate() {
            put(k, u, 1.0, 0.0);
        }
    }

    fn full_row(&self, row: usize) -> usize {
        row
    }

    fn reduced_index(&self, u: usize) -> Option<usize> {
        Some(u)
    }

    fn outputs_read_derivatives(&self) -> bool {
        false
    }

    fn residual_timed(
        &mut self,
        full: &mut Full,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
        costs: &mut crate::profile::ResidualCosts,
    ) {
        crate::profile::full_residual_timed(full, t, y, yp, r, costs);
    }
}
