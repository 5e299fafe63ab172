//! Results as a MATLAB Level 5 MAT-file (the "v5"/"v6" format, uncompressed), which MATLAB's
//! `load` and `scipy.io.loadmat` read.
//!
//! The byte layout follows MathWorks' "MAT-File Format" document (matfile_format.pdf, chapter 1,
//! "Level 5 MAT-File Format"): a 128-byte header, then one `miMATRIX` data element per variable.
//! Every number is written little-endian (the header's endian indicator says so) and every data
//! element in the long form, an 8-byte tag (type, byte count) and its data padded to 8 bytes.
//!
//! # What a results file holds
//! With `k` outputs, `n` output rows and `m` events:
//! - `t`: `n×1` double, the output times [s];
//! - one `n×1` double per output, named by [`matlab_names`] (`P1`, `cylinder_a_p`);
//! - `names`: `k×1` cell of char, the outputs' names as the model file spells them;
//! - `units`: `k×1` cell of char, their SI units (`Pa`, `m/s`);
//! - `vars`: `k×1` cell of char, the MATLAB variable holding each output (`S.(S.vars{j})`);
//! - `event_t`: `m×1` double [s], `event_component` and `event_text`: `m×1` cells of char (the
//!   component and what happened, `open`), `event_direction`: `m×1` double, +1 for a surface
//!   crossed rising, −1 falling, 0 for a time event.

use std::collections::HashSet;
use std::io::{self, Write};

/// Data types of the format's Table 1-1.
const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MI_UTF8: u32 = 16;
/// Array classes of the format's Table 1-3.
const MX_CELL_CLASS: u32 = 1;
const MX_CHAR_CLASS: u32 = 4;
const MX_DOUBLE_CLASS: u32 = 6;

/// The variables a results file always has besides the outputs: an output never takes these names.
pub const RESERVED: [&str; 8] =
    ["t", "names", "units", "vars", "event_t", "event_component", "event_text", "event_direction"];

/// MATLAB's `namelengthmax`: longer names are not identifiers.
const NAME_LENGTH_MAX: usize = 63;

/// MATLAB's keywords (`iskeyword`): valid identifiers that cannot name a variable.
const KEYWORDS: [&str; 20] = [
    "break",
    "case",
    "catch",
    "classdef",
    "continue",
    "else",
    "elseif",
    "end",
    "for",
    "function",
    "global",
    "if",
    "otherwise",
    "parfor",
    "persistent",
    "return",
    "spmd",
    "switch",
    "try",
    "while",
];

/// A run's results, column by column, as [`write_results`] lays them out.
#[derive(Debug, Default, Clone)]
pub struct MatResults {
    /// Output names as the model spells them.
    pub names: Vec<String>,
    /// Their SI units.
    pub units: Vec<String>,
    /// Output times [s].
    pub t: Vec<f64>,
    /// One column per output, as long as `t`.
    pub columns: Vec<Vec<f64>>,
    /// Event times [s].
    pub event_t: Vec<f64>,
    /// The component of each event.
    pub event_component: Vec<String>,
    /// What happened at each event (`open`, `close`, `step`).
    pub event_text: Vec<String>,
    /// +1 rising, −1 falling, 0 for a time event.
    pub event_direction: Vec<f64>,
}

/// MATLAB variable names for `names`, in order, as `matlab.lang.makeValidName` and
/// `makeUniqueStrings` would make them: every character other than an ASCII letter, digit or
/// underscore becomes `_` (`cylinder_a.p` → `cylinder_a_p`); a name that does not start with a
/// letter gets an `x` in front (`2nd` → `x2nd`, `_p` → `x_p`), a keyword too, capitalised
/// (`end` → `xEnd`); names are cut to 63 characters. A name taken by an earlier output or by
/// one of `reserved` gets `_2`, `_3`, … (the first free one), so the result depends only on the
/// names and their order.
pub fn matlab_names(names: &[String], reserved: &[&str]) -> Vec<String> {
    let mut taken: HashSet<String> = reserved.iter().map(|s| s.to_string()).collect();
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let mut base: String =
            name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
        if KEYWORDS.contains(&base.as_str()) {
            base = format!("x{}{}", base[..1].to_ascii_uppercase(), &base[1..]);
        } else if !base.starts_with(|c: char| c.is_ascii_alphabetic()) {
            base.insert(0, 'x');
        }
        base.truncate(NAME_LENGTH_MAX);
        let mut candidate = base.clone();
        let mut k = 2;
        while taken.contains(&candidate) {
            let suffix = format!("_{k}");
            let mut b = base.clone();
            b.truncate(NAME_LENGTH_MAX - suffix.len());
            candidate = b + &suffix;
            k += 1;
        }
        taken.insert(candidate.clone());
        out.push(candidate);
    }
    out
}

/// Writes `r` as a MAT-file with the layout of the module's documentation. `description` goes
/// into the header's text after `MATLAB 5.0 MAT-file, ` (cut to fit its 116 bytes).
pub fn write_results<W: Write>(mut w: W, r: &MatResults, description: &str) -> io::Result<()> {
    let n = r.t.len();
    if r.columns.len() != r.names.len() || r.columns.iter().any(|c| c.len() != n) {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "every output column must be as long as t"));
    }
    write_header(&mut w, description)?;
    write_double(&mut w, "t", n, 1, &r.t)?;
    let vars = matlab_names(&r.names, &RESERVED);
    for (var, col) in vars.iter().zip(&r.columns) {
        write_double(&mut w, var, n, 1, col)?;
    }
    write_cellstr(&mut w, "names", &r.names)?;
    write_cellstr(&mut w, "units", &r.units)?;
    write_cellstr(&mut w, "vars", &vars)?;
    write_double(&mut w, "event_t", r.event_t.len(), 1, &r.event_t)?;
    write_cellstr(&mut w, "event_component", &r.event_component)?;
    write_cellstr(&mut w, "event_text", &r.event_text)?;
    write_double(&mut w, "event_direction", r.event_direction.len(), 1, &r.event_direction)?;
    w.flush()
}

/// The 128-byte header: 116 bytes of text padded with spaces, 8 bytes of subsystem data offset
/// (zero: none), the version 0x0100 and the endian indicator `IM`, both as 16-bit numbers in the
/// writer's byte order (little-endian: `00 01`, `I M`).
pub fn write_header<W: Write>(w: &mut W, description: &str) -> io::Result<()> {
    let mut text = format!("MATLAB 5.0 MAT-file, {description}");
    while text.len() > 116 {
        text.pop();
    }
    let mut h = [b' '; 128];
    h[..text.len()].copy_from_slice(text.as_bytes());
    h[116..124].fill(0);
    h[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
    h[126..128].copy_from_slice(&u16::from_le_bytes(*b"IM").to_le_bytes());
    w.write_all(&h)
}

/// A real `rows×cols` double matrix named `name`; `data` in column-major order.
pub fn write_double<W: Write>(
    w: &mut W,
    name: &str,
    rows: usize,
    cols: usize,
    data: &[f64],
) -> io::Result<()> {
    assert_eq!(data.len(), rows * cols, "{name}: {rows}×{cols} needs {} values", rows * cols);
    let real = 8 + 8 * data.len();
    matrix_start(w, MX_DOUBLE_CLASS, &[rows, cols], name, real)?;
    tag(w, MI_DOUBLE, 8 * data.len())?;
    for v in data {
        w.write_all(&v.to_le_bytes())?;
    }
    Ok(())
}

/// A `k×1` cell array of char row vectors (`1×len`, or `0×0` for an empty string).
pub fn write_cellstr<W: Write>(w: &mut W, name: &str, strings: &[String]) -> io::Result<()> {
    let cells: usize = strings.iter().map(|s| char_len("", s)).sum();
    matrix_start(w, MX_CELL_CLASS, &[strings.len(), 1], name, cells)?;
    for s in strings {
        write_char(w, "", s)?;
    }
    Ok(())
}

/// A char row vector holding `s` as UTF-8 (`miUTF8` data, dimensions in characters, as MATLAB
/// and scipy read it).
fn write_char<W: Write>(w: &mut W, name: &str, s: &str) -> io::Result<()> {
    let chars = s.chars().count();
    let dims = if chars == 0 { [0, 0] } else { [1, chars] };
    matrix_start(w, MX_CHAR_CLASS, &dims, name, element_len(s.len()))?;
    tag(w, MI_UTF8, s.len())?;
    w.write_all(s.as_bytes())?;
    pad(w, s.len())
}

/// Bytes of the whole `miMATRIX` element of a char row vector, tag included.
fn char_len(name: &str, s: &str) -> usize {
    8 + head_len(2, name) + element_len(s.len())
}

/// Bytes of a data element with `n` bytes of data: its tag and the data padded to 8 bytes.
fn element_len(n: usize) -> usize {
    8 + n.next_multiple_of(8)
}

/// Bytes of an array's flags, dimensions and name elements.
fn head_len(ndims: usize, name: &str) -> usize {
    element_len(8) + element_len(4 * ndims) + element_len(name.len())
}

/// Starts an `miMATRIX` element: its tag, then the array flags (the class in the low byte, no
/// complex, global or logical bit, `nzmax` 0), the dimensions and the name. `rest` is the byte
/// count of the elements that follow (the real part, or the cells).
fn matrix_start<W: Write>(w: &mut W, class: u32, dims: &[usize], name: &str, rest: usize) -> io::Result<()> {
    tag(w, MI_MATRIX, head_len(dims.len(), name) + rest)?;
    tag(w, MI_UINT32, 8)?;
    w.write_all(&class.to_le_bytes())?;
    w.write_all(&0u32.to_le_bytes())?;
    tag(w, MI_INT32, 4 * dims.len())?;
    for &d in dims {
        let d = i32::try_from(d).map_err(|_| too_large(name))?;
        w.write_all(&d.to_le_bytes())?;
    }
    pad(w, 4 * dims.len())?;
    tag(w, MI_INT8, name.len())?;
    w.write_all(name.as_bytes())?;
    pad(w, name.len())
}

/// A data element's tag: type and byte count as 32-bit numbers. A v5 element holds < 4 GiB.
fn tag<W: Write>(w: &mut W, ty: u32, n: usize) -> io::Result<()> {
    let n = u32::try_from(n).map_err(|_| too_large("a variable"))?;
    w.write_all(&ty.to_le_bytes())?;
    w.write_all(&n.to_le_bytes())
}

/// Zeros after `n` bytes of data, up to the next multiple of 8.
fn pad<W: Write>(w: &mut W, n: usize) -> io::Result<()> {
    w.write_all(&[0; 8][..n.next_multiple_of(8) - n])
}

fn too_large(what: &str) -> io::Error {
    io::Error::other(format!(
        "{what} is too large for a Level 5 MAT-file (4 GiB per variable); write CSV instead"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Little-endian 32-bit words.
    fn words(ws: &[u32]) -> Vec<u8> {
        ws.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    /// The header as the MAT-File Format document's "MAT-File Header Format" lays it out: text in
    /// bytes 0–115, subsystem data offset 116–123, version 124–125 (0x0100), endian indicator
    /// 126–127 (`I`,`M` as written by a little-endian machine).
    #[test]
    fn header_layout() {
        let mut b = Vec::new();
        write_header(&mut b, "Created by: test").unwrap();
        assert_eq!(b.len(), 128);
        let text = b"MATLAB 5.0 MAT-file, Created by: test";
        assert_eq!(&b[..text.len()], text);
        assert!(b[text.len()..116].iter().all(|&c| c == b' '));
        assert_eq!(&b[116..124], &[0; 8]);
        assert_eq!(&b[124..128], &[0x00, 0x01, b'I', b'M']);
        // Text longer than 116 bytes is cut, never spills into the version.
        let mut long = Vec::new();
        write_header(&mut long, &"x".repeat(200)).unwrap();
        assert_eq!(long.len(), 128);
        assert_eq!(&long[124..128], &[0x00, 0x01, b'I', b'M']);
    }

    /// `a = [1; 2]` byte for byte, from the document's "Data Element Format" and "miMATRIX
    /// Format" sections: the miMATRIX tag (14, and 72 bytes of subelements: 16 + 16 + 16 + 24),
    /// array flags (miUINT32, 8 bytes: class mxDOUBLE_CLASS = 6, nzmax 0), dimensions (miINT32,
    /// 8 bytes: 2, 1), name (miINT8, 1 byte `a`, padded to 8), real part (miDOUBLE, 16 bytes:
    /// 1.0, 2.0).
    #[test]
    fn double_matrix_layout() {
        let mut b = Vec::new();
        write_double(&mut b, "a", 2, 1, &[1.0, 2.0]).unwrap();
        let mut want = words(&[14, 72, 6, 8, 6, 0, 5, 8, 2, 1, 1, 1]);
        want.extend(b"a\0\0\0\0\0\0\0");
        want.extend(words(&[9, 16]));
        want.extend(1.0f64.to_le_bytes());
        want.extend(2.0f64.to_le_bytes());
        assert_eq!(b, want);
    }

    /// `c = {'ab'}`: a cell (class mxCELL_CLASS = 1, 1×1, 112 bytes of subelements: 16 + 16 + 16
    /// and the cell's 64) whose one element is an miMATRIX of class mxCHAR_CLASS = 4, 1×2, with an
    /// empty name (a bare miINT8 tag) and miUTF8 (16) data `ab` padded to 8 bytes: 56 bytes of
    /// subelements, 16 + 16 + 8 + 16.
    #[test]
    fn cell_of_char_layout() {
        let mut b = Vec::new();
        write_cellstr(&mut b, "c", &["ab".to_string()]).unwrap();
        let mut inner = words(&[14, 56, 6, 8, 4, 0, 5, 8, 1, 2, 1, 0, 16, 2]);
        inner.extend(b"ab\0\0\0\0\0\0");
        let mut want = words(&[14, 112, 6, 8, 1, 0, 5, 8, 1, 1, 1, 1]);
        want.extend(b"c\0\0\0\0\0\0\0");
        want.extend(inner);
        assert_eq!(b, want);
    }

    #[test]
    fn names_made_valid_and_unique() {
        let names: Vec<String> = ["P1", "cylinder_a.p", "2nd", "end", "t", "a.b", "a_b", "Ω", "_x"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            matlab_names(&names, &RESERVED),
            ["P1", "cylinder_a_p", "x2nd", "xEnd", "t_2", "a_b", "a_b_2", "x_", "x_x"]
        );
        let long = vec!["v".repeat(70), "v".repeat(64)];
        let got = matlab_names(&long, &[]);
        assert_eq!(got[0], "v".repeat(63));
        assert_eq!(got[1], "v".repeat(61) + "_2");
    }

    #[test]
    fn columns_must_match_t() {
        let r = MatResults {
            names: vec!["x".into()],
            units: vec!["m".into()],
            t: vec![0.0],
            ..Default::default()
        };
        assert!(write_results(Vec::new(), &r, "").is_err());
    }
}
