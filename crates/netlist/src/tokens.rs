//! A small RON tokenizer that keeps byte spans. `ron` reports positions only for syntax errors;
//! this finds the spans of names and port references for the errors found after parsing.

use crate::diagnostic::Span;

/// Kind of token. Texts borrow from the file: a large model is tokenized without allocating a
/// string per token.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tok<'a> {
    /// A string literal: the text between its quotes, escapes not yet processed (see
    /// [`Tok::string`]); `true` for a raw string (`r"…"`, `r#"…"#`), whose text has no escapes.
    Str(&'a str, bool),
    /// An identifier.
    Ident(&'a str),
    /// A number or other bare word.
    Other,
    /// One punctuation character.
    Punct(char),
}

impl Tok<'_> {
    /// The value of a string literal, escapes processed (`\n`, `\t`, and `\x` for any other x).
    pub fn string(&self) -> Option<std::borrow::Cow<'_, str>> {
        let Tok::Str(raw, is_raw) = *self else { return None };
        if is_raw || !raw.contains('\\') {
            return Some(raw.into());
        }
        let mut s = String::with_capacity(raw.len());
        let mut chars = raw.chars();
        while let Some(ch) = chars.next() {
            if ch == '\\' {
                if let Some(e) = chars.next() {
                    s.push(match e {
                        'n' => '\n',
                        't' => '\t',
                        other => other,
                    });
                }
            } else {
                s.push(ch);
            }
        }
        Some(s.into())
    }

    /// Is this the string literal whose value is `value`?
    pub fn is_string(&self, value: &str) -> bool {
        self.string().is_some_and(|s| s == value)
    }
}

/// A token and its byte range.
#[derive(Clone, Debug)]
pub struct Token<'a> {
    /// Kind and text.
    pub tok: Tok<'a>,
    /// Byte range.
    pub span: Span,
    /// Bracket depth at the token (an opening bracket has the outer depth).
    pub depth: usize,
}

/// Tokenizes `text`; never fails (malformed input is reported by `ron` itself).
pub fn tokenize(text: &str) -> Vec<Token<'_>> {
    Lexer::new(text).collect()
}

/// The tokens of a text, one at a time.
pub struct Lexer<'a> {
    text: &'a str,
    i: usize,
    depth: usize,
}

impl<'a> Lexer<'a> {
    /// A lexer at the start of `text`.
    pub fn new(text: &'a str) -> Self {
        Lexer { text, i: 0, depth: 0 }
    }
}

impl<'a> Iterator for Lexer<'a> {
    type Item = Token<'a>;

    fn next(&mut self) -> Option<Token<'a>> {
        let text = self.text;
        let b = text.as_bytes();
        let n = b.len();
        let mut i = self.i;
        loop {
            while i < n && b[i].is_ascii_whitespace() {
                i += 1;
            }
            if i >= n {
                self.i = n;
                return None;
            }
            let c = b[i];
            let depth = self.depth;
            let (tok, end) = match c {
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    i = b[i..].iter().position(|&x| x == b'\n').map_or(n, |k| i + k);
                    continue;
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    let mut level = 0;
                    while i < n {
                        if b[i..].starts_with(b"/*") {
                            level += 1;
                            i += 2;
                        } else if b[i..].starts_with(b"*/") {
                            level -= 1;
                            i += 2;
                            if level == 0 {
                                break;
                            }
                        } else {
                            i += 1;
                        }
                    }
                    continue;
                }
                b'"' => {
                    let mut j = i + 1;
                    while j < n && b[j] != b'"' {
                        j += if b[j] == b'\\' { 2 } else { 1 };
                    }
                    if j < n {
                        (Tok::Str(&text[i + 1..j], false), j + 1)
                    } else {
                        // Not closed (an escape at the very end may step past the text).
                        (Tok::Str(text.get(i + 1..).unwrap_or(""), false), n)
                    }
                }
                b'r' if matches!(b.get(i + 1), Some(b'"' | b'#')) => {
                    let hashes = b[i + 1..].iter().take_while(|&&h| h == b'#').count();
                    let mut open = (i + 1 + hashes + 1).min(n);
                    while !text.is_char_boundary(open) {
                        open += 1;
                    }
                    let close_at = b[open..]
                        .windows(hashes + 1)
                        .position(|w| w[0] == b'"' && w[1..].iter().all(|&h| h == b'#'));
                    match close_at {
                        Some(k) => (Tok::Str(&text[open..open + k], true), open + k + 1 + hashes),
                        None => (Tok::Str(&text[open..], true), n),
                    }
                }
                b'a'..=b'z' | b'A'..=b'Z' | b'_' => {
                    let mut j = i + 1;
                    while j < n && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                        j += 1;
                    }
                    (Tok::Ident(&text[i..j]), j)
                }
                b'0'..=b'9' | b'-' | b'+' | b'.' => {
                    let mut j = i + 1;
                    while j < n && (b[j].is_ascii_alphanumeric() || matches!(b[j], b'.' | b'_' | b'-' | b'+'))
                    {
                        j += 1;
                    }
                    (Tok::Other, j)
                }
                b'(' | b'[' | b'{' => {
                    self.depth += 1;
                    (Tok::Punct(c as char), i + 1)
                }
                b')' | b']' | b'}' => {
                    self.depth = depth.saturating_sub(1);
                    self.i = i + 1;
                    return Some(Token { tok: Tok::Punct(c as char), span: i..i + 1, depth: self.depth });
                }
                0..=0x7f => (Tok::Punct(c as char), i + 1),
                _ => {
                    let ch = text[i..].chars().next().unwrap_or(' ');
                    (Tok::Punct(ch), i + ch.len_utf8())
                }
            };
            self.i = end;
            return Some(Token { tok, span: i..end, depth });
        }
    }
}

/// What parsing needs from the tokens when the file is correct, gathered in one pass without
/// keeping the tokens (a 10⁵-component file has millions of them).
#[derive(Debug, Default, PartialEq)]
pub struct Outline {
    /// For each component key of `components` in file order: is its type followed by `(`?
    pub parens: Vec<bool>,
    /// The span of each component's key in `components`.
    pub comp_keys: Vec<Span>,
    /// The span of every string in `connections`.
    pub conn_strs: Vec<Span>,
    /// The span of every string in `outputs`.
    pub out_strs: Vec<Span>,
    /// The span of every string in `inputs`.
    pub in_strs: Vec<Span>,
    /// The span of every string in `parameters`.
    pub par_strs: Vec<Span>,
    /// For each parameter value of `components` in file order: what it looks like.
    pub values: Vec<ValueKind>,
}

/// How a parameter value is written, seen from its first token.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    /// A decimal number (`1e-5`, `-0.5`, `3`).
    Number,
    /// A string literal (`"1 kOhm"`).
    String,
    /// Anything else (a list, `inf`, a mistake): left to the parser to tell.
    Other,
}

/// Is `s` a decimal number in the grammar every parser agrees on: optional sign, digits with at
/// most one point (at least one digit), optional exponent with digits?
fn is_decimal(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let digits = |i: &mut usize| {
        let start = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i - start
    };
    let mut n = digits(&mut i);
    if b.get(i) == Some(&b'.') {
        i += 1;
        n += digits(&mut i);
    }
    if n == 0 {
        return false;
    }
    let integer = !s.contains(['.', 'e', 'E']);
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
    }
    // `-0` written as an integer is +0 to `ron` (an integer) but -0 to a float parser: left to
    // the parser.
    let negative_zero = integer && b.first() == Some(&b'-') && b[1..].iter().all(|&c| c == b'0');
    i == b.len() && !negative_zero
}

/// The [`Outline`] of `text`: the same as scanning [`field_tokens`] of `tokenize(text)`.
pub fn outline(text: &str) -> Outline {
    outline_feeding(text, |_| {}, |_| {})
}

/// [`outline`], handing each component's parenthesis flag and each parameter's value kind to
/// `paren` and `value` as soon as they are seen (so that a parser can start on them at once).
pub fn outline_feeding(text: &str, mut paren: impl FnMut(bool), mut value: impl FnMut(ValueKind)) -> Outline {
    #[derive(PartialEq)]
    enum Field {
        Components,
        Connections,
        Outputs,
        Inputs,
        Parameters,
        Other,
    }
    let mut out = Outline::default();
    // The previous token, if it was an identifier at depth 1 (a top-level field name).
    let mut prev_field: Option<&str> = None;
    // Inside the value of a top-level field: which, and the depth of its first token.
    let mut inside: Option<(Field, Option<usize>)> = None;
    // Component key waiting for `:`, then for its type, then for what follows the type.
    let mut pending_key: Option<(Span, u8)> = None;
    // Parameter name seen (1), then its `:` (2): the next token is its value.
    let mut param_stage = 0u8;
    // Only the first of a field given twice counts (the parser rejects the second).
    let mut seen = [false; 5];
    for t in Lexer::new(text) {
        if let Some((field, first_depth)) = &mut inside {
            if (t.depth == 1 && t.tok == Tok::Punct(',')) || (t.depth == 0 && t.tok == Tok::Punct(')')) {
                inside = None;
                pending_key = None;
            } else {
                let key_depth = *first_depth.get_or_insert(t.depth) + 1;
                match field {
                    Field::Components => {
                        if let Some((span, stage)) = pending_key.take() {
                            match (stage, t.tok) {
                                (0, Tok::Punct(':')) => {
                                    out.comp_keys.push(span.clone());
                                    pending_key = Some((span, 1));
                                }
                                (1, Tok::Ident(_)) => pending_key = Some((span, 2)),
                                (2, tok) => {
                                    out.parens.push(tok == Tok::Punct('('));
                                    paren(tok == Tok::Punct('('));
                                }
                                _ => {}
                            }
                        }
                        if pending_key.is_none() && t.depth == key_depth && matches!(t.tok, Tok::Str(..)) {
                            pending_key = Some((t.span.clone(), 0));
                        }
                        // A parameter's value: the token after `name:` inside a component's `(..)`.
                        if t.depth == key_depth + 1 {
                            if param_stage == 2 {
                                let kind = match t.tok {
                                    Tok::Other if is_decimal(&text[t.span.clone()]) => ValueKind::Number,
                                    Tok::Str(..) => ValueKind::String,
                                    _ => ValueKind::Other,
                                };
                                out.values.push(kind);
                                value(kind);
                            }
                            param_stage = match (param_stage, t.tok) {
                                (_, Tok::Ident(_)) if param_stage != 1 => 1,
                                (1, Tok::Punct(':')) => 2,
                                _ => 0,
                            };
                        } else {
                            param_stage = 0;
                        }
                    }
                    Field::Connections if matches!(t.tok, Tok::Str(..)) => out.conn_strs.push(t.span.clone()),
                    Field::Outputs if matches!(t.tok, Tok::Str(..)) => out.out_strs.push(t.span.clone()),
                    Field::Inputs if matches!(t.tok, Tok::Str(..)) => out.in_strs.push(t.span.clone()),
                    Field::Parameters if matches!(t.tok, Tok::Str(..)) => out.par_strs.push(t.span.clone()),
                    _ => {}
                }
            }
        } else if t.tok == Tok::Punct(':') {
            if let Some(name) = prev_field {
                let (field, k) = match name {
                    "components" => (Field::Components, 0),
                    "connections" => (Field::Connections, 1),
                    "outputs" => (Field::Outputs, 2),
                    "inputs" => (Field::Inputs, 3),
                    "parameters" => (Field::Parameters, 4),
                    _ => (Field::Other, usize::MAX),
                };
                let first = k < 5 && !std::mem::replace(&mut seen[k], true);
                inside = Some((if first { field } else { Field::Other }, None));
            }
        }
        prev_field = match t.tok {
            Tok::Ident(name) if t.depth == 1 => Some(name),
            _ => None,
        };
    }
    out
}

/// Tokens of the value of top-level field `field` (the tokens after `field:` at depth 1, up to
/// the matching close), or an empty slice.
pub fn field_tokens<'t, 'a>(tokens: &'t [Token<'a>], field: &str) -> &'t [Token<'a>] {
    for (k, t) in tokens.iter().enumerate() {
        if t.depth == 1 && t.tok == Tok::Ident(field) {
            if let Some(colon) = tokens.get(k + 1) {
                if colon.tok == Tok::Punct(':') {
                    let start = k + 2;
                    // The value ends at the next comma of the top-level struct, or at its closing
                    // parenthesis (depth 0) when it is the last field without a trailing comma.
                    let end = tokens[start..]
                        .iter()
                        .position(|t| {
                            (t.depth == 1 && t.tok == Tok::Punct(','))
                                || (t.depth == 0 && t.tok == Tok::Punct(')'))
                        })
                        .map_or(tokens.len(), |e| start + e);
                    return &tokens[start..end];
                }
            }
        }
    }
    &[]
}

/// The last token that ends at or before byte `offset`.
pub fn token_before<'t, 'a>(tokens: &'t [Token<'a>], offset: usize) -> Option<&'t Token<'a>> {
    tokens.iter().take_while(|t| t.span.end <= offset).last()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_comments_and_depth() {
        let text = "( a: { \"x\": R(r: \"1 k\\\"\"), // c\n /* n /* m */ */ }, b: [r\"q\"] )";
        let toks = tokenize(text);
        let strs: Vec<_> =
            toks.iter().filter_map(|t| t.tok.string().map(|s| (s.into_owned(), t.depth))).collect();
        assert_eq!(strs, vec![("x".into(), 2), ("1 k\"".into(), 3), ("q".into(), 2)]);
        let a = field_tokens(&toks, "a");
        assert_eq!(a.first().map(|t| t.tok), Some(Tok::Punct('{')));
        assert_eq!(a.last().map(|t| t.tok), Some(Tok::Punct('}')));
        let b = field_tokens(&toks, "b");
        assert_eq!(b.len(), 3);
        assert_eq!(&text[b[1].span.clone()], "r\"q\"");
    }

    /// The outline by the windows over the field's tokens (how it was computed before it was
    /// gathered in one pass).
    fn outline_by_windows(text: &str) -> Outline {
        let tokens = tokenize(text);
        let strings = |toks: &[Token]| -> Vec<Span> {
            toks.iter().filter(|t| matches!(t.tok, Tok::Str(..))).map(|t| t.span.clone()).collect()
        };
        let comp_toks = field_tokens(&tokens, "components");
        let key_depth = comp_toks.first().map_or(0, |t| t.depth + 1);
        let parens = comp_toks
            .windows(4)
            .filter(|w| {
                w[0].depth == key_depth
                    && matches!(w[0].tok, Tok::Str(..))
                    && w[1].tok == Tok::Punct(':')
                    && matches!(w[2].tok, Tok::Ident(_))
            })
            .map(|w| w[3].tok == Tok::Punct('('))
            .collect();
        let comp_keys = comp_toks
            .windows(2)
            .filter(|w| {
                w[0].depth == key_depth && matches!(w[0].tok, Tok::Str(..)) && w[1].tok == Tok::Punct(':')
            })
            .map(|w| w[0].span.clone())
            .collect();
        Outline {
            parens,
            comp_keys,
            conn_strs: strings(field_tokens(&tokens, "connections")),
            out_strs: strings(field_tokens(&tokens, "outputs")),
            in_strs: strings(field_tokens(&tokens, "inputs")),
            par_strs: strings(field_tokens(&tokens, "parameters")),
            values: Vec::new(),
        }
    }

    /// The outline without the value kinds (which the windows do not compute).
    fn spans_of(text: &str) -> Outline {
        Outline { values: Vec::new(), ..outline(text) }
    }

    #[test]
    fn one_pass_outline_is_the_outline_of_the_tokens() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "ron") {
                let text = std::fs::read_to_string(&path).unwrap();
                let o = spans_of(&text);
                assert!(!o.comp_keys.is_empty(), "{}", path.display());
                assert_eq!(o, outline_by_windows(&text), "{}", path.display());
                n += 1;
            }
        }
        assert!(n >= 3);
        // Odd shapes: `Ground` without parentheses as the last component, a missing comma, a key
        // that is not followed by `:`, a string with an escaped quote, raw strings, no
        // trailing comma at the end, comments.
        for text in [
            "( components: { \"a\": R(r: 1), \"g\": Ground }, connections: [[\"a.p\", \"g.p\"]] )",
            "( components: { \"a\": R(r: 1) \"b\": Ground \"c\" }, outputs: { \"x\": \"a.\\\"i\" } )",
            "(version: 1, /* components: { \"z\": Q } */ components: {r#\"k\"#: C(c: r\"1 F\"), // \"q\": W\n},)",
            "( components: { \"a\": R(r: 1), }, connections: [], outputs: {}, components: { \"b\": G } )",
            "( components: {",
        ] {
            assert_eq!(spans_of(text), outline_by_windows(text), "{text}");
        }
    }
}
