//! Model Exchange: the derivatives, outputs and surfaces solved from the states the importer
//! integrates, and the event iteration of `fmi2NewDiscreteStates`.

use kirchhoff_compiler::{Dae, System};
use kirchhoff_model::Direction;
use kirchhoff_solver::{Consistency, Session};

/// The model as Model Exchange runs it.
pub(crate) struct Me {
    pub(crate) dae: Dae,
    pub(crate) consistency: Consistency,
    pub(crate) t: f64,
    pub(crate) y: Vec<f64>,
    pub(crate) yp: Vec<f64>,
    pub(crate) out: Vec<f64>,
    /// Whether `y`, `yp` and `out` are consistent with the time, the states and the inputs.
    pub(crate) valid: bool,
    /// The surfaces at the last completed step or event, and at the current point.
    pub(crate) g_prev: Vec<f64>,
    pub(crate) g: Vec<f64>,
    /// The next of the model's time events.
    pub(crate) next_te: usize,
}

/// Whether a surface that was at `a` and is at `g` has crossed zero, and in which direction: a
/// sign change, reaching exactly zero from a side, or leaving an exact zero. The last is the
/// solver's rule too (`left_zero` in the run loop): a surface sits exactly at zero after the
/// event that switched on it (a root located on the boundary), and a valve that opened there and
/// whose pressure falls back within the importer's next step must close when it leaves zero on
/// the negative side; left on the side its mode already has, nothing switches.
pub(crate) fn crossing(a: f64, g: f64) -> Option<Direction> {
    match (a, g) {
        (a, g) if a < 0.0 && g >= 0.0 => Some(Direction::Rising),
        (a, g) if a > 0.0 && g <= 0.0 => Some(Direction::Falling),
        (a, g) if a == 0.0 && g > 0.0 => Some(Direction::Rising),
        (a, g) if a == 0.0 && g < 0.0 => Some(Direction::Falling),
        _ => None,
    }
}

impl Me {
    /// Model Exchange of `dae`, starting from the session's consistent initial point and modes.
    pub(crate) fn new(mut dae: Dae, session: &Session) -> Result<Me, String> {
        let (y, yp) = session.state();
        dae.set_modes(session.dae().modes());
        let t = session.time();
        let next_te = dae.time_events.partition_point(|e| e.t <= t);
        let consistency = Consistency::new(&dae);
        let nsurf = dae.surfaces.len();
        let nout = dae.outputs.len();
        let mut me = Me {
            dae,
            consistency,
            t,
            y: y.to_vec(),
            yp: yp.to_vec(),
            out: vec![0.0; nout],
            valid: false,
            g_prev: vec![0.0; nsurf],
            g: vec![0.0; nsurf],
            next_te,
        };
        me.solve()?;
        me.g_prev.copy_from_slice(&me.g);
        Ok(me)
    }

    /// The algebraic unknowns and the derivatives at the current time, states and inputs; the
    /// outputs and surfaces there.
    pub(crate) fn solve(&mut self) -> Result<(), String> {
        if self.valid {
            return Ok(());
        }
        let mut consistent = false;
        for _ in 0..5 {
            if self.consistency.apply(&mut self.dae, self.t, &mut self.y, &mut self.yp) {
                consistent = true;
                break;
            }
        }
        if !consistent {
            let mut r = vec![0.0; self.dae.n];
            self.dae.residual(self.t, &self.y, &self.yp, &mut r);
            if let Some(k) = r.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "at t = {} s the equations cannot be solved for the derivatives: {} is not finite",
                    self.t,
                    self.dae.describe_row(k)
                ));
            }
        }
        self.dae.output_values(self.t, &self.y, &self.yp, &mut self.out);
        self.dae.surface_values(self.t, &self.y, &self.yp, &mut self.g);
        self.valid = true;
        Ok(())
    }

    /// An event: the surfaces that crossed since the last completed step switch their
    /// components, the time events due are applied, and the modes are chosen again from the
    /// consistent values until they agree with them. Returns the events in words.
    pub(crate) fn events(&mut self) -> Result<Vec<String>, String> {
        self.solve()?;
        let mut log = Vec::new();
        let mut fired = Vec::new();
        let (t, nsurf) = (self.t, self.g.len());
        for s in 0..nsurf {
            let Some(dir) = crossing(self.g_prev[s], self.g[s]) else { continue };
            let si = &self.dae.surfaces[s];
            let (comp, local, limit, name) = (si.comp, si.local, si.limit, si.name);
            let cname = self.dae.components()[comp].name.clone();
            if limit.is_some() {
                if dir == Direction::Falling {
                    return Err(format!(
                        "`{cname}`: {name} reached zero at t = {t:.9} s, outside the component's physics"
                    ));
                }
                continue;
            }
            if let Some(what) = self.dae.on_surface(comp, local, dir, t, &self.y, &self.yp) {
                log.push(format!("t = {t:.9} s: {cname} {what}"));
                fired.push(s);
            }
        }
        while let Some((te, comp)) = self.dae.time_events.get(self.next_te).map(|e| (e.t, e.comp)) {
            if te > t + 1e-12 * t.abs().max(1.0) {
                break;
            }
            let what = self.dae.on_time_event(self.next_te);
            log.push(format!("t = {t:.9} s: {} {what}", self.dae.components()[comp].name));
            self.next_te += 1;
            fired.push(usize::MAX);
        }
        if !fired.is_empty() {
            self.valid = false;
            self.solve()?;
            self.settle_modes(&fired, &mut log)?;
        }
        self.g_prev.copy_from_slice(&self.g);
        Ok(log)
    }

    /// After a switch: every other surface whose component's mode disagrees with the side it is
    /// on switches (a jump across a whole band), until the modes agree with the values.
    fn settle_modes(&mut self, fired: &[usize], log: &mut Vec<String>) -> Result<(), String> {
        let nsurf = self.g.len();
        for _ in 0..=nsurf {
            let mut changed = false;
            for s in 0..nsurf {
                let si = &self.dae.surfaces[s];
                let (comp, local) = (si.comp, si.local);
                let follows = self.dae.components()[comp].model.modes_follow_sides();
                if fired.contains(&s) || si.limit.is_some() || !follows {
                    continue;
                }
                let dir = match self.g[s] {
                    g if g > 0.0 => Direction::Rising,
                    g if g < 0.0 => Direction::Falling,
                    _ => continue,
                };
                if let Some(what) = self.dae.on_surface(comp, local, dir, self.t, &self.y, &self.yp) {
                    log.push(format!("t = {:.9} s: {} {what}", self.t, self.dae.components()[comp].name));
                    changed = true;
                }
            }
            if !changed {
                return Ok(());
            }
            self.valid = false;
            self.solve()?;
        }
        Err(format!("at t = {} s the modes do not settle: each choice selects another", self.t))
    }
}

#[cfg(test)]
mod tests {
    use super::crossing;
    use kirchhoff_model::Direction;

    /// Sign changes, reaching zero and leaving zero, as the solver's run loop counts them.
    #[test]
    fn crossings() {
        assert_eq!(crossing(-1.0, 1.0), Some(Direction::Rising));
        assert_eq!(crossing(1.0, -1.0), Some(Direction::Falling));
        assert_eq!(crossing(-1.0, 0.0), Some(Direction::Rising));
        assert_eq!(crossing(0.0, -2.6e-6), Some(Direction::Falling));
        assert_eq!(crossing(0.0, 0.0), None);
        assert_eq!(crossing(1.0, 2.0), None);
    }
}
