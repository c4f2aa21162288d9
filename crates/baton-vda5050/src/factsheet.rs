//! A vehicle's factsheet against the fleet file: Baton plans with the fleet file's speed and
//! capacity, so a vehicle slower than planned, or with fewer load places than items planned
//! aboard at once, cannot keep its plans.

use crate::messages::Factsheet;

/// The capacity a factsheet gives: its load positions, else one if it has load sets, else
/// nothing said.
pub fn capacity(f: &Factsheet) -> Option<u32> {
    let ls = f.load_specification.as_ref()?;
    if !ls.load_positions.is_empty() {
        return Some(ls.load_positions.len() as u32);
    }
    (!ls.load_sets.is_empty()).then_some(1)
}

/// Why the fleet file's `speed` (map units per second) and `capacity` do not fit the
/// vehicle's factsheet; `None` when they fit or the factsheet does not say.
pub fn mismatch(f: &Factsheet, speed: f64, capacity_planned: u32) -> Option<String> {
    let mut why = Vec::new();
    if let Some(max) = f.physical_parameters.as_ref().and_then(|p| p.speed_max) {
        if speed > max * (1.0 + 1e-9) {
            why.push(format!(
                "the fleet file plans it at {speed} m/s, above its speedMax {max} m/s"
            ));
        }
    }
    if let Some(c) = capacity(f) {
        if capacity_planned > c {
            why.push(format!(
                "the fleet file gives it capacity {capacity_planned}, but it has {c} load place(s)"
            ));
        }
    }
    (!why.is_empty()).then(|| why.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet(speed_max: f64, positions: usize) -> Factsheet {
        serde_json::from_value(serde_json::json!({
            "headerId": 0, "timestamp": "2026-12-23T22:00:00.000Z", "version": "2.0.0",
            "manufacturer": "m", "serialNumber": "s",
            "physicalParameters": {"speedMin": 0.0, "speedMax": speed_max, "accelerationMax": 1.0,
                "decelerationMax": 1.0, "heightMin": 0.5, "heightMax": 1.0, "width": 1.0, "length": 1.0},
            "loadSpecification": {"loadPositions": (0..positions).map(|i| format!("p{i}")).collect::<Vec<_>>(),
                "loadSets": [{"setName": "EPAL", "loadType": "EPAL"}]}
        }))
        .expect("a factsheet")
    }

    #[test]
    fn speed_and_capacity_are_checked() {
        assert_eq!(mismatch(&sheet(1.0, 1), 1.0, 1), None);
        assert!(mismatch(&sheet(1.0, 1), 1.5, 1)
            .unwrap()
            .contains("speedMax"));
        assert!(mismatch(&sheet(1.0, 1), 1.0, 2)
            .unwrap()
            .contains("load place"));
        assert_eq!(capacity(&sheet(1.0, 0)), Some(1));
        assert_eq!(capacity(&sheet(1.0, 3)), Some(3));
    }
}
