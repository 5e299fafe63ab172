//! Run settings given on the command line, over the model file's.

use crate::solver;

/// Run settings given on the command line, over the model file's: the one place where the
/// command line changes a run's [`crate::netlist::Settings`].
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RunOverrides {
    pub(super) stop: Option<f64>,
    pub(super) rtol: Option<f64>,
    pub(super) atol: Option<f64>,
    pub(super) linear_solver: Option<solver::LinearSolver>,
}

impl RunOverrides {
    /// Applies the options to `settings` and checks the result with the validator the parser
    /// applies to the file ([`crate::netlist::Settings::check`]). The file's settings passed it,
    /// so a failure is the command line's: the message names the options involved (`--stop nan`,
    /// or `--stop` for an `output_step` too small for the longer run).
    pub(super) fn apply(&self, settings: &mut crate::netlist::Settings) -> Result<(), String> {
        let options =
            [("stop", "--stop", self.stop), ("rtol", "--rtol", self.rtol), ("atol", "--atol", self.atol)];
        let mut s = settings.clone();
        s.stop = self.stop.unwrap_or(s.stop);
        s.rtol = self.rtol.unwrap_or(s.rtol);
        s.atol = self.atol.unwrap_or(s.atol);
        s.linear_solver = self.linear_solver.unwrap_or(s.linear_solver);
        s.check().map_err(|b| {
            let named: Vec<String> = options
                .iter()
                .filter_map(|&(key, flag, v)| {
                    v.filter(|_| key == b.key || b.with.contains(&key)).map(|v| format!("{flag} {v}"))
                })
                .collect();
            if named.is_empty() {
                format!("setting {}", b.message)
            } else {
                format!("{}: {}", named.join(", "), b.message)
            }
        })?;
        *settings = s;
        Ok(())
    }
}
