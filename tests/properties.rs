//! Properties of random valid ladder networks: a voltage or current source drives 1–8 sections,
//! each a series resistor or inductor followed by a shunt resistor or capacitor to ground, with
//! random values over three decades.
//!
//! - They always compile to a balanced system with exactly one state per capacitor and inductor
//!   (series elements are R or L and shunts R or C, so there is no capacitor–source loop and no
//!   inductor cut set: the index is 1 by construction).
//! - Shuffling the order of the components, of the connections and of the ports within each
//!   connection in the file does not change the results (every output within 1e-9 of its scale at
//!   every output time).

mod common;

use common::Lcg;
use proptest::prelude::*;

#[derive(Clone, Copy, Debug)]
enum Series {
    R(f64),
    L(f64),
}

#[derive(Clone, Copy, Debug)]
enum Shunt {
    R(f64),
    C(f64),
}

#[derive(Clone, Debug)]
struct Ladder {
    /// Voltage source [V] when true, current source [A] otherwise.
    voltage_source: bool,
    amplitude: f64,
    sections: Vec<(Series, Shunt)>,
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

fn ladder() -> impl Strategy<Value = Ladder> {
    let series =
        prop_oneof![log_uniform(10.0, 1e4).prop_map(Series::R), log_uniform(1e-3, 1.0).prop_map(Series::L)];
    let shunt =
        prop_oneof![log_uniform(10.0, 1e4).prop_map(Shunt::R), log_uniform(1e-6, 1e-3).prop_map(Shunt::C)];
    (any::<bool>(), log_uniform(0.1, 10.0), prop::collection::vec((series, shunt), 1..=8)).prop_map(
        |(voltage_source, amplitude, mut sections)| {
            // A current source in series with an inductor would fix the inductor's current
            // (index 2): the first series element of a current-driven ladder is a resistor.
            if !voltage_source {
                if let Series::L(l) = sections[0].0 {
                    sections[0].0 = Series::R(l * 1e4);
                }
            }
            Ladder { voltage_source, amplitude, sections }
        },
    )
}

/// `(name, declaration)` of the components, the connections (lists of ports) and the
/// `(column, path)` outputs of a netlist.
type Parts = (Vec<(String, String)>, Vec<Vec<String>>, Vec<(String, String)>);

impl Ladder {
    fn states(&self) -> usize {
        self.sections
            .iter()
            .map(|(a, b)| usize::from(matches!(a, Series::L(_))) + usize::from(matches!(b, Shunt::C(_))))
            .sum()
    }

    /// Components, connections and outputs. Series element `s{k}` runs from node k to node
    /// k + 1, shunt `h{k}` from node k + 1 to ground; node 0 is the source's driving terminal.
    fn netlist(&self) -> Parts {
        let n = self.sections.len();
        let mut comps = vec![("gnd".to_string(), "Ground".to_string())];
        // A current source drives its current from p to n through itself: out of `n` into node 0.
        let (drive, back) = if self.voltage_source {
            comps.push(("src".into(), format!("VoltageSource(v: {:e})", self.amplitude)));
            ("src.p", "src.n")
        } else {
            comps.push(("src".into(), format!("CurrentSource(i: {:e})", self.amplitude)));
            ("src.n", "src.p")
        };
        let mut ground = vec!["gnd.p".to_string(), back.to_string()];
        let mut conns = vec![vec![drive.to_string(), "s0.p".to_string()]];
        let mut outputs = Vec::new();
        for (k, (series, shunt)) in self.sections.iter().enumerate() {
            let (s, h) = (format!("s{k}"), format!("h{k}"));
            match *series {
                Series::R(r) => comps.push((s.clone(), format!("Resistor(r: {r:e})"))),
                Series::L(l) => {
                    comps.push((s.clone(), format!("Inductor(l: {l:e})")));
                    outputs.push((format!("i{k}"), format!("{s}.p.i")));
                }
            }
            match *shunt {
                Shunt::R(r) => comps.push((h.clone(), format!("Resistor(r: {r:e})"))),
                Shunt::C(c) => {
                    comps.push((h.clone(), format!("Capacitor(c: {c:e})")));
                    outputs.push((format!("v{k}"), format!("{h}.v")));
                }
            }
            let mut node = vec![format!("{s}.n"), format!("{h}.p")];
            if k + 1 < n {
                node.push(format!("s{}.p", k + 1));
            }
            conns.push(node);
            ground.push(format!("{h}.n"));
        }
        conns.push(ground);
        outputs.push(("out".into(), format!("h{}.p.v", n - 1)));
        (comps, conns, outputs)
    }

    /// RON text with the components, connections and ports in the order given by `rng` (or in
    /// declaration order without one).
    fn text(&self, rng: Option<&mut Lcg>) -> String {
        let (mut comps, mut conns, outputs) = self.netlist();
        if let Some(r) = rng {
            shuffle(&mut comps, r);
            shuffle(&mut conns, r);
            for c in &mut conns {
                shuffle(c, r);
            }
        }
        let mut s = String::from("(\n    version: 1,\n    components: {\n");
        for (name, decl) in &comps {
            s.push_str(&format!("        \"{name}\": {decl},\n"));
        }
        s.push_str("    },\n    connections: [\n");
        for c in &conns {
            let ports: Vec<String> = c.iter().map(|p| format!("\"{p}\"")).collect();
            s.push_str(&format!("        [{}],\n", ports.join(", ")));
        }
        s.push_str("    ],\n    outputs: {\n");
        for (name, path) in &outputs {
            s.push_str(&format!("        \"{name}\": \"{path}\",\n"));
        }
        s.push_str(
            "    },\n    simulation: (stop: 0.02, output_step: \"1 ms\", rtol: 1e-8, atol: 1e-8),\n)\n",
        );
        s
    }
}

fn shuffle<T>(v: &mut [T], rng: &mut Lcg) {
    for i in (1..v.len()).rev() {
        let j = (rng.next_f64() * (i + 1) as f64) as usize;
        v.swap(i, j.min(i));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_ladders_compile_to_balanced_index_one_systems(l in ladder(), seed in any::<u64>()) {
        for text in [l.text(None), l.text(Some(&mut Lcg::new(seed)))] {
            let nl = kirchhoff::parse("ladder.ron", &text).map_err(|d| TestCaseError::fail(d.render()))?;
            let dae = kirchhoff::compiler::compile(&nl)
                .map_err(|d| TestCaseError::fail(format!("{}\n{text}", d.render())))?;
            // Every equation either remains for IDA or computes one substituted unknown.
            prop_assert_eq!(dae.origins.len(), dae.n + dae.stats.substituted, "equations ≠ unknowns");
            prop_assert_eq!(dae.stats.differential, l.states(), "one state per capacitor and inductor");
            prop_assert_eq!(dae.stats.components, 2 + 2 * l.sections.len());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn shuffling_the_file_does_not_change_the_results(l in ladder(), seed in any::<u64>()) {
        let base = l.text(None);
        let shuffled = l.text(Some(&mut Lcg::new(seed)));
        let (a, _) = kirchhoff::run("ladder.ron", &base).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let (b, _) = kirchhoff::run("shuffled.ron", &shuffled).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&a.names, &b.names);
        prop_assert_eq!(&a.t, &b.t);
        for (k, name) in a.names.iter().enumerate() {
            let scale = a.rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max).max(1e-300);
            for (i, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
                prop_assert!(
                    (ra[k] - rb[k]).abs() <= 1e-9 * scale,
                    "`{}` at t = {}: {} vs {} (scale {:e})\n{}", name, a.t[i], ra[k], rb[k], scale, shuffled
                );
            }
        }
    }
}
