//! The model structure of the model description: which states and inputs each output and each
//! derivative depends on, from the compiler's sparsity pattern.
//!
//! The derivatives `ẋ` and the algebraic unknowns `z` (together `w`) are solved from
//! `F(t, x, w, u) = 0`. With the pattern of `∂F/∂w` structurally non-singular, a known (a state
//! `x_j`, an input `u_k`) reaches the unknowns `w` along the matching: a row it appears in
//! determines the unknown matched to that row, whose column appears in further rows, and so
//! on. The compiler's pattern is the union over every mode of `∂F/∂y + cj·∂F/∂ẏ`, so a state's
//! column stands for both `x_j` and `ẋ_j`: the dependencies found are a superset of every mode's
//! (FMI allows more dependencies than there are, never fewer). The outputs' own reads are their
//! exact derivatives at two points (the start and a perturbed one).

use kirchhoff_compiler::{Dae, System};

use crate::variables::{Role, Variables};

/// Above this many unknowns the dependencies are not computed (each known is a search over the
/// pattern): the model description then omits them, which means "depends on every known".
pub const MAX_UNKNOWNS: usize = 5000;

/// The dependencies (value references of states and inputs) of every output and derivative.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dependencies {
    /// Per output, in output order; `None`: not computed.
    pub outputs: Vec<Option<Vec<u32>>>,
    /// Per derivative, in state order.
    pub derivatives: Vec<Option<Vec<u32>>>,
}

/// The dependencies of `vars` in `dae` (see the module documentation).
pub fn dependencies(dae: &mut Dae, vars: &Variables) -> Dependencies {
    let n = dae.n;
    if n > MAX_UNKNOWNS {
        return Dependencies {
            outputs: vec![None; vars.n_outputs],
            derivatives: vec![None; vars.states.len()],
        };
    }
    let (col_ptr, row_idx) = (dae.pattern.col_ptr.clone(), dae.pattern.row_idx.clone());
    let matched = matching(n, &col_ptr, &row_idx);
    // Which w each IDA row determines, and the rows each known enters.
    let mut knowns: Vec<(u32, Vec<usize>)> = Vec::new();
    for (k, &j) in vars.states.iter().enumerate() {
        knowns.push((vars.state_vr(k), row_idx[col_ptr[j]..col_ptr[j + 1]].to_vec()));
    }
    let comps = dae.components();
    for v in &vars.all {
        if let Role::Input { comp, .. } = v.role {
            let c = &comps[comp];
            let rows: Vec<usize> =
                (0..n).filter(|&r| (c.row0..c.row0 + c.neq).contains(&dae.full_row(r))).collect();
            knowns.push((v.vr, rows));
        }
    }
    // reach[w] = the knowns that w depends on.
    let mut reach: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut seen = vec![usize::MAX; n];
    for (ki, (vr, rows)) in knowns.iter().enumerate() {
        let mut stack: Vec<usize> = rows.iter().filter_map(|&r| matched[r]).collect();
        while let Some(c) = stack.pop() {
            if seen[c] == ki {
                continue;
            }
            seen[c] = ki;
            reach[c].push(*vr);
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                if let Some(c2) = matched[r] {
                    if seen[c2] != ki {
                        stack.push(c2);
                    }
                }
            }
        }
    }
    let derivatives = vars.states.iter().map(|&j| Some(sorted(reach[j].clone()))).collect();
    let outputs = output_reads(dae)
        .into_iter()
        .map(|reads| {
            let mut deps = Vec::new();
            for (col, value, derivative) in reads {
                let state = vars.states.iter().position(|&s| s == col);
                match (state, value, derivative) {
                    (Some(k), true, _) => deps.push(vars.state_vr(k)),
                    (Some(_), false, true) | (None, true, _) => deps.extend_from_slice(&reach[col]),
                    _ => {}
                }
            }
            Some(sorted(deps))
        })
        .collect();
    Dependencies { outputs, derivatives }
}

fn sorted(mut v: Vec<u32>) -> Vec<u32> {
    v.sort_unstable();
    v.dedup();
    v
}

/// For each output, the IDA unknowns it reads: `(col, through its value, through its
/// derivative)`, from the outputs' exact derivatives at the start values and at a perturbed
/// point (a derivative that vanishes at one point by chance does not at the other).
fn output_reads(dae: &mut Dae) -> Vec<Vec<(usize, bool, bool)>> {
    let n = dae.n;
    let mut reads: Vec<Vec<(usize, bool, bool)>> = vec![Vec::new(); dae.outputs.len()];
    let y0 = dae.y0.clone();
    let points = [
        (y0.clone(), vec![0.0; n]),
        (
            y0.iter().enumerate().map(|(i, v)| v * (1.0 + 1e-3 * wobble(i)) + 1e-3 * wobble(i + n)).collect(),
            (0..n).map(|i| 1e-3 * wobble(i + 2 * n)).collect::<Vec<f64>>(),
        ),
    ];
    for (y, yp) in &points {
        dae.outputs_jacobian(0.0, y, yp, |o, col, dy, dyp| {
            let e = (col, dy != 0.0, dyp != 0.0);
            if e.1 || e.2 {
                reads[o].push(e);
            }
        });
    }
    reads
}

/// A fixed pseudo-random number in (−1, 1) for index `i` (deterministic: the description of a
/// model is always the same).
fn wobble(i: usize) -> f64 {
    let x = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17) ^ 0xD1B5_4A32_D192_ED03;
    (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// A maximum matching of rows to columns on the pattern: `matched[row] = Some(col)`.
fn matching(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Vec<Option<usize>> {
    let mut row_of: Vec<Option<usize>> = vec![None; n];
    let mut col_of: Vec<Option<usize>> = vec![None; n];
    // Cheap assignment first, then augmenting paths for the columns left.
    for c in 0..n {
        if let Some(&r) = row_idx[col_ptr[c]..col_ptr[c + 1]].iter().find(|&&r| row_of[r].is_none()) {
            row_of[r] = Some(c);
            col_of[c] = Some(r);
        }
    }
    let mut visited = vec![usize::MAX; n];
    for c in 0..n {
        if col_of[c].is_some() {
            continue;
        }
        // Depth-first search for an augmenting path from column c (iterative).
        let mut stack: Vec<(usize, usize)> = vec![(c, col_ptr[c])];
        let mut path: Vec<(usize, usize)> = Vec::new();
        visited.iter_mut().for_each(|v| *v = usize::MAX);
        let mut found = None;
        while let Some(&mut (col, ref mut next)) = stack.last_mut() {
            if *next >= col_ptr[col + 1] {
                stack.pop();
                path.pop();
                continue;
            }
            let r = row_idx[*next];
            *next += 1;
            if visited[r] == c {
                continue;
            }
            visited[r] = c;
            path.push((col, r));
            match row_of[r] {
                None => {
                    found = Some(path.clone());
                    break;
                }
                Some(c2) => stack.push((c2, col_ptr[c2])),
            }
        }
        if let Some(p) = found {
            for (col, r) in p {
                row_of[r] = Some(col);
                col_of[col] = Some(r);
            }
        }
    }
    row_of
}

#[cfg(test)]
mod tests {
    use super::matching;

    /// A 3×3 pattern whose greedy assignment (column 0 takes row 0) leaves column 1 without a
    /// row until an augmenting path moves column 0 to row 2.
    #[test]
    fn augmenting_path_finds_the_perfect_matching() {
        // Columns: 0 → rows {0, 1, 2}, 1 → {0}, 2 → {1}. The only perfect matching: c1–r0,
        // c2–r1, c0–r2 (row 2 appears only in column 0).
        let col_ptr = [0, 3, 4, 5];
        let row_idx = [0, 1, 2, 0, 1];
        let m = matching(3, &col_ptr, &row_idx);
        assert_eq!(m, vec![Some(1), Some(2), Some(0)]);
    }
}
