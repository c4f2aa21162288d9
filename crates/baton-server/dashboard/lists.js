// The lists: requests (live status, cancel), robots (operator actions) and the event log.
//
// Only the rows in view (and a few either side) exist in the DOM, built as one HTML string
// (every value escaped) and parsed once; spacer rows above and below stand for the rest. So
// drawing 240 requests costs what drawing 25 does, and one event re-makes one row.

import { statusText, clockText, duration } from './state.js';

const ESC = { '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' };
export function esc(s) {
  return String(s ?? '').replace(/[&<>"']/g, (c) => ESC[c]);
}

const ROW_PX = 27; // matches --row in style.css
const LOG_PX = 18; // matches --logrow in style.css
const LIVE = new Set(['planned', 'picked_up', 'returning']);

export class VirtualRows {
  // make(key) -> the row's HTML; rows have a fixed height `rowHeight` (CSS), which is what
  // makes the arithmetic exact. `cols` > 0 for table rows (the spacers span them).
  constructor(body, scroller, tag, rowHeight, cols, make) {
    this.body = body;
    this.scroller = scroller;
    this.tag = tag;
    this.h = rowHeight;
    this.spacer = cols ? `<tr class="spacer" aria-hidden="true"><td colspan="${cols}"></td></tr>` : `<li class="spacer" aria-hidden="true"></li>`;
    this.make = make;
    this.keys = [];
    this.shown = new Map(); // key -> {el, html}
    this.maxHeight = 352;
    // Scroll position and size are kept from events: reading them while drawing would force a
    // layout of the page in the middle of a redraw.
    this.scrollTop = 0;
    this.viewHeight = 400;
    let queued = false;
    scroller.addEventListener('scroll', () => {
      this.scrollTop = scroller.scrollTop;
      if (queued) return;
      queued = true;
      requestAnimationFrame(() => { queued = false; this.render(); });
    });
    new ResizeObserver((entries) => {
      for (const e of entries) this.viewHeight = e.contentRect.height || this.viewHeight;
    }).observe(scroller);
  }

  setKeys(keys) {
    this.keys = keys;
  }

  has(key) {
    return this.keys.includes(key);
  }

  // Builds the rows in view from scratch.
  render() {
    // The scroller's own height is fixed (CSS containment: what changes inside it never makes
    // the rest of the page lay out again); it fits the rows, up to its maximum.
    let view = this.viewHeight;
    if (this.maxHeight) {
      view = Math.min(this.maxHeight, (this.keys.length + 1) * this.h + 6);
      const fit = `${view}px`;
      if (this.scroller.style.height !== fit) this.scroller.style.height = fit;
    }
    // Laying out a row costs far more than building its HTML: only the rows in view, and one
    // either side (a sticky table header covers the first row in view).
    const first = Math.max(0, Math.floor(this.scrollTop / this.h) - 1);
    const last = Math.min(this.keys.length, Math.ceil((this.scrollTop + view) / this.h) + 1);
    const html = [];
    for (let i = first; i < last; i++) html.push(this.make(this.keys[i]));
    this.body.innerHTML = this.spacer + html.join('') + this.spacer;
    this.body.firstElementChild.style.height = `${first * this.h}px`;
    this.body.lastElementChild.style.height = `${(this.keys.length - last) * this.h}px`;
    this.shown = new Map();
    let e = this.body.firstElementChild.nextElementSibling;
    for (let i = first; i < last && e; i++, e = e.nextElementSibling) this.shown.set(this.keys[i], { el: e, html: html[i - first] });
  }

  // Re-makes one row if it is in view and changed.
  refresh(key) {
    const old = this.shown.get(key);
    if (!old) return;
    const html = this.make(key);
    if (html === old.html) return;
    const t = document.createElement('template');
    t.innerHTML = html;
    const e = t.content.firstElementChild;
    old.el.replaceWith(e);
    this.shown.set(key, { el: e, html });
  }
}

export class RequestsTable {
  // onCancel(id) is called when a Cancel button is used.
  constructor(tbody, scroller, onCancel) {
    this.requests = new Map();
    this.now = 0;
    this.virt = new VirtualRows(tbody, scroller, 'tr', ROW_PX, 8, (id) => this.row(this.requests.get(id), this.now));
    tbody.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-cancel]');
      if (b) onCancel(b.getAttribute('data-cancel'));
    });
  }

  row(q, now) {
    if (!q) return '';
    const late = q.status === 'delivered' && (q.delivery_time ?? 0) > q.latest + 0.05;
    const robots = q.robots && q.robots.length ? q.robots.join(' → ') : '—';
    const when = (t) => (t == null ? '—' : t > now ? `${clockText(t)} (in ${duration(t - now)})` : clockText(t));
    const cancel = LIVE.has(q.status) && q.status !== 'returning'
      ? `<button type="button" data-cancel="${esc(q.id)}" aria-label="Cancel request ${esc(q.id)}">Cancel</button>` : '';
    return `<tr id="req-${esc(q.id)}" data-status="${esc(q.status)}"><th scope="row">${esc(q.id)}</th>` +
      `<td>${esc(q.pickup)} → ${esc(q.dropoff)}</td>` +
      `<td class="window">${clockText(q.earliest)}–${clockText(q.latest)} ${esc(q.window)}</td>` +
      `<td class="status st-${esc(q.status)}${late ? ' late' : ''}">${esc(statusText(q))}</td>` +
      `<td class="robots">${esc(robots)}</td><td class="time pickup">${when(q.pickup_time)}</td>` +
      `<td class="time delivery">${when(q.delivery_time)}</td><td>${cancel}</td></tr>`;
  }

  // Re-renders one request's row in place (a new request goes on top).
  update(q, now) {
    this.requests.set(q.id, q);
    this.now = now;
    if (!this.virt.has(q.id)) {
      this.virt.setKeys([q.id, ...this.virt.keys]);
      this.virt.render();
    } else {
      this.virt.refresh(q.id);
    }
  }

  // Renders every request, newest first.
  render(requests, now) {
    this.requests = requests;
    this.now = now;
    const list = [...requests.values()].sort((a, b) => b.created - a.created || idNum(b.id) - idNum(a.id));
    this.virt.setKeys(list.map((q) => q.id));
    this.virt.render();
  }
}

function idNum(id) {
  return parseInt(String(id).replace(/\D/g, ''), 10) || 0;
}

export class RobotsTable {
  constructor(tbody, scroller, onAction) {
    this.model = null;
    this.operator = false;
    this.virt = new VirtualRows(tbody, scroller, 'tr', ROW_PX, 7, (id) => this.row(id, this.model));
    tbody.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-act]');
      if (b) onAction(b.getAttribute('data-act'), b.getAttribute('data-robot'));
    });
  }

  row(id, model) {
    const r = model.robots.get(id) || { id, status: '?', node: '?', held: [] };
    const p = model.plans.get(id);
    let work = 0;
    let next = null;
    if (p) {
      for (const a of p.actions) {
        if (a.kind === 'start' || a.kind === 'end') continue;
        work++;
        next = next || a;
      }
    }
    const at = r.moving ? `${r.from} → ${r.node}` : r.node;
    const nextText = next ? `${next.kind.replace('_', ' ')} ${next.item ?? ''} at ${next.location ?? '—'}` : '—';
    let act = '';
    if (this.operator && r.status !== 'dead' && r.status !== 'decommissioned') {
      act = `<button type="button" data-act="dead" data-robot="${esc(id)}" aria-label="Mark ${esc(id)} dead">Mark dead</button>` +
        `<button type="button" data-act="decommission" data-robot="${esc(id)}" aria-label="Decommission ${esc(id)}">Decommission</button>`;
    } else if (this.operator && r.status === 'dead') {
      act = '<span class="muted">back when it reports</span>';
    }
    return `<tr id="robot-${esc(id)}" data-status="${esc(r.status)}" data-planned="${work}"><th scope="row">${esc(id)}</th>` +
      `<td class="rstatus rs-${esc(r.status)}">${esc(r.status)}</td><td>${esc(at)}</td>` +
      `<td class="held">${r.held && r.held.length ? esc(r.held.join(', ')) : '—'}</td><td class="planned">${work}</td>` +
      `<td>${esc(nextText)}</td><td class="op-only">${act}</td></tr>`;
  }

  update(id, model) {
    this.model = model;
    if (!this.virt.has(id)) this.render(model);
    else this.virt.refresh(id);
  }

  render(model) {
    this.model = model;
    this.virt.setKeys([...model.order]);
    this.virt.render();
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

// Newest first. Keys are positions from the newest, so a new event shifts every key by one
// and the rows in view are simply built again (a few dozen lines).
export class EventLog {
  constructor(list, keep = 300) {
    this.keep = keep;
    this.hideRevisions = false;
    this.events = [];
    this.virt = new VirtualRows(list, list, 'li', LOG_PX, 0, (i) => {
      const e = this.events[this.events.length - 1 - i];
      return `<li class="ev ev-${esc(e.kind)}" data-kind="${esc(e.kind)}">${esc(eventText(e))}</li>`;
    });
    this.virt.maxHeight = 0; // the log keeps its CSS height
  }

  add(e) {
    if (this.hideRevisions && e.kind === 'plan_revised') return;
    this.events.push(e);
    if (this.events.length > this.keep) this.events.splice(0, this.events.length - this.keep);
    this.sync();
  }

  sync() {
    if (this.virt.keys.length !== this.events.length) this.virt.setKeys(this.events.map((_, i) => i));
    this.virt.render();
  }

  // The whole log: its text, newest first (for tests and for copying).
  text() {
    return this.events.map(eventText).reverse().join('\n');
  }

  render(events) {
    this.events = events.filter((e) => !(this.hideRevisions && e.kind === 'plan_revised')).slice(-this.keep);
    this.sync();
  }
}
