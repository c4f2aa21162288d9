//! Items no plan can deliver, so a plan may reject them whatever their windows, and the one
//! rule a plan made without transfers adds ([`CheckOptions::transfers`] off).
//!
//! A soft-window item is normally never rejected: it is planned late if need be. It may still
//! be rejected when it is *provably unservable*, by a condition that ignores time and
//! therefore never excuses a planner that merely did badly:
//! - its size exceeds every robot's capacity;
//! - no chain of robots whose zones share nodes joins its pickup to its dropoff
//!   ([`crate::model::can_bridge`]; the scenario reader refuses such files, but scenarios built
//!   in memory can have them);
//! - the plan was made without transfers, and no single robot can drive from its start to the
//!   pickup and on to the dropoff inside its zone (distances recomputed here, [`ZoneDists`]).
//!
//! [`ZoneDists`]: super::zone::ZoneDists

use super::resolve::Run;
use super::{Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::model::{can_bridge, zone_groups, ItemIdx, RobotIdx};

/// The robots' zone groups ([`zone_groups`]) when some robot is zoned, else empty: computed
/// once per check, only when a plan rejects a soft-window item.
pub(super) fn groups(ctx: &Ctx<'_>) -> Vec<RobotIdx> {
    if ctx.sc.has_zones() {
        zone_groups(ctx.sc)
    } else {
        Vec::new()
    }
}

/// Whether item `m` is provably unservable in the plan's setting (see the module doc);
/// `groups` from [`groups`].
pub(super) fn provably_unservable(ctx: &Ctx<'_>, groups: &[RobotIdx], m: ItemIdx) -> bool {
    let sc = ctx.sc;
    let it = &sc.items[m];
    let fits = |r: usize| sc.robots[r].capacity >= it.size;
    if !(0..sc.robots.len()).any(fits) {
        return true;
    }
    if sc.has_zones() && !can_bridge(sc, groups, it.pickup, it.dropoff) {
        return true;
    }
    if ctx.transfers {
        return false;
    }
    let alone = |r: usize| {
        fits(r)
            && ctx
                .zones
                .leg(sc, r, sc.robots[r].start, it.pickup)
                .is_finite()
            && ctx.zones.leg(sc, r, it.pickup, it.dropoff).is_finite()
    };
    !(0..sc.robots.len()).any(alone)
}

/// A plan checked as made without transfers has no hand-over.
pub(super) fn check_no_transfers(ctx: &mut Ctx<'_>, runs: &[Run<'_>]) {
    if ctx.transfers {
        return;
    }
    for run in runs {
        for a in &run.acts {
            if matches!(
                a.kind,
                ActionKindWire::TransferSend | ActionKindWire::TransferReceive
            ) {
                let why = "a hand-over in a plan checked as made without transfers".to_string();
                ctx.at(Rule::TransferMatch, run, a, why);
            }
        }
    }
}
