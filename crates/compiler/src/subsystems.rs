//! The independent subsystems of a compiled model: parts that share no unknown, no row and no
//! component (a fleet of separate machines in one file, two circuits that are never connected).
//!
//! An event in one of them (a command step, a valve opening) leaves the others' equations as
//! they were, so the work that follows it need not touch them: the consistent values after it
//! are those of its own block of the equations ([`crate::System::consistency_block`]), and its
//! surfaces alone start a new history ([`crate::System::surface_values_of`]). The reduced form
//! evaluates one subsystem by running only its stretch of each chain, which the compiler keeps
//! contiguous (`reduce::schedule::localize`).

/// Which independent subsystem each of IDA's unknowns and rows, each surface and each component
/// belongs to, and the members of each. Labels are `0..count`, in the order the subsystems'
/// first unknowns come in the full system.
#[derive(Clone, Debug, Default)]
pub struct Subsystems {
    /// Number of subsystems.
    pub count: usize,
    /// The subsystem of each of IDA's unknowns.
    pub of_unknown: Vec<u32>,
    /// The subsystem of each of IDA's rows.
    pub of_row: Vec<u32>,
    /// The subsystem of each surface.
    pub of_surface: Vec<u32>,
    /// The subsystem of each component; [`Subsystems::NONE`] for one without unknowns.
    pub of_component: Vec<u32>,
    unknowns: Members,
    rows: Members,
    surfaces: Members,
}

/// The members of each subsystem, all in one array: subsystem `s`'s are `idx[ptr[s]..ptr[s + 1]]`.
#[derive(Clone, Debug, Default)]
struct Members {
    ptr: Vec<u32>,
    idx: Vec<u32>,
}

impl Members {
    fn new(labels: &[u32], count: usize) -> Self {
        let mut ptr = vec![0u32; count + 1];
        for &l in labels.iter().filter(|&&l| l != Subsystems::NONE) {
            ptr[l as usize + 1] += 1;
        }
        for s in 0..count {
            ptr[s + 1] += ptr[s];
        }
        let mut next = ptr.clone();
        let mut idx = vec![0u32; ptr[count] as usize];
        for (i, &l) in labels.iter().enumerate().filter(|(_, &l)| l != Subsystems::NONE) {
            idx[next[l as usize] as usize] = i as u32;
            next[l as usize] += 1;
        }
        Members { ptr, idx }
    }

    fn of(&self, s: usize) -> &[u32] {
        &self.idx[self.ptr[s] as usize..self.ptr[s + 1] as usize]
    }
}

impl Subsystems {
    /// The label of a component that belongs to no subsystem (it has no unknown).
    pub const NONE: u32 = u32::MAX;

    /// The description from the labels (each in `0..count`).
    pub(crate) fn new(
        count: usize,
        of_unknown: Vec<u32>,
        of_row: Vec<u32>,
        of_surface: Vec<u32>,
        of_component: Vec<u32>,
    ) -> Self {
        Subsystems {
            count,
            unknowns: Members::new(&of_unknown, count),
            rows: Members::new(&of_row, count),
            surfaces: Members::new(&of_surface, count),
            of_unknown,
            of_row,
            of_surface,
            of_component,
        }
    }

    /// IDA's unknowns of subsystem `s`, ascending.
    pub fn unknowns(&self, s: usize) -> &[u32] {
        self.unknowns.of(s)
    }

    /// IDA's rows of subsystem `s`, ascending.
    pub fn rows(&self, s: usize) -> &[u32] {
        self.rows.of(s)
    }

    /// The surfaces of subsystem `s`, ascending.
    pub fn surfaces(&self, s: usize) -> &[u32] {
        self.surfaces.of(s)
    }
}
