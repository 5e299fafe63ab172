//! Piecewise-constant time table (command and load profiles).

use kirchhoff_model::{Check, Component, ComponentType, Eval, Model, ParamSpec, Port, Scalar};

/// `y = before` for `t < times[0]`, `y = values[k]` for `times[k] ≤ t < times[k+1]`. Every breakpoint
/// is a time event, hit exactly; the mode is the number of breakpoints passed.
pub struct Table {
    times: Vec<f64>,
    values: Vec<f64>,
    before: f64,
}

impl Component for Table {
    fn ports(&self) -> Vec<Port> {
        vec![Port::output("y", "table value")]
    }
    fn equations(&self) -> Vec<&'static str> {
        vec!["table output"]
    }
    fn residuals<S: Scalar>(&self, e: &Eval<S>, r: &mut [S]) {
        let m = e.mode(0) as usize;
        let v = if m == 0 { self.before } else { self.values[m - 1] };
        r[0] = e.signal(0) - v;
    }
    fn n_modes(&self) -> usize {
        1
    }
    fn mode_values(&self, _m: usize) -> Vec<i32> {
        (0..=self.times.len() as i32).collect()
    }
    fn init_modes(&self, e: &Eval<f64>, modes: &mut [i32]) {
        modes[0] = self.times.partition_point(|&t| t <= e.t) as i32;
    }
    fn time_events(&self) -> Vec<f64> {
        self.times.clone()
    }
    fn on_time_event(&self, k: usize, modes: &mut [i32]) -> &'static str {
        modes[0] = k as i32 + 1;
        "breakpoint"
    }
}

/// Table.
pub static TABLE: ComponentType = ComponentType {
    name: "Table",
    domain: "signal",
    summary: "piecewise-constant function of time",
    doc: "y = before for t < times[0]; y = values[k] from times[k] until times[k+1]",
    params: &[
        ParamSpec::list("times", "s", None, Check::Finite, "breakpoint times, increasing"),
        ParamSpec::list("values", "any", None, Check::Finite, "value from each breakpoint on (SI)"),
        ParamSpec::with_default(
            "before",
            "any",
            0.0,
            Check::Finite,
            "value before the first breakpoint (SI)",
        ),
    ],
    build: |p| {
        let (times, values) = (p.list("times").to_vec(), p.list("values").to_vec());
        if times.len() != values.len() {
            return Err(format!("`times` has {} entries but `values` has {}", times.len(), values.len()));
        }
        if times.is_empty() {
            return Err("`times` needs at least one breakpoint".into());
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err("`times` must be strictly increasing".into());
        }
        Ok(Box::new(Table { times, values, before: p.get("before") }) as Box<dyn Model>)
    },
};
