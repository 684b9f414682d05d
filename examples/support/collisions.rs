//! Advancing an event-driven run by a count of collisions, for the measuring examples.

use granular_rheology::prelude::*;
use granular_rheology::{EventDrivenSolver, EventKind};

/// Runs events until `count` more collisions have happened.
pub fn advance_collisions<const D: usize, M: EventDrivenSolver<D>>(md: &mut M, count: u64)
where
    Dim<D>: Dimension,
{
    let mut done = 0;
    while done < count {
        if let EventKind::Collision { .. } = md.next_event().unwrap().kind {
            done += 1;
        }
    }
}
