//! Writing a graph map's building fields: the [`Layout`] as [`BuildingWire`], names for ids.

use super::wire::{BuildingWire, DoorWire, LevelWire, LiftWire, Num, PlaceWire, ZoneWire};
use crate::map::{Layout, Map, NodeId};

/// The building fields of `map` (all empty when it has no layout).
pub(super) fn building(map: &dyn Map) -> BuildingWire {
    match map.layout() {
        Some(l) => wire(map, l),
        None => BuildingWire::default(),
    }
}

fn wire(map: &dyn Map, l: &Layout) -> BuildingWire {
    let names = |ns: &[NodeId]| ns.iter().map(|&n| map.name(n)).collect();
    BuildingWire {
        levels: l
            .levels
            .iter()
            .map(|v| LevelWire {
                name: v.name.clone(),
                nodes: names(&v.nodes),
            })
            .collect(),
        lifts: l
            .lifts
            .iter()
            .map(|v| LiftWire {
                id: v.id.clone(),
                stops: names(&v.stops),
                boarding_time: Num(v.boarding_time),
                floor_time: Num(v.floor_time),
                reference_speed: Num(v.reference_speed),
            })
            .collect(),
        doors: l
            .doors
            .iter()
            .map(|d| DoorWire {
                name: d.name.clone(),
                edges: d
                    .edges
                    .iter()
                    .map(|&(a, b)| [map.name(a), map.name(b)])
                    .collect(),
            })
            .collect(),
        zones: l
            .zones
            .iter()
            .map(|z| ZoneWire {
                name: z.name.clone(),
                nodes: names(&z.nodes),
            })
            .collect(),
        places: l
            .places
            .iter()
            .map(|p| PlaceWire {
                name: p.name.clone(),
                node: map.name(p.node),
                kind: p.kind.word(),
            })
            .collect(),
    }
}
