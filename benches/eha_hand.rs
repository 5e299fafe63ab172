//! The EHA of `models/eha.ron` written by hand against `sundials-wrapper`: the paper's equations
//! 1–8 as an implicit ODE in seven states, an analytic dense Jacobian, root functions for the
//! saturation, check valves and end stops, and time events for the command and load steps. It is
//! the yardstick the netlist model is measured against (benches) and checked against (tests).
#![allow(dead_code)]

/// N copies in one IDA with KLU (the fleet benchmark's yardstick).
#[path = "eha_hand/fleet.rs"]
pub mod fleet;

use sundials_wrapper::{Atol, IcMode, Ida, Stats, StepKind, Task};

/// Parameters (SI), as in `models/eha.ron`.
#[derive(Clone, Copy, Debug)]
pub struct Eha {
    pub m: f64,
    pub l: f64,
    pub r: f64,
    pub kt: f64,
    pub ke: f64,
    pub j: f64,
    pub kf: f64,
    pub kil: f64,
    pub kel: f64,
    pub kij: f64,
    pub dr: f64,
    pub v10: f64,
    pub v20: f64,
    pub a: f64,
    pub b: f64,
    pub vg: f64,
    pub paci: f64,
    pub k: f64,
    pub kcv: f64,
    pub crack: f64,
    pub kp: f64,
    pub umax: f64,
    pub x_max: f64,
    pub ks: f64,
    pub cs: f64,
    /// Command steps (time, value) and load steps (time, Fex).
    pub cmd: &'static [(f64, f64)],
    pub fex: &'static [(f64, f64)],
}

impl Eha {
    /// The paper's case (`models/eha.ron`).
    pub fn nominal() -> Eha {
        Eha {
            m: 20.0,
            l: 2.5e-3,
            r: 1.5,
            kt: 0.2,
            ke: 0.2,
            j: 1.2e-3,
            kf: 4e-4,
            kil: 1e-13,
            kel: 1e-13,
            kij: 1e-13,
            dr: 1.2e-6 / (2.0 * std::f64::consts::PI),
            v10: 152e-6,
            v20: 152e-6,
            a: 19e-4,
            b: 6.5e8,
            vg: 150e-6,
            paci: 2.5e6,
            k: 1.4,
            kcv: 1e-9,
            crack: 1e4,
            kp: 7400.0,
            umax: 270.0,
            x_max: 0.04,
            ks: 1e8,
            cs: 1e4,
            cmd: &[(0.1, 0.01)],
            fex: &[],
        }
    }
}

/// States: i, ω, P1, P2, V_ac (liquid in the accumulator), x, v.
pub const N: usize = 7;
/// Modes: saturation (0 linear, 1 high, 2 low), valve 1, valve 2 (0/1), upper and lower stop (0/1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Modes {
    pub sat: i32,
    pub cv1: bool,
    pub cv2: bool,
    pub upper: bool,
    pub lower: bool,
    pub cmd: usize,
    pub fex: usize,
}

/// Applies a root of surface `s` in direction `d` (IDA's sign) to `md`; whether a mode changed.
pub fn on_root(md: &mut Modes, s: usize, d: i32) -> bool {
    let before = (md.sat, md.cv1, md.cv2, md.upper, md.lower);
    match (s, d) {
        (0, 1) if md.sat == 0 => md.sat = 1,
        (0, -1) if md.sat == 1 => md.sat = 0,
        (1, -1) if md.sat == 0 => md.sat = 2,
        (1, 1) if md.sat == 2 => md.sat = 0,
        (2, 1) => md.cv1 = true,
        (2, -1) => md.cv1 = false,
        (3, 1) => md.cv2 = true,
        (3, -1) => md.cv2 = false,
        (4, 1) => md.upper = true,
        (4, -1) => md.upper = false,
        (5, 1) => md.lower = true,
        (5, -1) => md.lower = false,
        _ => {}
    }
    before != (md.sat, md.cv1, md.cv2, md.upper, md.lower)
}

fn step_value(steps: &[(f64, f64)], k: usize) -> f64 {
    if k == 0 {
        0.0
    } else {
        steps[k - 1].1
    }
}

impl Eha {
    fn pac(&self, vac: f64) -> (f64, f64) {
        let ratio = self.vg / (self.vg - vac);
        let p = self.paci * ratio.powf(self.k);
        (p, p * self.k / (self.vg - vac))
    }

    /// Residual F(y, ẏ) in the modes `md`.
    pub fn residual(&self, md: &Modes, y: &[f64], yp: &[f64], r: &mut [f64]) {
        let (i, w, p1, p2, vac, x, v) = (y[0], y[1], y[2], y[3], y[4], y[5], y[6]);
        let xcmd = step_value(self.cmd, md.cmd);
        let fex = step_value(self.fex, md.fex);
        let u = match md.sat {
            1 => self.umax,
            2 => -self.umax,
            _ => self.kp * (xcmd - x),
        };
        let (pac, _) = self.pac(vac);
        let dp = p1 - p2;
        let q1 = self.dr * w - self.kil * dp - self.kel * (p1 - pac);
        let q2 = self.dr * w - self.kil * dp + self.kel * (p2 - pac);
        let qel = self.kel * (p1 - pac) + self.kel * (p2 - pac);
        let qc1 = if md.cv1 { self.kcv * (pac - p1 - self.crack) } else { 0.0 };
        let qc2 = if md.cv2 { self.kcv * (pac - p2 - self.crack) } else { 0.0 };
        let mut fstop = 0.0;
        if md.upper {
            fstop += self.ks * (x - self.x_max) + self.cs * v;
        }
        if md.lower {
            fstop -= self.ks * (-self.x_max - x) - self.cs * v;
        }
        r[0] = self.l * yp[0] - (u - self.r * i - self.ke * w);
        r[1] = self.j * yp[1] - (self.kt * i - self.kf * w - self.dr * dp);
        r[2] = (self.v10 + self.a * x) / self.b * yp[2] - (q1 + qc1 - self.a * v - self.kij * dp);
        r[3] = (self.v20 - self.a * x) / self.b * yp[3] - (-q2 + qc2 + self.a * v + self.kij * dp);
        r[4] = yp[4] - (qel - qc1 - qc2);
        r[5] = yp[5] - v;
        r[6] = self.m * yp[6] - (self.a * dp - fex - fstop);
    }

    /// The derivative consistent with `y` in the modes `md`, from `yp`: each row i is affine in
    /// ẏ_i alone (coefficients L, J, C1, C2, 1, 1, M), so one division per row makes F zero.
    pub fn consistent_yp(&self, md: &Modes, y: &[f64], yp: &mut [f64]) {
        let mut r = [0.0; N];
        self.residual(md, y, yp, &mut r);
        let x = y[5];
        let c = [
            self.l,
            self.j,
            (self.v10 + self.a * x) / self.b,
            (self.v20 - self.a * x) / self.b,
            1.0,
            1.0,
            self.m,
        ];
        for i in 0..N {
            yp[i] -= r[i] / c[i];
        }
    }

    /// Analytic `∂F/∂y + cj·∂F/∂ẏ`, column-major `N × N` via `set(row, col, value)`.
    pub fn jacobian(
        &self,
        md: &Modes,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut set: impl FnMut(usize, usize, f64),
    ) {
        let (x, vac) = (y[5], y[4]);
        let (_, dpac) = self.pac(vac);
        let (kel, kil, kij, kcv) = (self.kel, self.kil, self.kij, self.kcv);
        let c1 = if md.cv1 { kcv } else { 0.0 };
        let c2 = if md.cv2 { kcv } else { 0.0 };
        // Row 0: L·i' − U + R·i + Ke·ω.
        set(0, 0, cj * self.l + self.r);
        set(0, 1, self.ke);
        if md.sat == 0 {
            set(0, 5, self.kp);
        }
        // Row 1: J·ω' − Kt·i + Kf·ω + Dr·(p1 − p2).
        set(1, 0, -self.kt);
        set(1, 1, cj * self.j + self.kf);
        set(1, 2, self.dr);
        set(1, 3, -self.dr);
        // Row 2: C1·p1' − (q1 + qc1 − A·v − Kij·Δp), C1 = (V10 + A·x)/B.
        // q1 + qc1 = Dr·ω − Kil·Δp − Kel·(p1 − pac) + c1·(pac − p1 − crack).
        set(2, 1, -self.dr);
        set(2, 2, cj * (self.v10 + self.a * x) / self.b + kil + kel + c1 + kij);
        set(2, 3, -kil - kij);
        set(2, 4, -(kel + c1) * dpac);
        set(2, 5, self.a / self.b * yp[2]);
        set(2, 6, self.a);
        // Row 3: C2·p2' − (−q2 + qc2 + A·v + Kij·Δp), C2 = (V20 − A·x)/B.
        // −q2 + qc2 = −Dr·ω + Kil·Δp − Kel·(p2 − pac) + c2·(pac − p2 − crack).
        set(3, 1, self.dr);
        set(3, 2, -kil - kij);
        set(3, 3, cj * (self.v20 - self.a * x) / self.b + kil + kel + c2 + kij);
        set(3, 4, -(kel + c2) * dpac);
        set(3, 5, -self.a / self.b * yp[3]);
        set(3, 6, -self.a);
        // Row 4: vac' − (Kel·(p1 + p2 − 2·pac) − qc1 − qc2).
        set(4, 2, -kel - c1);
        set(4, 3, -kel - c2);
        set(4, 4, cj + (2.0 * kel + c1 + c2) * dpac);
        // Row 5: x' − v.
        set(5, 5, cj);
        set(5, 6, -1.0);
        // Row 6: M·v' − A·Δp + Fex + F_stop.
        set(6, 2, -self.a);
        set(6, 3, self.a);
        let (mut ks, mut cs) = (0.0, 0.0);
        if md.upper {
            ks += self.ks;
            cs += self.cs;
        }
        if md.lower {
            ks += self.ks;
            cs += self.cs;
        }
        set(6, 5, ks);
        set(6, 6, cj * self.m + cs);
    }

    /// Surfaces: saturation high/low, valve 1/2, upper/lower stop (mode-dependent as in the library).
    pub fn surfaces(&self, md: &Modes, y: &[f64], g: &mut [f64]) {
        let (p1, p2, vac, x, v) = (y[2], y[3], y[4], y[5], y[6]);
        let e = self.kp * (step_value(self.cmd, md.cmd) - x);
        let (pac, _) = self.pac(vac);
        g[0] = e - self.umax;
        g[1] = e + self.umax;
        g[2] = pac - p1 - self.crack;
        g[3] = pac - p2 - self.crack;
        let du = x - self.x_max;
        g[4] = if md.upper { self.ks * du + self.cs * v } else { du };
        let dl = -self.x_max - x;
        g[5] = if md.lower { self.ks * dl - self.cs * v } else { dl };
    }
}

/// Result of a hand-written run.
pub struct Run {
    /// Output times.
    pub t: Vec<f64>,
    /// x at each output time.
    pub x: Vec<f64>,
    /// P1 at each output time.
    pub p1: Vec<f64>,
    /// IDA counters summed over restarts.
    pub steps: i64,
    /// Residual evaluations.
    pub residual_evals: i64,
    /// Jacobian evaluations.
    pub jacobian_evals: i64,
    /// Events (time, surface or −1 for a time event).
    pub events: Vec<(f64, i32)>,
}

fn add(acc: &mut Run, s: &Stats) {
    acc.steps += s.steps;
    acc.residual_evals += s.residual_evals;
    acc.jacobian_evals += s.jacobian_evals;
}

/// Simulates `p` from 0 to `stop` with output every `dt`, IDA's root finding for the surfaces and
/// exact stops at the time events.
pub fn simulate(p: Eha, stop: f64, dt: f64, rtol: f64, atol: f64) -> Run {
    use std::cell::Cell;
    use std::rc::Rc;
    let modes = Rc::new(Cell::new(Modes::default()));
    let mut y = vec![0.0; N];
    y[2] = p.paci;
    y[3] = p.paci;
    let yp = vec![0.0; N];
    let (m1, m2, m3) = (modes.clone(), modes.clone(), modes.clone());
    let mut ida = Ida::new(0.0, &y, &yp, move |_t, y, yp, r| {
        p.residual(&m1.get(), y, yp, r);
        Ok(())
    })
    .expect("IDA");
    ida.set_tolerances(rtol, Atol::Scalar(atol)).unwrap();
    ida.set_dense_solver(Some(Box::new(move |a, mat| {
        p.jacobian(&m2.get(), a.cj, a.y, a.yp, |r, c, v| mat.set(r, c, v));
        Ok(())
    })))
    .unwrap();
    ida.set_roots(6, move |_t, y, _yp, g| {
        p.surfaces(&m3.get(), y, g);
        Ok(())
    })
    .unwrap();
    ida.set_no_inactive_root_warning().unwrap();
    ida.set_max_num_steps(1_000_000).unwrap();
    ida.set_id(&[true; N]).unwrap();
    let mut times: Vec<(f64, usize, bool)> = p.cmd.iter().enumerate().map(|(k, s)| (s.0, k, true)).collect();
    times.extend(p.fex.iter().enumerate().map(|(k, s)| (s.0, k, false)));
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut run = Run {
        t: Vec::new(),
        x: Vec::new(),
        p1: Vec::new(),
        steps: 0,
        residual_evals: 0,
        jacobian_evals: 0,
        events: Vec::new(),
    };
    ida.calc_ic(IcMode::YaYdp, dt).unwrap();
    let mut out = vec![0.0; N];
    let mut k_out = 0u64;
    let mut next_te = 0;
    let mut t = 0.0;
    let mut roots = [0i32; 6];
    let mut emit = |ida: &Ida, t: f64, run: &mut Run, k_out: &mut u64| loop {
        let tk = *k_out as f64 * dt;
        if tk > t + 1e-12 || tk > stop + 1e-9 * dt {
            break;
        }
        ida.dky(tk.min(stop), 0, &mut out).unwrap();
        run.t.push(tk.min(stop));
        run.x.push(out[5]);
        run.p1.push(out[2]);
        *k_out += 1;
    };
    emit(&ida, 0.0, &mut run, &mut k_out);
    while t < stop {
        let target = times.get(next_te).map_or(stop, |e| e.0.min(stop));
        ida.set_stop_time(target).unwrap();
        let step = ida.solve(target, Task::OneStep).unwrap();
        t = step.t;
        emit(&ida, t, &mut run, &mut k_out);
        let mut md = modes.get();
        let mut changed = false;
        match step.kind {
            StepKind::Reached => {}
            StepKind::StopTime => {
                while next_te < times.len() && times[next_te].0 <= t {
                    let (_, k, is_cmd) = times[next_te];
                    if is_cmd {
                        md.cmd = k + 1;
                    } else {
                        md.fex = k + 1;
                    }
                    run.events.push((t, -1));
                    next_te += 1;
                    changed = true;
                }
            }
            StepKind::Root => {
                ida.roots_found(&mut roots).unwrap();
                for (s, &d) in roots.iter().enumerate() {
                    if on_root(&mut md, s, d) {
                        run.events.push((t, s as i32));
                        changed = true;
                    }
                }
            }
        }
        if changed && t < stop {
            // A jump in the command may carry the saturation across a limit: set it from the state.
            let mut g = [0.0; 6];
            p.surfaces(&md, ida.y(), &mut g);
            if md.sat == 0 && g[0] > 0.0 {
                md.sat = 1;
            } else if md.sat == 0 && g[1] < 0.0 {
                md.sat = 2;
            }
            modes.set(md);
            add(&mut run, &ida.stats().unwrap());
            let (yy, yyp) = (ida.y().to_vec(), ida.yp().to_vec());
            ida.reinit(t, &yy, &yyp).unwrap();
            let next = times.get(next_te).map_or(stop, |e| e.0.min(stop));
            ida.calc_ic(IcMode::YaYdp, t + (next - t).min(dt)).unwrap();
        }
    }
    add(&mut run, &ida.stats().unwrap());
    run
}
