// The operator's alerts: a robot dead, an item lost, a delivery late, a robot delayed past its
// threshold, the server out of reach. Each is one entry, keyed by what it is about (one per
// robot, per item, per late delivery), raised by an event (or the page's own connection),
// acknowledged once, and cleared when what caused it is over (the robot back, the connection
// back, a late request on time again or settled). An alert nothing can resolve (a lost item, a
// late delivery that happened) is cleared by acknowledging it.
//
// So that a flood (fifty late deliveries after a robot died) is not fifty lines, the alerts of
// a kind are shown as one line when there are more than a few of them: how many, which, and
// one button that acknowledges them all. An item's lateness acknowledged stays acknowledged,
// even if it is on time again and then late again.

import { clockText } from './state.js';
import { esc } from './lists.js';

// How each kind reads, and whether something other than a person can resolve it.
const KINDS = {
  dead: { label: 'robot dead', many: 'robots dead', resolvable: true },
  delayed: { label: 'robot delayed', many: 'robots delayed', resolvable: true },
  lost: { label: 'item lost', many: 'items lost', resolvable: false },
  late: { label: 'delivery late', many: 'deliveries late', resolvable: true },
  connection: { label: 'connection lost', many: 'connections lost', resolvable: true },
};
// More alerts of one kind than this are shown as one line.
const GROUP_OVER = 3;
// A grouped line names at most this many subjects.
const NAMED = 6;
const LIVE = new Set(['planned', 'picked_up']);

export class Alerts {
  // `list` is the <ul> the alerts go in, `count` the element that shows how many are open.
  constructor(list, count) {
    this.list = list;
    this.count = count;
    this.items = new Map(); // key -> {key, kind, subject, text, time, acked, over}
    this.ackedLate = new Set(); // items whose lateness was acknowledged
    this.raised = []; // {key, at: Date.now()} of each new alert, the last 200 (tests read it)
    this.onChange = () => {};
    list.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-ack]');
      if (b) this.ack(b.getAttribute('data-ack'));
    });
  }

  // Raises (or updates) the alert about `subject`; one acknowledged stays acknowledged.
  // `over`: what it is about has happened and nothing will resolve it (a late delivery made).
  raise(kind, subject, text, time, over = false) {
    const key = `${kind}:${subject}`;
    const old = this.items.get(key);
    const acked = old ? old.acked : kind === 'late' && this.ackedLate.has(subject);
    if (old && old.text === text && old.over === over) return;
    if (!old) {
      this.raised.push({ key, at: Date.now() });
      if (this.raised.length > 200) this.raised.shift();
    }
    this.items.set(key, { key, kind, subject, text, time: old ? old.time : time, acked, over });
    this.render();
  }

  // What caused the alert is over: it leaves the list, acknowledged or not.
  resolve(kind, subject) {
    if (this.items.delete(`${kind}:${subject}`)) this.render();
  }

  // Acknowledges alert `key`, or every alert of a kind (`group:kind`).
  ack(key) {
    const group = key.startsWith('group:') ? key.slice(6) : null;
    const keys = group ? [...this.items.values()].filter((a) => a.kind === group).map((a) => a.key) : [key];
    for (const k of keys) this.ackOne(k);
    this.render();
  }

  ackOne(key) {
    const a = this.items.get(key);
    if (!a) return;
    if (a.kind === 'late') this.ackedLate.add(a.subject);
    if (KINDS[a.kind].resolvable && !a.over) a.acked = true;
    else this.items.delete(key);
  }

  clear() {
    this.items.clear();
    this.ackedLate.clear();
    this.render();
  }

  // An event from the stream, live (not the backlog): the alerts it raises or resolves.
  applyEvent(ev) {
    const r = ev.robot;
    switch (ev.kind) {
      case 'robot_dead':
        this.raise('dead', r, `${r} is dead: what it held is lost, its other work re-planned`, ev.time);
        this.resolve('delayed', r);
        break;
      case 'robot_back':
        this.resolve('dead', r);
        this.resolve('delayed', r);
        break;
      case 'robot_delayed':
        this.raise('delayed', r, `${r} is late on its plan, past the delay threshold: its work not yet aboard is re-planned`, ev.time);
        break;
      case 'item_picked_up':
      case 'item_transferred':
        // Doing its work again: no longer delayed.
        if (r) this.resolve('delayed', r);
        break;
      case 'item_delivered':
        if (r) this.resolve('delayed', r);
        this.delivered(ev.item, ev.detail, ev.time);
        break;
      case 'item_lost':
        this.resolve('late', ev.item);
        this.raise('lost', ev.item, `${ev.item} lost: ${ev.detail || 'aboard a robot that died'}`, ev.time);
        break;
      case 'request_late':
        this.raise('late', ev.item, `${ev.item} running late: ${ev.detail || 'expected after its window'}`, ev.time);
        break;
      case 'request_cancelled':
      case 'request_dropped':
      case 'item_returned':
        this.resolve('late', ev.item);
        break;
      default:
        break;
    }
  }

  // Item `item` delivered (`late` the event's detail when it was late): on time, its late
  // alert is resolved; late, the alert says so and stays until acknowledged (unless its
  // lateness was acknowledged already: nothing more to do).
  delivered(item, late, time) {
    const key = `late:${item}`;
    if (!late || this.ackedLate.has(item) || this.items.get(key)?.acked) {
      this.resolve('late', item);
      return;
    }
    this.raise('late', item, `${item} delivered ${late}`, time, true);
  }

  // The robots as the server lists them: a dead alert for each dead robot, none for the others
  // (a death or a return the page missed, e.g. while reconnecting).
  syncRobots(robots, now) {
    for (const r of robots.values()) {
      const key = `dead:${r.id}`;
      if (r.status === 'dead' && !this.items.has(key)) this.raise('dead', r.id, `${r.id} is dead`, now);
      if (r.status !== 'dead' && this.items.has(key)) this.resolve('dead', r.id);
    }
  }

  // The requests as the server lists them: a late alert whose request is on time again, or
  // settled (cancelled, dropped, lost, delivered while the page was not looking) is resolved.
  syncRequests(requests) {
    let changed = false;
    for (const a of [...this.items.values()]) {
      if (a.kind !== 'late' || a.over) continue;
      const q = requests.get(a.subject);
      if (!q) continue;
      const late = q.delivery_time != null && q.delivery_time > q.latest + 0.05;
      if (LIVE.has(q.status) && late) continue;
      if (q.status === 'delivered' && late && !a.acked) {
        a.over = true;
        a.text = `${a.subject} delivered late`;
      } else {
        this.items.delete(a.key);
      }
      changed = true;
    }
    if (changed) this.render();
  }

  // How many are open, how many of them not yet acknowledged, and how many lines show them.
  counts() {
    const all = [...this.items.values()];
    return { open: all.length, fresh: all.filter((a) => !a.acked).length, lines: this.lines().length };
  }

  // The lines shown: each alert, or one line for the alerts of a kind when there are many;
  // those not acknowledged first, newest first.
  lines() {
    const byKind = new Map();
    for (const a of this.items.values()) {
      if (!byKind.has(a.kind)) byKind.set(a.kind, []);
      byKind.get(a.kind).push(a);
    }
    const out = [];
    for (const [kind, list] of byKind) {
      if (list.length <= GROUP_OVER) {
        out.push(...list);
        continue;
      }
      list.sort((a, b) => b.time - a.time);
      const fresh = list.filter((a) => !a.acked).length;
      const names = list.slice(0, NAMED).map((a) => a.subject).join(', ');
      const more = list.length > NAMED ? ` and ${list.length - NAMED} more` : '';
      out.push({
        key: `group:${kind}`, kind, group: list.length, time: list[0].time, acked: fresh === 0,
        text: `${list.length} ${KINDS[kind].many}${fresh && fresh < list.length ? ` (${fresh} new)` : ''}: ${names}${more}`,
      });
    }
    return out.sort((a, b) => Number(a.acked) - Number(b.acked) || b.time - a.time);
  }

  render() {
    const lines = this.lines();
    this.list.innerHTML = lines.map((a) => {
      const label = a.group ? `Acknowledge all ${a.group}` : 'Acknowledge';
      const button = a.acked ? '<span class="muted">acknowledged</span>'
        : `<button type="button" data-ack="${esc(a.key)}" aria-label="${esc(label)}: ${esc(a.text)}">${esc(label)}</button>`;
      const head = a.group ? '' : `<strong>${esc(KINDS[a.kind].label)}</strong> `;
      return `<li class="alert al-${esc(a.kind)}${a.acked ? ' acked' : ''}${a.group ? ' group' : ''}" data-key="${esc(a.key)}">` +
        `<span class="when">${esc(clockText(a.time))}</span> ${head}${esc(a.text)} ${button}</li>`;
    }).join('');
    const { open, fresh } = this.counts();
    const shown = lines.length < open ? ` (in ${lines.length} line${lines.length === 1 ? '' : 's'})` : '';
    this.count.textContent = open === 0 ? 'none' : `${open} open, ${fresh} new${shown}`;
    this.count.dataset.fresh = String(fresh);
    this.onChange(open, fresh);
  }
}
