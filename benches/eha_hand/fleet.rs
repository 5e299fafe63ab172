//! N independent copies of the hand-written EHA in one IDA: the yardstick of the fleet
//! benchmark (`benches/fleet.rs`, issue 17). KLU with an analytic block-diagonal Jacobian (CSC),
//! IDA's root finding for every copy's six surfaces, and at each command step (and each root)
//! `IDAReInit` with IDA's y and the consistent ẏ computed in closed form for the copies that
//! switched (every row is affine in one derivative): no `IDACalcIC` after the start. Copy `k` steps its
//! command by 10 mm at `0.1 + 0.01·k/N` s (spread), or every copy at 0.1 s (identical), exactly
//! the times `benches/fleet.rs` writes into the netlist.

use super::{on_root, Eha, Modes, Run, N};
use std::cell::RefCell;
use std::rc::Rc;
use sundials_wrapper::{Atol, IcMode, Ida, SparsePattern, StepKind, Task};

/// Command step time of copy `k` of `n` (the expression `benches/fleet.rs` prints).
pub fn step_time(k: usize, n: usize, spread: bool) -> f64 {
    if spread {
        0.1 + 0.01 * k as f64 / n as f64
    } else {
        0.1
    }
}

/// A fleet run: copy 0's trajectory and the whole run's counters.
pub struct FleetRun {
    /// Copy 0's outputs and the counters summed over restarts.
    pub run: Run,
    /// Re-initialisations after the start.
    pub restarts: usize,
}

/// One copy's block of the Jacobian: its (row, column) entries in CSC order (column-major), and
/// for each (row, column) the entry's position in the block, `usize::MAX` where structurally zero.
struct Block {
    entries: Vec<(usize, usize)>,
    at: [[usize; N]; N],
}

fn block(p: &Eha) -> Block {
    // Every entry set in the linear-saturation mode with both valves and both stops on (the
    // superset of every mode's pattern), found by running the Jacobian itself.
    let md = Modes { cv1: true, cv2: true, upper: true, lower: true, ..Modes::default() };
    let mut set = [[false; N]; N];
    p.jacobian(&md, 1.0, &[0.0; N], &[0.0; N], |r, c, _| set[r][c] = true);
    let mut entries = Vec::new();
    let mut at = [[usize::MAX; N]; N];
    for c in 0..N {
        for (r, row) in set.iter().enumerate() {
            if row[c] {
                at[r][c] = entries.len();
                entries.push((r, c));
            }
        }
    }
    Block { entries, at }
}

/// Simulates `n` copies of `p` (whose `cmd` is replaced by each copy's 10 mm step) from 0 to
/// `stop`, output every `dt` (copy 0's x and P1).
pub fn simulate_fleet(p: Eha, n: usize, spread: bool, stop: f64, dt: f64, rtol: f64, atol: f64) -> FleetRun {
    const S: usize = 6;
    let times: Vec<f64> = (0..n).map(|k| step_time(k, n, spread)).collect();
    let modes = Rc::new(RefCell::new(vec![Modes::default(); n]));
    // Copy k's command table has one step (leaked: `Eha` holds its tables as `'static`, a few
    // bytes per copy and run); its `cmd` index is 0 before it and 1 after.
    let copies: Rc<Vec<Eha>> =
        Rc::new(times.iter().map(|&t| Eha { cmd: Box::leak(Box::new([(t, 0.01)])), ..p }).collect());
    let mut y = vec![0.0; N * n];
    for k in 0..n {
        y[N * k + 2] = p.paci;
        y[N * k + 3] = p.paci;
    }
    let yp = vec![0.0; N * n];
    let (m1, m2, m3) = (modes.clone(), modes.clone(), modes.clone());
    let (c1, c2, c3) = (copies.clone(), copies.clone(), copies.clone());
    let mut ida = Ida::new(0.0, &y, &yp, move |_t, y, yp, r| {
        let md = m1.borrow();
        for k in 0..n {
            let s = N * k..N * (k + 1);
            c1[k].residual(&md[k], &y[s.clone()], &yp[s.clone()], &mut r[s]);
        }
        Ok(())
    })
    .expect("IDA");
    ida.set_tolerances(rtol, Atol::Scalar(atol)).unwrap();
    let b = block(&p);
    let nb = b.entries.len();
    let mut col_ptr = vec![0usize];
    let mut row_idx = Vec::with_capacity(nb * n);
    for k in 0..n {
        for c in 0..N {
            row_idx.extend(b.entries.iter().filter(|e| e.1 == c).map(|e| N * k + e.0));
            col_ptr.push(row_idx.len());
        }
    }
    let pattern = SparsePattern { n: N * n, col_ptr, row_idx };
    ida.set_klu_solver(pattern, move |a, v| {
        let md = m2.borrow();
        for k in 0..n {
            let s = N * k..N * (k + 1);
            let vals = &mut v[nb * k..nb * (k + 1)];
            c2[k].jacobian(&md[k], a.cj, &a.y[s.clone()], &a.yp[s], |r, c, x| vals[b.at[r][c]] = x);
        }
        Ok(())
    })
    .unwrap();
    ida.set_roots(S * n, move |_t, y, _yp, g| {
        let md = m3.borrow();
        for k in 0..n {
            c3[k].surfaces(&md[k], &y[N * k..N * (k + 1)], &mut g[S * k..S * (k + 1)]);
        }
        Ok(())
    })
    .unwrap();
    ida.set_no_inactive_root_warning().unwrap();
    ida.set_max_num_steps(10_000_000).unwrap();
    ida.set_id(&vec![true; N * n]).unwrap();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| times[a].total_cmp(&times[b]));
    let mut run = Run {
        t: Vec::new(),
        x: Vec::new(),
        p1: Vec::new(),
        steps: 0,
        residual_evals: 0,
        jacobian_evals: 0,
        events: Vec::new(),
    };
    ida.calc_ic(IcMode::YaYdp, dt.min(times[order[0]])).unwrap();
    let mut out = vec![0.0; N * n];
    let (mut k_out, mut next_te, mut t, mut restarts) = (0u64, 0usize, 0.0, 0usize);
    let mut roots = vec![0i32; S * n];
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
        let target = order.get(next_te).map_or(stop, |&k| times[k].min(stop));
        ida.set_stop_time(target).unwrap();
        let step = ida.solve(target, Task::OneStep).unwrap();
        t = step.t;
        emit(&ida, t, &mut run, &mut k_out);
        let mut changed = false;
        let mut switched: Vec<usize> = Vec::new();
        {
            let mut md = modes.borrow_mut();
            match step.kind {
                StepKind::Reached => {}
                StepKind::StopTime => {
                    while next_te < n && times[order[next_te]] <= t {
                        let k = order[next_te];
                        md[k].cmd = 1;
                        // A jump in the command may carry the saturation across a limit.
                        let mut g = [0.0; S];
                        copies[k].surfaces(&md[k], &ida.y()[N * k..N * (k + 1)], &mut g);
                        if md[k].sat == 0 && g[0] > 0.0 {
                            md[k].sat = 1;
                        } else if md[k].sat == 0 && g[1] < 0.0 {
                            md[k].sat = 2;
                        }
                        run.events.push((t, -1));
                        switched.push(k);
                        next_te += 1;
                        changed = true;
                    }
                }
                StepKind::Root => {
                    ida.roots_found(&mut roots).unwrap();
                    for (i, &d) in roots.iter().enumerate().filter(|r| *r.1 != 0) {
                        if on_root(&mut md[i / S], i % S, d) {
                            run.events.push((t, (i % S) as i32));
                            switched.push(i / S);
                            changed = true;
                        }
                    }
                }
            }
        }
        if changed && t < stop {
            super::add(&mut run, &ida.stats().unwrap());
            let (yy, mut yyp) = (ida.y().to_vec(), ida.yp().to_vec());
            let md = modes.borrow();
            for &k in &switched {
                let s = N * k..N * (k + 1);
                copies[k].consistent_yp(&md[k], &yy[s.clone()], &mut yyp[s]);
            }
            drop(md);
            ida.reinit(t, &yy, &yyp).unwrap();
            restarts += 1;
        }
    }
    super::add(&mut run, &ida.stats().unwrap());
    FleetRun { run, restarts }
}
