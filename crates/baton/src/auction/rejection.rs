//! Why an item is rejected, in words: [`rejection_reason`], and the one sentence whose numbers
//! a caller reads back ([`TooLate`]).

use crate::model::{ItemIdx, Scenario};
use crate::tol;
use crate::units::Time;

/// The numbers behind the rejection "cannot be delivered by …": the item's deadline and the
/// earliest time any robot could deliver it directly. A rejection carries only its sentence
/// (`Rejection::reason`, `ItemState::Rejected`); [`TooLate::from_reason`] reads the numbers
/// back out of it, so a caller that knows the wall clock (the server) can say them in clock
/// times. `sentence` and `from_reason` are the two halves of one format and are tested together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooLate {
    /// The item's `latest`.
    pub deadline: Time,
    /// The earliest delivery any robot could make, going straight for the item.
    pub earliest: Time,
}

impl TooLate {
    const HEAD: &'static str = "cannot be delivered by ";
    const MIDDLE: &'static str = ": the earliest any robot could deliver it is ";

    /// The library's sentence: "cannot be delivered by 1296.26…: the earliest any robot could
    /// deliver it is 1389.262" (the deadline in full, so it reads back exactly).
    pub fn sentence(&self) -> String {
        format!(
            "{}{}{}{:.3}",
            Self::HEAD,
            self.deadline,
            Self::MIDDLE,
            self.earliest.0
        )
    }

    /// The numbers of a reason that contains [`TooLate::sentence`] (also after a prefix such as
    /// "no longer feasible: "); `None` for any other reason.
    pub fn from_reason(reason: &str) -> Option<TooLate> {
        let rest = &reason[reason.find(Self::HEAD)? + Self::HEAD.len()..];
        let (deadline, earliest) = rest.split_once(Self::MIDDLE)?;
        Some(TooLate {
            deadline: Time(deadline.parse().ok()?),
            earliest: Time(earliest.trim_end().parse().ok()?),
        })
    }
}

/// Why no robot could take item `m`, in words for the requester.
pub fn rejection_reason(sc: &Scenario, m: ItemIdx) -> String {
    let it = &sc.items[m];
    let map = &*sc.map;
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    if it.size > max_cap {
        return format!(
            "size {} exceeds every robot's capacity (largest {max_cap})",
            it.size
        );
    }
    let direct = sc
        .robots
        .iter()
        .map(|r| {
            let reach = r.available_from + map.dist(r.start, it.pickup).over(r.speed);
            let pick = reach.max(it.earliest) + sc.retrieve_duration(m);
            pick + map.dist(it.pickup, it.dropoff).over(r.speed)
        })
        .fold(Time::INFINITY, Time::min);
    if !direct.is_finite() {
        return "no robot can reach the pickup and the dropoff on this map".to_string();
    }
    if direct.0 > it.latest.0 + tol::REL {
        let late = TooLate {
            deadline: it.latest,
            earliest: direct,
        };
        return late.sentence();
    }
    "no robot, alone or with a hand-over, can fit it into its schedule without missing a hard time window or exceeding its capacity".to_string()
}

#[cfg(test)]
mod tests {
    use super::TooLate;
    use crate::units::Time;

    #[test]
    fn the_sentence_reads_back_into_its_numbers() {
        let late = TooLate {
            deadline: Time(1296.2620627880096),
            earliest: Time(1389.262),
        };
        let s = late.sentence();
        assert_eq!(
            s,
            "cannot be delivered by 1296.2620627880096: the earliest any robot could deliver it is 1389.262"
        );
        assert_eq!(TooLate::from_reason(&s), Some(late));
        let prefixed = format!("no longer feasible: {s}");
        assert_eq!(TooLate::from_reason(&prefixed), Some(late));
        assert_eq!(
            TooLate::from_reason("size 3 exceeds every robot's capacity"),
            None
        );
        assert_eq!(
            TooLate::from_reason(
                "cannot be delivered by soon: the earliest any robot could deliver it is later"
            ),
            None
        );
    }
}
