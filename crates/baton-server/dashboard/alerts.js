// The operator's alerts: a robot dead, an item lost, a delivery late, a robot delayed past its
// threshold, the server out of reach. Each is one entry, keyed by what it is about, raised by
// an event (or the page's own connection), acknowledged once, and cleared when what caused it
// is over (the robot back, the connection back). An alert nothing can resolve (a lost item, a
// late delivery) is cleared by acknowledging it.

import { clockText } from './state.js';
import { esc } from './lists.js';

// How each kind reads, and whether something other than a person can resolve it.
const KINDS = {
  dead: { label: 'robot dead', resolvable: true },
  delayed: { label: 'robot delayed', resolvable: true },
  lost: { label: 'item lost', resolvable: false },
  late: { label: 'delivery late', resolvable: false },
  connection: { label: 'connection lost', resolvable: true },
};

export class Alerts {
  // `list` is the <ul> the alerts go in, `count` the element that shows how many are open.
  constructor(list, count) {
    this.list = list;
    this.count = count;
    this.items = new Map(); // key -> {key, kind, subject, text, time, acked}
    this.onChange = () => {};
    list.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-ack]');
      if (b) this.ack(b.getAttribute('data-ack'));
    });
  }

  raise(kind, subject, text, time) {
    const key = `${kind}:${subject}`;
    const old = this.items.get(key);
    this.items.set(key, { key, kind, subject, text, time, acked: old ? old.acked && old.text === text : false });
    this.render();
  }

  // What caused the alert is over: it leaves the list, acknowledged or not.
  resolve(kind, subject) {
    if (this.items.delete(`${kind}:${subject}`)) this.render();
  }

  ack(key) {
    const a = this.items.get(key);
    if (!a) return;
    if (KINDS[a.kind].resolvable) a.acked = true;
    else this.items.delete(key);
    this.render();
  }

  clear() {
    this.items.clear();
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
      case 'item_delivered':
        // Doing its work again: no longer delayed.
        if (r) this.resolve('delayed', r);
        if (ev.kind === 'item_delivered' && ev.detail) this.raise('late', ev.item, `${ev.item} delivered ${ev.detail}`, ev.time);
        break;
      case 'item_lost':
        this.raise('lost', ev.item, `${ev.item} lost: ${ev.detail || 'aboard a robot that died'}`, ev.time);
        break;
      case 'request_late':
        this.raise('late', ev.item, `${ev.item} running late: ${ev.detail || 'expected after its window'}`, ev.time);
        break;
      default:
        break;
    }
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

  // How many are open, how many of them not yet acknowledged.
  counts() {
    const all = [...this.items.values()];
    return { open: all.length, fresh: all.filter((a) => !a.acked).length };
  }

  render() {
    const all = [...this.items.values()].sort((a, b) => Number(a.acked) - Number(b.acked) || b.time - a.time);
    this.list.innerHTML = all.map((a) => {
      const button = a.acked ? '<span class="muted">acknowledged</span>'
        : `<button type="button" data-ack="${esc(a.key)}" aria-label="Acknowledge: ${esc(a.text)}">Acknowledge</button>`;
      return `<li class="alert al-${esc(a.kind)}${a.acked ? ' acked' : ''}" data-key="${esc(a.key)}">` +
        `<span class="when">${esc(clockText(a.time))}</span> <strong>${esc(KINDS[a.kind].label)}</strong> ${esc(a.text)} ${button}</li>`;
    }).join('');
    const { open, fresh } = this.counts();
    this.count.textContent = open === 0 ? 'none' : `${open} open, ${fresh} new`;
    this.count.dataset.fresh = String(fresh);
    this.onChange(open, fresh);
  }
}
