//! Which zones can hand an item on to which: the necessary condition for a cross-zone delivery.
//!
//! Two robots can meet only at a node both may visit, so robots are linked when their zones
//! share a node (an unzoned robot may visit every node). An item can be carried from `a` to `b`
//! only by a chain of linked robots starting with one that may visit `a` and ending with one
//! that may visit `b`. The condition ignores time, capacity and the transfer budget, so it is
//! sound for refusing (a scenario reader) and for naming why an item was rejected, never a
//! guarantee of service.

use super::{RobotIdx, Scenario};
use crate::map::NodeId;

/// The groups of robots linked by shared zone nodes: `group[r]` is the smallest robot index in
/// `r`'s group.
pub fn zone_groups(sc: &Scenario) -> Vec<RobotIdx> {
    let n = sc.robots.len();
    let mut group: Vec<RobotIdx> = (0..n).collect();
    fn root(g: &mut [RobotIdx], mut x: RobotIdx) -> RobotIdx {
        while g[x] != x {
            g[x] = g[g[x]];
            x = g[x];
        }
        x
    }
    for r in 0..n {
        for s in r + 1..n {
            if share_a_node(sc, r, s) {
                let (a, b) = (root(&mut group, r), root(&mut group, s));
                group[a.max(b)] = a.min(b);
            }
        }
    }
    (0..n).map(|r| root(&mut group, r)).collect()
}

/// Whether robots `r` and `s` may both visit some node.
pub fn share_a_node(sc: &Scenario, r: RobotIdx, s: RobotIdx) -> bool {
    match (&sc.robots[r].zone, &sc.robots[s].zone) {
        (None, _) | (_, None) => true,
        (Some(a), Some(b)) => {
            let (a, b) = (a.nodes(), b.nodes());
            let (mut i, mut j) = (0, 0);
            while i < a.len() && j < b.len() {
                match a[i].cmp(&b[j]) {
                    std::cmp::Ordering::Less => i += 1,
                    std::cmp::Ordering::Greater => j += 1,
                    std::cmp::Ordering::Equal => return true,
                }
            }
            false
        }
    }
}

/// Whether some chain of robots linked by shared zone nodes leads from a robot that may visit
/// `a` to one that may visit `b` (`groups` from [`zone_groups`]).
pub fn can_bridge(sc: &Scenario, groups: &[RobotIdx], a: NodeId, b: NodeId) -> bool {
    let at = |n: NodeId| {
        let mut v: Vec<RobotIdx> = (0..sc.robots.len())
            .filter(|&r| sc.may_visit(r, Some(n)))
            .map(|r| groups[r])
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (from, to) = (at(a), at(b));
    from.iter().any(|g| to.binary_search(g).is_ok())
}
