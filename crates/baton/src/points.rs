//! Transfer-point choosers: where two robots may meet to hand an item over.
//!
//! Both choosers return only allowed nodes (the scenario's `transfer_points` when given, any node
//! otherwise). [`TransferChooser::Paper`] is the paper's rule: the first node of the leg `a → b`
//! that also lies on a shortest path `c → d` (on a grid, see [`crate::map::GridMap`] for which
//! staircase counts), and no transfer when the legs do not meet. [`TransferChooser::Meeting`]
//! adds the nodes of least combined detour of both legs, so robots whose routes pass near each
//! other without touching can still meet; each candidate is then priced by the full cost it gives.

use crate::map::{Legs, NodeId};
use crate::model::{Scenario, TransferChooser};

/// How many meeting-point candidates are priced per pair of legs (every allowed point when
/// there are at most twice as many).
pub const MEETING_CANDIDATES: usize = 3;

/// Candidate transfer points for a hand-over between leg `a → b` of one robot and `c → d` of the
/// other, written to `out` best first. A wildcard end of a leg (`None`) means the robot may go
/// anywhere after, so that leg is taken as the single point of its known end.
pub fn candidates(
    sc: &Scenario,
    a: Option<NodeId>,
    b: Option<NodeId>,
    c: Option<NodeId>,
    d: Option<NodeId>,
    out: &mut Vec<NodeId>,
) {
    out.clear();
    let (Some(a), Some(c)) = (a.or(b), c.or(d)) else {
        return;
    };
    let b = b.unwrap_or(a);
    let d = d.unwrap_or(c);
    let map = &*sc.map;
    let allowed = sc.transfer_points.as_deref();
    let legs = Legs { a, b, c, d };
    let first = map.first_shared(legs, allowed);
    match sc.params.chooser {
        TransferChooser::Paper => out.extend(first),
        TransferChooser::Meeting => {
            // A short list of allowed points (a building's few stations) is priced whole: the
            // least-detour rule cannot see that an item may wait at a station.
            let k = match allowed {
                Some(pts) if pts.len() <= 2 * MEETING_CANDIDATES => pts.len(),
                _ => MEETING_CANDIDATES,
            };
            map.meeting_candidates(legs, allowed, k, out);
            if let Some(f) = first {
                if !out.contains(&f) {
                    out.insert(0, f);
                }
            }
        }
    }
}
