//! The model generator and `kirchhoff generate`: generated models compile to the structure
//! counted by hand, the subcommand writes the same text, and compiling stays linear in size.

use std::process::Command;

use kirchhoff::generate::{hydraulic_line, rc_ladder, Inlet};

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn compile(text: &str) -> kirchhoff::compiler::Dae {
    let nl = kirchhoff::parse("generated.ron", text).unwrap_or_else(|d| panic!("{}", d.render()));
    kirchhoff::compiler::compile(&nl).unwrap_or_else(|d| panic!("{}", d.render()))
}

#[test]
fn ladder_structure_by_hand() {
    let n = 25;
    let dae = compile(&rc_ladder(n));
    // Source, ground, and a resistor and a capacitor per section.
    assert_eq!(dae.stats.components, 2 * n + 2);
    // Nodes: source.p–r1.p, the ground node, and one after each resistor.
    assert_eq!(dae.stats.nodes, n + 2);
    // Unknowns: n + 1 node voltages (the source's node and one per section); n resistor
    // currents (the source's is the first resistor's: a two-port node); n − 1 capacitor currents
    // (the last is the last resistor's); n capacitor voltages; the ground current.
    assert_eq!(dae.stats.raw_unknowns - dae.stats.eliminated, 4 * n + 1);
    // Explicit equations are substituted; IDA sees the rest.
    assert_eq!(dae.n + dae.stats.substituted, 4 * n + 1);
    assert_eq!(dae.stats.differential, n);
    assert_eq!(dae.outputs.len(), n);
}

#[test]
fn hydraulic_line_structure_by_hand() {
    let n = 25;
    let dae = compile(&hydraulic_line(n, Inlet::Flow(1e-5)));
    assert_eq!(dae.stats.components, 2 * n + 2);
    assert_eq!(dae.stats.differential, n, "one pressure state per volume");
    let dae = compile(&hydraulic_line(n, Inlet::Pressure(1e7)));
    assert_eq!(dae.stats.components, 2 * n + 3);
    assert_eq!(dae.stats.differential, n);
}

#[test]
fn subcommand_writes_the_generated_text() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("generate");
    std::fs::create_dir_all(&dir).unwrap();
    for (kind, text) in [("ladder", rc_ladder(7)), ("hydraulic-line", hydraulic_line(7, Inlet::default()))] {
        let file = dir.join(format!("{kind}.ron"));
        let out = Command::new(BIN).args(["generate", kind, "7", "-o"]).arg(&file).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
        let out = Command::new(BIN).args(["generate", kind, "7"]).output().unwrap();
        assert_eq!(String::from_utf8_lossy(&out.stdout), text, "stdout of `generate {kind} 7`");
        let out = Command::new(BIN).arg("check").arg(&file).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let out = Command::new(BIN).args(["generate", "ladder", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "an unusable argument");
}

#[test]
fn compiles_100k_components() {
    // Compile time is measured by `kirchhoff check` and the benchmarks, not asserted here (the
    // machines are shared); this proves that such a model compiles to the right size.
    let text = rc_ladder(49_999);
    let dae = compile(&text);
    assert_eq!(dae.stats.components, 100_000);
    assert_eq!(dae.stats.differential, 49_999);
}
