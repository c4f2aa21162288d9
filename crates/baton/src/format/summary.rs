//! The totals of a `baton-plan/1` file ([`summarize`]): what its [`Summary`] block holds,
//! computed from the file's entries alone, so the simulator, the server's history and tools
//! agree on them.

use super::plan::{ActionKindWire, PlanFile, Summary};
use crate::map::{leg, NodeId};
use crate::model::Scenario;
use crate::tol;

/// Totals of an executed history (or a plan), computed from its entries: distance driven
/// between consecutive locations (inside the robot's zone when it has one), deliveries, transfers, late items and their lateness, robots
/// that did any work, and the cost of all that under the scenario's parameters.
pub fn summarize(sc: &Scenario, plan: &PlanFile) -> Summary {
    let map = &*sc.map;
    let p = &sc.params;
    let mut s = Summary {
        rejected: plan.rejected.len(),
        ..Summary::default()
    };
    for rp in &plan.robots {
        let locs: Vec<Option<NodeId>> = rp
            .actions
            .iter()
            .map(|e| e.location.as_deref().and_then(|n| map.node(n)))
            .collect();
        // A zoned robot drives inside its zone (`Scenario::robot_map`), as the checker and
        // the planner measure it; an unknown robot id is measured on the map.
        let drives = sc.robot_index(&rp.id).map_or(map, |r| sc.robot_map(r));
        s.distance += locs
            .windows(2)
            .map(|w| leg(drives, w[0], w[1]).0)
            .sum::<f64>();
        let mut used = false;
        for e in &rp.actions {
            match e.kind {
                ActionKindWire::TransferSend => s.transfers += 1,
                ActionKindWire::Deliver => {
                    s.delivered += 1;
                    if let Some(m) = e.item.as_deref().and_then(|id| sc.item_index(id)) {
                        let it = &sc.items[m];
                        let late = (e.time - it.latest.0).max(0.0);
                        if late > tol::slack(it.latest.0) {
                            s.late_items += 1;
                        }
                        s.lateness += late;
                    }
                }
                _ => {}
            }
            used |= matches!(
                e.kind,
                ActionKindWire::Retrieve
                    | ActionKindWire::Deliver
                    | ActionKindWire::TransferSend
                    | ActionKindWire::TransferReceive
                    | ActionKindWire::Return
            );
        }
        s.robots_used += used as usize;
    }
    s.cost = p.distance_cost * s.distance
        + p.k_late * s.lateness
        + p.transfer_cost * s.transfers as f64
        + p.robot_fixed_cost * s.robots_used as f64;
    s
}
