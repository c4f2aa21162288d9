// The page's model of the fleet: the map, robots, plans, requests, and what the event stream
// told us happened (for the timelines and the log). Snapshots from the API replace parts of it;
// events patch it at once, so the page shows a change before the next snapshot arrives.

import { layout, path } from './geometry.js';

// Statuses a request can be in, in the order they can follow one another: an event never moves
// a request back (a backlog event older than the snapshot changes nothing).
const RANK = { planned: 0, picked_up: 1, returning: 2, delivered: 3, cancelled: 3, lost: 3, rejected: 3 };
export const LOG_KEEP = 300;

export class Model {
  constructor() {
    this.layout = null;
    this.robots = new Map(); // id -> RobotView
    this.order = []; // robot ids in registration order
    this.plans = new Map(); // id -> PlanView
    this.routes = new Map(); // id -> {rev, mapRev, key, pts: [node index]} (cached polylines)
    this.requests = new Map(); // id -> RequestView
    this.log = []; // EventView, oldest first, at most LOG_KEEP
    this.marks = new Map(); // robot -> [{t, kind, item?, partner?}] from the event stream
    this.transfers = []; // {t, from, to, item} done
    this.clock = { epoch_unix: Date.now() / 1000, speedup: 1, now: 0 };
    this.lastSeq = 0;
    this.snapshotTime = -Infinity;
    this.snapshotSeq = 0; // events up to this one are in the last schedule snapshot
    this.backlogSeq = 0; // events up to this one were history when the page last reloaded
    this.statusSeq = new Map(); // robot -> the event that last set its status
    this.frozen = null; // server time the clock stopped at while the server is unreachable
  }

  // Server time now, from the clock's epoch and speed-up; while the server cannot be reached,
  // the time it was last heard from (the page does not count time it cannot see).
  now() {
    return this.frozen ?? this.timeAt(Date.now());
  }

  // Server time at wall-clock `ms` (milliseconds since the Unix epoch).
  timeAt(ms) {
    return (ms / 1000 - this.clock.epoch_unix) * this.clock.speedup;
  }

  // Stops the clock at server time `t` (null: runs again).
  freeze(t) {
    this.frozen = t;
  }

  setClock(c) {
    this.clock = c;
    setTimeBase(c);
  }

  setMap(view) {
    this.layout = layout(view);
    this.routes.clear();
  }

  // Robots as a snapshot lists them. `seq`: the snapshot reflects at least the events up to
  // it; a robot whose status an event after that set (dead, back) keeps that status, so a
  // snapshot read just before the event cannot undo it.
  setRobots(list, seq = Infinity) {
    for (const r of list) {
      const old = this.robots.get(r.id);
      if (old && (this.statusSeq.get(r.id) ?? 0) > seq) r.status = old.status;
      this.robots.set(r.id, r);
      if (!this.order.includes(r.id)) this.order.push(r.id);
    }
  }

  setSchedule(s) {
    for (const p of s.plans) {
      this.plans.set(p.robot, p);
      if (!this.order.includes(p.robot)) this.order.push(p.robot);
    }
    this.snapshotTime = Math.max(this.snapshotTime, s.now);
    this.snapshotSeq = Math.max(this.snapshotSeq, s.last_event || 0);
  }

  setRequests(list) {
    for (const q of list) this.requests.set(q.id, q);
  }

  // Replaces everything the server owns with a fresh set of snapshots (after a reconnect: the
  // server may have restarted, and its history since may differ from what this page saw).
  // `schedule.last_event` is the last event the snapshots reflect; the stream resumes from
  // the smaller of it and the last event seen, so an event id the server reuses after a
  // restart is not mistaken for one seen already. Returns the id to resume after.
  // The timelines' marks and the log are history and stay.
  resync({ clock, map, robots, schedule, requests }) {
    this.setClock(clock);
    this.frozen = null;
    if (map) this.setMap(map);
    this.robots = new Map();
    this.statusSeq = new Map();
    this.order = [];
    this.plans = new Map();
    this.setRobots(robots);
    this.snapshotTime = -Infinity;
    this.snapshotSeq = 0;
    this.setSchedule(schedule);
    this.requests = new Map();
    this.setRequests(requests);
    this.lastSeq = Math.min(this.lastSeq, this.snapshotSeq);
    this.backlogSeq = this.snapshotSeq;
    return this.lastSeq;
  }

  // The planned route of robot `id` as node indices (its node, then each action's location),
  // cached until its plan, its node or the map changes.
  route(id) {
    const L = this.layout;
    const p = this.plans.get(id);
    const r = this.robots.get(id);
    if (!L || !p || !r) return [];
    const key = `${p.revision}|${r.node}|${L.revision}|${p.actions.length}`;
    const c = this.routes.get(id);
    if (c && c.key === key) return c.pts;
    const stops = [];
    const here = L.index.get(r.node);
    if (here !== undefined) stops.push(here);
    if (p.alive && p.active !== false) {
      for (const a of p.actions) {
        if (a.kind === 'start' || a.location == null) continue;
        if (a.kind === 'end' && a === p.actions[p.actions.length - 1] && p.actions.length <= 2) continue;
        const i = L.index.get(a.location);
        if (i !== undefined && i !== stops[stops.length - 1]) stops.push(i);
      }
    }
    const pts = [];
    for (let k = 0; k < stops.length; k++) {
      if (k === 0) { pts.push(stops[0]); continue; }
      const seg = path(L, stops[k - 1], stops[k]);
      for (let j = 1; j < seg.length; j++) pts.push(seg[j]);
    }
    this.routes.set(id, { key, pts });
    return pts;
  }

  mark(robot, m) {
    if (!robot) return;
    let list = this.marks.get(robot);
    if (!list) this.marks.set(robot, (list = []));
    list.push(m);
    if (list.length > 400) list.splice(0, list.length - 400);
  }

  // Applies one event; returns what it changed: {request?: id, robots: [ids], map, timeline}.
  applyEvent(ev) {
    if (ev.seq <= this.lastSeq) return null; // seen already (a reconnect's backlog)
    this.lastSeq = ev.seq;
    this.log.push(ev);
    if (this.log.length > LOG_KEEP) this.log.splice(0, this.log.length - LOG_KEEP);
    // An event the last snapshot already reflects (the backlog on first connect, or one that
    // arrives after a snapshot read later) must not patch what the snapshot says.
    const fresh = ev.seq > this.snapshotSeq;
    const out = { request: null, robots: [], map: false, timeline: false, schedule: false, requests: false };
    const q = ev.item ? this.requests.get(ev.item) : null;
    if (!this.itemEvent(ev, q, fresh, out)) this.fleetEvent(ev, fresh, out);
    if (ev.robot) out.robots.push(ev.robot);
    if (q) out.request = q.id;
    return out;
  }

  // An event about a request or its item (`q` the request's view, if the page has it): its
  // status moved on (never back), its times, the marks it leaves on the timelines. Returns
  // whether it was one.
  itemEvent(ev, q, fresh, out) {
    const advance = (status) => {
      if (q && RANK[status] >= RANK[q.status]) q.status = status;
    };
    switch (ev.kind) {
      case 'request_accepted':
      case 'request_rejected':
        out.requests = true;
        out.schedule = true;
        return true;
      case 'request_cancelled':
        if (q && q.status !== 'picked_up') advance('cancelled');
        else if (q) advance('returning');
        out.schedule = true;
        return true;
      case 'item_picked_up':
        advance('picked_up');
        if (q && fresh) q.pickup_time = ev.time;
        this.mark(ev.robot, { t: ev.time, kind: 'retrieve', item: ev.item });
        out.timeline = true;
        return true;
      case 'item_transferred':
        if (q && fresh && q.status === 'picked_up') q.handovers = (q.handovers || 0) + 1;
        this.mark(ev.robot, { t: ev.time, kind: 'send', item: ev.item, partner: ev.to_robot });
        this.mark(ev.to_robot, { t: ev.time, kind: 'receive', item: ev.item, partner: ev.robot });
        this.transfers.push({ t: ev.time, from: ev.robot, to: ev.to_robot, item: ev.item });
        if (this.transfers.length > 2000) this.transfers.splice(0, 1000);
        out.timeline = true;
        out.robots.push(ev.to_robot);
        return true;
      case 'item_delivered':
        advance('delivered');
        if (q && fresh) q.delivery_time = ev.time;
        this.mark(ev.robot, { t: ev.time, kind: 'deliver', item: ev.item });
        out.timeline = true;
        return true;
      case 'item_returned':
        advance('cancelled');
        this.mark(ev.robot, { t: ev.time, kind: 'return', item: ev.item });
        out.timeline = true;
        return true;
      case 'item_lost':
        advance('lost');
        return true;
      case 'request_dropped':
        // An accepted request re-planning could no longer place: the server says rejected.
        advance('rejected');
        if (q && fresh && ev.detail) q.reason = ev.detail;
        out.schedule = true;
        return true;
      case 'request_late':
        // Still going, expected to miss its window: the request's reload brings the times.
        out.timeline = true;
        return true;
      default:
        return false;
    }
  }

  // An event about the fleet or the map: robots' states and marks, plans, edges.
  fleetEvent(ev, fresh, out) {
    switch (ev.kind) {
      case 'plan_revised':
        this.mark(ev.robot, { t: ev.time, kind: 'replan', revision: ev.revision });
        out.timeline = true;
        out.schedule = true;
        break;
      case 'robot_dead':
      case 'robot_back':
      case 'robot_delayed':
      case 'robot_decommissioned': {
        this.mark(ev.robot, { t: ev.time, kind: ev.kind.slice(6) });
        const r = this.robots.get(ev.robot);
        if (r && fresh && ev.kind !== 'robot_delayed') this.statusSeq.set(ev.robot, ev.seq);
        if (r && fresh) {
          if (ev.kind === 'robot_dead') r.status = 'dead';
          if (ev.kind === 'robot_back') r.status = 'working';
          if (ev.kind === 'robot_decommissioned') r.status = 'decommissioned';
        }
        const p = this.plans.get(ev.robot);
        if (p && fresh && ev.kind === 'robot_dead') {
          // Dead: no more work until the server says otherwise.
          p.alive = false;
          p.actions = p.actions.filter((a) => a.kind === 'start');
        }
        out.timeline = true;
        out.schedule = true;
        out.map = true;
        break;
      }
      case 'robot_paused':
      case 'robot_resumed': {
        // Paused by an operator: the plan stays, the robot begins nothing new until resumed.
        const on = ev.kind === 'robot_paused';
        const r = this.robots.get(ev.robot);
        if (r && fresh) r.paused = on;
        const p = this.plans.get(ev.robot);
        if (p && fresh) p.paused = on;
        out.schedule = true;
        break;
      }
      case 'robots_unreachable':
      case 'robots_reachable': {
        // The robots are named in the detail: "bot-1, bot-2".
        const reachable = ev.kind === 'robots_reachable';
        for (const id of String(ev.detail ?? '').split(',').map((s) => s.trim()).filter(Boolean)) {
          const r = this.robots.get(id);
          if (r && fresh) r.reachable = reachable;
          out.robots.push(id);
        }
        out.schedule = true;
        break;
      }
      case 'edge_blocked':
      case 'edge_reopened':
      case 'door_closed':
      case 'door_opened':
        out.map = true;
        out.schedule = true;
        break;
      case 'robot_registered':
        out.schedule = true;
        break;
      default:
        break;
    }
  }
}

// What a person reads for a request's state (durations in wall-clock time).
export function statusText(q) {
  switch (q.status) {
    case 'planned': {
      const late = (q.delivery_time ?? 0) - q.latest;
      return late > 0.05 ? `planned, late by ${span(late)}` : 'planned';
    }
    case 'picked_up':
      return q.handovers > 0 ? `handed over${q.handovers > 1 ? ` ×${q.handovers}` : ''}` : 'picked up';
    case 'delivered': {
      const late = (q.delivery_time ?? 0) - q.latest;
      return late > 0.05 ? `delivered late by ${span(late)}` : 'delivered on time';
    }
    case 'returning':
      return 'cancelled, returning';
    case 'rejected':
      // Accepted once, then dropped by re-planning (a map change, a robot lost): say so.
      return q.accepted ? `dropped${q.reason ? `: ${q.reason}` : ''}` : 'rejected';
    default:
      return q.status;
  }
}

// How server time maps to the wall clock (GET /api/v1/clock): server time t is Unix time
// epoch + t / speedup. Set from the clock snapshot; one page has one server.
const TIME = { epoch: Date.now() / 1000, speedup: 1 };
export function setTimeBase(clock) {
  if (!clock) return;
  if (isFinite(clock.epoch_unix)) TIME.epoch = clock.epoch_unix;
  if (isFinite(clock.speedup) && clock.speedup > 0) TIME.speedup = clock.speedup;
}

// A duration in wall-clock seconds, short: "45 s", "3 min 20 s", "1 h 5 min".
export function duration(s) {
  s = Math.max(0, Math.round(s));
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min${s % 60 ? ` ${s % 60} s` : ''}`;
  return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
}

// A span of server seconds as the wall-clock time it lasts (at ×5, 300 server s are 1 min).
export function span(serverSecs) {
  return duration(serverSecs / TIME.speedup);
}

const pad = (n) => String(n).padStart(2, '0');

// Server time `t` as a wall-clock time in the viewer's time zone, "14:03:21" (24-hour), with
// the day and month when it is not today.
export function clockText(t) {
  if (t == null || !isFinite(t)) return '—';
  const d = new Date((TIME.epoch + t / TIME.speedup) * 1000);
  const hms = `${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
  const today = new Date();
  if (d.getDate() === today.getDate() && d.getMonth() === today.getMonth()) return hms;
  return `${hms} on ${d.getDate()} ${MONTHS[d.getMonth()]}`;
}
const MONTHS = ['Jan', 'Feb', 'Mar', 'Apr', 'May', 'Jun', 'Jul', 'Aug', 'Sep', 'Oct', 'Nov', 'Dec'];

// A server time as the server counts it, h:mm:ss since its clock began (for tooltips).
export function serverText(t) {
  if (t == null || !isFinite(t)) return '—';
  t = Math.max(0, Math.round(t));
  const h = Math.floor(t / 3600);
  const m = Math.floor((t % 3600) / 60);
  const s = t % 60;
  return `${h}:${pad(m)}:${pad(s)}`;
}

// A stable colour per robot (golden-angle hues, none red: red means blocked or dead).
const COLOURS = [];
export function robotColour(i) {
  if (COLOURS[i]) return COLOURS[i];
  let hue = (210 + i * 137.508) % 360;
  if (hue > 335 || hue < 25) hue = (hue + 50) % 360;
  return (COLOURS[i] = `hsl(${hue.toFixed(0)} 70% 40%)`);
}
