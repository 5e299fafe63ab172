//! The mode combinations of a component, numbered: the structural analysis (`equations.rs`)
//! and the row analyses of the substitution (`reduce.rs`) visit every one.

/// Mode combination number `combo` of a component whose modes take the `values`, into `out`
/// (mixed-radix digits, the first mode fastest).
pub(crate) fn decode_modes(values: &[Vec<i32>], combo: usize, out: &mut [i32]) {
    let mut rest = combo;
    for (m, vals) in values.iter().enumerate() {
        let l = vals.len().max(1);
        out[m] = vals.get(rest % l).copied().unwrap_or(0);
        rest /= l;
    }
}
