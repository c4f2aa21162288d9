// The lists: requests (live status, cancel), robots (operator actions) and the event log.
// Each keeps one DOM row per entry, updated in place, so one event touches one row.

import { statusText, clockText, duration } from './state.js';

function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('data-')) e.setAttribute(k, v);
    else e[k] = v;
  }
  if (text !== undefined) e.textContent = text;
  return e;
}

const LIVE = new Set(['planned', 'picked_up', 'returning']);

export class RequestsTable {
  // onCancel(id) is called when a Cancel button is used.
  constructor(tbody, onCancel) {
    this.tbody = tbody;
    this.rows = new Map();
    this.onCancel = onCancel;
    tbody.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-cancel]');
      if (b) this.onCancel(b.getAttribute('data-cancel'));
    });
  }

  cells(q, now) {
    const late = q.status === 'delivered' && (q.delivery_time ?? 0) > q.latest + 0.05;
    const robots = q.robots && q.robots.length ? q.robots.join(' → ') : '—';
    const when = (t) => (t == null ? '—' : t > now ? `${clockText(t)} (in ${duration(t - now)})` : clockText(t));
    return {
      status: statusText(q),
      cls: `st-${q.status}${late ? ' late' : ''}`,
      robots,
      pickup: when(q.pickup_time),
      delivery: when(q.delivery_time),
      window: `${clockText(q.earliest)}–${clockText(q.latest)} ${q.window}`,
    };
  }

  row(q, now) {
    const tr = el('tr', { id: `req-${q.id}`, 'data-status': q.status });
    const c = this.cells(q, now);
    tr.append(
      el('th', { scope: 'row' }, q.id),
      el('td', {}, `${q.pickup} → ${q.dropoff}`),
      el('td', { class: 'window' }, c.window),
      el('td', { class: `status ${c.cls}` }, c.status),
      el('td', { class: 'robots' }, c.robots),
      el('td', { class: 'time pickup' }, c.pickup),
      el('td', { class: 'time delivery' }, c.delivery),
    );
    const act = el('td');
    if (LIVE.has(q.status) && q.status !== 'returning') {
      act.append(el('button', { type: 'button', 'data-cancel': q.id, 'aria-label': `Cancel request ${q.id}` }, 'Cancel'));
    }
    tr.append(act);
    tr._sig = JSON.stringify(c) + q.status;
    return tr;
  }

  // Re-renders one request's row in place (or adds it on top).
  update(q, now) {
    const old = this.rows.get(q.id);
    const tr = this.row(q, now);
    if (old && old._sig === tr._sig) return;
    if (old) old.replaceWith(tr);
    else this.tbody.prepend(tr);
    this.rows.set(q.id, tr);
  }

  // Renders every request, newest first.
  render(requests, now) {
    const frag = document.createDocumentFragment();
    this.rows.clear();
    const list = [...requests.values()].sort((a, b) => b.created - a.created || idNum(b.id) - idNum(a.id));
    for (const q of list) {
      const tr = this.row(q, now);
      this.rows.set(q.id, tr);
      frag.append(tr);
    }
    this.tbody.replaceChildren(frag);
  }
}

function idNum(id) {
  return parseInt(String(id).replace(/\D/g, ''), 10) || 0;
}

export class RobotsTable {
  constructor(tbody, onAction) {
    this.tbody = tbody;
    this.rows = new Map();
    this.operator = false;
    tbody.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-act]');
      if (b) onAction(b.getAttribute('data-act'), b.getAttribute('data-robot'));
    });
  }

  row(id, model) {
    const r = model.robots.get(id) || { id, status: '?', node: '?', held: [] };
    const p = model.plans.get(id);
    const work = p ? p.actions.filter((a) => a.kind !== 'start' && a.kind !== 'end') : [];
    const next = work[0];
    const tr = el('tr', { id: `robot-${id}`, 'data-status': r.status, 'data-planned': String(work.length) });
    tr.append(
      el('th', { scope: 'row' }, id),
      el('td', { class: `rstatus rs-${r.status}` }, r.status),
      el('td', {}, r.moving ? `${r.from} → ${r.node}` : r.node),
      el('td', { class: 'held' }, r.held && r.held.length ? r.held.join(', ') : '—'),
      el('td', { class: 'planned' }, String(work.length)),
      el('td', {}, next ? `${next.kind.replace('_', ' ')} ${next.item ?? ''} at ${next.location ?? '—'}` : '—'),
    );
    const act = el('td', { class: 'op-only' });
    if (this.operator && r.status !== 'dead' && r.status !== 'decommissioned') {
      act.append(
        el('button', { type: 'button', 'data-act': 'dead', 'data-robot': id, 'aria-label': `Mark ${id} dead` }, 'Mark dead'),
        el('button', { type: 'button', 'data-act': 'decommission', 'data-robot': id, 'aria-label': `Decommission ${id}` }, 'Decommission'),
      );
    } else if (this.operator && r.status === 'dead') {
      act.append(el('span', { class: 'muted' }, 'comes back when it reports'));
    }
    tr.append(act);
    tr._sig = tr.innerHTML;
    return tr;
  }

  update(id, model) {
    const old = this.rows.get(id);
    const tr = this.row(id, model);
    if (old && old._sig === tr._sig) return;
    if (old) old.replaceWith(tr);
    else this.tbody.append(tr);
    this.rows.set(id, tr);
  }

  render(model) {
    const frag = document.createDocumentFragment();
    this.rows.clear();
    for (const id of model.order) {
      const tr = this.row(id, model);
      this.rows.set(id, tr);
      frag.append(tr);
    }
    this.tbody.replaceChildren(frag);
  }
}

const WORDS = {
  request_accepted: 'accepted',
  request_rejected: 'rejected',
  request_cancelled: 'cancelled',
  plan_revised: 'plan revised',
  item_picked_up: 'picked up',
  item_transferred: 'handed over',
  item_delivered: 'delivered',
  item_returned: 'returned',
  item_lost: 'lost',
  robot_registered: 'robot joined',
  robot_decommissioned: 'decommissioned',
  robot_delayed: 'delayed',
  robot_dead: 'robot dead',
  robot_back: 'robot back',
  edge_blocked: 'edge blocked',
  edge_reopened: 'edge reopened',
};

export function eventText(e) {
  const who = [];
  if (e.item) who.push(e.item);
  if (e.robot) who.push(e.kind === 'item_transferred' ? `${e.robot} → ${e.to_robot}` : e.robot);
  const more = e.detail ? ` (${e.detail})` : '';
  const rev = e.revision ? ` r${e.revision}` : '';
  return `${clockText(e.time)}  ${WORDS[e.kind] || e.kind}  ${who.join(' ')}${rev}${more}`;
}

export class EventLog {
  constructor(list, keep = 200) {
    this.list = list;
    this.keep = keep;
    this.hideRevisions = false;
  }

  line(e) {
    return el('li', { class: `ev ev-${e.kind}`, 'data-kind': e.kind }, eventText(e));
  }

  add(e) {
    if (this.hideRevisions && e.kind === 'plan_revised') return;
    this.list.prepend(this.line(e));
    while (this.list.childElementCount > this.keep) this.list.lastElementChild.remove();
  }

  render(events) {
    const frag = document.createDocumentFragment();
    let n = 0;
    for (let i = events.length - 1; i >= 0 && n < this.keep; i--) {
      if (this.hideRevisions && events[i].kind === 'plan_revised') continue;
      frag.append(this.line(events[i]));
      n++;
    }
    this.list.replaceChildren(frag);
  }
}
