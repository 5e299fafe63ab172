//! A small RON tokenizer that keeps byte spans. `ron` reports positions only for syntax errors;
//! this finds the spans of names and port references for the errors found after parsing.

use crate::diagnostic::Span;

/// Kind of token.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// A string literal, unescaped.
    Str(String),
    /// An identifier.
    Ident(String),
    /// A number or other bare word.
    Other,
    /// One punctuation character.
    Punct(char),
}

/// A token and its byte range.
#[derive(Clone, Debug)]
pub struct Token {
    /// Kind and text.
    pub tok: Tok,
    /// Byte range.
    pub span: Span,
    /// Bracket depth at the token (an opening bracket has the outer depth).
    pub depth: usize,
}

/// Tokenizes `text`; never fails (malformed input is reported by `ron` itself).
pub fn tokenize(text: &str) -> Vec<Token> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut depth = 0usize;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if text[i..].starts_with("//") {
            i = text[i..].find('\n').map_or(b.len(), |k| i + k);
        } else if text[i..].starts_with("/*") {
            let mut level = 0;
            while i < b.len() {
                if text[i..].starts_with("/*") {
                    level += 1;
                    i += 2;
                } else if text[i..].starts_with("*/") {
                    level -= 1;
                    i += 2;
                    if level == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c == b'"' || (c == b'r' && matches!(b.get(i + 1), Some(b'"' | b'#'))) {
            let start = i;
            let (content, end) = if c == b'r' {
                let hashes = text[i + 1..].bytes().take_while(|&h| h == b'#').count();
                let open = i + 1 + hashes + 1;
                let close = format!("\"{}", "#".repeat(hashes));
                match text.get(open..).and_then(|t| t.find(&close)) {
                    Some(k) => (text[open..open + k].to_string(), open + k + close.len()),
                    None => (text[open.min(b.len())..].to_string(), b.len()),
                }
            } else {
                let mut s = String::new();
                let mut j = i + 1;
                let mut chars = text[j..].char_indices();
                let mut end = b.len();
                while let Some((k, ch)) = chars.next() {
                    match ch {
                        '"' => {
                            end = j + k + 1;
                            break;
                        }
                        '\\' => {
                            if let Some((_, e)) = chars.next() {
                                s.push(match e {
                                    'n' => '\n',
                                    't' => '\t',
                                    other => other,
                                });
                            }
                        }
                        other => s.push(other),
                    }
                }
                j = end;
                (s, j)
            };
            out.push(Token { tok: Tok::Str(content), span: start..end, depth });
            i = end;
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push(Token { tok: Tok::Ident(text[start..i].to_string()), span: start..i, depth });
        } else if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' {
            let start = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || matches!(b[i], b'.' | b'_' | b'-' | b'+')) {
                i += 1;
            }
            out.push(Token { tok: Tok::Other, span: start..i, depth });
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            let len = ch.len_utf8();
            match ch {
                '(' | '[' | '{' => {
                    out.push(Token { tok: Tok::Punct(ch), span: i..i + len, depth });
                    depth += 1;
                }
                ')' | ']' | '}' => {
                    depth = depth.saturating_sub(1);
                    out.push(Token { tok: Tok::Punct(ch), span: i..i + len, depth });
                }
                _ => out.push(Token { tok: Tok::Punct(ch), span: i..i + len, depth }),
            }
            i += len;
        }
    }
    out
}

/// Tokens of the value of top-level field `field` (the tokens after `field:` at depth 1, up to
/// the matching close), or an empty slice.
pub fn field_tokens<'t>(tokens: &'t [Token], field: &str) -> &'t [Token] {
    for (k, t) in tokens.iter().enumerate() {
        if t.depth == 1 && t.tok == Tok::Ident(field.to_string()) {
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
pub fn token_before(tokens: &[Token], offset: usize) -> Option<&Token> {
    tokens.iter().take_while(|t| t.span.end <= offset).last()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_comments_and_depth() {
        let text = "( a: { \"x\": R(r: \"1 k\\\"\"), // c\n /* n /* m */ */ }, b: [r\"q\"] )";
        let toks = tokenize(text);
        let strs: Vec<_> = toks
            .iter()
            .filter_map(|t| if let Tok::Str(s) = &t.tok { Some((s.clone(), t.depth)) } else { None })
            .collect();
        assert_eq!(strs, vec![("x".into(), 2), ("1 k\"".into(), 3), ("q".into(), 2)]);
        let a = field_tokens(&toks, "a");
        assert_eq!(a.first().map(|t| t.tok.clone()), Some(Tok::Punct('{')));
        assert_eq!(a.last().map(|t| t.tok.clone()), Some(Tok::Punct('}')));
        let b = field_tokens(&toks, "b");
        assert_eq!(b.len(), 3);
        assert_eq!(&text[b[1].span.clone()], "r\"q\"");
    }
}
