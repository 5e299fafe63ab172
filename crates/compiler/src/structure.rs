//! Structural analysis: maximum bipartite matching of equations to unknowns, and the over- and
//! under-determined parts of a structurally singular system (the coarse Dulmage–Mendelsohn
//! decomposition), so that a diagnostic can name every equation and unknown involved.

/// Rows of a sparse structure stored flat: one allocation for all rows, not one per row (a
/// model of 10⁵ components has hundreds of thousands of rows).
#[derive(Clone, Debug, PartialEq)]
pub struct Rows<T> {
    ptr: Vec<u32>,
    data: Vec<T>,
}

impl<T> Default for Rows<T> {
    fn default() -> Self {
        Rows { ptr: vec![0], data: Vec::new() }
    }
}

impl<T> Rows<T> {
    /// No rows.
    pub fn new() -> Self {
        Self::default()
    }
    /// No rows, room for `rows` of them.
    pub fn with_capacity(rows: usize) -> Self {
        let mut ptr = Vec::with_capacity(rows + 1);
        ptr.push(0);
        Rows { ptr, data: Vec::new() }
    }
    /// Appends a row.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = T>) {
        self.data.extend(row);
        self.ptr.push(self.data.len() as u32);
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.ptr.len() - 1
    }
    /// No rows at all?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The rows in order.
    pub fn iter(&self) -> impl Iterator<Item = &[T]> + '_ {
        self.ptr.windows(2).map(|w| &self.data[w[0] as usize..w[1] as usize])
    }
    /// Each row's entries mapped, those mapped to `None` left out.
    pub fn filter_map<U>(&self, mut f: impl FnMut(&T) -> Option<U>) -> Rows<U> {
        let mut out =
            Rows { ptr: Vec::with_capacity(self.ptr.len()), data: Vec::with_capacity(self.data.len()) };
        out.ptr.push(0);
        for row in self.iter() {
            out.push_row(row.iter().filter_map(&mut f));
        }
        out
    }
}

impl<T> std::ops::Index<usize> for Rows<T> {
    type Output = [T];
    fn index(&self, r: usize) -> &[T] {
        &self.data[self.ptr[r] as usize..self.ptr[r + 1] as usize]
    }
}

impl<T> From<Vec<Vec<T>>> for Rows<T> {
    fn from(v: Vec<Vec<T>>) -> Self {
        let mut out = Rows::new();
        for row in v {
            out.push_row(row);
        }
        out
    }
}

/// A maximum matching of rows (equations) to columns (unknowns) of a sparse structure given as
/// row adjacency lists. Returns `row_match[r] = Some(col)`.
pub fn maximum_matching(rows: &Rows<u32>, ncols: usize) -> Vec<Option<u32>> {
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

/// The over-determined part of a system with matching `row_match`: every row reachable from an
/// unmatched row by an alternating path (row → any of its columns → the row matched to that
/// column), and the columns on those paths. These rows are more equations than their columns
/// can satisfy; an unmatched row alone is only one arbitrary witness of the conflict.
pub fn over_determined(
    rows: &Rows<u32>,
    ncols: usize,
    row_match: &[Option<u32>],
) -> (Vec<usize>, Vec<usize>) {
    let mut col_match: Vec<Option<u32>> = vec![None; ncols];
    for (r, m) in row_match.iter().enumerate() {
        if let Some(c) = m {
            col_match[*c as usize] = Some(r as u32);
        }
    }
    let mut row_seen = vec![false; rows.len()];
    let mut col_seen = vec![false; ncols];
    let mut stack: Vec<usize> = (0..rows.len()).filter(|&r| row_match[r].is_none()).collect();
    for &r in &stack {
        row_seen[r] = true;
    }
    while let Some(r) = stack.pop() {
        for &c in &rows[r] {
            let c = c as usize;
            if std::mem::replace(&mut col_seen[c], true) {
                continue;
            }
            if let Some(r2) = col_match[c] {
                if !std::mem::replace(&mut row_seen[r2 as usize], true) {
                    stack.push(r2 as usize);
                }
            }
        }
    }
    ((0..rows.len()).filter(|&r| row_seen[r]).collect(), (0..ncols).filter(|&c| col_seen[c]).collect())
}

/// The under-determined part: every column reachable from an unmatched column by an alternating
/// path (column → any row containing it → the column matched to that row), and the rows on those
/// paths. These columns are more unknowns than their rows can fix.
pub fn under_determined(
    rows: &Rows<u32>,
    ncols: usize,
    row_match: &[Option<u32>],
) -> (Vec<usize>, Vec<usize>) {
    let mut col_rows: Vec<Vec<u32>> = vec![Vec::new(); ncols];
    let mut col_matched = vec![false; ncols];
    for (r, adj) in rows.iter().enumerate() {
        for &c in adj {
            col_rows[c as usize].push(r as u32);
        }
        if let Some(c) = row_match[r] {
            col_matched[c as usize] = true;
        }
    }
    let mut row_seen = vec![false; rows.len()];
    let mut col_seen = vec![false; ncols];
    let mut stack: Vec<usize> = (0..ncols).filter(|&c| !col_matched[c]).collect();
    for &c in &stack {
        col_seen[c] = true;
    }
    while let Some(c) = stack.pop() {
        for &r in &col_rows[c] {
            let r = r as usize;
            if std::mem::replace(&mut row_seen[r], true) {
                continue;
            }
            if let Some(c2) = row_match[r] {
                if !std::mem::replace(&mut col_seen[c2 as usize], true) {
                    stack.push(c2 as usize);
                }
            }
        }
    }
    ((0..rows.len()).filter(|&r| row_seen[r]).collect(), (0..ncols).filter(|&c| col_seen[c]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_perfect_matching_that_greedy_misses() {
        // Greedy matches row 0 to col 0; row 1 only fits col 0: needs an augmenting path.
        let rows: Rows<u32> = vec![vec![0, 1], vec![0], vec![1, 2]].into();
        let m = maximum_matching(&rows, 3);
        assert_eq!(m, vec![Some(1), Some(0), Some(2)]);
    }

    #[test]
    fn reports_deficiency() {
        let rows: Rows<u32> = vec![vec![0], vec![0], vec![1]].into();
        let m = maximum_matching(&rows, 2);
        assert_eq!(m.iter().filter(|x| x.is_some()).count(), 2);
    }

    #[test]
    fn over_determined_part_contains_every_conflicting_row() {
        // Two sources fix column 0 (rows 0 and 1); row 2 fixes column 2; column 1 is in no row.
        let rows: Rows<u32> = vec![vec![0], vec![0], vec![2]].into();
        let m = maximum_matching(&rows, 3);
        let (r, c) = over_determined(&rows, 3, &m);
        assert_eq!((r, c), (vec![0, 1], vec![0]));
        let (r, c) = under_determined(&rows, 3, &m);
        assert_eq!((r, c), (vec![], vec![1]));
    }

    #[test]
    fn under_determined_part_follows_alternating_paths() {
        // Row 0 = {0, 1}, row 1 = {1, 2}: three unknowns, two equations, all of them involved.
        let rows: Rows<u32> = vec![vec![0, 1], vec![1, 2], vec![3]].into();
        let m = maximum_matching(&rows, 4);
        let (r, c) = under_determined(&rows, 4, &m);
        assert_eq!((r, c), (vec![0, 1], vec![0, 1, 2]));
        assert_eq!(over_determined(&rows, 4, &m), (vec![], vec![]));
    }

    #[test]
    fn a_regular_system_has_no_singular_part() {
        let rows: Rows<u32> = vec![vec![0, 1], vec![1], vec![1, 2]].into();
        let m = maximum_matching(&rows, 3);
        assert_eq!(over_determined(&rows, 3, &m), (vec![], vec![]));
        assert_eq!(under_determined(&rows, 3, &m), (vec![], vec![]));
    }
}
