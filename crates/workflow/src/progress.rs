//! Progress reporting: the workflows say what they do through a [`Progress`] given by the caller
//! (the command line draws progress bars; a library user passes [`Silent`] or its own).

use mamma_mechanics::SolverEvent;

/// A solver observer ([`mamma_mechanics::Solver::solve`]'s callback).
pub type SolveObserver = Box<dyn FnMut(&SolverEvent<'_>) + Send>;

/// Where the workflows report progress. Shared between concurrent solves (the demo solves its
/// states in parallel), hence `Sync`.
pub trait Progress: Sync {
    /// The observer of one solve, with a short label (`solve`, `cc`, `level 2`).
    fn solve(&self, label: &str) -> SolveObserver;
    /// A line of progress text (the accuracy mode's estimate at each level).
    fn note(&self, line: &str);
}

/// No progress output.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {
    fn solve(&self, _label: &str) -> SolveObserver {
        Box::new(|_| {})
    }
    fn note(&self, _line: &str) {}
}
