//! Disjoint sets, the compiler's one union-find: [`UnionFind`] joins ports into nodes, electrical
//! ports into islands and unknowns into independent subsystems; [`Classes`] is the same forest
//! with a sign on each edge and a constant per class, for alias elimination.
//!
//! Which element is a class's root depends only on the order of the unions (`union(a, b)` hangs
//! the root of `a` below the root of `b`), never on path compression.

/// Plain union-find over `0..n` with path halving.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub(crate) fn new(n: usize) -> Self {
        UnionFind { parent: (0..n as u32).collect() }
    }
    /// The root of `i`'s class.
    pub(crate) fn find(&mut self, i: usize) -> usize {
        let p = &mut self.parent;
        let mut i = i as u32;
        while p[i as usize] != i {
            p[i as usize] = p[p[i as usize] as usize];
            i = p[i as usize];
        }
        i as usize
    }
    /// Joins the classes of `a` and `b`: the root of `a` goes below the root of `b`.
    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.parent[ra] = rb as u32;
    }
}

/// Union-find over raw slots with a sign on each edge and an optional constant per class.
pub(crate) struct Classes {
    parent: Vec<u32>,
    sign: Vec<f64>,
    /// The value of a class's root, and the slot that fixed it, if it is a constant.
    pub(crate) constant: Vec<Option<(f64, usize)>>,
}

impl Classes {
    /// `n` singletons, none constant.
    pub(crate) fn new(n: usize) -> Self {
        Classes { parent: (0..n as u32).collect(), sign: vec![1.0; n], constant: vec![None; n] }
    }
    /// Root of `i` and the sign with `value(i) = sign · value(root)`.
    pub(crate) fn find(&mut self, i: usize) -> (usize, f64) {
        let mut s = 1.0;
        let mut r = i;
        while self.parent[r] as usize != r {
            s *= self.sign[r];
            r = self.parent[r] as usize;
        }
        // Path compression.
        let mut j = i;
        let mut sj = s;
        while self.parent[j] as usize != r {
            let next = self.parent[j] as usize;
            let snext = sj * self.sign[j];
            self.parent[j] = r as u32;
            self.sign[j] = sj;
            j = next;
            sj = snext;
        }
        (r, s)
    }
    /// `value(a) = sign · value(b)`. Returns the conflicting constants on failure.
    pub(crate) fn union(&mut self, a: usize, b: usize, sign: f64) -> Result<(), (usize, usize)> {
        let (ra, sa) = self.find(a);
        let (rb, sb) = self.find(b);
        if ra == rb {
            return Ok(());
        }
        // value(ra) = sa·value(a) = sa·sign·sb·value(rb)
        let s = sa * sign * sb;
        let ca = self.constant[ra];
        let cb = self.constant[rb];
        self.parent[ra] = rb as u32;
        self.sign[ra] = s;
        match (ca, cb) {
            (Some((va, wa)), Some((vb, wb))) if !same_value(va, s * vb) => {
                return Err((wa, wb));
            }
            (Some((va, wa)), None) => self.constant[rb] = Some((s * va, wa)),
            _ => {}
        }
        Ok(())
    }
    /// `value(a) = value`. Returns the conflicting constants on failure.
    pub(crate) fn bind(&mut self, a: usize, value: f64) -> Result<(), (usize, usize)> {
        let (r, s) = self.find(a);
        match self.constant[r] {
            Some((v, w)) if !same_value(v, s * value) => Err((w, a)),
            Some(_) => Ok(()),
            None => {
                self.constant[r] = Some((s * value, a));
                Ok(())
            }
        }
    }
}

/// Two constants that are the same value to rounding (relative 1e-12, absolute below 1).
pub(crate) fn same_value(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}
