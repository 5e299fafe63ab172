//! RON text to [`Netlist`] through serde seeds that know the component registry, so that unknown
//! types, unknown parameters, wrong units and non-physical values fail *inside* the RON parser and
//! inherit its position.
//!
//! This module is the entry point: [`parse`] outlines the file (on a second thread when it is
//! large), reads it with the seeds (`fast`, a strict reader of correct files; `ron` when it
//! declines, and always to explain an error), and [`locate`] turns the result, a [`Raw`] netlist,
//! into a [`Netlist`] whose names and port references carry their spans. The parts:
//!
//! - `context`: what the seeds share (`Ctx`): the registry, the outline's hints (`Feed`,
//!   `Batches`), the error a visitor raised (`Pending`, `Anchor`);
//! - `netlist`: the top-level fields;
//! - `components`: the `components` block, one component, its parameters;
//! - `value`: one value with its unit, for parameters and settings;
//! - `outputs` and `settings`: the `outputs` and `simulation` blocks;
//! - `inputs` and `parameters`: the model's interface, read by their seeds and resolved against
//!   the components after the parse (an input becomes a component and a connection);
//! - `fast`: the strict reader that serves correct files in place of `ron`;
//! - `diagnose`: `ron`'s error and the pending one to a [`Diagnostic`] placed in the file.

mod components;
mod context;
mod diagnose;
mod fast;
mod flatten;
mod inputs;
mod netlist;
mod outputs;
mod parameters;
mod settings;
mod submodel;
#[cfg(test)]
mod testing;
mod value;

use std::sync::Arc;

use kirchhoff_model::Registry;

use crate::diagnostic::{Diagnostic, SourceFile, Span};
use crate::tokens::{outline, outline_feeding, Outline, ValueKind};
use crate::{ComponentDecl, Connection, Netlist, OutputDecl, PortRef, Settings};

use components::Parsed;
use context::{Batches, Ctx, Feed};
pub(crate) use flatten::Chain;
use netlist::NetlistSeed;
pub(crate) use parameters::exported_value;
pub(crate) use value::scalar_from_text;

/// Files from this size on are outlined on a second thread while they are parsed.
const PARALLEL_OUTLINE: usize = 1 << 20;

/// A netlist as `ron` read it, before [`locate`] gives its names and port references their spans.
struct Raw {
    version: u32,
    components: Vec<(String, Parsed)>,
    ports: Vec<(String, String)>,
    connections: Vec<Vec<String>>,
    outputs: Vec<(String, String)>,
    inputs: Vec<inputs::RawInput>,
    parameters: parameters::RawParameters,
    simulation: Settings,
}

pub(crate) fn parse(src: Arc<SourceFile>, registry: Registry) -> Result<Netlist, Diagnostic> {
    parse_in(src, registry, true, &Chain::default())
}

/// [`parse_in`] at the top of no inclusion.
#[cfg(test)]
pub(crate) fn parse_with(
    src: Arc<SourceFile>,
    registry: Registry,
    hints: bool,
) -> Result<Netlist, Diagnostic> {
    parse_in(src, registry, hints, &Chain::default())
}

/// [`parse`]; `hints`: read values as the outline saw them written (see `Ctx::values`);
/// `chain`: the files including this one.
pub(crate) fn parse_in(
    src: Arc<SourceFile>,
    registry: Registry,
    hints: bool,
    chain: &Chain,
) -> Result<Netlist, Diagnostic> {
    // The tokens are kept only to explain an error; a correct file needs its outline only. A
    // large file is outlined on a second thread while `ron` parses it: the parser takes each
    // component's hints as the outline hands them over, in batches.
    let text: &str = &src.text;
    // The first parse, with the outline's hints, by the fast reader of correct files (none
    // when `hints` is off); `ron` reads the file when it declines.
    let parse_hinted = |parens: Feed<bool>, values: Feed<ValueKind>| {
        let ctx = Ctx::new(registry, parens, Some(values));
        hints.then(|| fast::from_str_seed(text, NetlistSeed(&ctx)).ok()).flatten()
    };
    let sequential = || {
        let mut o = outline(text);
        let first = parse_hinted(Feed::of(o.parens.clone()), Feed::of(std::mem::take(&mut o.values)));
        (o, first)
    };
    let threaded = || {
        std::thread::scope(|scope| {
            let (ptx, prx) = std::sync::mpsc::channel();
            let (vtx, vrx) = std::sync::mpsc::channel();
            let outliner =
                std::thread::Builder::new().name("outline".into()).spawn_scoped(scope, move || {
                    let (mut pb, mut vb) = (Batches::new(ptx), Batches::new(vtx));
                    outline_feeding(text, |p| pb.push(p), |v| vb.push(v))
                    // Dropping the batches hands over what is left.
                });
            // No thread to be had (a process limit): the caller outlines first, then parses.
            let outliner = outliner.ok()?;
            // The feeds are dropped with the parse: the outline then finishes freely.
            let first = parse_hinted(Feed::from_channel(prx), Feed::from_channel(vrx));
            let o = outliner.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
            Some((o, first))
        })
    };
    let (outline, first) =
        if text.len() < PARALLEL_OUTLINE { sequential() } else { threaded().unwrap_or_else(sequential) };
    let Outline { parens, comp_keys, conn_strs, out_strs, in_strs, par_strs, .. } = outline;
    // A file with an error is parsed again without the outline's hints on how values are
    // written, so that what is reported never depends on them.
    let ctx = Ctx::new(registry, Feed::of(parens), None);
    let result = match first {
        Some(raw) => Ok(raw),
        None => ron::Options::default().from_str_seed(text, NetlistSeed(&ctx)),
    };
    let raw = match result {
        Ok(raw) => raw,
        Err(e) => return Err(diagnose::diagnose(&src, &e, ctx.pending.borrow_mut().take())),
    };
    let mut raw = raw;
    let raw_inputs = std::mem::take(&mut raw.inputs);
    let raw_parameters = std::mem::take(&mut raw.parameters);
    let (mut nl, subs) = locate(raw, Outline { comp_keys, conn_strs, out_strs, ..Outline::default() }, src);
    flatten::flatten(&mut nl, subs, registry, hints, chain)?;
    inputs::add_inputs(&mut nl, raw_inputs, &in_strs, registry)?;
    parameters::export_parameters(&mut nl, raw_parameters, &par_strs)?;
    Ok(nl)
}

/// Gives every name and port reference its span.
fn locate(raw: Raw, outline: Outline, source: Arc<SourceFile>) -> (Netlist, Vec<flatten::SubDecl>) {
    let Outline { comp_keys, conn_strs, out_strs, .. } = outline;
    let span_at = |v: &[Span], i: usize| v.get(i).cloned().unwrap_or(0..0);

    let mut components = Vec::with_capacity(raw.components.len());
    let mut subs = Vec::new();
    for (i, (name, parsed)) in raw.components.into_iter().enumerate() {
        let span = span_at(&comp_keys, i);
        match parsed {
            Parsed::Leaf(ty, params) => components.push(ComponentDecl { name, ty, params, span }),
            Parsed::Sub(raw) => subs.push(flatten::SubDecl { name, raw, span, at: components.len() }),
        }
    }
    let mut k = 0;
    let connections = raw
        .connections
        .into_iter()
        .map(|ports| Connection {
            ports: ports
                .into_iter()
                .map(|mut s| {
                    let span = span_at(&conn_strs, k);
                    k += 1;
                    // The component's name keeps the string read (no new allocation, no hole
                    // left by freeing it); the port's is copied out of it.
                    let port = match s.split_once('.') {
                        Some((c, p)) => {
                            let (at, port) = (c.len(), p.to_string());
                            s.truncate(at);
                            port
                        }
                        None => String::new(),
                    };
                    PortRef { component: s, port, span }
                })
                .collect(),
        })
        .collect();
    let outputs = raw
        .outputs
        .into_iter()
        .enumerate()
        .map(|(i, (name, path))| OutputDecl { name, path, span: span_at(&out_strs, 2 * i + 1) })
        .collect();
    let ports = raw.ports.into_iter().map(|(name, target)| crate::PortDecl { name, target }).collect();
    let nl = Netlist {
        version: raw.version,
        components,
        connections,
        outputs,
        inputs: Vec::new(),
        parameters: Vec::new(),
        parameter_groups: Vec::new(),
        ports,
        submodels: Vec::new(),
        simulation: raw.simulation,
        source,
    };
    (nl, subs)
}

#[cfg(test)]
mod tests {
    use crate::parse;
    use crate::parse::testing::{error, BASE};

    /// Every model of the project, and a component with every way of writing a value, parse to
    /// the same netlist whether values are read as the outline saw them or as any value.
    #[test]
    fn value_hints_do_not_change_the_netlist() {
        use crate::diagnostic::SourceFile;
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
        let mut texts: Vec<(String, String)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "ron"))
            .map(|p| (p.display().to_string(), std::fs::read_to_string(&p).unwrap()))
            .collect();
        assert!(texts.len() >= 3);
        let odd = BASE.replace(
            r#""r": Resistor(r: "1 kOhm"),"#,
            r#""r": Resistor(r: 1e3), "r2": Resistor(r: 1000), "r3": Resistor(r: 1.5E+3), "r4": Resistor(r: .5),
        "r5": Resistor(r: +2.), "t": Table(times: [0, "1 ms", 2e-3], values: [1, 2, 3]), "gain": Gain(k: -0.5),
        "g0": Gain(k: -0), "g00": Gain(k: -00), "g1": Gain(k: +0), "g2": Gain(k: -0.0),"#,
        );
        texts.push(("odd".into(), odd));
        for (name, text) in &texts {
            let with =
                super::parse_with(SourceFile::new(name, text.as_str()), kirchhoff_library::REGISTRY, true);
            let without =
                super::parse_with(SourceFile::new(name, text.as_str()), kirchhoff_library::REGISTRY, false);
            match (with, without) {
                (Ok(a), Ok(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name}"),
                (Err(a), Err(b)) if name == "odd" => assert_eq!(a.render(), b.render()),
                (a, b) => panic!("{name}: {:?} / {:?}", a.map_err(|d| d.render()), b.map_err(|d| d.render())),
            }
        }
        let values = crate::tokens::outline(&texts.last().unwrap().1).values;
        use crate::tokens::ValueKind as K;
        use K::{Number as N, Other as O};
        assert_eq!(values, [K::String, N, N, N, N, N, O, O, N, O, O, N, N, K::String]);
    }

    /// The fast reader serves every model shipped in `models/` (it does not decline them to
    /// `ron`), so the test above compares it with `ron` on them; and it declines what `ron`
    /// reads differently or rejects.
    #[test]
    fn the_fast_reader_reads_every_shipped_model_and_declines_the_rest() {
        use super::context::{Ctx, Feed};
        use super::fast::from_str_seed;
        use super::netlist::NetlistSeed;
        let read = |text: &str| {
            let parens = crate::tokens::outline(text).parens;
            let ctx = Ctx::new(kirchhoff_library::REGISTRY, Feed::of(parens), None);
            from_str_seed(text, NetlistSeed(&ctx)).is_ok()
        };
        let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
        let mut n = 0;
        for dir in [models.to_string(), format!("{models}/parts")] {
            for e in std::fs::read_dir(dir).unwrap() {
                let p = e.unwrap().path();
                if p.extension().is_some_and(|x| x == "ron") {
                    assert!(read(&std::fs::read_to_string(&p).unwrap()), "{}", p.display());
                    n += 1;
                }
            }
        }
        assert!(n >= 3);
        assert!(read(BASE));
        let declined = [
            // Hexadecimal and underscores (ron reads 16 and 1000), an escape, a raw string, a
            // block comment, an extension attribute, `inf`, a named struct, a wrong unit (the
            // seed's own error), trailing text.
            BASE.replace(r#"Resistor(r: "1 kOhm")"#, "Resistor(r: 0x10)"),
            BASE.replace(r#"Resistor(r: "1 kOhm")"#, "Resistor(r: 1_000)"),
            BASE.replace(r#""1 kOhm""#, r#""1 k\u{3a9}""#),
            BASE.replace(r#""1 kOhm""#, r##"r#"1 kOhm"#"##),
            BASE.replace("version: 1,", "version: 1, /* a */"),
            format!("#![enable(implicit_some)]\n{BASE}"),
            BASE.replace(r#"Resistor(r: "1 kOhm")"#, "Resistor(r: inf)"),
            BASE.replace("simulation: (stop: 1)", "simulation: Simulation(stop: 1)"),
            BASE.replace(r#""1 kOhm""#, r#""1 kV""#),
            format!("{BASE} x"),
        ];
        for text in &declined {
            assert!(!read(text), "{text}");
        }
    }

    /// Differential test of the fast reader against `ron`: every shipped model and the base
    /// model, mutated at random (a byte deleted, doubled, or one of RON's awkward spellings
    /// inserted: signs, exponents, hexadecimal, underscores, escapes, comments, brackets), read
    /// with the fast reader (hints on) and by `ron` alone (hints off). Both must give the same
    /// netlist, or the same diagnostic: a file's meaning and its errors never depend on which
    /// reader served it.
    #[test]
    fn the_fast_reader_agrees_with_ron_on_mutated_files() {
        use crate::diagnostic::SourceFile;
        const INSERTS: &[&str] = &[
            "-",
            "+",
            ".",
            "e",
            "E5",
            "e-3",
            "_",
            "0x1F",
            "1_0",
            "\\",
            "\\n",
            "\"",
            "r#\"",
            "//",
            "/*",
            "*/",
            ",",
            ":",
            "(",
            ")",
            "[",
            "]",
            "{",
            "}",
            " ",
            "\n",
            "inf",
            "NaN",
            "true",
            "Some(",
            "1.",
            ".5",
            "1e",
            "-0",
            "00",
            "99999999999999999999",
            "#",
        ];
        let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
        let mut texts = vec![BASE.to_string()];
        for e in std::fs::read_dir(models).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "ron") {
                texts.push(std::fs::read_to_string(&p).unwrap());
            }
        }
        // A fixed xorshift sequence: reproducible, no dependency.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        let (mut same_ok, mut same_err) = (0, 0);
        for case in 0..1500 {
            let base = &texts[case % texts.len()];
            let mut text = base.clone();
            for _ in 0..1 + next(3) {
                // A char boundary near a random place.
                let mut at = next(text.len());
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                match next(3) {
                    0 if at < text.len() => {
                        let c = text[at..].chars().next().unwrap();
                        text.replace_range(at..at + c.len_utf8(), "");
                    }
                    1 if at < text.len() => {
                        let c = text[at..].chars().next().unwrap();
                        text.insert(at, c);
                    }
                    _ => text.insert_str(at, INSERTS[next(INSERTS.len())]),
                }
            }
            let read = |hints| {
                super::parse_with(SourceFile::new("m.ron", text.as_str()), kirchhoff_library::REGISTRY, hints)
            };
            match (read(true), read(false)) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(format!("{a:?}"), format!("{b:?}"), "case {case}:\n{text}");
                    same_ok += 1;
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a.render(), b.render(), "case {case}:\n{text}");
                    same_err += 1;
                }
                (a, b) => panic!(
                    "case {case}: fast {:?} / ron {:?}\n{text}",
                    a.map(|_| ()).map_err(|d| d.render()),
                    b.map(|_| ()).map_err(|d| d.render())
                ),
            }
        }
        // Both outcomes occur often enough for the comparison to mean something.
        assert!(same_ok > 100 && same_err > 100, "{same_ok} read, {same_err} rejected");
    }

    /// A file large enough to be outlined on a second thread, with components with and without
    /// parentheses and values of every kind: it parses, to the same netlist as without hints,
    /// and an error in it is reported as in a small file.
    #[test]
    fn a_large_file_outlined_on_a_second_thread_parses_the_same() {
        use crate::diagnostic::SourceFile;
        let file = |ks: std::ops::Range<usize>| {
            let mut text = String::from("(\n    version: 1,\n    components: {\n");
            for k in ks.clone() {
                text.push_str(&format!(
                    "        \"r{k}\": Resistor(r: {}),\n        \"c{k}\": Capacitor(c: \"{} uF\", v0: 0),\n        \"g{k}\": Ground,\n",
                    1.0 + k as f64 * 1e-3,
                    k + 1
                ));
            }
            text.push_str("    },\n    connections: [\n");
            for k in ks {
                text.push_str(&format!(
                    "        [\"r{k}.p\", \"c{k}.p\"], [\"r{k}.n\", \"c{k}.n\", \"g{k}.p\"],\n"
                ));
            }
            text.push_str("    ],\n    simulation: (stop: 1),\n)\n");
            text
        };
        let n = 12_000;
        let text = file(0..n);
        assert!(text.len() > super::PARALLEL_OUTLINE);
        let parse = |t: &str, hints| {
            super::parse_with(SourceFile::new("big.ron", t), kirchhoff_library::REGISTRY, hints)
        };
        let a = parse(&text, true).map_err(|d| d.render()).unwrap();
        assert_eq!(a.components.len(), 3 * n);
        assert_eq!(a.components[3 * 7].params.get("r"), 1.007);
        let b = parse(&text, false).map_err(|d| d.render()).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        // The same mistake near the end of the large file and in a small one.
        let bad = |t: &str| t.replacen("Capacitor(c: \"11999 uF\"", "Capacitor(c: \"11999 uV\"", 1);
        assert_ne!(bad(&text), text);
        let big_err = parse(&bad(&text), true).unwrap_err();
        assert_eq!(big_err.code, "kirchhoff::bad_unit");
        let small = file(n - 3..n);
        assert!(small.len() < super::PARALLEL_OUTLINE);
        let small_err = parse(&bad(&small), true).unwrap_err();
        assert_eq!(big_err.message, small_err.message);
    }

    #[test]
    fn the_base_model_parses() {
        let nl = parse("m.ron", BASE, kirchhoff_library::REGISTRY).map_err(|d| d.render()).unwrap();
        assert_eq!(nl.components.len(), 4);
        assert_eq!(nl.connections.len(), 3);
    }

    /// Non-ASCII text inside a block comment (the tokenizer used to panic on it).
    #[test]
    fn non_ascii_text_in_comments_parses() {
        let text =
            BASE.replace("    version: 1,", "    version: 1, /* Ω µF ° */ // ü\n    /* nested /* ∂ */ é */");
        let nl = parse("m.ron", &text, kirchhoff_library::REGISTRY).map_err(|d| d.render()).unwrap();
        assert_eq!(nl.components.len(), 4);
        let bad = text.replace("\"1 kOhm\"", "\"1 kV\"");
        assert_eq!(error(&bad).code, "kirchhoff::bad_unit");
    }
}
