//! The servo of `models/servo_cylinder.ron` written by hand against `sundials-wrapper`, from the
//! laws `kirchhoff components NAME` states (FlowSource, Volume, ReliefValve, PressureSource,
//! ProportionalValve4x3, Cylinder, Mass, Friction, Fixed, PositionSensor, Sum, Table, PID) and not
//! from the library: ten unknowns, a finite-difference dense Jacobian of this residual, IDA's root
//! finding for every mode switch (relief valve, spool centre and stops, friction stick/slip, PID
//! limits), a sign check of the same surfaces after every plain step and at every restart (a
//! surface that leaves zero at a restart, as the spool centre does at the command's step, is not
//! a root IDA reports), and the command's time event.

use sundials_wrapper::{Atol, IcMode, Ida, StepKind, Task};

/// Parameters (SI), as in `models/servo_cylinder.ron`.
#[derive(Clone, Copy, Debug)]
pub struct Servo {
    pub q_pump: f64,
    pub v_supply: f64,
    pub b_supply: f64,
    pub ps0: f64,
    pub crack: f64,
    pub k_relief: f64,
    pub p_tank: f64,
    pub area_max: f64,
    pub cd: f64,
    pub rho: f64,
    pub dp_t: f64,
    pub wn: f64,
    pub zeta: f64,
    pub area: f64,
    pub v1: f64,
    pub v2: f64,
    pub b_oil: f64,
    pub p0: f64,
    pub m: f64,
    pub coulomb: f64,
    pub stat: f64,
    pub viscous: f64,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub td: f64,
    pub tt: f64,
    pub t_cmd: f64,
    pub x_cmd: f64,
}

impl Servo {
    /// The file's values: every number as written in `models/servo_cylinder.ron`, in SI.
    pub fn nominal() -> Servo {
        let (kp, ki) = (100.0, 200.0);
        Servo {
            q_pump: 20e-3 / 60.0,
            v_supply: 1e-3,
            b_supply: 1.5e9,
            ps0: 161e5,
            crack: 150e5,
            k_relief: 3.3333333333e-10,
            p_tank: 1e5,
            area_max: 5e-6,
            cd: 0.7,
            rho: 850.0,
            dp_t: 1e4,
            wn: 300.0,
            zeta: 0.8,
            area: 942.4778e-6,
            v1: 120e-6,
            v2: 120e-6,
            b_oil: 1.2e9,
            p0: 80e5,
            m: 50.0,
            coulomb: 200.0,
            stat: 300.0,
            viscous: 500.0,
            kp,
            ki,
            kd: 0.0,
            td: 0.01,
            // PID's automatic tracking time with kd = 0: Ti = kp/ki (`components PID`).
            tt: kp / ki,
            t_cmd: 0.1,
            x_cmd: 0.05,
        }
    }
}

/// Unknowns: supply, chamber A and B pressures, x, v, spool position and velocity, PID integral
/// and filter state, friction force (algebraic).
pub const N: usize = 10;
const PS: usize = 0;
const PA: usize = 1;
const PB: usize = 2;
const X: usize = 3;
const V: usize = 4;
const S: usize = 5;
const W: usize = 6;
const I: usize = 7;
const Z: usize = 8;
const F: usize = 9;
/// Surfaces: relief, spool centre, spool +1, spool −1, friction ×2, PID upper, PID lower.
pub const NS: usize = 8;

/// Friction modes and the PID's band, as the components number them.
const STUCK: i32 = 0;
const FORWARD: i32 = 1;
const BACKWARD: i32 = 2;
const INSIDE: i32 = 0;
const ABOVE: i32 = 1;
const BELOW: i32 = 2;

/// The modes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Modes {
    pub relief_open: bool,
    pub side_pa: bool,
    pub upper: bool,
    pub lower: bool,
    pub friction: i32,
    pub pid: i32,
    pub cmd: bool,
}

/// `Q(a, Δp) = cd·a·sqrt(2/ρ)·Δp/(Δp² + dp_t²)^(1/4)` (`components ProportionalValve4x3`).
fn edge(p: &Servo, a: f64, dp: f64) -> f64 {
    p.cd * a * (2.0 / p.rho).sqrt() * dp / (dp * dp + p.dp_t * p.dp_t).powf(0.25)
}

impl Servo {
    /// Control error, unlimited PID output and limited output.
    fn pid(&self, md: &Modes, y: &[f64]) -> (f64, f64, f64) {
        let e = if md.cmd { self.x_cmd } else { 0.0 } - y[X];
        let v = self.kp * e + y[I] + self.kd * (e - y[Z]) / self.td;
        let u = match md.pid {
            ABOVE => 1.0,
            BELOW => -1.0,
            _ => v,
        };
        (e, v, u)
    }

    /// Residual F(y, ẏ) in the modes `md`.
    pub fn residual(&self, md: &Modes, y: &[f64], yp: &[f64], r: &mut [f64]) {
        let (ps, pa, pb, x, v, f) = (y[PS], y[PA], y[PB], y[X], y[V], y[F]);
        let (e, vpid, u) = self.pid(md, y);
        // Valve: opening y = clamp(s, −1, 1) by the stop modes, the side by the centre mode.
        let open = if md.upper {
            1.0
        } else if md.lower {
            -1.0
        } else {
            y[S]
        };
        let (pos, neg) = if md.side_pa { (open, 0.0) } else { (0.0, -open) };
        let q_pa = edge(self, pos * self.area_max, ps - pa);
        let q_bt = edge(self, pos * self.area_max, pb - self.p_tank);
        let q_pb = edge(self, neg * self.area_max, ps - pb);
        let q_at = edge(self, neg * self.area_max, pa - self.p_tank);
        let q_relief = if md.relief_open { self.k_relief * (ps - self.p_tank - self.crack) } else { 0.0 };
        let a = self.area;
        r[PS] = self.v_supply / self.b_supply * yp[PS] - (self.q_pump - q_relief - q_pa - q_pb);
        r[PA] = (self.v1 + a * x) / self.b_oil * yp[PA] - (q_pa - q_at - a * v);
        r[PB] = (self.v2 - a * x) / self.b_oil * yp[PB] - (q_pb - q_bt + a * v);
        r[X] = yp[X] - v;
        r[V] = self.m * yp[V] - (a * (pa - pb) - f);
        r[S] = yp[S] - y[W];
        r[W] = yp[W] - (self.wn * self.wn * (u - y[S]) - 2.0 * self.zeta * self.wn * y[W]);
        r[I] = yp[I] - (self.ki * e + (u - vpid) / self.tt);
        r[Z] = self.td * yp[Z] - (e - y[Z]);
        r[F] = match md.friction {
            FORWARD => f - (self.coulomb + self.viscous * v),
            BACKWARD => f - (-self.coulomb + self.viscous * v),
            _ => yp[V],
        };
    }

    /// `∂F/∂y + cj·∂F/∂ẏ` by forward differences of [`Servo::residual`], column by column.
    pub fn jacobian(
        &self,
        md: &Modes,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        mut set: impl FnMut(usize, usize, f64),
    ) {
        // Typical magnitudes of the unknowns, the floor of each perturbation.
        const TYP: [f64; N] = [1e7, 1e7, 1e7, 0.1, 0.1, 1.0, 100.0, 1.0, 0.1, 100.0];
        let (mut r0, mut r1) = ([0.0; N], [0.0; N]);
        self.residual(md, y, yp, &mut r0);
        let (mut yy, mut yyp) = (y.to_vec(), yp.to_vec());
        for j in 0..N {
            let h = 1e-7 * y[j].abs().max(TYP[j]);
            yy[j] = y[j] + h;
            yyp[j] = yp[j] + cj * h;
            self.residual(md, &yy, &yyp, &mut r1);
            for i in 0..N {
                let d = (r1[i] - r0[i]) / h;
                if d != 0.0 {
                    set(i, j, d);
                }
            }
            yy[j] = y[j];
            yyp[j] = yp[j];
        }
    }

    /// Surfaces as the components define them (the friction's depend on its mode).
    pub fn surfaces(&self, md: &Modes, y: &[f64], g: &mut [f64]) {
        let (_, vpid, _) = self.pid(md, y);
        g[0] = y[PS] - self.p_tank - self.crack;
        g[1] = y[S];
        g[2] = y[S] - 1.0;
        g[3] = y[S] + 1.0;
        let (f, v) = (y[F], y[V]);
        (g[4], g[5]) = match md.friction {
            FORWARD => (v, 1.0),
            BACKWARD => (-1.0, v),
            _ => (f - self.stat, f + self.stat),
        };
        g[6] = vpid - 1.0;
        g[7] = vpid + 1.0;
    }
}

/// The switch surface `s` crossed in direction `d` (+1 rising, −1 falling) makes, as each
/// component's `on_surface` does; whether the modes changed.
pub fn switch(md: &mut Modes, s: usize, d: i32) -> bool {
    let before = *md;
    match (s, d) {
        (0, 1) => md.relief_open = true,
        (0, -1) => md.relief_open = false,
        (1, 1) => md.side_pa = true,
        (1, -1) => md.side_pa = false,
        (2, 1) => md.upper = true,
        (2, -1) => md.upper = false,
        (3, 1) => md.lower = false,
        (3, -1) => md.lower = true,
        (4, 1) if md.friction == STUCK => md.friction = FORWARD,
        (4, -1) if md.friction == FORWARD => md.friction = STUCK,
        (5, -1) if md.friction == STUCK => md.friction = BACKWARD,
        (5, 1) if md.friction == BACKWARD => md.friction = STUCK,
        (6, 1) if md.pid == INSIDE => md.pid = ABOVE,
        (6, -1) if md.pid == ABOVE => md.pid = INSIDE,
        (7, -1) if md.pid == INSIDE => md.pid = BELOW,
        (7, 1) if md.pid == BELOW => md.pid = INSIDE,
        _ => {}
    }
    *md != before
}

/// Result of a hand-written run: the outputs at the output times and the events.
#[derive(Default)]
pub struct Run {
    pub t: Vec<f64>,
    /// Rows of (x, v, ps, pa, pb, spool, u).
    pub rows: Vec<[f64; 7]>,
    /// Events (time, surface, direction: +1 rising, −1 falling; surface −1 and direction 0 the
    /// command's step).
    pub events: Vec<(f64, i32, i32)>,
}

/// The initial state: the file's starts, every mode from the side of its surface.
fn start(p: &Servo) -> (Vec<f64>, Modes) {
    let mut y = vec![0.0; N];
    y[PS] = p.ps0;
    y[PA] = p.p0;
    y[PB] = p.p0;
    let md = Modes { relief_open: y[PS] - p.p_tank - p.crack > 0.0, ..Modes::default() };
    (y, md)
}

/// Simulates `p` from 0 to `stop` with output every `dt`.
pub fn simulate(p: Servo, stop: f64, dt: f64, rtol: f64, atol: f64) -> Run {
    use std::cell::Cell;
    use std::rc::Rc;
    let (y, md0) = start(&p);
    let modes = Rc::new(Cell::new(md0));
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
    ida.set_roots(NS, move |_t, y, _yp, g| {
        p.surfaces(&m3.get(), y, g);
        Ok(())
    })
    .unwrap();
    ida.set_no_inactive_root_warning().unwrap();
    ida.set_max_num_steps(1_000_000).unwrap();
    let mut id = [true; N];
    id[F] = false;
    ida.set_id(&id).unwrap();
    ida.calc_ic(IcMode::YaYdp, dt).unwrap();
    let mut run = Run::default();
    let mut k_out = 0u64;
    let mut out = vec![0.0; N];
    let mut emit = |ida: &Ida, t: f64, md: &Modes, run: &mut Run, k_out: &mut u64| loop {
        let tk = (*k_out as f64 * dt).min(stop);
        if tk > t + 1e-12 || *k_out as f64 * dt > stop + 1e-9 * dt {
            break;
        }
        ida.dky(tk, 0, &mut out).unwrap();
        let (_, _, u) = p.pid(md, &out);
        run.t.push(tk);
        run.rows.push([out[X], out[V], out[PS], out[PA], out[PB], out[S], u]);
        *k_out += 1;
    };
    emit(&ida, 0.0, &md0, &mut run, &mut k_out);
    let mut t = 0.0;
    let mut roots = [0i32; NS];
    let mut last: [(f64, i32); NS] = [(f64::NEG_INFINITY, 0); NS];
    while t < stop {
        let target = if modes.get().cmd { stop } else { p.t_cmd.min(stop) };
        ida.set_stop_time(target).unwrap();
        let step = ida.solve(target, Task::OneStep).unwrap();
        t = step.t;
        let mut md = modes.get();
        emit(&ida, t, &md, &mut run, &mut k_out);
        let mut fired = Vec::new();
        match step.kind {
            StepKind::Reached => {}
            StepKind::StopTime => {
                if !md.cmd && t >= p.t_cmd {
                    md.cmd = true;
                    run.events.push((t, -1, 0));
                    // A time event changes the input: no crossing before it counts as a flicker.
                    last = [(f64::NEG_INFINITY, 0); NS];
                }
            }
            StepKind::Root => {
                ida.roots_found(&mut roots).unwrap();
                for (s, &d) in roots.iter().enumerate() {
                    // A reversal within 1 ns of the surface's last switch is restart round-off.
                    if d == 0 || (last[s].1 == -d && t - last[s].0 < 1e-9) {
                        continue;
                    }
                    if switch(&mut md, s, d) {
                        run.events.push((t, s as i32, d));
                        last[s] = (t, d);
                        fired.push(s);
                    }
                }
            }
        }
        // Sign checks: a surface on the other side of its mode (one that left zero at a restart).
        let mut g = [0.0; NS];
        p.surfaces(&md, ida.y(), &mut g);
        for s in 0..NS {
            let d = if g[s] > 0.0 {
                1
            } else if g[s] < 0.0 {
                -1
            } else {
                0
            };
            if d != 0 && !fired.contains(&s) && step.kind == StepKind::Reached && switch(&mut md, s, d) {
                run.events.push((t, s as i32, d));
                last[s] = (t, d);
                fired.push(s);
            }
        }
        if md != modes.get() && t < stop {
            restart(&p, &mut ida, &modes, md, t, &fired, dt, &mut run, &mut last);
        }
    }
    run
}

/// Re-initialises IDA at `t` in the modes `md` and offers every surface but those just `fired`
/// its side, switching where the mode disagrees (as the solver's restart does), until nothing
/// changes.
#[allow(clippy::too_many_arguments)]
fn restart(
    p: &Servo,
    ida: &mut Ida,
    modes: &std::rc::Rc<std::cell::Cell<Modes>>,
    mut md: Modes,
    t: f64,
    fired: &[usize],
    dt: f64,
    run: &mut Run,
    last: &mut [(f64, i32); NS],
) {
    let mut skip = fired.to_vec();
    for _ in 0..=NS {
        modes.set(md);
        let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
        ida.reinit(t, &y, &yp).unwrap();
        ida.calc_ic(IcMode::YaYdp, t + dt).unwrap();
        let mut g = [0.0; NS];
        p.surfaces(&md, ida.y(), &mut g);
        let mut changed = false;
        for s in 0..NS {
            let d = if g[s] > 0.0 {
                1
            } else if g[s] < 0.0 {
                -1
            } else {
                0
            };
            if d != 0 && !skip.contains(&s) && switch(&mut md, s, d) {
                run.events.push((t, s as i32, d));
                last[s] = (t, d);
                skip.push(s);
                changed = true;
            }
        }
        if !changed {
            return;
        }
    }
}
