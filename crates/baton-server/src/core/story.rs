//! Each request's story: the events that named it, kept with the request (not only in the
//! event stream's recent memory), each with where its robot was and the step in words, for
//! `GET /api/v1/requests/{id}/story` and the dashboard's request detail.

use super::{parse_item_id, Applied, Core};
use crate::wire::{EventView, RequestStory, StoryStep};
use baton::model::ItemIdx;

/// Steps kept per request: a request's life is a handful of events (accepted, picked up,
/// handed over a few times, late, delivered); a request re-planned without end keeps its
/// first steps.
pub(super) const STORY_KEEP: usize = 64;

impl Core {
    /// Adds the events of an applied op that name a request to that request's story.
    pub(super) fn note_stories(&mut self, out: &Applied) {
        for ev in &out.events {
            let Some(m) = ev.item.as_deref().and_then(parse_item_id) else {
                continue;
            };
            if m >= self.reqs.len() || self.reqs[m].story.len() >= STORY_KEEP {
                continue;
            }
            let step = self.step_of(m, ev);
            self.reqs[m].story.push(step);
        }
    }

    /// Request `m`'s story (see the module docs).
    pub fn story(&self, m: ItemIdx) -> RequestStory {
        RequestStory {
            request: self.request_view(m),
            steps: self.reqs[m].story.clone(),
        }
    }

    /// A step's place and time: where and when the action behind it happened, when a report
    /// of this op began one (a report of several actions comes from one place at one time);
    /// otherwise where its robot is, at the event's time.
    fn step_of(&self, m: ItemIdx, ev: &EventView) -> StoryStep {
        let item_event = ev.kind.starts_with("item_") && ev.kind != "item_lost";
        let acted = self.action_behind(&ev.kind, m);
        let place = match acted {
            Some((place, _)) => place.map(|n| self.base.name(n)),
            None => ev
                .robot
                .as_deref()
                .and_then(|id| self.robot_index(id))
                .and_then(|r| self.bots[r].at)
                .map(|(n, _)| self.base.name(n))
                .filter(|_| item_event),
        };
        StoryStep {
            seq: ev.seq,
            time: acted.map_or(ev.time, |(_, time)| time),
            kind: ev.kind.clone(),
            robot: ev.robot.clone(),
            to_robot: ev.to_robot.clone(),
            text: self.step_text(m, ev, place.as_deref()),
            place,
        }
    }

    /// The step in words, without its time (the reader says the time in their own zone).
    fn step_text(&self, m: ItemIdx, ev: &EventView, place: Option<&str>) -> String {
        let robot = ev.robot.as_deref().unwrap_or("a robot");
        let at = place.map(|p| format!(" at {p}")).unwrap_or_default();
        let detail = ev.detail.as_deref().unwrap_or("");
        match ev.kind.as_str() {
            "request_accepted" => {
                let robots = &self.reqs[m].answer.robots;
                if robots.is_empty() {
                    "accepted".to_string()
                } else {
                    format!("accepted: {} will carry it", robots.join(" then "))
                }
            }
            "request_rejected" => format!("refused: {detail}"),
            "request_cancelled" => "cancelled".to_string(),
            "request_dropped" => format!("dropped: {detail}"),
            "request_late" => format!("running late: {detail}"),
            "item_picked_up" => format!("picked up by {robot}{at}"),
            "item_transferred" => {
                let to = ev.to_robot.as_deref().unwrap_or("another robot");
                format!("handed over by {robot} to {to}{at}")
            }
            "item_delivered" if detail.is_empty() => format!("delivered by {robot}{at}, on time"),
            "item_delivered" => format!("delivered by {robot}{at}, {detail}"),
            "item_returned" => format!("taken back{at} by {robot}"),
            "item_lost" => format!("lost: {detail}"),
            other => other.replace('_', " "),
        }
    }
}
