//! Errors in the words of the model file: a stable code, a message, labelled spans in the RON text
//! and a help line, rendered by `miette` with file, line, column and snippet.

use std::fmt;
use std::sync::Arc;

use miette::{LabeledSpan, NamedSource, SourceCode};

/// A model file's name and text, shared by every diagnostic that points into it.
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// Path as the user gave it.
    pub name: String,
    /// Whole text.
    pub text: Arc<str>,
}

impl SourceFile {
    /// Wraps a file's text.
    pub fn new(name: impl Into<String>, text: impl Into<Arc<str>>) -> Arc<Self> {
        Arc::new(SourceFile { name: name.into(), text: text.into() })
    }
    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let before = &self.text[..offset.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }
    /// Byte offset of a 1-based line and a 1-based *byte* column, as `ron` counts positions
    /// (`ron` 0.8 advances its column once per byte, so `µ` or `Ω` earlier on the line count 2).
    pub fn offset_of_byte_column(&self, line: usize, col: usize) -> usize {
        let mut off = 0;
        for (i, l) in self.text.split_inclusive('\n').enumerate() {
            if i + 1 == line {
                let mut k = col.saturating_sub(1).min(l.len());
                while !l.is_char_boundary(k) {
                    k -= 1;
                }
                return off + k;
            }
            off += l.len();
        }
        self.text.len()
    }
    /// Byte offset of a 1-based line and a 1-based column counted in characters.
    pub fn offset(&self, line: usize, col: usize) -> usize {
        let mut off = 0;
        for (i, l) in self.text.split_inclusive('\n').enumerate() {
            if i + 1 == line {
                return off + l.char_indices().nth(col.saturating_sub(1)).map_or(l.len(), |(b, _)| b);
            }
            off += l.len();
        }
        self.text.len()
    }
}

/// A byte range in a [`SourceFile`].
pub type Span = std::ops::Range<usize>;

/// One error, in the model's words.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Stable code, e.g. `kirchhoff::unknown_port`.
    pub code: &'static str,
    /// What is wrong.
    pub message: String,
    /// Where, with a label each.
    pub labels: Vec<(Span, String)>,
    /// How to fix it.
    pub help: Option<String>,
    /// The file the spans point into.
    pub source: Option<Arc<SourceFile>>,
    /// A warning (the model is used as it is) rather than an error.
    pub warning: bool,
    /// Where the file of the spans is included (`main.ron:12:5`), innermost first; empty for
    /// the top file. (A boxed slice: it is rarely set, and keeps the diagnostic small.)
    pub included_from: Box<[String]>,
}

impl Diagnostic {
    /// A diagnostic without location.
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            message: message.into(),
            labels: Vec::new(),
            help: None,
            source: None,
            warning: false,
            included_from: Box::default(),
        }
    }
    /// Makes it a warning: rendered as `warning: …`, and the model is used as it is.
    pub fn as_warning(mut self) -> Self {
        self.warning = true;
        self
    }
    /// Adds a labelled span.
    pub fn label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push((span, text.into()));
        self
    }
    /// Sets the help line.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    /// Adds `site` (`main.ron:12:5`) to the chain of inclusions, after the ones inside it.
    pub fn included_at(mut self, site: String) -> Self {
        let mut chain = std::mem::take(&mut self.included_from).into_vec();
        chain.push(site);
        self.included_from = chain.into_boxed_slice();
        self
    }
    /// Attaches the source the spans point into.
    pub fn in_file(mut self, source: &Arc<SourceFile>) -> Self {
        self.source = Some(source.clone());
        self
    }
    /// `file:line:col` of the first label, if any.
    pub fn location(&self) -> Option<String> {
        let src = self.source.as_ref()?;
        let (span, _) = self.labels.first()?;
        let (l, c) = src.line_col(span.start);
        Some(format!("{}:{l}:{c}", src.name))
    }
    /// Renders with miette's graphical handler (no colours), as the CLI prints it.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let handler = miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
        if handler.render_report(&mut out, self).is_err() {
            out = self.to_string();
        }
        if let Some(loc) = self.location() {
            // miette prints `[file:line:col]`; keep a plain first line for grep-friendly logs too.
            let kind = if self.warning { "warning" } else { "error" };
            out = format!("{kind}: {loc}: {}\n{out}", self.message);
        }
        for site in &self.included_from {
            out.push_str(&format!("  included from {site}\n"));
        }
        out
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

impl miette::Diagnostic for Diagnostic {
    fn severity(&self) -> Option<miette::Severity> {
        Some(if self.warning { miette::Severity::Warning } else { miette::Severity::Error })
    }
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.source.as_ref().map(|s| &s.text as &dyn SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.labels.is_empty() || self.source.is_none() {
            return None;
        }
        Some(Box::new(
            self.labels
                .iter()
                .map(|(s, l)| LabeledSpan::new_with_span(Some(l.clone()), s.start..s.end.max(s.start + 1))),
        ))
    }
}

/// A named source for miette (kept for callers that want `miette::Report`).
pub fn named_source(src: &SourceFile) -> NamedSource<Arc<str>> {
    NamedSource::new(src.name.clone(), src.text.clone())
}

/// The closest candidate to `word` by edit distance, when close enough to be a likely typo.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let all: Vec<&'a str> = candidates.into_iter().collect();
    let mut best: Option<(usize, &str)> = None;
    for &c in &all {
        let d = edit_distance(&word.to_lowercase(), &c.to_lowercase());
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    if let Some((_, c)) = best.filter(|&(d, c)| d <= (c.len().max(word.len()) / 3).max(1)) {
        return Some(c);
    }
    // Short names abbreviate: `pos` for `p`, `flang` for `flange`. Suggest a candidate that is
    // a prefix of the word, or that the word begins, when exactly one is.
    let w = word.to_lowercase();
    let mut prefixed = candidates_prefix(&w, &all);
    match (prefixed.next(), prefixed.next()) {
        (Some(c), None) => Some(c),
        _ => None,
    }
}

fn candidates_prefix<'a, 'b>(w: &'b str, all: &'b [&'a str]) -> impl Iterator<Item = &'a str> + 'b {
    all.iter().copied().filter(move |c| {
        let c = c.to_lowercase();
        (!c.is_empty() && w.starts_with(&c)) || (w.len() >= 2 && c.starts_with(w))
    })
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_round_trip() {
        let s = SourceFile::new("m.ron", "ab\ncdé\nf");
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(3), (2, 1));
        assert_eq!(s.line_col(5), (2, 3));
        assert_eq!(s.offset(2, 3), 5);
        // "ab\n" is 3 bytes and "cdé\n" 5 (é is 2): line 3 starts at byte 8.
        assert_eq!(s.offset(3, 1), 8);
        assert_eq!(s.line_col(8), (3, 1));
    }

    #[test]
    fn ron_positions_count_bytes() {
        let s = SourceFile::new("m.ron", "ab\ncdé!\nf");
        // Line 2 starts at byte 3; `!` is its 5th byte (é takes 2) but its 4th character.
        assert_eq!(s.offset_of_byte_column(2, 5), 7);
        assert_eq!(&s.text[7..8], "!");
        assert_eq!(s.offset(2, 4), 7);
        // A column inside `é` is moved to its start; past the end of the line, to the line end.
        assert_eq!(s.offset_of_byte_column(2, 4), 5);
        assert_eq!(s.offset_of_byte_column(3, 9), 10);
    }

    #[test]
    fn suggestions() {
        assert_eq!(did_you_mean("Resistr", ["Resistor", "Capacitor"]), Some("Resistor"));
        assert_eq!(did_you_mean("pp", ["p", "n"]), Some("p"));
        assert_eq!(did_you_mean("zzzzzz", ["p", "n"]), None);
        // Abbreviations and prefixes, when unambiguous.
        assert_eq!(did_you_mean("pos", ["p", "n"]), Some("p"));
        assert_eq!(did_you_mean("neg", ["p", "n"]), Some("n"));
        assert_eq!(did_you_mean("sha", ["shaft", "case"]), Some("shaft"));
        assert_eq!(did_you_mean("x", ["x_min", "x_max"]), None);
    }
}
