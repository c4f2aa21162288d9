//! Transfer-point choosers: where two robots may meet to hand an item over.
//!
//! Both choosers return only allowed nodes (the scenario's `transfer_points` when given, any node
//! otherwise). [`TransferChooser::Paper`] is the paper's rule: the first node of the leg `a → b`
//! that also lies on a shortest path `c → d` (on a grid, see [`crate::map::GridMap`] for which
//! staircase counts), and no transfer when the legs do not meet. [`TransferChooser::Meeting`]
//! adds the nodes of least combined detour of both legs, so robots whose routes pass near each
//! other without touching can still meet; each candidate is then priced by the full cost it gives.
//!
//! When either robot is bound to a zone, [`zoned_candidates`] replaces both rules: the two robots
//! can only meet where both may go, and shortest paths differ from robot to robot, so the
//! candidates are the allowed nodes of both zones of least combined detour, each leg's detour
//! in its own robot's distances (the paper's "first shared node" has no meaning across two
//! metrics).

use crate::map::{Legs, NodeId};
use crate::model::{RobotIdx, Scenario, TransferChooser};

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

/// Candidate hand-over points between robot `r`'s leg `r_leg` and robot `s`'s leg `s_leg` when
/// either is bound to a zone: nodes both may visit (and allowed as transfer points), of least
/// combined detour, each robot's detour in its own distances ([`Scenario::metric`]); at most
/// [`MEETING_CANDIDATES`] (every shared node when there are at most twice as many), best first,
/// ties by node id. Nodes either robot cannot reach from its leg are left out.
pub fn zoned_candidates(
    sc: &Scenario,
    (r, s): (RobotIdx, RobotIdx),
    r_leg: [Option<NodeId>; 2],
    s_leg: [Option<NodeId>; 2],
    out: &mut Vec<NodeId>,
) {
    out.clear();
    let (Some(a), Some(c)) = (r_leg[0].or(r_leg[1]), s_leg[0].or(s_leg[1])) else {
        return;
    };
    let b = r_leg[1].unwrap_or(a);
    let d = s_leg[1].unwrap_or(c);
    let (mr, ms) = (sc.metric(r), sc.metric(s));
    let shared: Vec<NodeId> = match (&sc.robots[r].zone, &sc.robots[s].zone) {
        (Some(z), _) => z.nodes().to_vec(),
        (None, Some(z)) => z.nodes().to_vec(),
        (None, None) => (0..sc.map.len() as NodeId).collect(),
    };
    let allowed = |x: NodeId| {
        sc.may_visit(r, Some(x))
            && sc.may_visit(s, Some(x))
            && sc
                .transfer_points
                .as_ref()
                .is_none_or(|pts| pts.contains(&x))
    };
    let (base_r, base_s) = (mr.dist(a, b).0, ms.dist(c, d).0);
    let mut best: Vec<(f64, NodeId)> = shared
        .into_iter()
        .filter(|&x| allowed(x))
        .map(|x| {
            let score = (mr.dist(a, x).0 + mr.dist(x, b).0 - base_r)
                + (ms.dist(c, x).0 + ms.dist(x, d).0 - base_s);
            (score, x)
        })
        .filter(|(score, _)| score.is_finite())
        .collect();
    best.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
    let k = if best.len() <= 2 * MEETING_CANDIDATES {
        best.len()
    } else {
        MEETING_CANDIDATES
    };
    out.extend(best.into_iter().take(k).map(|(_, x)| x));
}
