//! Fuzzing the whole pipeline through the real binary: random well-formed netlists — components of
//! the library with random valid parameters, physical ports joined into nodes of their own domain,
//! every signal input read from some output — each simulated by `kirchhoff simulate` with a short
//! stop time and a wall-clock guard. Many of them do not compile (an open port, a circuit without
//! ground, a structurally singular system) or fail in the solver; that is fine. What the contract
//! forbids, and what fails the test:
//! - a panic (or a death by a signal);
//! - a hang: a case that runs past its time budget is killed;
//! - an exit code outside the documented ones {0, 1, 2, 3, 4, 5, 130};
//! - a success (exit 0) whose results hold NaN or inf.
//!
//! By default 1000 cases run (about 10 s on a two-core machine). For a long run by hand:
//!
//! ```sh
//! KIRCHHOFF_FUZZ_CASES=5000 cargo test --release --test fuzz -- --nocapture
//! ```
//!
//! `KIRCHHOFF_FUZZ_SEED=N` starts the generator from another seed (default fixed, so CI is
//! reproducible); a failing case prints its model text, and the model is kept in
//! `target/tmp/fuzz/`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");
/// Exit codes the README documents.
const EXIT_CODES: [i32; 7] = [0, 1, 2, 3, 4, 5, 130];
/// Wall-clock budget of one case; every stop time is at most 1 s of model time.
const BUDGET: Duration = Duration::from_secs(20);

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Dom {
    Electrical,
    Translational,
    Rotational,
    Hydraulic,
    Input,
    Output,
}
use Dom::*;

/// A small deterministic generator (64-bit LCG) seeded by proptest: one seed is one model.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn unit(&mut self) -> f64 {
        self.next() as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n.max(1)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    /// Log-uniform within two decades either side of `nominal`, sometimes six.
    fn pos(&mut self, nominal: f64) -> f64 {
        let decades = if self.chance(0.1) { 6.0 } else { 2.0 };
        nominal * 10f64.powf(decades * (2.0 * self.unit() - 1.0))
    }
    /// A signed value of the size of `nominal`, sometimes zero.
    fn signed(&mut self, nominal: f64) -> f64 {
        if self.chance(0.1) {
            return 0.0;
        }
        let v = self.pos(nominal);
        if self.chance(0.5) {
            -v
        } else {
            v
        }
    }
    fn pick<'a>(&mut self, xs: &[&'a str]) -> &'a str {
        xs[self.below(xs.len())]
    }
}

/// A library type: its ports and a writer of random valid parameters (`Torque` is left out while
/// its parameter is being renamed).
struct Kind {
    name: &'static str,
    ports: &'static [(&'static str, Dom)],
    params: fn(&mut Gen) -> String,
}

fn none(_: &mut Gen) -> String {
    String::new()
}

fn times(g: &mut Gen, n: usize) -> Vec<f64> {
    let mut t = g.unit() * 0.2;
    (0..n)
        .map(|_| {
            t += 1e-3 + g.unit() * 0.3;
            t
        })
        .collect()
}

fn list(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
}

const KINDS: &[Kind] = &[
    Kind { name: "Ground", ports: &[("p", Electrical)], params: none },
    Kind {
        name: "Resistor",
        ports: &[("p", Electrical), ("n", Electrical)],
        params: |g| format!("r: {:e}", g.pos(100.0)),
    },
    Kind {
        name: "Capacitor",
        ports: &[("p", Electrical), ("n", Electrical)],
        params: |g| format!("c: {:e}, v0: {:e}", g.pos(1e-3), g.signed(1.0)),
    },
    Kind {
        name: "Inductor",
        ports: &[("p", Electrical), ("n", Electrical)],
        params: |g| format!("l: {:e}, i0: {:e}", g.pos(1e-2), g.signed(0.1)),
    },
    Kind {
        name: "VoltageSource",
        ports: &[("p", Electrical), ("n", Electrical)],
        params: |g| {
            format!("v: {:e}, v_before: {:e}, step_time: {:e}", g.signed(10.0), g.signed(1.0), g.unit() * 0.5)
        },
    },
    Kind {
        name: "CurrentSource",
        ports: &[("p", Electrical), ("n", Electrical)],
        params: |g| format!("i: {:e}, step_time: {:e}", g.signed(0.1), g.unit() * 0.5),
    },
    Kind {
        name: "SignalVoltageSource",
        ports: &[("p", Electrical), ("n", Electrical), ("v", Input)],
        params: none,
    },
    Kind {
        name: "DcMotor",
        ports: &[("p", Electrical), ("n", Electrical), ("shaft", Rotational)],
        params: |g| {
            format!(
                "r: {:e}, l: {:e}, kt: {:e}, ke: {:e}, j: {:e}, friction: {:e}",
                g.pos(1.5),
                g.pos(2.5e-3),
                g.pos(0.2),
                g.pos(0.2),
                g.pos(1.2e-3),
                g.pos(4e-4)
            )
        },
    },
    Kind { name: "Fixed", ports: &[("flange", Translational)], params: none },
    Kind {
        name: "Mass",
        ports: &[("flange", Translational)],
        params: |g| format!("m: {:e}, x0: {:e}, v0: {:e}", g.pos(1.0), g.signed(0.1), g.signed(0.1)),
    },
    Kind {
        name: "Spring",
        ports: &[("a", Translational), ("b", Translational)],
        params: |g| format!("k: {:e}, s0: {:e}", g.pos(1e3), g.signed(0.01)),
    },
    Kind {
        name: "Damper",
        ports: &[("a", Translational), ("b", Translational)],
        params: |g| format!("d: {:e}", g.pos(10.0)),
    },
    Kind { name: "Force", ports: &[("flange", Translational), ("f", Input)], params: none },
    Kind { name: "RotationalFixed", ports: &[("flange", Rotational)], params: none },
    Kind {
        name: "Inertia",
        ports: &[("flange", Rotational)],
        params: |g| format!("j: {:e}, phi0: {:e}, w0: {:e}", g.pos(1e-2), g.signed(1.0), g.signed(10.0)),
    },
    Kind {
        name: "RotationalSpring",
        ports: &[("a", Rotational), ("b", Rotational)],
        params: |g| format!("k: {:e}, s0: {:e}", g.pos(10.0), g.signed(0.1)),
    },
    Kind {
        name: "RotationalDamper",
        ports: &[("a", Rotational), ("b", Rotational)],
        params: |g| format!("d: {:e}", g.pos(0.1)),
    },
    Kind {
        name: "Volume",
        ports: &[("port", Hydraulic)],
        params: |g| {
            format!("volume: {:e}, bulk_modulus: {:e}, p0: {:e}", g.pos(1e-4), g.pos(1e9), g.pos(1e5))
        },
    },
    Kind {
        name: "LaminarOrifice",
        ports: &[("a", Hydraulic), ("b", Hydraulic)],
        params: |g| format!("g: {:e}", g.pos(1e-10)),
    },
    Kind {
        name: "PressureSource",
        ports: &[("port", Hydraulic)],
        params: |g| format!("p: {:e}", g.pos(1e5)),
    },
    Kind {
        name: "FlowSource",
        ports: &[("port", Hydraulic)],
        params: |g| format!("q: {:e}", g.signed(1e-5)),
    },
    Kind {
        name: "Pump",
        ports: &[("a", Hydraulic), ("b", Hydraulic), ("case", Hydraulic), ("shaft", Rotational)],
        params: |g| {
            format!(
                "displacement: {:e}, k_internal: {:e}, k_external: {:e}",
                g.pos(2e-7),
                g.pos(1e-13),
                g.pos(1e-13)
            )
        },
    },
    Kind {
        name: "CheckValve",
        ports: &[("a", Hydraulic), ("b", Hydraulic)],
        params: |g| format!("k: {:e}, crack: {:e}", g.pos(1e-9), g.pos(1e4)),
    },
    Kind {
        name: "GasAccumulator",
        ports: &[("port", Hydraulic)],
        params: |g| {
            let vg = g.pos(1e-4);
            format!(
                "p0: {:e}, v_gas: {vg:e}, k: {}, v0: {:e}",
                g.pos(2.5e6),
                1.0 + 0.67 * g.unit(),
                vg * 0.5 * g.unit()
            )
        },
    },
    Kind {
        name: "Cylinder",
        ports: &[("a", Hydraulic), ("b", Hydraulic), ("rod", Translational)],
        params: |g| {
            let (xmax, area) = (g.pos(0.04), g.pos(2e-3));
            // Each chamber keeps a volume over the whole stroke (a parameter check otherwise).
            let chamber = |g: &mut Gen| area * xmax * (1.0 + g.pos(1.0));
            format!(
                "area: {:e}, v1: {:e}, v2: {:e}, bulk_modulus: {:e}, k_leak: {:e}, x_min: {:e}, x_max: {xmax:e}, \
                 stop_stiffness: {:e}, x0: {:e}, p1_0: {:e}, p2_0: {:e}",
                area,
                chamber(g),
                chamber(g),
                g.pos(6.5e8),
                g.pos(1e-13),
                -xmax,
                g.pos(1e8),
                xmax * (2.0 * g.unit() - 1.0) * 0.9,
                g.pos(2.5e6),
                g.pos(2.5e6)
            )
        },
    },
    Kind { name: "PositionSensor", ports: &[("flange", Translational), ("y", Output)], params: none },
    Kind { name: "VelocitySensor", ports: &[("port", Translational), ("y", Output)], params: none },
    Kind { name: "SpeedSensor", ports: &[("port", Rotational), ("y", Output)], params: none },
    Kind { name: "PressureSensor", ports: &[("port", Hydraulic), ("y", Output)], params: none },
    Kind { name: "PotentialSensor", ports: &[("port", Electrical), ("y", Output)], params: none },
    Kind {
        name: "CurrentSensor",
        ports: &[("p", Electrical), ("n", Electrical), ("y", Output)],
        params: none,
    },
    Kind { name: "Constant", ports: &[("y", Output)], params: |g| format!("k: {:e}", g.signed(1.0)) },
    Kind {
        name: "Step",
        ports: &[("y", Output)],
        params: |g| {
            format!("after: {:e}, before: {:e}, time: {:e}", g.signed(1.0), g.signed(1.0), g.unit() * 0.5)
        },
    },
    Kind {
        name: "Table",
        ports: &[("y", Output)],
        params: |g| {
            let n = 1 + g.below(4);
            let v: Vec<f64> = (0..n).map(|_| g.signed(1.0)).collect();
            format!("times: {}, values: {}, before: {:e}", list(&times(g, n)), list(&v), g.signed(1.0))
        },
    },
    Kind {
        name: "Gain",
        ports: &[("u", Input), ("y", Output)],
        params: |g| format!("k: {:e}", g.signed(10.0)),
    },
    Kind {
        name: "Sum",
        ports: &[("u1", Input), ("u2", Input), ("y", Output)],
        params: |g| format!("signs: [{:e}, {:e}]", g.signed(1.0), g.signed(1.0)),
    },
    Kind {
        name: "Saturation",
        ports: &[("u", Input), ("y", Output)],
        params: |g| {
            let lo = g.signed(1.0);
            format!("min: {lo:e}, max: {:e}", lo + g.pos(1.0))
        },
    },
    Kind { name: "Product", ports: &[("u1", Input), ("u2", Input), ("y", Output)], params: none },
    Kind { name: "Division", ports: &[("u1", Input), ("u2", Input), ("y", Output)], params: none },
    Kind {
        name: "Power",
        ports: &[("u", Input), ("y", Output)],
        params: |g| format!("exponent: {}", g.pick(&["0.5", "2", "-1", "1.5", "3", "0"])),
    },
    Kind {
        name: "DeadZone",
        ports: &[("u", Input), ("y", Output)],
        params: |g| {
            let lo = g.signed(1.0);
            format!("min: {lo:e}, max: {:e}", lo + g.pos(1.0))
        },
    },
    Kind { name: "Max", ports: &[("u1", Input), ("u2", Input), ("y", Output)], params: none },
    Kind { name: "Min", ports: &[("u1", Input), ("u2", Input), ("y", Output)], params: none },
    Kind {
        name: "LinearTable",
        ports: &[("y", Output)],
        params: |g| {
            let n = 1 + g.below(4);
            let v: Vec<f64> = (0..n).map(|_| g.signed(1.0)).collect();
            format!("times: {}, values: {}", list(&times(g, n)), list(&v))
        },
    },
    Kind {
        name: "Integrator",
        ports: &[("u", Input), ("y", Output)],
        params: |g| format!("k: {:e}, y0: {:e}", g.signed(1.0), g.signed(1.0)),
    },
    Kind {
        name: "TransferFunction",
        ports: &[("u", Input), ("y", Output)],
        params: |g| {
            let n = 1 + g.below(4);
            let m = g.below(n + 1);
            let mut den: Vec<f64> = (0..=n).map(|_| g.pos(1.0)).collect();
            if g.chance(0.2) {
                let k = 1 + g.below(n);
                den[k] = -den[k];
            }
            let num: Vec<f64> = (0..=m).map(|_| g.signed(1.0)).collect();
            format!("num: {}, den: {}", list(&num), list(&den))
        },
    },
];

/// Model text from `seed`: `n` components of random kinds, their physical ports joined at random
/// into nodes of their own domain, each signal input read (most of the time) from a random output.
fn model(seed: u64, n: usize) -> String {
    let mut g = Gen(seed);
    let comps: Vec<(String, &Kind)> = (0..n)
        .map(|k| {
            let kind = &KINDS[g.below(KINDS.len())];
            (format!("c{k}"), kind)
        })
        .collect();
    // Physical nodes: each port joins an existing node of its domain or starts one.
    let mut nodes: Vec<(Dom, Vec<String>)> = Vec::new();
    let mut outputs: Vec<String> = Vec::new();
    let mut inputs: Vec<String> = Vec::new();
    for (name, kind) in &comps {
        for &(port, dom) in kind.ports {
            let path = format!("{name}.{port}");
            match dom {
                Input => inputs.push(path),
                Output => outputs.push(path),
                _ => {
                    let same: Vec<usize> = (0..nodes.len()).filter(|&i| nodes[i].0 == dom).collect();
                    if !same.is_empty() && g.chance(0.6) {
                        nodes[same[g.below(same.len())]].1.push(path);
                    } else {
                        nodes.push((dom, vec![path]));
                    }
                }
            }
        }
    }
    // Most open ports, and most circuits, get a reference of their domain (a ground, a wall, a
    // tank or a volume): without them nearly every model would stop at the compiler.
    let mut comps: Vec<(String, &Kind)> = comps;
    let reference = |dom: Dom, g: &mut Gen| -> &'static str {
        match dom {
            Electrical => "Ground",
            Translational => "Fixed",
            Rotational => "RotationalFixed",
            _ => g.pick(&["Volume", "PressureSource"]),
        }
    };
    let kind_of = |name: &str| KINDS.iter().find(|k| k.name == name).expect("a kind");
    for node in &mut nodes {
        let lonely = node.1.len() == 1;
        let ground_missing = node.0 == Electrical && !comps.iter().any(|c| c.1.name == "Ground");
        if (lonely || ground_missing) && g.chance(0.9) {
            let name = format!("c{}", comps.len());
            let kind = kind_of(reference(node.0, &mut g));
            node.1.push(format!("{name}.{}", kind.ports[0].0));
            comps.push((name, kind));
        }
    }
    let mut text = String::from("(version: 1,\n components: {\n");
    for (name, kind) in &comps {
        let p = (kind.params)(&mut g);
        if p.is_empty() {
            let _ = writeln!(text, "  \"{name}\": {},", kind.name);
        } else {
            let _ = writeln!(text, "  \"{name}\": {}({p}),", kind.name);
        }
    }
    // Signal nodes: one writer and its readers.
    let mut readers: Vec<Vec<String>> = vec![Vec::new(); outputs.len()];
    for input in inputs {
        if !outputs.is_empty() && g.chance(0.97) {
            readers[g.below(outputs.len())].push(input);
        }
    }
    text.push_str(" },\n connections: [\n");
    for (_, ports) in nodes.iter().filter(|n| n.1.len() > 1) {
        let quoted: Vec<String> = ports.iter().map(|p| format!("\"{p}\"")).collect();
        let _ = writeln!(text, "  [{}],", quoted.join(", "));
    }
    for (out, rs) in outputs.iter().zip(&readers).filter(|(_, r)| !r.is_empty()) {
        let quoted: Vec<String> = std::iter::once(out).chain(rs).map(|p| format!("\"{p}\"")).collect();
        let _ = writeln!(text, "  [{}],", quoted.join(", "));
    }
    let stop = g.pick(&["0.01", "0.1", "0.5", "1"]);
    let rtol = g.pick(&["1e-4", "1e-6", "1e-8"]);
    let step = if g.chance(0.5) { ", output_step: \"1 ms\"" } else { "" };
    let control = if g.chance(0.3) { ", error_control: \"states\"" } else { "" };
    let _ = write!(text, " ],\n simulation: (stop: {stop}, rtol: {rtol}{step}{control}),\n)\n");
    text
}

/// How a case ended, for the summary.
#[derive(Default, Debug)]
struct Tally {
    by_code: std::collections::BTreeMap<i32, usize>,
    rows: usize,
    slowest: Duration,
}

/// Runs one model through the binary under the time budget and checks the contract.
fn run_case(dir: &Path, text: &str, tally: &mut Tally) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let model = dir.join("model.ron");
    std::fs::write(&model, text).map_err(|e| e.to_string())?;
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    let csv = dir.join("out.csv");
    let _ = std::fs::remove_file(&csv);
    let started = Instant::now();
    let mut child = Command::new(BIN)
        .args(["simulate", "model.ron", "-o", "out.csv", "--quiet"])
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).map_err(|e| e.to_string())?)
        .stderr(std::fs::File::create(&err).map_err(|e| e.to_string())?)
        .spawn()
        .map_err(|e| e.to_string())?;
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| e.to_string())? {
            break s;
        }
        if started.elapsed() > BUDGET {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("hang: still running after {BUDGET:?}"));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    tally.slowest = tally.slowest.max(started.elapsed());
    let stderr = std::fs::read_to_string(&err).unwrap_or_default();
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        return Err(format!("panic:\n{stderr}"));
    }
    let Some(code) = status.code() else {
        return Err(format!("killed by a signal ({status}):\n{stderr}"));
    };
    *tally.by_code.entry(code).or_default() += 1;
    if !EXIT_CODES.contains(&code) {
        return Err(format!("undocumented exit code {code}:\n{stderr}"));
    }
    if code == 0 {
        let results = std::fs::read_to_string(&csv).map_err(|e| format!("exit 0 but no results: {e}"))?;
        for (k, line) in results.lines().enumerate().skip(1) {
            tally.rows += 1;
            for field in line.split(',') {
                let v: f64 = field.parse().map_err(|_| format!("row {k}: `{field}` is not a number"))?;
                if !v.is_finite() {
                    return Err(format!("exit 0 with a non-finite value in row {k}: {line}"));
                }
            }
        }
    }
    Ok(())
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
fn random_netlists_keep_the_contract() {
    let cases = env_u64("KIRCHHOFF_FUZZ_CASES", 1000) as u32;
    let seed = env_u64("KIRCHHOFF_FUZZ_SEED", 12);
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz");
    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes));
    let tally = std::cell::RefCell::new(Tally::default());
    let count = std::cell::Cell::new(0usize);
    let started = Instant::now();
    let result = runner.run(&(any::<u64>(), 1usize..14), |(seed, n)| {
        let text = model(seed, n);
        let k = count.get();
        count.set(k + 1);
        let dir = root.join(format!("case{}", k % 8));
        run_case(&dir, &text, &mut tally.borrow_mut())
            .map_err(|e| TestCaseError::fail(format!("{e}\nmodel:\n{text}")))
    });
    let t = tally.borrow();
    eprintln!(
        "fuzz: {} runs of {cases} cases in {:.1} s; exit codes {:?}; {} result rows checked; slowest {:?}",
        count.get(),
        started.elapsed().as_secs_f64(),
        t.by_code,
        t.rows,
        t.slowest
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
