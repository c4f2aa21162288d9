//! How far each robot is behind what its plan promised: the online planner's delay detection.
//!
//! A robot is *delayed* when the earliest it can begin its next action is more than
//! [`super::PlannerConfig::delay_threshold`] later than the plan promised. Comparing each report
//! with the plan as refreshed by the report before it would miss a robot that falls behind a
//! little at a time (a robot that stands still but heartbeats every second is, at each report,
//! only a second behind the last one), so lateness is *carried* from report to report:
//!
//! - At each report of robot r, with N its next action after the report: `own` is the earliest
//!   r can begin N on its own (its reported ready time, then the last fixed action's duration
//!   and the drive to N; no waits), and `fair` what the plan promised for N: N's planned time
//!   before the report, but never earlier than r could have done it once it was told — N's
//!   drive after the time N was planned ([`Lateness::note_ids`]) or after r's baseline (a
//!   restart or a declared delay), whichever is later. The carried lateness becomes
//!   `max(0, carried + own − fair)`: being behind adds, being ahead (slack before a window
//!   opens, or a partner's arrival) absorbs.
//! - Between r's reports (a tick, or another robot's report) r's lateness is estimated the same
//!   way with r unable to begin anything before now, without carrying the estimate, so a robot
//!   that falls silent mid-plan, or never starts on work it was given, is found too.
//! - A robot standing at a hand-over with the hand-over next is waiting for its partner, not
//!   late: its lateness is not counted there (the partner's is).
//! - Replanning never counts: plans made or changed by a request, a cancellation or a re-plan
//!   set new planned times, and only what the robot's own progress adds is carried.
//!
//! Once a robot is declared delayed (its unheld items re-planned), the planner resumes after
//! an outage ([`super::Planner::resume`]) or the robot is reachable again after being marked
//! unreachable ([`super::Planner::set_unreachable`]; while marked it is not judged at all), its
//! carried lateness is cleared and its baseline set to that moment: it is judged again only on
//! time that passes afterwards.

use crate::model::RobotIdx;
use crate::schedule::ActionId;
use crate::units::Time;

/// Lateness carried per robot, with the times action ids were made (see the module docs).
#[derive(Clone, Debug, Default)]
pub(crate) struct Lateness {
    carried: Vec<Time>,
    baseline: Vec<Time>,
    /// `(first, t)`, ascending in `first`: ids from `first` on were made at `t` or later.
    made: Vec<(ActionId, Time)>,
    next_id: ActionId,
}

impl Lateness {
    /// No robot late; ids below `next_id` made at `now`.
    pub(crate) fn new(robots: usize, now: Time, next_id: ActionId) -> Lateness {
        Lateness {
            carried: vec![Time::ZERO; robots],
            baseline: vec![now; robots],
            made: vec![(0, now)],
            next_id,
        }
    }

    /// A robot joins at `now`.
    pub(crate) fn add_robot(&mut self, now: Time) {
        self.carried.push(Time::ZERO);
        self.baseline.push(now);
    }

    /// Notes that the ids from the last call's `next_id` up to `next_id` were made at `now`.
    pub(crate) fn note_ids(&mut self, next_id: ActionId, now: Time) {
        if next_id > self.next_id {
            self.made.push((self.next_id, now));
            self.next_id = next_id;
        }
    }

    /// When action `id` was planned (at the latest: an id is made once and never reused).
    pub(crate) fn made_at(&self, id: ActionId) -> Time {
        let k = self.made.partition_point(|&(first, _)| first <= id);
        self.made[k.saturating_sub(1)].1
    }

    /// What the plan fairly promised for robot `r`'s next action `id`, planned at `planned`,
    /// which the robot reaches `drive` after it is free (see the module docs).
    pub(crate) fn fair(&self, r: RobotIdx, id: ActionId, planned: Time, drive: Time) -> Time {
        let told = self.made_at(id).max(self.baseline[r]);
        planned.max(told + drive)
    }

    /// A report: `own` against `fair` adds to (or absorbs) the carried lateness, returned.
    pub(crate) fn report(&mut self, r: RobotIdx, own: Time, fair: Time) -> Time {
        let c = (self.carried[r] + own - fair).max(Time::ZERO);
        self.carried[r] = c;
        c
    }

    /// Lateness between reports: the carried lateness plus what `own` adds now, not kept.
    pub(crate) fn estimate(&self, r: RobotIdx, own: Time, fair: Time) -> Time {
        self.carried[r] + (own - fair).max(Time::ZERO)
    }

    /// Robot `r` is judged afresh from `now` on (a declared delay, a resume).
    pub(crate) fn excuse(&mut self, r: RobotIdx, now: Time) {
        self.carried[r] = Time::ZERO;
        self.baseline[r] = self.baseline[r].max(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_remember_when_they_were_made() {
        let mut l = Lateness::new(1, Time(0.0), 5);
        l.note_ids(9, Time(10.0));
        l.note_ids(9, Time(20.0)); // nothing new
        l.note_ids(12, Time(30.0));
        assert_eq!(l.made_at(3), Time(0.0));
        assert_eq!(l.made_at(5), Time(10.0));
        assert_eq!(l.made_at(8), Time(10.0));
        assert_eq!(l.made_at(9), Time(30.0));
        assert_eq!(l.made_at(11), Time(30.0));
    }

    #[test]
    fn small_slips_add_up_and_slack_absorbs_them() {
        let mut l = Lateness::new(1, Time(0.0), 0);
        // Standing still: each report one second behind the plan refreshed at the last one.
        for k in 1..=40 {
            let c = l.report(0, Time(f64::from(k) + 5.0), Time(f64::from(k) + 4.0));
            assert_eq!(c, Time(f64::from(k)));
        }
        // Ahead of a later promise (a window that opens later): the lateness is absorbed.
        assert_eq!(l.report(0, Time(100.0), Time(200.0)), Time::ZERO);
    }

    #[test]
    fn work_given_late_is_judged_from_when_it_was_given() {
        let mut l = Lateness::new(1, Time(0.0), 0);
        // Action 0 planned at time 0 from a Start that was 50 s stale: planned for 10, drive 10.
        l.note_ids(1, Time(50.0));
        assert_eq!(l.fair(0, 0, Time(10.0), Time(10.0)), Time(60.0));
        // After a delay is declared at 300, nothing counts before 300.
        l.excuse(0, Time(300.0));
        assert_eq!(l.fair(0, 0, Time(10.0), Time(10.0)), Time(310.0));
        assert_eq!(l.estimate(0, Time(320.0), Time(310.0)), Time(10.0));
    }
}
