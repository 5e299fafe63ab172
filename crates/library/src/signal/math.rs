//! Gain, sum and saturation.

use kirchhoff_model::{Check, Component, ComponentType, Direction, Eval, Model, ParamSpec, Port, Scalar};

/// `y = k·u`.
pub struct Gain {
    k: f64,
}

impl Component for Gain {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "k·u")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["gain"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = e.signal(1) - e.signal(0) * self.k;
    }
}

/// Gain.
pub static GAIN: ComponentType = ComponentType {
    name: "Gain",
    domain: "signal",
    summary: "multiplies its input by a constant",
    doc: "y = k·u",
    params: &[ParamSpec::required("k", "any", Check::Finite, "gain (SI)")],
    build: |p| Ok(Box::new(Gain { k: p.get("k") }) as Box<dyn Model>),
};

/// Input port names of [`Sum`].
const INPUTS: [&str; 8] = ["u1", "u2", "u3", "u4", "u5", "u6", "u7", "u8"];

/// `y = Σ signs[k]·u_k`.
pub struct Sum {
    signs: Vec<f64>,
}

impl Component for Sum {
    fn ports(&self) -> Vec<Port> {
        let mut p: Vec<Port> =
            self.signs.iter().enumerate().map(|(k, _)| Port::input(INPUTS[k], "summand")).collect();
        p.push(Port::output("y", "weighted sum"));
        p
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["sum"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let n = self.signs.len();
        let mut s = e.signal(n);
        for (k, &g) in self.signs.iter().enumerate() {
            s -= e.signal(k) * g;
        }
        r[0] = s;
    }
}

/// Sum.
pub static SUM: ComponentType = ComponentType {
    name: "Sum",
    domain: "signal",
    summary: "weighted sum of up to 8 inputs u1, u2, … (a feedback comparator with signs [1, -1])",
    doc: "y = Σ signs[k]·u(k+1)",
    params: &[ParamSpec::list(
        "signs",
        "1",
        Some(&[1.0, -1.0]),
        Check::Finite,
        "weight of each input, usually +1 or −1",
    )],
    build: |p| {
        let signs = p.list("signs").to_vec();
        if signs.is_empty() || signs.len() > INPUTS.len() {
            return Err(format!("`signs` needs 1 to {} entries, got {}", INPUTS.len(), signs.len()));
        }
        Ok(Box::new(Sum { signs }) as Box<dyn Model>)
    },
};

/// `y = min(max(u, lo), hi)`, with both kinks located as events. Mode 0 linear, 1 at `hi`, 2 at `lo`.
pub struct Saturation {
    lo: f64,
    hi: f64,
}

const LINEAR: i32 = 0;
const HIGH: i32 = 1;
const LOW: i32 = 2;

impl Component for Saturation {
    fn ports(&self) -> Vec<Port> {
        vec![Port::input("u", "input"), Port::output("y", "limited input")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["saturation"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        r[0] = match e.mode(0) {
            HIGH => e.signal(1) - self.hi,
            LOW => e.signal(1) - self.lo,
            _ => e.signal(1) - e.signal(0),
        };
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_values(&self, _m: usize) -> Vec<i32> {
        vec![LINEAR, HIGH, LOW]
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        let u = e.signal(0);
        modes[0] = if u > self.hi {
            HIGH
        } else if u < self.lo {
            LOW
        } else {
            LINEAR
        };
    }
    fn surfaces(&self) -> Vec<&'static str> {
        vec!["upper limit", "lower limit"]
    }
    fn surface_values(&self, e: &Eval<f64>, g: &mut [f64]) {
        let u = e.signal(0);
        g[0] = u - self.hi;
        g[1] = u - self.lo;
    }
    fn on_surface(
        &self,
        s: usize,
        dir: Direction,
        _e: &Eval<f64>,
        modes: &mut [i32],
    ) -> Option<&'static str> {
        let (new, what) = match (s, dir, modes[0]) {
            (0, Direction::Rising, LINEAR) => (HIGH, "saturate high"),
            (0, Direction::Falling, HIGH) => (LINEAR, "leave high"),
            (1, Direction::Falling, LINEAR) => (LOW, "saturate low"),
            (1, Direction::Rising, LOW) => (LINEAR, "leave low"),
            _ => return None,
        };
        modes[0] = new;
        Some(what)
    }
}

/// Saturation.
pub static SATURATION: ComponentType = ComponentType {
    name: "Saturation",
    domain: "signal",
    summary: "limits a signal to [min, max]; the kinks are located as events",
    doc: "y = min(max(u, min), max)",
    params: &[
        ParamSpec::required("max", "any", Check::Finite, "upper limit (SI)"),
        ParamSpec::required("min", "any", Check::Finite, "lower limit (SI)"),
    ],
    build: |p| {
        let (lo, hi) = (p.get("min"), p.get("max"));
        if lo >= hi {
            return Err(format!("min ({lo}) must be below max ({hi})"));
        }
        Ok(Box::new(Saturation { lo, hi }) as Box<dyn Model>)
    },
};
