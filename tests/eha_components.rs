//! Each EHA component through the whole pipeline against a closed form or an exact balance.

use kirchhoff::solver::{Memory, Summary};

fn run(text: &str) -> (Memory, Summary) {
    kirchhoff::run("test.ron", text).unwrap_or_else(|e| panic!("{e}"))
}

fn col(m: &Memory, name: &str) -> Vec<f64> {
    m.column(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// A volume charged by a constant flow opens a check valve to a tank exactly when its pressure
/// passes tank + crack; then it relaxes exponentially towards the flow the valve can pass.
#[test]
fn check_valve_opening_time_and_relaxation() {
    let (v, beta, p0, q, pt, crack, k): (f64, f64, f64, f64, f64, f64, f64) =
        (1e-3, 1e9, 1e5, 1e-5, 2e5, 5e4, 1e-9);
    let text = format!(
        r#"(version: 1,
        components: {{
            "src": FlowSource(q: {q}),
            "vol": Volume(volume: {v}, bulk_modulus: {beta}, p0: {p0}),
            "cv": CheckValve(k: {k}, crack: {crack}),
            "tank": PressureSource(p: {pt}),
        }},
        connections: [["src.port", "vol.port", "cv.a"], ["cv.b", "tank.port"]],
        outputs: {{ "p": "vol.port.p", "q": "cv.a.q" }},
        simulation: (stop: 0.1, output_step: "0.5 ms", rtol: 1e-10, atol: 1e-12),
    )"#
    );
    let (m, s) = run(&text);
    let t_open = (pt + crack - p0) * v / (beta * q);
    let open: Vec<_> = s.events.iter().filter(|e| e.component == "cv").collect();
    assert_eq!(open.len(), 1);
    assert_eq!(open[0].event, "open");
    assert!((open[0].t - t_open).abs() < 1e-9, "opens at {} s, exact {t_open} s", open[0].t);
    let tau = v / (beta * k);
    let (p, qv) = (col(&m, "p"), col(&m, "q"));
    for (i, &t) in m.t.iter().enumerate() {
        let exact = if t < t_open {
            p0 + beta * q * t / v
        } else {
            pt + crack + q / k * (1.0 - (-(t - t_open) / tau).exp())
        };
        assert!((p[i] - exact).abs() < 1e-6 * exact, "t = {t}: p = {} vs {exact}", p[i]);
        let exact_q = if t < t_open { 0.0 } else { k * (exact - pt - crack) };
        assert!((qv[i] - exact_q).abs() < 1e-6 * q, "t = {t}: q = {} vs {exact_q}", qv[i]);
    }
}

/// A gas accumulator charged at a constant flow follows p = p0·(V_gas/(V_gas − q·t))^k.
#[test]
fn gas_accumulator_polytropic_charge() {
    let (p0, vg, k, q): (f64, f64, f64, f64) = (2.5e6, 150e-6, 1.4, 1e-4);
    let text = format!(
        r#"(version: 1,
        components: {{ "src": FlowSource(q: {q}), "acc": GasAccumulator(p0: {p0}, v_gas: {vg}, k: {k}) }},
        connections: [["src.port", "acc.port"]],
        outputs: {{ "p": "acc.port.p", "v": "acc.v" }},
        simulation: (stop: 1.0, output_step: "10 ms", rtol: 1e-10, atol: 1e-14),
    )"#
    );
    let (m, _) = run(&text);
    let (p, v) = (col(&m, "p"), col(&m, "v"));
    for (i, &t) in m.t.iter().enumerate() {
        let exact = p0 * (vg / (vg - q * t)).powf(k);
        assert!((p[i] - exact).abs() < 1e-7 * exact, "t = {t}: {} vs {exact}", p[i]);
        assert!((v[i] - q * t).abs() < 1e-9 * vg);
    }
}

/// A cylinder between two constant pressures accelerates its load uniformly, x = ½·(A·Δp/M)·t²,
/// each chamber passes exactly A·v, and the upper stop is reached at t = √(2·x_max·M/(A·Δp)).
#[test]
fn cylinder_uniform_acceleration_and_stop_contact() {
    let (area, m_load, p1, p2, x_max): (f64, f64, f64, f64, f64) = (19e-4, 20.0, 3e6, 1e6, 0.04);
    let text = format!(
        r#"(version: 1,
        components: {{
            "hp": PressureSource(p: {p1}),
            "lp": PressureSource(p: {p2}),
            "cyl": Cylinder(area: {area}, v1: 152e-6, v2: 152e-6, bulk_modulus: 6.5e8,
                            x_min: -0.04, x_max: {x_max}, p1_0: {p1}, p2_0: {p2}),
            "load": Mass(m: {m_load}),
        }},
        connections: [["hp.port", "cyl.a"], ["lp.port", "cyl.b"], ["cyl.rod", "load.flange"]],
        outputs: {{ "x": "load.x", "v": "load.v", "qa": "cyl.a.q", "qb": "cyl.b.q" }},
        simulation: (stop: 0.03, output_step: "0.1 ms", rtol: 1e-10, atol: 1e-12),
    )"#
    );
    let (m, s) = run(&text);
    let acc = area * (p1 - p2) / m_load;
    let t_c = (2.0 * x_max / acc).sqrt();
    let contact: Vec<_> = s.events.iter().filter(|e| e.component == "cyl").collect();
    assert_eq!(contact[0].event, "upper stop contact");
    assert!((contact[0].t - t_c).abs() < 1e-9, "contact at {} s, exact {t_c} s", contact[0].t);
    let (x, v, qa, qb) = (col(&m, "x"), col(&m, "v"), col(&m, "qa"), col(&m, "qb"));
    for (i, &t) in m.t.iter().enumerate().filter(|(_, &t)| t < t_c) {
        assert!((x[i] - 0.5 * acc * t * t).abs() < 1e-9, "t = {t}");
        assert!((v[i] - acc * t).abs() < 1e-8);
        // Chamber 1 takes in A·v (its pressure is constant), chamber 2 gives it back.
        assert!((qa[i] - area * v[i]).abs() < 1e-12, "t = {t}: qa {} vs {}", qa[i], area * v[i]);
        assert!((qb[i] + area * v[i]).abs() < 1e-12);
    }
    // In contact: M·d'' = F − k_s·d − c_s·d', d(0) = 0, d'(0) = v_c — a damped oscillator.
    let (ks, cs) = (1e8, 1e4);
    let f = area * (p1 - p2);
    let (wn, zeta) = ((ks / m_load).sqrt(), cs / (2.0 * (ks * m_load).sqrt()));
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let (d0, vc) = (-f / ks, acc * t_c);
    let pen = |tau: f64| {
        let e = (-zeta * wn * tau).exp();
        f / ks + e * (d0 * (wd * tau).cos() + (vc + zeta * wn * d0) / wd * (wd * tau).sin())
    };
    let release = contact.get(1).map_or(f64::INFINITY, |e| e.t);
    let mut checked = 0;
    for (i, &t) in m.t.iter().enumerate().filter(|(_, &t)| t > t_c && t < release) {
        let exact = x_max + pen(t - t_c);
        assert!((x[i] - exact).abs() < 1e-9, "t = {t}: x {} vs {exact}", x[i]);
        checked += 1;
    }
    assert!(checked > 5);
}

/// 2×2 matrix exponential times a vector, from the eigenvalues of `a` (real or complex pair).
fn expm2(a: [[f64; 2]; 2], t: f64, x: [f64; 2]) -> [f64; 2] {
    let s = 0.5 * (a[0][0] + a[1][1]);
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let disc = s * s - det;
    let (c, sh) = if disc > 0.0 {
        let q = disc.sqrt();
        ((q * t).cosh(), (q * t).sinh() / q)
    } else {
        let q = (-disc).sqrt();
        ((q * t).cos(), (q * t).sin() / q)
    };
    let e = (s * t).exp();
    let m = |i: usize, j: usize| {
        e * (c * f64::from(u8::from(i == j)) + sh * (a[i][j] - s * f64::from(u8::from(i == j))))
    };
    [m(0, 0) * x[0] + m(0, 1) * x[1], m(1, 0) * x[0] + m(1, 1) * x[1]]
}

/// DC motor on a voltage step with a viscous load: the linear 2×2 system of eq. (1).
#[test]
fn dc_motor_step_response_is_the_linear_closed_form() {
    let (u, r, l, kt, ke, j, kf, d): (f64, f64, f64, f64, f64, f64, f64, f64) =
        (24.0, 1.5, 2.5e-3, 0.2, 0.2, 1.2e-3, 4e-4, 1e-3);
    let text = format!(
        r#"(version: 1,
        components: {{
            "src": VoltageSource(v: {u}), "gnd": Ground,
            "motor": DcMotor(r: {r}, l: {l}, kt: {kt}, ke: {ke}, j: {j}, friction: {kf}),
            "load": RotationalDamper(d: {d}), "wall": RotationalFixed,
        }},
        connections: [["src.p", "motor.p"], ["src.n", "motor.n", "gnd.p"],
                      ["motor.shaft", "load.b"], ["load.a", "wall.flange"]],
        outputs: {{ "i": "motor.i", "w": "motor.w" }},
        simulation: (stop: 0.2, output_step: "1 ms", rtol: 1e-10, atol: 1e-12),
    )"#
    );
    let (m, _) = run(&text);
    let a = [[-r / l, -ke / l], [kt / j, -(kf + d) / j]];
    let b = [u / l, 0.0];
    // x(t) = e^{At}(x0 − x∞) + x∞ with x∞ = −A⁻¹b.
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let xinf = [-(a[1][1] * b[0] - a[0][1] * b[1]) / det, -(-a[1][0] * b[0] + a[0][0] * b[1]) / det];
    let (i, w) = (col(&m, "i"), col(&m, "w"));
    for (k, &t) in m.t.iter().enumerate() {
        let e = expm2(a, t, [-xinf[0], -xinf[1]]);
        let (ie, we) = (e[0] + xinf[0], e[1] + xinf[1]);
        assert!((i[k] - ie).abs() < 1e-6 * xinf[0].abs().max(1.0), "t = {t}: i {} vs {ie}", i[k]);
        assert!((w[k] - we).abs() < 1e-6 * xinf[1].abs(), "t = {t}: w {} vs {we}", w[k]);
    }
}

/// A spinning inertia driving a pump between two closed volumes: without leakage the sum of
/// kinetic and hydraulic energy is conserved exactly; with leakage the pump still conserves volume
/// (Σ V/β·Δp = 0 over the three volumes).
#[test]
fn pump_conserves_energy_and_volume() {
    let (j, w0, disp, v, beta, p0): (f64, f64, f64, f64, f64, f64) = (1e-3, 100.0, 1.9e-7, 1e-4, 1e9, 1e6);
    for (kil, kel) in [(0.0, 0.0), (1e-12, 2e-12)] {
        let text = format!(
            r#"(version: 1,
            components: {{
                "rotor": Inertia(j: {j}, w0: {w0}),
                "pump": Pump(displacement: {disp}, k_internal: {kil}, k_external: {kel}),
                "va": Volume(volume: {v}, bulk_modulus: {beta}, p0: {p0}),
                "vb": Volume(volume: {v}, bulk_modulus: {beta}, p0: {p0}),
                "vc": Volume(volume: {v}, bulk_modulus: {beta}, p0: {p0}),
            }},
            connections: [["rotor.flange", "pump.shaft"], ["pump.a", "va.port"], ["pump.b", "vb.port"],
                          ["pump.case", "vc.port"]],
            outputs: {{ "w": "rotor.w", "pa": "va.port.p", "pb": "vb.port.p", "pc": "vc.port.p" }},
            simulation: (stop: 0.05, output_step: "0.1 ms", rtol: 1e-10, atol: 1e-10,
                         negative_pressure: "warn"),
        )"#
        );
        // The 10 MPa swing takes line b below zero: the energy balance holds for any pressure,
        // so the run allows it (a warning) instead of stopping there.
        let (m, _) = run(&text);
        let (w, pa, pb, pc) = (col(&m, "w"), col(&m, "pa"), col(&m, "pb"), col(&m, "pc"));
        let energy = |k: usize| {
            0.5 * j * w[k] * w[k] + v / (2.0 * beta) * (pa[k] * pa[k] + pb[k] * pb[k] + pc[k] * pc[k])
        };
        let e0 = energy(0);
        let swing = pa.iter().map(|p| (p - p0).abs()).fold(0.0, f64::max);
        assert!(swing > 1e5, "the pump does pressurise line a ({swing} Pa)");
        for k in 0..m.t.len() {
            let dv = v / beta * ((pa[k] - p0) + (pb[k] - p0) + (pc[k] - p0));
            assert!(dv.abs() < 1e-9 * v * swing / beta * 1e3, "volume not conserved: {dv}");
            if kil == 0.0 {
                assert!((energy(k) - e0).abs() < 1e-7 * e0, "t = {}: energy {} vs {e0}", m.t[k], energy(k));
            } else {
                assert!(energy(k) <= e0 * (1.0 + 1e-9), "leakage cannot create energy");
            }
        }
    }
}
