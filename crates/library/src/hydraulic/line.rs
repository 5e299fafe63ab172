//! Lumped hydraulic line: compressibility, laminar friction and fluid inertia in N segments.

use kirchhoff_model::{
    Check, Component, ComponentType, Domain, Eval, Model, OwnVar, Port, Scalar, Start, Var,
};

/// The most segments a line may have.
pub const MAX_SEGMENTS: usize = 16;
const P_NAMES: [&str; MAX_SEGMENTS] =
    ["p1", "p2", "p3", "p4", "p5", "p6", "p7", "p8", "p9", "p10", "p11", "p12", "p13", "p14", "p15", "p16"];
const Q_NAMES: [&str; MAX_SEGMENTS + 1] = [
    "q0", "q1", "q2", "q3", "q4", "q5", "q6", "q7", "q8", "q9", "q10", "q11", "q12", "q13", "q14", "q15",
    "q16",
];

kirchhoff_model::parameters! {
    /// Line of length `L` and bore `d` cut into `N = segments` cells: cell `k` holds the pressure
    /// `p_k` in its volume `A·L/N` (`C = A·L/(N·β)`), and the flows `q_k` run between the cells, a
    /// half-cell branch at each end and a full one between cells, each with the fluid's inertance
    /// `I = ρ·l/A` and the Hagen–Poiseuille resistance `R = 128·μ·l/(π·d⁴)` of its length `l`
    /// (`μ = ρ·ν`). Steady, the whole drop is `128·μ·L/(π·d⁴)·q`. The ends are flow branches:
    /// connect each to a node with a capacitance or a fixed pressure (a flow source needs a
    /// volume in between).
    law: "I_k·dq_k/dt + R_k·q_k = p_(k) − p_(k+1) (p_0 = a.p, p_(N+1) = b.p; l = L/(2N) at the ends, L/N between); (A·L/(N·β))·dp_k/dt = q_(k−1) − q_k; a.q = q_0; b.q = −q_N";
    pub struct Line {
        length: "m", Check::Positive, "line length L";
        diameter: "m", Check::Positive, "bore d";
        density: "kg/m^3", Check::Positive, "fluid density ρ", default 850.0;
        viscosity: "m^2/s", Check::Positive, "kinematic viscosity ν", default 4.6e-5;
        bulk_modulus: "Pa", Check::Positive, "effective bulk modulus β (fluid and wall)", default 1.5e9;
        segments: "1", Check::Range(1.0, 16.0), "number of cells N (structural, an integer)", default 4.0;
        p0: "Pa", Check::Finite, "initial pressure of every cell", default 1e5;
    }
}

kirchhoff_model::slots! {
    physical A, B;
}

impl Line {
    fn n(&self) -> usize {
        self.segments as usize
    }
    fn area(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.diameter / 4.0
    }
    /// Inertance and resistance of a branch of length `l`.
    fn branch(&self, l: f64) -> (f64, f64) {
        let mu = self.density * self.viscosity;
        (self.density * l / self.area(), 128.0 * mu * l / (std::f64::consts::PI * self.diameter.powi(4)))
    }
    /// Local slot of cell pressure `k` (1-based) and of flow `k` (0-based).
    fn p_var(&self, k: usize) -> OwnVar {
        OwnVar::at(4 + k - 1)
    }
    fn q_var(&self, k: usize) -> OwnVar {
        OwnVar::at(4 + self.n() + k)
    }
}

impl Component for Line {
    fn ports(&self) -> Vec<Port> {
        vec![
            Port::physical("a", Domain::Hydraulic, "end a (q0 enters here)"),
            Port::physical("b", Domain::Hydraulic, "end b"),
        ]
    }
    fn variables(&self) -> Vec<Var> {
        let p = P_NAMES[..self.n()].iter().map(|&n| Var::new(n, "Pa", "cell pressure"));
        let q = Q_NAMES[..=self.n()].iter().map(|&n| Var::new(n, "m^3/s", "branch flow towards b"));
        p.chain(q).collect()
    }
    fn equations(&self) -> Vec<&'static str> {
        let mut eq = vec!["flow in at a", "flow out at b"];
        eq.extend(std::iter::repeat_n("branch momentum", self.n() + 1));
        eq.extend(std::iter::repeat_n("cell volume balance", self.n()));
        eq
    }
    fn starts(&self) -> Vec<Start> {
        let p = (1..=self.n()).map(|k| Start::fixed(self.p_var(k), self.p0));
        let q = (0..=self.n()).map(|k| Start::fixed(self.q_var(k), 0.0));
        p.chain(q).collect()
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let n = self.n();
        let p = |k: usize| match k {
            0 => e.across(A),
            k if k == n + 1 => e.across(B),
            k => e.var(self.p_var(k)),
        };
        let q = |k: usize| e.var(self.q_var(k));
        let dq = |k: usize| e.der(self.q_var(k));
        r[0] = e.through(A) - q(0);
        r[1] = e.through(B) + q(n);
        let seg = self.length / n as f64;
        let (end, mid) = (self.branch(seg / 2.0), self.branch(seg));
        for k in 0..=n {
            let (i, res) = if k == 0 || k == n { end } else { mid };
            r[2 + k] = dq(k) * i + q(k) * res - (p(k) - p(k + 1));
        }
        let c = self.area() * seg / self.bulk_modulus;
        for k in 1..=n {
            r[2 + n + k] = e.der(self.p_var(k)) * c - (q(k - 1) - q(k));
        }
    }
}

/// Hydraulic line.
pub static LINE: ComponentType = ComponentType {
    name: "Line",
    domain: "hydraulic",
    summary:
        "lumped hydraulic line: N cells with compressibility, Hagen–Poiseuille friction and fluid inertia",
    doc: Line::LAW,
    params: Line::PARAMS,
    build: |p| {
        let l = Line::from_params(p);
        if l.segments.fract() != 0.0 {
            return Err(format!("segments must be an integer, got {}", l.segments));
        }
        Ok(Box::new(l) as Box<dyn Model>)
    },
};
