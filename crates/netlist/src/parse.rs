//! RON text to [`Netlist`] through serde seeds that know the component registry, so that unknown
//! types, unknown parameters, wrong units and non-physical values fail *inside* the RON parser and
//! inherit its position.

use rustc_hash::FxHashSet as HashSet;
use std::cell::RefCell;
use std::fmt;
use std::sync::Arc;

use kirchhoff_model::units::{self, Dimension};
use kirchhoff_model::{ComponentType, Kind, ParamSpec, Params, Registry, Value};
use serde::de::{
    self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor,
};

use crate::diagnostic::{did_you_mean, Diagnostic, SourceFile, Span};
use crate::tokens::{
    field_tokens, outline, outline_feeding, token_before, tokenize, Outline, Tok, Token, ValueKind,
};
use crate::{ComponentDecl, Connection, LinearSolver, Netlist, OutputDecl, PortRef, Settings};

/// A semantic error raised inside a visitor; ron adds the position.
struct Pending {
    code: &'static str,
    message: String,
    help: Option<String>,
    /// Where to point besides the position ron reports.
    anchor: Anchor,
}

/// A second place in the file an error points at.
enum Anchor {
    /// Nothing more.
    None,
    /// The first definition of component `name` (for a duplicate).
    FirstDefinition(String),
    /// The type name of component `name`, instead of ron's position (a missing parameter is
    /// noticed at the closing parenthesis).
    TypeOf(String),
    /// The value of simulation setting `key`, instead of ron's position (a condition between
    /// settings is checked at the end of the block), and those of the settings `with` it.
    Setting { key: &'static str, with: &'static [&'static str] },
}

/// A struct field name: ron hands field names to `deserialize_identifier` only.
struct Key(String);

impl<'de> serde::Deserialize<'de> for Key {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Key, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Key;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a field name")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Key, E> {
                Ok(Key(s.to_string()))
            }
        }
        d.deserialize_identifier(V)
    }
}

struct Ctx {
    registry: Registry,
    pending: RefCell<Option<Pending>>,
    /// For each component in file order: is its type followed by `(`? (`Ground` or `Ground()`.)
    parens: RefCell<Option<Feed<bool>>>,
    /// For each component parameter in file order: how its value is written, so that a number
    /// is read as a number directly (`deserialize_any` makes `ron` try an identifier first and
    /// allocate an error for every number). `None`: no hints, every value read as any.
    values: RefCell<Option<Feed<ValueKind>>>,
    /// Dimensions of the values of the parameter being read, when its unit is `"any"` (`None`:
    /// a bare number); taken by the component's parameter map after each value.
    dims: RefCell<Vec<Option<Dimension>>>,
}

/// Files from this size on are outlined on a second thread while they are parsed.
const PARALLEL_OUTLINE: usize = 1 << 20;
/// Hints handed from the outline to the parser at a time.
const BATCH: usize = 4096;

/// Hints sent to the parser [`BATCH`] at a time, the rest when dropped. A send fails only when
/// the parser has stopped (an error): the outline goes on regardless.
struct Batches<T> {
    buf: Vec<T>,
    tx: std::sync::mpsc::Sender<Vec<T>>,
}

impl<T> Batches<T> {
    fn new(tx: std::sync::mpsc::Sender<Vec<T>>) -> Self {
        Batches { buf: Vec::with_capacity(BATCH), tx }
    }
    fn push(&mut self, x: T) {
        self.buf.push(x);
        if self.buf.len() == BATCH {
            let _ = self.tx.send(std::mem::replace(&mut self.buf, Vec::with_capacity(BATCH)));
        }
    }
}

impl<T> Drop for Batches<T> {
    fn drop(&mut self) {
        let _ = self.tx.send(std::mem::take(&mut self.buf));
    }
}

/// Hints in file order: all known, or handed over in batches by the outline's thread.
struct Feed<T> {
    items: std::vec::IntoIter<T>,
    more: Option<std::sync::mpsc::Receiver<Vec<T>>>,
}

impl<T> Feed<T> {
    fn of(items: Vec<T>) -> Self {
        Feed { items: items.into_iter(), more: None }
    }
    fn from_channel(rx: std::sync::mpsc::Receiver<Vec<T>>) -> Self {
        Feed { items: Vec::new().into_iter(), more: Some(rx) }
    }
    /// The next hint, waiting for the outline if it has not got there yet; `None` past the end.
    fn next(&mut self) -> Option<T> {
        loop {
            if let Some(x) = self.items.next() {
                return Some(x);
            }
            let batch = self.more.as_ref()?.recv().ok()?;
            self.items = batch.into_iter();
        }
    }
}

impl Ctx {
    fn new(registry: Registry, parens: Feed<bool>, values: Option<Feed<ValueKind>>) -> Self {
        Ctx {
            registry,
            pending: RefCell::new(None),
            parens: RefCell::new(Some(parens)),
            values: RefCell::new(values),
            dims: RefCell::new(Vec::new()),
        }
    }
    fn fail<E: de::Error>(&self, code: &'static str, message: String, help: Option<String>) -> E {
        let e = E::custom(&message);
        *self.pending.borrow_mut() = Some(Pending { code, message, help, anchor: Anchor::None });
        e
    }
    /// Like [`Ctx::fail`], with a second place to point at.
    fn fail_at<E: de::Error>(
        &self,
        code: &'static str,
        message: String,
        help: Option<String>,
        anchor: Anchor,
    ) -> E {
        let e: E = self.fail(code, message, help);
        if let Some(p) = self.pending.borrow_mut().as_mut() {
            p.anchor = anchor;
        }
        e
    }
}

struct Raw {
    version: u32,
    components: Vec<(String, &'static ComponentType, Params)>,
    connections: Vec<Vec<String>>,
    outputs: Vec<(String, String)>,
    simulation: Settings,
}

pub(crate) fn parse(src: Arc<SourceFile>, registry: Registry) -> Result<Netlist, Diagnostic> {
    parse_with(src, registry, true)
}

/// [`parse`]; `hints`: read values as the outline saw them written (see `Ctx::values`).
pub(crate) fn parse_with(
    src: Arc<SourceFile>,
    registry: Registry,
    hints: bool,
) -> Result<Netlist, Diagnostic> {
    // The tokens are kept only to explain an error; a correct file needs its outline only. A
    // large file is outlined on a second thread while `ron` parses it: the parser takes each
    // component's hints as the outline hands them over, in batches.
    let text: &str = &src.text;
    // The first parse, with the outline's hints (none when `hints` is off).
    let parse_hinted = |parens: Feed<bool>, values: Feed<ValueKind>| {
        let ctx = Ctx::new(registry, parens, Some(values));
        hints.then(|| ron::Options::default().from_str_seed(text, NetlistSeed(&ctx)).ok()).flatten()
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
    let Outline { parens, comp_keys, conn_strs, out_strs, .. } = outline;
    // A file with an error is parsed again without the outline's hints on how values are
    // written, so that what is reported never depends on them.
    let ctx = Ctx::new(registry, Feed::of(parens), None);
    let result = match first {
        Some(raw) => Ok(raw),
        None => ron::Options::default().from_str_seed(text, NetlistSeed(&ctx)),
    };
    let raw = match result {
        Ok(raw) => raw,
        Err(e) => {
            let tokens = tokenize(&src.text);
            let comp_toks = field_tokens(&tokens, "components");
            let key_depth = comp_toks.first().map_or(0, |t| t.depth + 1);
            let offset = src.offset_of_byte_column(e.position.line, e.position.col);
            let d = match ctx.pending.borrow_mut().take() {
                Some(p) => {
                    let span = token_before(&tokens, offset).map_or(offset..offset, |t| t.span.clone());
                    let label = short_label(p.code).map_or(p.message.clone(), str::to_string);
                    // The key token of component `name` in `components`.
                    let key = |name: &str, not: &Span| {
                        comp_toks.iter().enumerate().find(|(k, t)| {
                            t.depth == key_depth
                                && t.tok.is_string(name)
                                && comp_toks.get(k + 1).is_some_and(|c| c.tok == Tok::Punct(':'))
                                && t.span != *not
                        })
                    };
                    let mut d = Diagnostic::new(p.code, p.message);
                    match &p.anchor {
                        Anchor::None => d = d.label(span, label),
                        Anchor::FirstDefinition(name) => {
                            d = d.label(span.clone(), label);
                            if let Some((_, t)) = key(name, &span) {
                                d = d.label(t.span.clone(), "first defined here");
                            }
                        }
                        Anchor::TypeOf(name) => {
                            let ty = key(name, &(0..0)).and_then(|(k, _)| comp_toks.get(k + 2));
                            d = d.label(ty.map_or(span, |t| t.span.clone()), label);
                        }
                        Anchor::Setting { key, with } => {
                            let sim = field_tokens(&tokens, "simulation");
                            d = d.label(setting_span(sim, key).unwrap_or(span), label);
                            for w in *with {
                                if let Some(s) = setting_span(sim, w) {
                                    d = d.label(s, format!("`{w}`"));
                                }
                            }
                        }
                    }
                    if let Some(h) = p.help {
                        d = d.help(h);
                    }
                    d
                }
                None => {
                    let tok = tokens.iter().find(|t| t.span.end > offset);
                    let (start, end, found) = match tok {
                        Some(t) if t.span.start <= offset + 1 => {
                            (t.span.start, t.span.end, format!("`{}`", &src.text[t.span.clone()]))
                        }
                        _ => (offset, offset, "end of file".to_string()),
                    };
                    let mut d = Diagnostic::new("kirchhoff::syntax", format!("RON syntax error: {}", e.code))
                        .label(start..end, format!("{}, found {found}", e.code))
                        .help("see the netlist format in README.md (`Writing a model`)");
                    if let Some((field, close)) = tok.and_then(|t| closed_too_early(&tokens, t)) {
                        d = d.label(close, format!("`{field}` ends here: is this bracket one too many?"));
                    }
                    d
                }
            };
            return Err(d.in_file(&src));
        }
    };
    Ok(locate(raw, Outline { comp_keys, conn_strs, out_strs, ..Outline::default() }, src))
}

/// The span of the value of setting `key` among the tokens of the `simulation` block.
fn setting_span(sim: &[Token], key: &str) -> Option<Span> {
    let depth = sim.first()?.depth + 1;
    let k = sim.iter().enumerate().position(|(k, t)| {
        t.depth == depth
            && t.tok == Tok::Ident(key)
            && sim.get(k + 1).is_some_and(|c| c.tok == Tok::Punct(':'))
    })?;
    let value = &sim[k + 2..];
    let end = value
        .iter()
        .position(|t| t.depth < depth || (t.depth == depth && t.tok == Tok::Punct(',')))
        .unwrap_or(value.len());
    Some(value.first()?.span.start..value[..end].last()?.span.end)
}

/// When a syntax error is found back at the top level of the file right after a field's value
/// closed, that value may have been closed too early (`["r.n", "c.p"]],`): the field's name and
/// the span of its closing bracket.
fn closed_too_early(tokens: &[Token], at: &Token) -> Option<(String, Span)> {
    if at.depth != 1 {
        return None;
    }
    let k = tokens.iter().position(|t| t.span == at.span)?;
    let mut j = k.checked_sub(1)?;
    if tokens[j].tok == Tok::Punct(',') {
        j = j.checked_sub(1)?;
    }
    let close = &tokens[j];
    if close.depth != 1 || !matches!(close.tok, Tok::Punct(']' | '}' | ')')) {
        return None;
    }
    let open =
        tokens[..j].iter().rposition(|t| t.depth == 1 && matches!(t.tok, Tok::Punct('[' | '{' | '(')))?;
    match (open.checked_sub(2).map(|i| &tokens[i].tok), tokens.get(open.wrapping_sub(1)).map(|t| &t.tok)) {
        (Some(Tok::Ident(field)), Some(Tok::Punct(':'))) => Some((field.to_string(), close.span.clone())),
        _ => None,
    }
}

/// The label under the offending text, where the message alone says it all.
fn short_label(code: &str) -> Option<&'static str> {
    Some(match code {
        "kirchhoff::bad_unit" => "wrong unit",
        "kirchhoff::non_physical" => "not admissible",
        "kirchhoff::unknown_component_type" => "unknown type",
        "kirchhoff::unknown_parameter" => "unknown parameter",
        "kirchhoff::duplicate_component" => "defined again here",
        "kirchhoff::duplicate_parameter" => "given again here",
        "kirchhoff::duplicate_output" => "named again here",
        "kirchhoff::unknown_setting" => "unknown setting",
        "kirchhoff::bad_setting" => "not admissible",
        "kirchhoff::unknown_field" => "unknown field",
        "kirchhoff::missing_parameter" => "a required parameter is missing",
        "kirchhoff::unterminated_string" => "this string is not closed on its line",
        _ => return None,
    })
}

/// Gives every name and port reference its span.
fn locate(raw: Raw, outline: Outline, source: Arc<SourceFile>) -> Netlist {
    let Outline { comp_keys, conn_strs, out_strs, .. } = outline;
    let span_at = |v: &[Span], i: usize| v.get(i).cloned().unwrap_or(0..0);

    let components = raw
        .components
        .into_iter()
        .enumerate()
        .map(|(i, (name, ty, params))| ComponentDecl { name, ty, params, span: span_at(&comp_keys, i) })
        .collect();
    let mut k = 0;
    let connections = raw
        .connections
        .into_iter()
        .map(|ports| Connection {
            ports: ports
                .into_iter()
                .map(|s| {
                    let span = span_at(&conn_strs, k);
                    k += 1;
                    let (component, port) = match s.split_once('.') {
                        Some((c, p)) => (c.to_string(), p.to_string()),
                        None => (s.clone(), String::new()),
                    };
                    PortRef { component, port, span }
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
    Netlist { version: raw.version, components, connections, outputs, simulation: raw.simulation, source }
}

struct NetlistSeed<'c>(&'c Ctx);

const TOP_FIELDS: &[&str] = &["version", "components", "connections", "outputs", "simulation"];

impl<'de> DeserializeSeed<'de> for NetlistSeed<'_> {
    type Value = Raw;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Raw, D::Error> {
        d.deserialize_struct("Netlist", TOP_FIELDS, self)
    }
}

impl<'de> Visitor<'de> for NetlistSeed<'_> {
    type Value = Raw;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a netlist `(version: 1, components: {..}, connections: [..], ..)`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Raw, A::Error> {
        let ctx = self.0;
        let mut version = None;
        let mut components = None;
        let mut connections = None;
        let mut outputs = None;
        let mut simulation = None;
        let mut seen = HashSet::default();
        while let Some(Key(key)) = map.next_key::<Key>()? {
            if !seen.insert(key.clone()) {
                return Err(ctx.fail("kirchhoff::duplicate_field", format!("`{key}` is given twice"), None));
            }
            match key.as_str() {
                "version" => {
                    let v: u32 = map.next_value()?;
                    if v != 1 {
                        return Err(ctx.fail(
                            "kirchhoff::version",
                            format!("netlist version {v} is not supported"),
                            Some("this Kirchhoff reads `version: 1`".into()),
                        ));
                    }
                    version = Some(v);
                }
                "components" => components = Some(map.next_value_seed(ComponentsSeed(ctx))?),
                "connections" => connections = Some(map.next_value::<Vec<Vec<String>>>()?),
                "outputs" => outputs = Some(map.next_value_seed(OutputsSeed(ctx))?),
                "simulation" => simulation = Some(map.next_value_seed(SettingsSeed(ctx))?),
                other => {
                    let help = did_you_mean(other, TOP_FIELDS.iter().copied())
                        .map(|s| format!("did you mean `{s}`?"))
                        .unwrap_or_else(|| format!("the fields are {}", TOP_FIELDS.join(", ")));
                    return Err(ctx.fail(
                        "kirchhoff::unknown_field",
                        format!("unknown field `{other}`"),
                        Some(help),
                    ));
                }
            }
        }
        let version = version.ok_or_else(|| {
            ctx.fail(
                "kirchhoff::version",
                "missing `version: 1`".into(),
                Some("add `version: 1,` at the top".into()),
            )
        })?;
        Ok(Raw {
            version,
            components: components.unwrap_or_default(),
            connections: connections.unwrap_or_default(),
            outputs: outputs.unwrap_or_default(),
            simulation: simulation.unwrap_or_default(),
        })
    }
}

struct ComponentsSeed<'c>(&'c Ctx);

impl<'de> DeserializeSeed<'de> for ComponentsSeed<'_> {
    type Value = Vec<(String, &'static ComponentType, Params)>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for ComponentsSeed<'_> {
    type Value = Vec<(String, &'static ComponentType, Params)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of component names to components, `{ \"r1\": Resistor(r: \"1 kOhm\"), .. }`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let ctx = self.0;
        let mut out: Vec<(String, &'static ComponentType, Params)> = Vec::new();
        // A set, not a scan of `out`: a scan made parsing quadratic (27 s for 100,000 components).
        let mut seen: HashSet<String> = HashSet::default();
        while let Some(name) = map.next_key::<String>()? {
            if !seen.insert(name.clone()) {
                return Err(ctx.fail_at(
                    "kirchhoff::duplicate_component",
                    format!("duplicate component name `{name}`"),
                    Some("component names must be unique; rename one of them".into()),
                    Anchor::FirstDefinition(name),
                ));
            }
            if name.is_empty() || name.contains('.') || name.chars().any(char::is_whitespace) {
                return Err(ctx.fail(
                    "kirchhoff::bad_name",
                    format!("`{name}` is not a valid component name"),
                    Some("use letters, digits and `_`, without dots or spaces".into()),
                ));
            }
            let (ty, params) = map.next_value_seed(ComponentSeed { ctx, name: &name })?;
            out.push((name, ty, params));
        }
        Ok(out)
    }
}

struct ComponentSeed<'c> {
    ctx: &'c Ctx,
    name: &'c str,
}

impl<'de> DeserializeSeed<'de> for ComponentSeed<'_> {
    type Value = (&'static ComponentType, Params);
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_enum("Component", &[], self)
    }
}

impl<'de> Visitor<'de> for ComponentSeed<'_> {
    type Value = (&'static ComponentType, Params);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a component such as `Resistor(r: \"1 kOhm\")`")
    }
    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        let ctx = self.ctx;
        let (Key(type_name), variant): (Key, _) = data.variant()?;
        let Some(ty) = ctx.registry.iter().copied().find(|t| t.name == type_name) else {
            let help = match did_you_mean(&type_name, ctx.registry.iter().map(|t| t.name)) {
                Some(s) => format!("did you mean `{s}`? (`kirchhoff components` lists them all)"),
                None => "`kirchhoff components` lists the component types".into(),
            };
            return Err(ctx.fail(
                "kirchhoff::unknown_component_type",
                format!("unknown component type `{type_name}` for `{}`", self.name),
                Some(help),
            ));
        };
        let has_parens = ctx.parens.borrow_mut().as_mut().and_then(Feed::next).unwrap_or(true);
        let params = if has_parens {
            variant.struct_variant(&[], ParamsSeed { ctx, ty, name: self.name })?
        } else {
            variant.unit_variant()?;
            ParamsSeed { ctx, ty, name: self.name }.finish(vec![None; ty.params.len()])?
        };
        if let Err(m) = (ty.build)(&params) {
            return Err(ctx.fail(
                "kirchhoff::invalid_parameters",
                format!("{} `{}`: {m}", ty.name, self.name),
                None,
            ));
        }
        Ok((ty, params))
    }
}

struct ParamsSeed<'c> {
    ctx: &'c Ctx,
    ty: &'static ComponentType,
    name: &'c str,
}

impl<'de> Visitor<'de> for ParamsSeed<'_> {
    type Value = Params;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the parameters of {}", self.ty.name)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Params, A::Error> {
        let ctx = self.ctx;
        let specs = self.ty.params;
        let mut values: Vec<Option<Value>> = vec![None; specs.len()];
        let mut dims: Vec<(usize, Vec<Option<Dimension>>)> = Vec::new();
        while let Some(Key(key)) = map.next_key::<Key>()? {
            let Some(i) = specs.iter().position(|s| s.name == key) else {
                let names: Vec<&str> = specs.iter().map(|s| s.name).collect();
                let help = match did_you_mean(&key, names.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`? {} takes: {}", self.ty.name, names.join(", ")),
                    None => format!("{} takes: {}", self.ty.name, names.join(", ")),
                };
                return Err(ctx.fail(
                    "kirchhoff::unknown_parameter",
                    format!("{} has no parameter `{key}` (in `{}`)", self.ty.name, self.name),
                    Some(help),
                ));
            };
            if values[i].is_some() {
                return Err(ctx.fail(
                    "kirchhoff::duplicate_parameter",
                    format!("parameter `{key}` is given twice"),
                    None,
                ));
            }
            let owner = Owner::Component(self.ty.name, self.name);
            ctx.dims.borrow_mut().clear();
            values[i] = Some(map.next_value_seed(ValueSeed { ctx, spec: &specs[i], owner })?);
            if specs[i].unit == "any" && ctx.dims.borrow().iter().any(Option::is_some) {
                dims.push((i, std::mem::take(&mut *ctx.dims.borrow_mut())));
            }
        }
        let mut params = self.finish(values)?;
        for (i, d) in dims {
            params.set_dims(specs[i].name, d);
        }
        Ok(params)
    }
}

impl ParamsSeed<'_> {
    /// Fills defaults; errors for missing required parameters.
    fn finish<E: de::Error>(&self, values: Vec<Option<Value>>) -> Result<Params, E> {
        let ctx = self.ctx;
        let specs = self.ty.params;
        let mut out = Vec::with_capacity(specs.len());
        let given: Vec<bool> = values.iter().map(Option::is_some).collect();
        for (spec, v) in specs.iter().zip(values) {
            let v = match (v, spec.default) {
                (Some(v), _) => v,
                (None, kirchhoff_model::param::Default::Scalar(d)) => Value::Scalar(d),
                (None, kirchhoff_model::param::Default::List(d)) => Value::List(d.to_vec()),
                (None, kirchhoff_model::param::Default::Required) => {
                    return Err(ctx.fail_at(
                        "kirchhoff::missing_parameter",
                        format!(
                            "{} `{}` needs parameter `{}` [{}]",
                            self.ty.name, self.name, spec.name, spec.unit
                        ),
                        Some(format!("add `{}: ..` [{}]: {}", spec.name, spec.unit, spec.doc)),
                        Anchor::TypeOf(self.name.to_string()),
                    ))
                }
            };
            out.push(v);
        }
        let mut params = Params::new(specs, out);
        for (spec, _) in specs.iter().zip(given).filter(|(_, g)| *g) {
            params.mark_given(spec.name);
        }
        Ok(params)
    }
}

/// What a value belongs to.
#[derive(Clone, Copy)]
enum Owner<'c> {
    /// Parameter of a component: type and instance name.
    Component(&'static str, &'c str),
    /// A simulation setting, by its key.
    Setting(&'c str),
}

struct ValueSeed<'c> {
    ctx: &'c Ctx,
    spec: &'static ParamSpec,
    /// Whose value it is, for the messages.
    owner: Owner<'c>,
}

impl ValueSeed<'_> {
    /// `Resistor `r1`: parameter `r`` or `setting `stop``: what the messages name.
    fn what(&self) -> String {
        match self.owner {
            Owner::Component(ty, name) => format!("{ty} `{name}`: parameter `{}`", self.spec.name),
            Owner::Setting(key) => format!("setting `{key}`"),
        }
    }
    fn checked<E: de::Error>(&self, v: f64) -> Result<f64, E> {
        self.spec.check.check(v).map_err(|m| {
            let unit = match self.spec.unit {
                "1" | "any" => String::new(),
                u => format!(" [{u}]"),
            };
            self.ctx.fail(
                "kirchhoff::non_physical",
                format!("{} {m}{unit}", self.what()),
                Some(format!("`{}` [{}]: {}", self.spec.name, self.spec.unit, self.spec.doc)),
            )
        })?;
        Ok(v)
    }
    fn parse_text<E: de::Error>(&self, s: &str) -> Result<f64, E> {
        if s.contains('\n') {
            return Err(self.ctx.fail(
                "kirchhoff::unterminated_string",
                format!("{}: the string runs over a line break", self.what()),
                Some("is its closing `\"` missing?".into()),
            ));
        }
        let (v, dim) = quantity(s, self.spec).map_err(|m| {
            self.ctx.fail(
                "kirchhoff::bad_unit",
                format!("{}: {m}", self.what()),
                Some(format!("`{}` [{}]: {}", self.spec.name, self.spec.unit, self.spec.doc)),
            )
        })?;
        let v = self.checked(v)?;
        if self.spec.unit == "any" {
            self.ctx.dims.borrow_mut().push(dim);
        }
        Ok(v)
    }
    /// A bare number: SI, of unknown dimension for a parameter of unit `"any"`.
    fn number<E: de::Error>(&self, v: f64) -> Result<f64, E> {
        let v = self.checked(v)?;
        if self.spec.unit == "any" {
            self.ctx.dims.borrow_mut().push(None);
        }
        Ok(v)
    }
    /// `Err` when the parameter is a list.
    fn scalar_kind<E: de::Error>(&self) -> Result<(), E> {
        if self.spec.kind == Kind::List {
            return Err(self.ctx.fail(
                "kirchhoff::expected_list",
                format!("parameter `{}` is a list", self.spec.name),
                Some(format!("write it as `[..]`: {}", self.spec.doc)),
            ));
        }
        Ok(())
    }
    fn scalar<E: de::Error>(&self, v: f64) -> Result<Value, E> {
        Ok(Value::Scalar(v))
    }
}

/// The SI value of `s`, and for a parameter of unit `"any"` the dimension it was written with.
fn quantity(s: &str, spec: &ParamSpec) -> Result<(f64, Option<Dimension>), String> {
    if spec.unit == "any" {
        units::parse_quantity_dim(s).map_err(|e| e.to_string())
    } else {
        units::parse_quantity(s, spec.unit).map(|v| (v, None)).map_err(|e| e.to_string())
    }
}

/// A scalar given on the command line (`--set`), checked like one in the file, with the
/// dimension it was written with (for a parameter of unit `"any"`).
pub(crate) fn scalar_from_text(s: &str, spec: &ParamSpec) -> Result<(f64, Option<Dimension>), String> {
    let (v, dim) = quantity(s, spec)?;
    spec.check.check(v).map_err(|m| format!("`{}` {m}", spec.name))?;
    Ok((v, dim))
}

impl<'de> DeserializeSeed<'de> for ValueSeed<'_> {
    type Value = Value;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        let kind = match self.owner {
            Owner::Component(..) => {
                self.ctx.values.borrow_mut().as_mut().and_then(Feed::next).unwrap_or(ValueKind::Other)
            }
            Owner::Setting(_) => ValueKind::Other,
        };
        match kind {
            ValueKind::Number => d.deserialize_f64(self),
            ValueKind::String => d.deserialize_str(self),
            ValueKind::Other => d.deserialize_any(self),
        }
    }
}

impl<'de> Visitor<'de> for ValueSeed<'_> {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a number (SI) or a string with a unit for `{}` [{}]", self.spec.name, self.spec.unit)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        self.scalar_kind()?;
        self.scalar(self.number(v)?)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Value, E> {
        self.scalar_kind()?;
        self.scalar(self.number(v as f64)?)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Value, E> {
        self.scalar_kind()?;
        self.scalar(self.number(v as f64)?)
    }
    fn visit_str<E: de::Error>(self, s: &str) -> Result<Value, E> {
        let v = self.parse_text(s)?;
        self.scalar_kind()?;
        self.scalar(v)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        if self.spec.kind != Kind::List {
            return Err(self.ctx.fail(
                "kirchhoff::expected_scalar",
                format!("parameter `{}` takes one value, not a list", self.spec.name),
                None,
            ));
        }
        let mut out = Vec::new();
        while let Some(item) = seq.next_element::<NumOrStr>()? {
            let v = match item {
                NumOrStr::Num(v) => self.number(v)?,
                NumOrStr::Str(s) => self.parse_text(&s)?,
            };
            out.push(v);
        }
        Ok(Value::List(out))
    }
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum NumOrStr {
    Num(f64),
    Str(String),
}

struct OutputsSeed<'c>(&'c Ctx);

impl<'de> DeserializeSeed<'de> for OutputsSeed<'_> {
    type Value = Vec<(String, String)>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for OutputsSeed<'_> {
    type Value = Vec<(String, String)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of column names to variable paths, `{ \"x\": \"load.x\" }`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out: Vec<(String, String)> = Vec::new();
        let mut seen: HashSet<String> = HashSet::default();
        while let Some((k, v)) = map.next_entry::<String, String>()? {
            if !seen.insert(k.clone()) {
                return Err(self.0.fail(
                    "kirchhoff::duplicate_output",
                    format!("output `{k}` is named twice"),
                    None,
                ));
            }
            out.push((k, v));
        }
        Ok(out)
    }
}

struct SettingsSeed<'c>(&'c Ctx);

const SETTINGS_FIELDS: &[&str] = &[
    "start",
    "stop",
    "rtol",
    "atol",
    "output_step",
    "max_step",
    "linear_solver",
    "error_control",
    "negative_pressure",
];

impl<'de> DeserializeSeed<'de> for SettingsSeed<'_> {
    type Value = Settings;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Settings, D::Error> {
        d.deserialize_struct("Simulation", SETTINGS_FIELDS, self)
    }
}

static TIME: ParamSpec = ParamSpec::required("time", "s", kirchhoff_model::Check::Finite, "time");
static POS_TIME: ParamSpec =
    ParamSpec::required("time", "s", kirchhoff_model::Check::Positive, "time interval");
static TOL: ParamSpec = ParamSpec::required("tolerance", "1", kirchhoff_model::Check::Positive, "tolerance");

impl<'de> Visitor<'de> for SettingsSeed<'_> {
    type Value = Settings;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("simulation settings `(stop: 2, output_step: \"1 ms\", rtol: 1e-6)`")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Settings, A::Error> {
        let ctx = self.0;
        let mut s = Settings::default();
        let mut stop = None;
        while let Some(Key(key)) = map.next_key::<Key>()? {
            let spec = match key.as_str() {
                "start" | "stop" => &TIME,
                "output_step" | "max_step" => &POS_TIME,
                "rtol" | "atol" => &TOL,
                "error_control" => {
                    s.error_control = match map.next_value::<String>()?.as_str() {
                        "all" => crate::ErrorControl::All,
                        "states" => crate::ErrorControl::States,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!("`error_control` must be \"all\" or \"states\", not \"{other}\""),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                "negative_pressure" => {
                    s.allow_negative_pressure = match map.next_value::<String>()?.as_str() {
                        "error" => false,
                        "warn" => true,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!("`negative_pressure` must be \"error\" or \"warn\", not \"{other}\""),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                "linear_solver" => {
                    s.linear_solver = match map.next_value::<String>()?.as_str() {
                        "auto" => LinearSolver::Auto,
                        "dense" => LinearSolver::Dense,
                        "klu" => LinearSolver::Klu,
                        other => {
                            return Err(ctx.fail(
                                "kirchhoff::bad_setting",
                                format!(
                                    "`linear_solver` must be \"auto\", \"dense\" or \"klu\", not \"{other}\""
                                ),
                                None,
                            ))
                        }
                    };
                    continue;
                }
                other => {
                    let help = did_you_mean(other, SETTINGS_FIELDS.iter().copied())
                        .map(|x| format!("did you mean `{x}`?"))
                        .unwrap_or_else(|| format!("the settings are {}", SETTINGS_FIELDS.join(", ")));
                    return Err(ctx.fail(
                        "kirchhoff::unknown_setting",
                        format!("unknown simulation setting `{other}`"),
                        Some(help),
                    ));
                }
            };
            let v = match map.next_value_seed(ValueSeed { ctx, spec, owner: Owner::Setting(&key) })? {
                Value::Scalar(v) => v,
                Value::List(_) => unreachable!("scalar spec"),
            };
            match key.as_str() {
                "start" => s.start = v,
                "stop" => stop = Some(v),
                "output_step" => s.output_step = Some(v),
                "max_step" => s.max_step = Some(v),
                "rtol" => s.rtol = v,
                _ => s.atol = v,
            }
        }
        s.stop = stop.ok_or_else(|| {
            ctx.fail(
                "kirchhoff::missing_setting",
                "simulation settings need `stop`".into(),
                Some("e.g. `simulation: (stop: 2)`".into()),
            )
        })?;
        s.check().map_err(|b| {
            ctx.fail_at(
                "kirchhoff::bad_setting",
                format!("setting {}", b.message),
                None,
                Anchor::Setting { key: b.key, with: b.with },
            )
        })?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use crate::{parse, Diagnostic};

    const BASE: &str = r#"(
    version: 1,
    components: {
        "source": VoltageSource(v: "10 V"),
        "r": Resistor(r: "1 kOhm"),
        "c": Capacitor(c: "1 mF"),
        "gnd": Ground,
    },
    connections: [["source.p", "r.p"], ["r.n", "c.p"], ["c.n", "source.n", "gnd.p"]],
    simulation: (stop: 1),
)"#;

    fn error(text: &str) -> Diagnostic {
        match parse("m.ron", text, kirchhoff_library::REGISTRY) {
            Ok(_) => panic!("parsed without error:\n{text}"),
            Err(d) => d,
        }
    }

    /// `(line, column)` of the first occurrence of `needle` in `text`, 1-based, the column in
    /// characters (as the diagnostics print it).
    fn at(text: &str, needle: &str) -> (usize, usize) {
        let off = text.find(needle).unwrap_or_else(|| panic!("`{needle}` not in the text"));
        let line = text[..off].matches('\n').count() + 1;
        let line_start = text[..off].rfind('\n').map_or(0, |k| k + 1);
        let col = text[line_start..off].chars().count() + 1;
        (line, col)
    }

    fn labels(d: &Diagnostic) -> Vec<((usize, usize), String)> {
        let src = d.source.as_ref().expect("diagnostic has its source");
        d.labels.iter().map(|(s, l)| (src.line_col(s.start), l.clone())).collect()
    }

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

    #[test]
    fn missing_parameter_points_at_the_component_type() {
        let text = BASE.replace(r#"Capacitor(c: "1 mF")"#, r#"Capacitor(v0: "1 V")"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::missing_parameter");
        assert_eq!(d.message, "Capacitor `c` needs parameter `c` [F]");
        assert_eq!(labels(&d)[0].0, at(&text, "Capacitor("));
    }

    #[test]
    fn duplicate_component_points_at_both_definitions() {
        let text = BASE.replace(
            "        \"gnd\": Ground,\n",
            "        \"gnd\": Ground,\n        \"r\": Resistor(r: 5),\n",
        );
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::duplicate_component");
        let second = text.rfind("\"r\": Resistor").unwrap();
        let second = (text[..second].matches('\n').count() + 1, 9);
        assert_eq!(d.location().as_deref(), Some(format!("m.ron:{}:{}", second.0, second.1).as_str()));
        assert_eq!(
            labels(&d),
            vec![
                (second, "defined again here".to_string()),
                (at(&text, "\"r\": Resistor"), "first defined here".into())
            ]
        );
    }

    /// A raw-string key's backslash is not an escape: a duplicate of it is found at its first
    /// definition too.
    #[test]
    fn duplicate_raw_string_key_points_at_both_definitions() {
        let text = BASE.replace(
            "        \"gnd\": Ground,\n",
            "        \"gnd\": Ground,\n        r\"x\\y\": Resistor(r: 5),\n        r\"x\\y\": Resistor(r: 6),\n",
        );
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::duplicate_component");
        let labels = labels(&d);
        assert_eq!(labels.len(), 2, "{labels:?}");
        assert_eq!(labels[1], (at(&text, "r\"x\\y\": Resistor(r: 5)"), "first defined here".into()));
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

    #[test]
    fn non_physical_value_names_component_parameter_and_unit() {
        let text = BASE.replace(r#"Capacitor(c: "1 mF")"#, r#"Capacitor(c: "-1 mF")"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::non_physical");
        assert_eq!(d.message, "Capacitor `c`: parameter `c` must be > 0, got -0.001 [F]");
        assert_eq!(labels(&d), vec![(at(&text, r#""-1 mF""#), "not admissible".to_string())]);
    }

    #[test]
    fn wrong_dimension_names_both_units() {
        let text = BASE.replace(r#"Resistor(r: "1 kOhm")"#, r#"Resistor(r: "5 mm")"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::bad_unit");
        assert!(d.message.starts_with("Resistor `r`: parameter `r`: "), "{}", d.message);
        assert!(d.message.contains("length [m]") && d.message.contains("resistance [Ohm]"), "{}", d.message);
        assert_eq!(labels(&d)[0].0, at(&text, r#""5 mm""#));
    }

    #[test]
    fn settings_errors_do_not_claim_a_component() {
        let text = BASE.replace("simulation: (stop: 1)", "simulation: (stop: -2, start: 0)");
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::bad_setting");
        let text = BASE.replace("simulation: (stop: 1)", r#"simulation: (stop: 1, output_step: "0 s")"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::non_physical");
        assert!(d.message.starts_with("setting `output_step` must be > 0"), "{}", d.message);
    }

    #[test]
    fn regression_error_column_after_non_ascii_unit() {
        // ron counts columns in bytes: `Ω` (2 bytes) used to shift the error one character right.
        let text = BASE.replace(r#"Resistor(r: "1 kOhm")"#, r#"Resistor(r: "1 kΩ", rr: 2)"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::unknown_parameter");
        assert_eq!(labels(&d), vec![(at(&text, "rr: 2"), "unknown parameter".to_string())]);
        let (line, col) = at(&text, "rr: 2");
        assert_eq!(d.location(), Some(format!("m.ron:{line}:{col}")));
    }

    /// The bounds of `Settings::check`: exactly 10⁸ rows and 10⁹ forced steps are allowed, one
    /// more refused, each naming the setting and the ones it depends on.
    #[test]
    fn settings_check_bounds_rows_and_forced_steps() {
        let s = crate::Settings { start: 1.0, stop: 3.0, ..Default::default() };
        let with = |output_step, max_step| crate::Settings { output_step, max_step, ..s.clone() };
        assert_eq!(with(Some(2e-8), Some(2e-9)).check(), Ok(()));
        let rows = with(Some(2e-8 * (1.0 - 1e-9)), None).check().unwrap_err();
        assert_eq!((rows.key, rows.with), ("output_step", &["stop", "start"][..]));
        let steps = with(None, Some(2e-9 * (1.0 - 1e-9))).check().unwrap_err();
        assert_eq!(steps.key, "max_step");
        assert!(steps.message.contains("it must be at least 2e-9 s"), "{}", steps.message);
        let nan = crate::Settings { rtol: f64::NAN, ..s.clone() }.check().unwrap_err();
        assert_eq!(nan.key, "rtol");
        let back = crate::Settings { stop: 1.0, ..s.clone() }.check().unwrap_err();
        assert_eq!((back.key, back.with), ("stop", &["start"][..]));
    }

    #[test]
    fn regression_setting_errors_name_the_setting() {
        // The shared spec of time intervals is called `time`; the message must say `max_step`.
        let text = BASE.replace("simulation: (stop: 1)", "simulation: (stop: 1, max_step: -1)");
        let d = error(&text);
        assert_eq!(d.message, "setting `max_step` must be > 0, got -1 [s]");
        assert_eq!(labels(&d)[0].0, at(&text, "-1)"));
    }

    #[test]
    fn a_bracket_too_many_is_pointed_at() {
        let text = BASE.replace(r#"["r.n", "c.p"],"#, r#"["r.n", "c.p"]],"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::syntax");
        let l = labels(&d);
        // ron stops at the next connection, now outside the list; the extra `]` is the cause.
        assert_eq!(l[0].0, at(&text, r#"["c.n""#));
        let extra = text.find(r#""c.p"]]"#).unwrap() + 6;
        assert_eq!(
            l[1],
            (
                d.source.as_ref().unwrap().line_col(extra),
                "`connections` ends here: is this bracket one too many?".to_string()
            )
        );
    }

    #[test]
    fn an_unterminated_string_is_reported_as_such() {
        let text = BASE.replace(r#"Capacitor(c: "1 mF")"#, r#"Capacitor(c: "1 mF)"#);
        let d = error(&text);
        assert_eq!(d.code, "kirchhoff::unterminated_string");
        assert_eq!(d.message, "Capacitor `c`: parameter `c`: the string runs over a line break");
        assert_eq!(labels(&d)[0].0, at(&text, r#""1 mF)"#));
    }
}
