//! Structural analysis: maximum bipartite matching of equations to unknowns.

/// A maximum matching of rows (equations) to columns (unknowns) of a sparse structure given as
/// row adjacency lists. Returns `row_match[r] = Some(col)`.
pub fn maximum_matching(rows: &[Vec<u32>], ncols: usize) -> Vec<Option<u32>> {
    let nrows = rows.len();
    let mut row_match: Vec<Option<u32>> = vec![None; nrows];
    let mut col_match: Vec<Option<u32>> = vec![None; ncols];
    // Cheap greedy start; most rows match at once.
    for (r, adj) in rows.iter().enumerate() {
        if let Some(&c) = adj.iter().find(|&&c| col_match[c as usize].is_none()) {
            row_match[r] = Some(c);
            col_match[c as usize] = Some(r as u32);
        }
    }
    // Augmenting paths by iterative depth-first search; `seen` stamps avoid clearing.
    let mut seen = vec![u32::MAX; ncols];
    let mut stack: Vec<(u32, usize)> = Vec::new();
    let mut path_cols: Vec<u32> = Vec::new();
    for start in 0..nrows {
        if row_match[start].is_some() || rows[start].is_empty() {
            continue;
        }
        let stamp = start as u32;
        stack.clear();
        path_cols.clear();
        stack.push((start as u32, 0));
        let mut found = false;
        while let Some(&mut (r, ref mut next)) = stack.last_mut() {
            let adj = &rows[r as usize];
            if *next >= adj.len() {
                stack.pop();
                path_cols.pop();
                continue;
            }
            let c = adj[*next];
            *next += 1;
            if seen[c as usize] == stamp {
                continue;
            }
            seen[c as usize] = stamp;
            path_cols.push(c);
            match col_match[c as usize] {
                None => {
                    found = true;
                    break;
                }
                Some(r2) => stack.push((r2, 0)),
            }
        }
        if found {
            // stack[i].0 is matched to path_cols[i] along the path.
            for (i, &(r, _)) in stack.iter().enumerate() {
                let c = path_cols[i];
                row_match[r as usize] = Some(c);
                col_match[c as usize] = Some(r);
            }
        }
    }
    row_match
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_perfect_matching_that_greedy_misses() {
        // Greedy matches row 0 to col 0; row 1 only fits col 0: needs an augmenting path.
        let rows = vec![vec![0, 1], vec![0], vec![1, 2]];
        let m = maximum_matching(&rows, 3);
        assert_eq!(m, vec![Some(1), Some(0), Some(2)]);
    }

    #[test]
    fn reports_deficiency() {
        let rows = vec![vec![0], vec![0], vec![1]];
        let m = maximum_matching(&rows, 2);
        assert_eq!(m.iter().filter(|x| x.is_some()).count(), 2);
    }
}
