//! Sub-models flattened into the including netlist. Each `Submodel(file: ..)` is parsed on its
//! own first (its own sub-models flattened in turn), so an error inside it is reported in its
//! file, with the chain of inclusions. Its components then join the including netlist, renamed
//! `name.component`, where the sub-model stood in file order, and its connections after the
//! including file's. Its spans point into its own file, so the flattened declarations take the
//! span of the sub-model's name in the including file: a later error (the compiler's) about
//! `plant.cylinder` points at `"plant"`. The including file connects to the sub-model's
//! interface: `plant.NAME` is a declared port (`ports`), an input (`inputs`: the input's
//! component is removed when it is connected from outside, and kept, with its start value,
//! when not) or an output (`outputs`, as a path in the including `outputs`, or in a connection
//! when it names a signal output port). The sub-model's `simulation` block is ignored, and its
//! outputs are columns of the including model only when that lists them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use kirchhoff_model::Registry;

use crate::diagnostic::{did_you_mean, Diagnostic, SourceFile, Span};
use crate::{Netlist, PortRef, SubmodelInfo};

use super::submodel::RawSub;

/// The files including the one being parsed (canonical paths, outermost first).
#[derive(Debug, Default, Clone)]
pub(crate) struct Chain(Vec<PathBuf>);

/// A `Submodel` entry of `components`.
pub(super) struct SubDecl {
    pub(super) name: String,
    pub(super) raw: RawSub,
    /// Span of its name.
    pub(super) span: Span,
    /// How many of the file's components come before it.
    pub(super) at: usize,
}

/// A sub-model's interface: outer name → flattened inner path (`plant.cylinder.a`).
type Interface = Vec<(String, String)>;

/// Replaces the sub-models `subs` of `nl` by their components and connections.
pub(super) fn flatten(
    nl: &mut Netlist,
    subs: Vec<SubDecl>,
    registry: Registry,
    hints: bool,
    chain: &Chain,
) -> Result<(), Diagnostic> {
    if subs.is_empty() {
        return Ok(());
    }
    let mut interfaces: Vec<(String, Interface)> = Vec::new();
    let mut inserted = 0;
    for sub in &subs {
        let mut inner = load(nl, sub, registry, hints, chain)?;
        set_arguments(nl, sub, &mut inner)?;
        let connected = |input: &str| {
            nl.connections.iter().flat_map(|c| &c.ports).any(|p| p.component == sub.name && p.port == input)
        };
        let mut iface: Interface = Vec::new();
        let p = |path: &str| format!("{}.{path}", sub.name);
        for port in &inner.ports {
            iface.push((port.name.clone(), p(&port.target)));
        }
        for input in std::mem::take(&mut inner.inputs) {
            if connected(&input.name) {
                inner.components.retain(|c| c.name != input.name);
                inner.connections.retain(|c| !c.ports.iter().any(|r| r.component == input.name));
                iface.push((input.name, p(&input.port)));
            }
        }
        for o in &inner.outputs {
            iface.push((o.name.clone(), p(&o.path)));
        }
        let n = inner.components.len();
        let comps = inner.components.into_iter().map(|mut c| {
            c.name = p(&c.name);
            c.span = sub.span.clone();
            c
        });
        let at = sub.at + inserted;
        nl.components.splice(at..at, comps);
        inserted += n;
        for mut c in inner.connections {
            for r in &mut c.ports {
                r.component = p(&r.component);
                r.span = sub.span.clone();
            }
            nl.connections.push(c);
        }
        nl.submodels.push(SubmodelInfo {
            name: sub.name.clone(),
            file: inner.source.name.clone(),
            children: inner.submodels.into_iter().map(|c| renamed(c, &sub.name)).collect(),
        });
        interfaces.push((sub.name.clone(), iface));
    }
    let find = |sub: &str, name: &str| {
        interfaces.iter().find(|(s, _)| s == sub).map(|(_, i)| i.iter().find(|(n, _)| n == name))
    };
    let n_outer = nl.connections.len();
    for k in 0..n_outer {
        for j in 0..nl.connections[k].ports.len() {
            let r = &nl.connections[k].ports[j];
            let Some(found) = find(&r.component, &r.port) else { continue };
            let Some((_, target)) = found else {
                return Err(unknown_port(nl, &subs, &interfaces, r));
            };
            let (component, port) = target.rsplit_once('.').unwrap_or_default();
            let (component, port) = (component.to_string(), port.to_string());
            let r = &mut nl.connections[k].ports[j];
            (r.component, r.port) = (component, port);
        }
    }
    // Interface paths in this file's own interface and outputs.
    let resolve = |path: &str| -> Option<String> {
        let (sub, rest) = path.split_once('.')?;
        let (name, tail) = rest.split_once('.').map_or((rest, None), |(a, b)| (a, Some(b)));
        let (_, target) = find(sub, name)??;
        Some(match tail {
            Some(t) => format!("{target}.{t}"),
            None => target.clone(),
        })
    };
    for o in &mut nl.outputs {
        if let Some(t) = resolve(&o.path) {
            o.path = t;
        }
    }
    for port in &mut nl.ports {
        if let Some(t) = resolve(&port.target) {
            port.target = t;
        }
    }
    Ok(())
}

fn renamed(mut info: SubmodelInfo, prefix: &str) -> SubmodelInfo {
    info.name = format!("{prefix}.{}", info.name);
    info.children = info.children.into_iter().map(|c| renamed(c, prefix)).collect();
    info
}

/// Reads and parses sub-model `sub` of `nl`, refusing a file that includes itself.
fn load(
    nl: &Netlist,
    sub: &SubDecl,
    registry: Registry,
    hints: bool,
    chain: &Chain,
) -> Result<Netlist, Diagnostic> {
    let here = Path::new(&nl.source.name);
    let path = here.parent().unwrap_or(Path::new("")).join(&sub.raw.file);
    let at = file_span(nl, sub);
    let fail = |code, message: String| {
        Diagnostic::new(code, message).label(at.clone(), "this file").in_file(&nl.source)
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        fail(
            "kirchhoff::missing_submodel",
            format!("sub-model `{}`: cannot read `{}`: {e}", sub.name, path.display()),
        )
        .help("the path is relative to the including file")
    })?;
    let canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
    let mut files = chain.0.clone();
    files.push(here.canonicalize().unwrap_or_else(|_| here.to_path_buf()));
    if let Some(k) = files.iter().position(|f| *f == canonical) {
        let cycle: Vec<String> =
            files[k..].iter().chain([&canonical]).map(|f| f.display().to_string()).collect();
        return Err(fail(
            "kirchhoff::submodel_cycle",
            format!("sub-model `{}` includes its own file: {}", sub.name, cycle.join(" → ")),
        )
        .help("a model cannot contain itself, directly or through other sub-models"));
    }
    let src = SourceFile::new(path.display().to_string(), text);
    super::parse_in(src, registry, hints, &Chain(files))
        .map_err(|d| d.included_at(location(&nl.source, &sub.span)))
}

/// `file:line:col` of `span` in `src`.
fn location(src: &Arc<SourceFile>, span: &Span) -> String {
    let (l, c) = src.line_col(span.start);
    format!("{}:{l}:{c}", src.name)
}

/// The span of the `file:` string of `sub` (after its name in the text).
fn file_span(nl: &Netlist, sub: &SubDecl) -> Span {
    let quoted = format!("\"{}\"", sub.raw.file);
    let text = &nl.source.text[sub.span.end.min(nl.source.text.len())..];
    match text.find(&quoted) {
        Some(k) => sub.span.end + k..sub.span.end + k + quoted.len(),
        None => sub.span.clone(),
    }
}

/// Gives the sub-model's declared parameters the values of the `Submodel(..)`.
fn set_arguments(nl: &Netlist, sub: &SubDecl, inner: &mut Netlist) -> Result<(), Diagnostic> {
    let fail = |code, message: String| {
        Diagnostic::new(code, message).label(sub.span.clone(), "this sub-model").in_file(&nl.source)
    };
    for (key, value) in &sub.raw.args {
        let Some(group) = inner.parameter_groups.iter().find(|g| g.name == *key).cloned() else {
            let names: Vec<&str> = inner.parameter_groups.iter().map(|g| g.name.as_str()).collect();
            let mut d = fail(
                "kirchhoff::unknown_parameter",
                format!("sub-model `{}` ({}) has no parameter `{key}`", sub.name, inner.source.name),
            );
            d = match did_you_mean(key, names.iter().copied()) {
                Some(s) => d.help(format!("did you mean `{s}`? it declares: {}", names.join(", "))),
                None if names.is_empty() => d.help("its file declares no `parameters: { \"name\": [..] }`"),
                None => d.help(format!("it declares: {}", names.join(", "))),
            };
            return Err(d);
        };
        for path in &group.sets {
            inner.set_parameter(&format!("{path}={value}")).map_err(|e| {
                fail(e.code, format!("sub-model `{}`, parameter `{key}`: {}", sub.name, e.message))
            })?;
        }
    }
    Ok(())
}

/// The error for `r`, a port of a sub-model that its interface does not declare.
fn unknown_port(
    nl: &Netlist,
    subs: &[SubDecl],
    interfaces: &[(String, Interface)],
    r: &PortRef,
) -> Diagnostic {
    let names: Vec<&str> = interfaces
        .iter()
        .find(|(s, _)| *s == r.component)
        .map(|(_, i)| i.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let file = subs.iter().find(|s| s.name == r.component).map_or("", |s| s.raw.file.as_str());
    let d = Diagnostic::new(
        "kirchhoff::unknown_port",
        format!("sub-model `{}` ({file}) has no port `{}`", r.component, r.port),
    )
    .label(r.span.clone(), "unknown port")
    .in_file(&nl.source);
    match did_you_mean(&r.port, names.iter().copied()) {
        Some(s) => d.help(format!("did you mean `{s}`? its interface: {}", names.join(", "))),
        None => d.help(format!("its interface (ports, inputs, outputs): {}", names.join(", "))),
    }
}
