//! Sub-models: a model file used as a component of another (`Submodel(file: ..)`), flattened
//! at parse time. The reference for `eha_hier.ron` is `eha.ron`'s own run: the flattened model
//! is the same system, so its results must be the same to the last digit, step for step.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::repo_path;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn load(path: &Path) -> kirchhoff::netlist::Netlist {
    kirchhoff::load(path).unwrap_or_else(|d| panic!("{}", d.render()))
}

fn run(nl: &kirchhoff::netlist::Netlist) -> (kirchhoff::solver::Memory, kirchhoff::solver::Summary) {
    let opts = kirchhoff::solver::Options::new(nl.simulation.clone());
    kirchhoff::run_netlist(nl, &opts).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh directory holding `files` (name, text).
fn dir_with(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kirchhoff-submodels-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    dir
}

/// `eha_hier.ron` (the controller around `parts/eha_plant.ron`) is `eha.ron`: the same output
/// columns to the last digit at every row, the same steps, evaluations and events.
#[test]
fn eha_hier_equals_eha_step_for_step() {
    let (flat, flat_sum) = run(&load(&repo_path("models/eha.ron")));
    let hier_nl = load(&repo_path("models/eha_hier.ron"));
    assert_eq!(hier_nl.components.len(), 17);
    assert!(hier_nl.component("plant.cylinder").is_some());
    let (hier, hier_sum) = run(&hier_nl);
    assert_eq!(flat.names, hier.names);
    assert_eq!(flat.t, hier.t);
    assert_eq!(flat.rows.len(), 2001);
    for (a, b) in flat.rows.iter().zip(&hier.rows) {
        assert_eq!(a, b);
    }
    assert_eq!(flat_sum.stats.steps, hier_sum.stats.steps);
    assert_eq!(flat_sum.stats.residual_evals, hier_sum.stats.residual_evals);
    let events =
        |s: &kirchhoff::solver::Summary| s.events.iter().map(|e| (e.t, e.event.clone())).collect::<Vec<_>>();
    assert_eq!(events(&flat_sum), events(&hier_sum));
}

/// `--set plant.cylinder.bulk_modulus=…` on the flattened path and the sub-model's declared
/// parameter `bulk_modulus` both give `eha.ron` with `--set cylinder.bulk_modulus=…`.
#[test]
fn inner_parameters_set_by_flattened_path_and_by_the_outer_parameter() {
    let mut flat = load(&repo_path("models/eha.ron"));
    flat.set_parameter("cylinder.bulk_modulus=7e8 Pa").unwrap();
    let (reference, _) = run(&flat);
    let mut by_path = load(&repo_path("models/eha_hier.ron"));
    by_path.set_parameter("plant.cylinder.bulk_modulus=7e8 Pa").unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(by_path.component("plant.cylinder").unwrap().params.get("bulk_modulus"), 7e8);
    assert_eq!(run(&by_path).0.rows, reference.rows);
    let text = std::fs::read_to_string(repo_path("models/eha_hier.ron")).unwrap();
    let text = text.replace(r#"bulk_modulus: "6.5e8 Pa""#, r#"bulk_modulus: "700 MPa""#);
    let by_arg = kirchhoff::netlist::parse(
        &repo_path("models/eha_hier_7e8.ron").display().to_string(),
        &text,
        kirchhoff::library::REGISTRY,
    )
    .unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(by_arg.component("plant.cylinder").unwrap().params.get("bulk_modulus"), 7e8);
    assert_eq!(run(&by_arg).0.rows, reference.rows);
    // The stiffer oil changes the response: the comparison above is not vacuous.
    let (base, _) = run(&load(&repo_path("models/eha.ron")));
    assert_ne!(base.rows, reference.rows);
    // The command line, on the flattened path: the CSV of `eha.ron` with the flat `--set`.
    let dir = dir_with("cli_set", &[]);
    let csv = |model: &str, set: &str, name: &str| {
        let out_path = dir.join(name);
        let out = Command::new(BIN)
            .args(["simulate", "-q", "--set", set, "-o"])
            .arg(&out_path)
            .arg(repo_path(model))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read_to_string(out_path).unwrap()
    };
    let hier = csv("models/eha_hier.ron", "plant.cylinder.bulk_modulus=7e8 Pa", "hier.csv");
    let flat = csv("models/eha.ron", "cylinder.bulk_modulus=7e8 Pa", "flat.csv");
    assert_eq!(hier.lines().count(), 2002);
    assert_eq!(hier, flat);
}

const PLANT: &str = r#"(
    version: 1,
    components: {
        "r": Resistor(r: "1 kOhm"),
        "c": Capacitor(c: "1 mF", v0: "0 V"),
    },
    connections: [["r.n", "c.p"]],
    ports: { "p": "r.p", "n": "c.n" },
    outputs: { "v": "c.v" },
    parameters: { "resistance": ["r.r"] },
)"#;

/// The including file of the diagnostics' tests: `plant` in `parts/rc.ron`.
fn main_with(sub: &str, port: &str) -> String {
    format!(
        r#"(
    version: 1,
    components: {{
        "src": VoltageSource(v: "10 V"),
        "gnd": Ground,
        "plant": Submodel(file: "{sub}", resistance: "2 kOhm"),
    }},
    connections: [["src.p", "plant.{port}"], ["plant.n", "src.n", "gnd.p"]],
    outputs: {{ "v": "plant.v" }},
    simulation: (stop: 1, output_step: "0.1 s"),
)"#
    )
}

fn load_err(path: &Path) -> kirchhoff::netlist::Diagnostic {
    match kirchhoff::load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(d) => d,
    }
}

/// A sub-model charges its capacitor through its resistor, set by the outer parameter:
/// v(1 s) = 10 V·(1 − e^(−1/2)) with R = 2 kΩ, C = 1 mF; `check` shows the tree.
#[test]
fn a_small_submodel_runs_and_check_shows_the_hierarchy() {
    let dir = dir_with("rc", &[("main.ron", &main_with("parts/rc.ron", "p")), ("parts/rc.ron", PLANT)]);
    let nl = load(&dir.join("main.ron"));
    assert_eq!(nl.component("plant.r").unwrap().params.get("r"), 2e3);
    let (mem, _) = run(&nl);
    let v = *mem.rows.last().unwrap().first().unwrap();
    let exact = 10.0 * (1.0 - (-0.5f64).exp());
    assert!((v - exact).abs() < 1e-4 * exact, "{v} vs {exact}");
    let out = Command::new(BIN).arg("check").arg(dir.join("main.ron")).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("  sub-models:\n    plant  ("), "{text}");
    assert!(text.contains("rc.ron)"), "{text}");
}

/// A missing file is reported at the `file:` string of the including file.
#[test]
fn a_missing_submodel_file_is_reported_at_its_file_string() {
    let text = main_with("parts/none.ron", "p");
    let dir = dir_with("missing", &[("main.ron", &text)]);
    let d = load_err(&dir.join("main.ron"));
    assert_eq!(d.code, "kirchhoff::missing_submodel");
    let col = text.lines().nth(5).unwrap().find("\"parts/none.ron\"").unwrap() + 1;
    assert!(d.location().unwrap().ends_with(&format!("main.ron:6:{col}")), "{}", d.render());
}

/// a.ron includes b.ron, which includes a.ron: an error naming the cycle.
#[test]
fn a_file_including_itself_through_another_is_an_error_naming_the_cycle() {
    let include =
        |file: &str| format!(r#"(version: 1, components: {{ "g": Ground, "s": Submodel(file: "{file}") }})"#);
    let dir = dir_with("cycle", &[("a.ron", &include("b.ron")), ("b.ron", &include("a.ron"))]);
    let d = load_err(&dir.join("a.ron"));
    assert_eq!(d.code, "kirchhoff::submodel_cycle", "{}", d.render());
    assert!(
        d.message.contains("a.ron → ") && d.message.contains("b.ron → ") && d.message.ends_with("a.ron"),
        "{}",
        d.message
    );
    // Reported in b.ron, at its `file:` string, included from a.ron.
    assert!(d.location().unwrap().contains("b.ron:1:"), "{}", d.render());
    assert_eq!(d.included_from.len(), 1);
    let col = include("b.ron").find(r#""s""#).unwrap() + 1;
    assert!(d.included_from[0].ends_with(&format!("a.ron:1:{col}")), "{:?}", d.included_from);
    // Directly.
    let dir = dir_with("self", &[("a.ron", &include("a.ron"))]);
    assert_eq!(load_err(&dir.join("a.ron")).code, "kirchhoff::submodel_cycle");
}

/// An error inside an included file names that file, its line and column, and the chain of
/// inclusions, innermost first.
#[test]
fn an_error_inside_an_included_file_names_it_and_the_chain() {
    let bad = PLANT.replace(r#"c: "1 mF""#, r#"c: "1 mV""#);
    let mid = r#"(version: 1, components: { "inner": Submodel(file: "rc.ron") }, ports: { "p": "inner.p", "n": "inner.n" })"#;
    let dir = dir_with(
        "inner",
        &[("main.ron", &main_with("parts/mid.ron", "p")), ("parts/mid.ron", mid), ("parts/rc.ron", &bad)],
    );
    let d = load_err(&dir.join("main.ron"));
    assert_eq!(d.code, "kirchhoff::bad_unit", "{}", d.render());
    let col = bad.lines().nth(4).unwrap().find("\"1 mV\"").unwrap() + 1;
    assert!(d.location().unwrap().ends_with(&format!("rc.ron:5:{col}")), "{}", d.render());
    assert_eq!(d.included_from.len(), 2, "{:?}", d.included_from);
    let col = mid.find(r#""inner""#).unwrap() + 1;
    assert!(d.included_from[0].ends_with(&format!("mid.ron:1:{col}")), "{:?}", d.included_from);
    assert!(d.included_from[1].ends_with("main.ron:6:9"), "{:?}", d.included_from);
    assert!(d.render().contains("included from "), "{}", d.render());
}

/// A port the sub-model does not declare is an error at the including file's string.
#[test]
fn an_unknown_port_of_a_submodel_is_reported_with_its_interface() {
    let text = main_with("parts/rc.ron", "pp");
    let dir = dir_with("port", &[("main.ron", &text), ("parts/rc.ron", PLANT)]);
    let d = load_err(&dir.join("main.ron"));
    assert_eq!(d.code, "kirchhoff::unknown_port");
    assert!(d.message.contains("has no port `pp`"), "{}", d.message);
    assert_eq!(d.help.as_deref().map(|h| h.starts_with("did you mean `p`?")), Some(true), "{:?}", d.help);
    let col = text.lines().nth(7).unwrap().find(r#""plant.pp""#).unwrap() + 1;
    assert!(d.location().unwrap().ends_with(&format!("main.ron:8:{col}")), "{}", d.render());
    // And a parameter it does not declare.
    let text = main_with("parts/rc.ron", "p").replace("resistance:", "resistnce:");
    let dir = dir_with("param", &[("main.ron", &text), ("parts/rc.ron", PLANT)]);
    let d = load_err(&dir.join("main.ron"));
    assert_eq!(d.code, "kirchhoff::unknown_parameter");
    assert!(d.help.unwrap().contains("did you mean `resistance`?"));
}

/// An FMU packs the sub-model's file beside `model.ron` (`resources/parts/eha_plant.ron`), where
/// the runtime's parse of `model.ron` finds it: an instance on those resources builds.
#[test]
fn an_fmu_instance_finds_its_submodel_files_beside_the_model() {
    let text = std::fs::read_to_string(repo_path("models/eha_hier.ron")).unwrap();
    let plant = std::fs::read_to_string(repo_path("models/parts/eha_plant.ron")).unwrap();
    let dir = dir_with("fmu", &[(kirchhoff_fmu::MODEL_FILE, &text), ("parts/eha_plant.ron", &plant)]);
    let guid = kirchhoff_fmu::guid(&text, kirchhoff_fmu::Kinds::Both);
    let instance =
        kirchhoff_fmu::Instance::new("eha_hier", kirchhoff_fmu::Interface::CoSimulation, &guid, &dir);
    assert!(instance.is_ok(), "{:?}", instance.err());
    // Without the sub-model's file the model cannot be read.
    std::fs::remove_file(dir.join("parts/eha_plant.ron")).unwrap();
    let missing =
        kirchhoff_fmu::Instance::new("eha_hier", kirchhoff_fmu::Interface::CoSimulation, &guid, &dir);
    assert!(missing.err().is_some_and(|e| e.contains("eha_plant.ron")));
}

/// The compiler's diagnostics name flattened components and point at the sub-model in the
/// including file: here the sub-model's port `n` is left open.
#[test]
fn a_compiler_error_inside_a_submodel_names_the_flattened_path() {
    let text =
        main_with("parts/rc.ron", "p").replace(r#"["plant.n", "src.n", "gnd.p"]"#, r#"["src.n", "gnd.p"]"#);
    let dir = dir_with("open", &[("main.ron", &text), ("parts/rc.ron", PLANT)]);
    let nl = load(&dir.join("main.ron"));
    let d = kirchhoff::compiler::compile(&nl).err().expect("an open port");
    assert!(d.render().contains("plant.c"), "{}", d.render());
    let col = text.lines().nth(5).unwrap().find(r#""plant""#).unwrap() + 1;
    assert!(d.location().unwrap().ends_with(&format!("main.ron:6:{col}")), "{}", d.render());
}

/// An input of the sub-model that the including file leaves unconnected keeps its `Input`
/// component, `plant.U`, holding its start value (0 V: the plant stays at rest, x = 0), which
/// `--set plant.U.start` changes.
#[test]
fn an_unconnected_submodel_input_keeps_its_start_value() {
    let text = std::fs::read_to_string(repo_path("models/eha_hier.ron")).unwrap();
    let text = text
        .replace(r#"["limit.y", "plant.U"],"#, "")
        .replace(r#""U":     "limit.y","#, r#""U": "plant.U.y","#);
    let path = repo_path("models/eha_hier_open.ron").display().to_string();
    let mut nl = kirchhoff::netlist::parse(&path, &text, kirchhoff::library::REGISTRY)
        .unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(nl.component("plant.U").unwrap().ty.name, "Input");
    // The last row's x and U (columns 0 and 7).
    let last = |nl: &kirchhoff::netlist::Netlist| {
        let row = run(nl).0.rows.last().unwrap().clone();
        (row[0], row[7])
    };
    assert_eq!(last(&nl), (0.0, 0.0));
    nl.set_parameter("plant.U.start=1 V").unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(last(&nl).1, 1.0);
}
