//! Force (translational) and torque (rotational) sources.

use super::Mech;
use kirchhoff_model::{Component, Domain, Eval, Params, Port, Scalar, UnitRule};

kirchhoff_model::slots! {
    physical FLANGE;
    signal DRIVE;
}

/// Drives its flange with force `f` (rotational: torque `tau`): the input signal, or the parameter
/// when the input is unconnected. A positive drive pushes the flange towards +x (turns it towards
/// +phi).
pub struct Source {
    pub(super) m: Mech,
    pub(super) drive: f64,
}

impl Component for Source {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("flange", self.m.domain, "driven flange"),
            Port::input_or(self.m.effort, self.drive, self.m.words.drive),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec![match self.m.domain {
            Domain::Rotational => "applied torque",
            _ => "applied force",
        }]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.through(FLANGE) + e.signal(DRIVE);
    }
    fn unit_rules(&self, _p: &Params) -> Vec<UnitRule> {
        let through = self.m.domain.through().map_or("1", |t| t.1);
        vec![UnitRule::is(DRIVE.port(), UnitRule::dim_of(through))]
    }
}
