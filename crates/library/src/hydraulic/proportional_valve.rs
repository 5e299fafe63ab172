//! Proportional 4/3 directional valve, critically centred, with second-order spool dynamics.

use super::orifice::turbulent_flow;
use crate::partial::Toggle;
use kirchhoff_model::{
    Check, Component, ComponentType, Direction, Domain, Eval, Model, Port, Scalar, Start, Var,
};

kirchhoff_model::parameters! {
    /// 4/3 proportional valve. The spool position `x` (−1…1 of the stroke) follows the command
    /// `u` as a second-order system, `ẍ = ωn²·(u − x) − 2·ζ·ωn·ẋ`; the opening `y` is `x` limited
    /// to the stroke ±1, each stop a located event. Critically centred: for `y > 0` the edges
    /// P→A and B→T are open with area `y·area_max`, for `y < 0` P→B and A→T with `−y·area_max`, at
    /// `y = 0` all are shut (the sign of `y` is a located event too). Each edge is the
    /// sharp-edged orifice law of `Orifice` with its laminar transition:
    /// `q = cd·area·sqrt(2/density)·Δp/(Δp² + dp_transition²)^(1/4)`.
    law: "dx/dt = v; dv/dt = omega_n²·(u − x) − 2·zeta·omega_n·v; y = clamp(x, −1, 1); P.q = q_PA + q_PB; A.q = q_AT − q_PA; B.q = q_BT − q_PB; T.q = −(q_AT + q_BT); q_PA = Q(max(y,0)·area_max, P.p − A.p), q_BT = Q(max(y,0)·area_max, B.p − T.p), q_PB = Q(max(−y,0)·area_max, P.p − B.p), q_AT = Q(max(−y,0)·area_max, A.p − T.p), Q(a, Δp) = cd·a·sqrt(2/density)·Δp/(Δp² + dp_transition²)^(1/4)";
    pub struct ProportionalValve4x3 {
        area_max: "m^2", Check::Positive, "area of each metering edge at full stroke";
        cd: "1", Check::Positive, "discharge coefficient", default 0.7;
        density: "kg/m^3", Check::Positive, "fluid density", default 850.0;
        dp_transition: "Pa", Check::Positive, "pressure drop of the laminar–turbulent transition", default 1e4;
        omega_n: "rad/s", Check::Positive, "spool natural frequency", default 300.0;
        zeta: "1", Check::Positive, "spool damping ratio", default 0.8;
        x0: "1", Check::Range(-1.0, 1.0), "initial spool position", default 0.0;
    }
}

kirchhoff_model::slots! {
    physical P, T, A, B;
    signal U;
    var X, V;
}

/// Mode 0: which side of centre the spool is on (1 towards P→A); 1: on the +1 stop; 2: on −1.
const SIDE: usize = 0;
const UPPER: usize = 1;
const LOWER: usize = 2;
const SIDE_T: Toggle = Toggle::on_off("spool to P→A side", "spool to P→B side");
const UPPER_T: Toggle = Toggle::on_off("spool at +1 stop", "spool off +1 stop");
const LOWER_T: Toggle = Toggle { rising: (0, "spool off −1 stop"), falling: (1, "spool at −1 stop") };

impl ProportionalValve4x3 {
    /// Spool opening: the position limited to the stroke, as in the current modes.
    fn opening<S: Scalar>(&self, e: &Eval<S>) -> S {
        if e.mode(UPPER) == 1 {
            S::cst(1.0)
        } else if e.mode(LOWER) == 1 {
            S::cst(-1.0)
        } else {
            e.var(X)
        }
    }
    fn edge<S: Scalar>(&self, opening: S, dp: S) -> S {
        turbulent_flow(dp, self.cd, self.density, self.dp_transition) * opening * self.area_max
    }
}

impl Component for ProportionalValve4x3 {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("P", Domain::Hydraulic, "supply"),
            Port::physical("T", Domain::Hydraulic, "tank (return)"),
            Port::physical("A", Domain::Hydraulic, "service port A (fed for positive spool)"),
            Port::physical("B", Domain::Hydraulic, "service port B (fed for negative spool)"),
            Port::input("u", "spool command, −1…1 of the stroke"),
        ]
    }
    fn variables(&self) -> Vec<Var> {
        vec![
            Var::new("x", "1", "spool position (fraction of stroke)"),
            Var::new("v", "1/s", "spool velocity"),
        ]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec![
            "supply port flow",
            "tank port flow",
            "port A flow",
            "port B flow",
            "spool kinematics",
            "spool dynamics",
        ]
    }
    fn starts(&self) -> Vec<Start> {
        vec![Start::fixed(X, self.x0), Start::fixed(V, 0.0)]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let y = self.opening(e);
        let zero = S::cst(0.0);
        let (pos, neg) = if e.mode(SIDE) == 1 { (y, zero) } else { (zero, -y) };
        let (pp, pt, pa, pb) = (e.across(P), e.across(T), e.across(A), e.across(B));
        let q_pa = self.edge(pos, pp - pa);
        let q_bt = self.edge(pos, pb - pt);
        let q_pb = self.edge(neg, pp - pb);
        let q_at = self.edge(neg, pa - pt);
        r[0] = e.through(P) - (q_pa + q_pb);
        r[1] = e.through(T) + (q_at + q_bt);
        r[2] = e.through(A) - (q_at - q_pa);
        r[3] = e.through(B) - (q_bt - q_pb);
        let (x, v) = (e.var(X), e.var(V));
        let wn = self.omega_n;
        r[4] = e.der(X) - v;
        r[5] = e.der(V) - (e.signal(U) - x) * (wn * wn) + v * (2.0 * self.zeta * wn);
    }
    fn n_modes(&self) -> usize {
        3
    }
    fn mode_text(&self, m: usize, value: i32) -> Option<String> {
        Some(
            match (m, value) {
                (SIDE, 1) => "P→A, B→T",
                (SIDE, _) => "P→B, A→T",
                (UPPER, 1) => "at the +1 stop",
                (LOWER, 1) => "at the −1 stop",
                _ => "within the stroke",
            }
            .into(),
        )
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        let x = e.var(X);
        modes[SIDE] = SIDE_T.mode_of(x);
        modes[UPPER] = UPPER_T.mode_of(x - 1.0);
        modes[LOWER] = LOWER_T.mode_of(x + 1.0);
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["spool centre", "spool +1 stop", "spool −1 stop"]
    }
    fn surface_values<S: Scalar>(&self, e: &Eval<S>, g: &mut [S]) {
        let x = e.var(X);
        g[SIDE] = x;
        g[UPPER] = x - 1.0;
        g[LOWER] = x + 1.0;
    }
    fn on_surface(
        &self,
        s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        let toggle = [SIDE_T, UPPER_T, LOWER_T][s];
        toggle.switch(dir, &mut modes[s])
    }
}

/// Proportional 4/3 valve.
pub static PROPORTIONAL_VALVE_4X3: ComponentType = ComponentType {
    name: "ProportionalValve4x3",
    domain: "hydraulic",
    summary: "critically centred 4/3 proportional valve: orifice metering edges, second-order spool, stroke limited by events",
    doc: ProportionalValve4x3::LAW,
    params: ProportionalValve4x3::PARAMS,
    build: |p| Ok(Box::new(ProportionalValve4x3::from_params(p)) as Box<dyn Model>),
};
