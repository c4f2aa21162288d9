//! The MIP with zone-bound robots: arcs outside a robot's zone are gone, so each robot's route
//! stays in its zone (distances in the zone), and an item no single robot may serve is
//! rejected (the model has no transfers), where the auction hands it over.

use baton::auction::{solve as auction, AuctionOptions};
use baton::check::check;
use baton::format::{plan_file, read_scenario};
use baton_mip::{solve, MipOptions, Status};
use serde_json::json;

#[test]
fn routes_stay_in_zones_and_cross_zone_items_are_rejected() {
    // A ring a-b-c-d-a; w's zone {a, c, d} lacks b, so a→c is 5 (via d), not 2 (via b).
    let v = json!({
        "format": "baton-scenario/1",
        "map": {
            "kind": "graph",
            "nodes": [
                { "id": "a", "x": 0, "y": 0 }, { "id": "b", "x": 1, "y": 0 },
                { "id": "c", "x": 1, "y": 1 }, { "id": "d", "x": 0, "y": 1 },
                { "id": "e", "x": 2, "y": 1 }
            ],
            "edges": [
                { "from": "a", "to": "b", "length": 1 }, { "from": "b", "to": "c", "length": 1 },
                { "from": "c", "to": "d", "length": 3 }, { "from": "d", "to": "a", "length": 2 },
                { "from": "c", "to": "e", "length": 1 }
            ]
        },
        "params": { "windows": "hard" },
        "robots": [
            { "id": "w", "start": "a", "capacity": 1, "speed": 1, "zone": ["a", "c", "d"] },
            { "id": "x", "start": "e", "capacity": 1, "speed": 1, "zone": ["c", "e"] }
        ],
        "items": [
            { "id": "near", "pickup": "a", "dropoff": "c", "earliest": 0, "latest": 100 },
            { "id": "across", "pickup": "d", "dropoff": "e", "earliest": 0, "latest": 100 }
        ]
    });
    let sc = read_scenario(&v.to_string()).unwrap();
    let out = solve(&sc, &MipOptions::default()).expect("solve");
    assert_eq!(out.solved.status, Status::Optimal);
    let sched = out.schedule.expect("a schedule");
    let rep = check(&sc, &plan_file(&sc, &sched));
    assert!(rep.is_valid(), "{rep}");
    let rejected: Vec<&str> = sched
        .rejected
        .iter()
        .map(|r| sc.items[r.item].id.as_str())
        .collect();
    assert_eq!(rejected, ["across"]);
    // w drives a→d→c inside its zone.
    assert_eq!(sched.plans[0].dist.0, 5.0);
    // The auction with transfers serves both: "across" is handed over at c.
    let (with, _) = auction(&sc, AuctionOptions::default());
    assert!(with.rejected.is_empty(), "{:?}", with.rejected);
    assert!(check(&sc, &plan_file(&sc, &with)).is_valid());
}
