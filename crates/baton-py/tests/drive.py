"""A fault-free execution simulator written in Python over `baton.OnlinePlanner`.

It follows the rules of the Rust simulator (crates/baton-sim/src/sim.rs) step for step:
requests reach the planner at their release times; robots drive their next action's location
hop by hop along shortest paths, wait there for the planned time (a hand-over for its partner
too) and act; every robot reports at each tick and whenever it begins an action. Its history
must therefore be `baton simulate`'s, byte for byte: the test that the online planner in Python
is the library's, one call for one call.
"""

import math

import baton

EPS = 1e-9
TRANSFERS = ("transfer_send", "transfer_receive")
PERFORMED = ("retrieve", "deliver", "transfer_send", "transfer_receive", "return")


def _entry(kind, item, partner, location, time, duration, action_id=None, carried=False):
    e = {"kind": kind, "item": item, "partner": partner, "location": location,
         "time": time, "duration": duration, "carried": carried}
    if action_id is not None:
        e["id"] = action_id
    return e


class _Bot:
    def __init__(self, robot):
        start = robot["start"]
        t0 = float(robot.get("available_from") or 0.0)
        self.id = robot["id"]
        self.end = robot.get("end")
        self.node = start
        self.moving = None          # (next node, arrival time)
        self.busy_until = t0
        self.hist = [_entry("start", None, None, start, t0, 0.0)]
        self.holding = list(robot.get("carrying") or [])
        self.unreported = []
        self.wake = t0
        self.leg_from = start
        self.leg_target = None      # the location it is driving to, if any
        self.finished = None
        self.waiting_for = None
        for item in self.holding:
            self.hist.append(_entry("retrieve", item, None, start, t0, 0.0, carried=True))


class Drive:
    """One run of `scenario` (a baton.Scenario) online, with `report_interval` ticks."""

    def __init__(self, scenario, transfers=True, report_interval=1.0):
        self.scenario = scenario
        self.doc = scenario.to_dict()
        self.interval = report_interval
        self.planner = baton.OnlinePlanner(scenario, transfers, plan_items=False)
        self.bots = [_Bot(r) for r in self.doc["robots"]]
        carried = {m for r in self.doc["robots"] for m in (r.get("carrying") or [])}
        self.known = [it["id"] in carried for it in self.doc["items"]]
        self.answers = []

    # -- the planner's view -------------------------------------------------------------
    def _plan(self, r):
        return self.planner.plan_of(self.bots[r].id)

    def _next_action(self, r):
        plan, b = self._plan(r), self.bots[r]
        for i in range(1, len(plan)):
            a = plan[i]
            if not a["carried"] and a["id"] not in b.unreported:
                if a["kind"] == "end" and (a["location"] is None or a["location"] == b.node):
                    return None
                return i
        return None

    def _index(self, robot_id):
        return next(i for i, b in enumerate(self.bots) if b.id == robot_id)

    # -- reports --------------------------------------------------------------------------
    def _state(self, r, now):
        b = self.bots[r]
        at, ready = b.moving if b.moving is not None else (b.node, b.busy_until)
        done, b.unreported = b.unreported, []
        return {"robot": b.id, "at": at, "ready_at": max(ready, now), "done": done}

    def _report(self, now, robots):
        states = [self._state(r, now) for r in robots]
        events = self.planner.advance(now, states)
        if any(e["event"] == "revised" for e in events):
            self._wake_all(now)

    def _wake_all(self, now):
        for b in self.bots:
            if b.moving is None:
                b.wake = min(b.wake, max(now, b.busy_until))

    # -- the run --------------------------------------------------------------------------
    def _all_done(self):
        for m, it in enumerate(self.doc["items"]):
            if not self.known[m]:
                return False
            if self.planner.item_state(it["id"])["state"] in ("planned", "held"):
                return False
        return all(
            b.finished is not None and b.moving is None and self._next_action(r) is None
            for r, b in enumerate(self.bots)
        )

    def run(self, max_steps=1_000_000):
        items = self.doc["items"]
        ext = sorted(
            ((max(float(it.get("release") or 0.0), 0.0), m)
             for m, it in enumerate(items) if not self.known[m]),
            key=lambda e: e[0],
        )
        next_ext, next_tick, now = 0, self.interval, 0.0
        for _ in range(max_steps):
            t_bot = min((b.wake for b in self.bots), default=math.inf)
            t_ext = ext[next_ext][0] if next_ext < len(ext) else math.inf
            if next_ext >= len(ext) and self._all_done():
                return self.history()
            now = max(min(t_bot, t_ext, next_tick), now)
            while next_ext < len(ext) and ext[next_ext][0] <= now:
                m = ext[next_ext][1]
                next_ext += 1
                self._report(now, range(len(self.bots)))
                self.answers.append(self.planner.request(items[m]))
                self.known[m] = True
                self._wake_all(now)
            if next_tick <= now:
                next_tick = now + self.interval
                self._report(now, range(len(self.bots)))
            self._step_bots(now)
        raise AssertionError("the drive did not finish")

    def _step_bots(self, now):
        for _ in range(10_000):
            due = [r for r, b in enumerate(self.bots) if b.wake <= now + EPS]
            if not due:
                return
            for r in due:
                self._step(r, now)

    def _step(self, r, now):
        b = self.bots[r]
        b.wake = math.inf
        if b.moving is not None:
            nxt, arr = b.moving
            if arr > now + EPS:
                b.wake = arr
                return
            b.node, b.moving = nxt, None
        if b.busy_until > now + EPS:
            b.wake = b.busy_until
            return
        i = self._next_action(r)
        if i is None:
            if b.finished is None:
                b.finished = now
            return
        b.finished = None
        a = self._plan(r)[i]
        if a["location"] is not None and a["location"] != b.node:
            self._drive(r, a["location"], now)
            return
        if a["kind"] == "end":
            b.finished = now
            return
        if now + EPS < a["time"]:
            b.wake = a["time"]
            return
        if a["kind"] in TRANSFERS:
            p = self._index(a["partner"])
            if not self._partner_ready(p, a["link"], b.node, now):
                b.waiting_for = p
                return
            pa = next(x for x in self._plan(p) if x["link"] == a["link"])
            self._perform(r, a, now)
            self._perform(p, pa, now)
            b.waiting_for = self.bots[p].waiting_for = None
            self._report(now, [r, p])
        else:
            self._perform(r, a, now)
            self._report(now, [r])
        for q in self.bots:
            if q.waiting_for == r:
                q.waiting_for, q.wake = None, now
        b.wake = max(b.busy_until, now)

    def _drive(self, r, target, now):
        b = self.bots[r]
        path = self.planner.path(b.node, target)
        if len(path) < 2:
            return  # unreachable now: wait for a replan
        hop = path[1]
        if b.leg_target != target and b.leg_from != b.node:
            b.hist.append(_entry("visit", None, None, b.node, now, 0.0))
            b.leg_from = b.node
        b.leg_target = target
        arrival = now + self.planner.travel_time(b.id, b.node, hop)
        b.moving, b.wake = (hop, arrival), arrival

    def _partner_ready(self, p, link, node, now):
        b = self.bots[p]
        if b.node != node or b.busy_until > now + EPS:
            return False
        if b.moving is not None and b.moving[1] > now + EPS:
            return False
        i = self._next_action(p)
        if i is None:
            return False
        pa = self._plan(p)[i]
        return pa["link"] == link and pa["kind"] in TRANSFERS

    def _perform(self, r, a, now):
        if a["kind"] not in PERFORMED:
            return
        b = self.bots[r]
        b.hist.append(_entry(a["kind"], a["item"], a["partner"], a["location"], now,
                             a["duration"], action_id=a["id"]))
        b.busy_until = now + a["duration"]
        b.leg_from, b.leg_target = b.node, None
        b.unreported.append(a["id"])
        if a["item"] is not None:
            if a["kind"] in ("retrieve", "transfer_receive"):
                b.holding.append(a["item"])
            else:
                b.holding = [h for h in b.holding if h != a["item"]]

    def history(self):
        """The executed history as a baton.Plan (totals recomputed as the simulator does)."""
        robots = []
        for b in self.bots:
            actions = list(b.hist)
            last = actions[-1]["time"] + actions[-1]["duration"] if actions else 0.0
            t = last if b.finished is None else max(b.finished, last)
            actions.append(_entry("end", None, None, b.end, t, 0.0))
            robots.append({"id": b.id, "actions": actions})
        rejected = [it["id"] for m, it in enumerate(self.doc["items"])
                    if self.known[m] and self.planner.item_state(it["id"])["state"] == "rejected"]
        plan = {"format": "baton-plan/1", "robots": robots, "rejected": rejected}
        return baton.summarize(self.scenario, plan)
