//! Why an item is rejected, in words: [`rejection_reason`], and the one sentence whose numbers
//! a caller reads back ([`TooLate`]).

use crate::model::{ItemIdx, RobotIdx, Scenario};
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
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    if it.size > max_cap {
        return format!(
            "size {} exceeds every robot's capacity (largest {max_cap})",
            it.size
        );
    }
    if sc.has_zones() && !(0..sc.robots.len()).any(|r| serves_alone(sc, r, m)) {
        return zones::cross_zone_reason(sc, m);
    }
    let direct = sc
        .robots
        .iter()
        .enumerate()
        .filter(|&(r, _)| serves_alone(sc, r, m))
        .map(|(r, rb)| {
            let map = sc.robot_map(r);
            let reach = rb.available_from + map.dist(rb.start, it.pickup).over(rb.speed);
            let pick = reach.max(it.earliest) + sc.retrieve_duration(m);
            pick + map.dist(it.pickup, it.dropoff).over(rb.speed)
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

/// Whether robot `r` may visit both ends of item `m` (every robot, without zones).
fn serves_alone(sc: &Scenario, r: RobotIdx, m: ItemIdx) -> bool {
    let it = &sc.items[m];
    sc.may_visit(r, Some(it.pickup)) && sc.may_visit(r, Some(it.dropoff))
}

/// The reasons for an item that lies across zones.
mod zones {
    use crate::model::{can_bridge, share_a_node, zone_groups, ItemIdx, RobotIdx, Scenario};
    use crate::tol;
    use crate::units::Time;

    /// Why item `m`, which no robot may serve alone, was rejected: the zones of its pickup
    /// and of its dropoff, and whether no chain of shared nodes joins them, or one hand-over
    /// cannot make the deadline (with the earliest it could), or no chain of several
    /// ([`crate::transfer::best_chain`]) fit.
    pub(super) fn cross_zone_reason(sc: &Scenario, m: ItemIdx) -> String {
        let it = &sc.items[m];
        let (from, to) = (zones_at(sc, it.pickup), zones_at(sc, it.dropoff));
        let ends = format!(
            "its pickup \"{}\" lies in {from} and its dropoff \"{}\" in {to}",
            sc.map.name(it.pickup),
            sc.map.name(it.dropoff)
        );
        if !can_bridge(sc, &zone_groups(sc), it.pickup, it.dropoff) {
            return format!("{ends}, and no chain of zones sharing nodes joins them: no hand-over can bridge them");
        }
        let earliest = one_handover(sc, m);
        if !earliest.is_finite() {
            return format!(
                "{ends}; no two robots' zones join them, and no chain of hand-overs through up to {} robots could fit it into their schedules without missing a hard time window or exceeding a capacity",
                crate::transfer::chain::MAX_ROBOTS
            );
        }
        if earliest.0 > it.latest.0 + tol::REL {
            return format!(
                "{ends}, which could not be bridged in time: with one hand-over at a node both zones share, the earliest delivery is {:.3}, after the deadline {}",
                earliest.0, it.latest
            );
        }
        format!("{ends}; no pair of robots can fit the hand-over into their schedules without missing a hard time window or exceeding a capacity")
    }

    /// The zones of the robots that may visit `n`, named.
    fn zones_at(sc: &Scenario, n: crate::map::NodeId) -> String {
        let mut names: Vec<String> = Vec::new();
        for r in (0..sc.robots.len()).filter(|&r| sc.may_visit(r, Some(n))) {
            let name = sc.robots[r]
                .zone
                .as_ref()
                .map_or("the whole map".to_string(), |z| z.label());
            if !names.contains(&name) {
                names.push(name);
            }
        }
        match names.len() {
            0 => "no robot's zone".to_string(),
            _ => names.join(" and "),
        }
    }

    /// The earliest delivery of `m` by robot r retrieving it, driving to a node x both it and
    /// s may visit, handing it over and s delivering, every robot going straight from its
    /// start; ∞ when no two robots have a shared node between the item's ends.
    fn one_handover(sc: &Scenario, m: ItemIdx) -> Time {
        let it = &sc.items[m];
        let n = sc.robots.len();
        let mut best = Time::INFINITY;
        let pickers = (0..n).filter(|&r| sc.may_visit(r, Some(it.pickup)));
        for r in pickers {
            for s in (0..n).filter(|&s| s != r && sc.may_visit(s, Some(it.dropoff))) {
                if share_a_node(sc, r, s) {
                    best = best.min(via_shared(sc, m, r, s));
                }
            }
        }
        best
    }

    /// [`one_handover`] for one pair.
    fn via_shared(sc: &Scenario, m: ItemIdx, r: RobotIdx, s: RobotIdx) -> Time {
        let it = &sc.items[m];
        let (rb, sb) = (&sc.robots[r], &sc.robots[s]);
        let (mr, ms) = (sc.robot_map(r), sc.robot_map(s));
        let reach = rb.available_from + mr.dist(rb.start, it.pickup).over(rb.speed);
        let picked = reach.max(it.earliest) + sc.retrieve_duration(m);
        let mut best = Time::INFINITY;
        for x in (0..sc.map.len() as u32).filter(|&x| {
            sc.may_visit(r, Some(x))
                && sc.may_visit(s, Some(x))
                && sc.transfer_points.as_ref().is_none_or(|p| p.contains(&x))
        }) {
            let r_at = picked + mr.dist(it.pickup, x).over(rb.speed);
            let s_at = sb.available_from + ms.dist(sb.start, x).over(sb.speed);
            let met = r_at.max(s_at).max(it.earliest) + sc.params.transfer_duration;
            best = best.min(met + ms.dist(x, it.dropoff).over(sb.speed));
        }
        best
    }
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
