// The lists: requests (live status, cancel), robots (operator actions) and the event log.
//
// Only the rows in view (and one either side) exist in the DOM; spacer rows above and below
// stand for the rest. So drawing 240 requests costs what drawing 17 does. Rows are kept, keyed
// by what they show (a request, a robot, an event): drawing again writes only the attributes,
// classes and texts that changed, so an unchanged row costs nothing to lay out again, and a row
// that leaves the view is reused for one that enters it.

import { statusText, clockText, serverText, span } from './state.js';

const ESC = { '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' };
export function esc(s) {
  return String(s ?? '').replace(/[&<>"']/g, (c) => ESC[c]);
}

const ROW_PX = 27; // matches --row in style.css
const LOG_PX = 18; // matches --logrow in style.css
export const LIVE = new Set(['planned', 'picked_up', 'returning']);

// What a row shows, as make(key) returns it: `attrs` the values of the row's attributes (named
// by the shape), `cls` and `text` each text part's class and text (a table row's cells but the
// last when the shape has `html`; a list item itself), `html` the markup of the last cell
// (buttons; every value in it escaped).
export class VirtualRows {
  // shape: {tag: 'tr' | 'li', cells: ['th', 'td', 'td.class', …] (table rows), attrs: [names],
  // html: the last cell holds markup}. Rows have a fixed height `rowHeight` (CSS), which is
  // what makes the arithmetic exact.
  constructor(body, scroller, rowHeight, shape, make) {
    this.body = body;
    this.scroller = scroller;
    this.h = rowHeight;
    this.shape = shape;
    this.make = make;
    this.keys = [];
    this.shown = new Map(); // key -> row {el, parts, texts, html, spec}, in order
    this.pool = []; // rows out of the DOM, for reuse
    this.maxHeight = 352;
    const spacer = () => {
      const s = document.createElement(shape.tag);
      s.className = 'spacer';
      s.setAttribute('aria-hidden', 'true');
      if (shape.cells) {
        const td = document.createElement('td');
        td.colSpan = shape.cells.length;
        s.append(td);
      }
      return s;
    };
    this.top = spacer();
    this.bottom = spacer();
    body.replaceChildren(this.top, this.bottom);
    // The cells' tags and fixed classes ('td.op-only'); all cells but the markup one hold text.
    this.cells = (shape.cells || []).map((c) => c.split('.'));
    this.nParts = shape.cells ? this.cells.length - (shape.html ? 1 : 0) : 1;
    this.template = document.createElement('template');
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

  // New rows showing `specs`, built as one HTML string (every value escaped) parsed at once:
  // cheaper than making their elements one by one.
  build(specs) {
    const s = this.shape;
    const attrs = (spec) => s.attrs.map((n, i) => ` ${n}="${esc(spec.attrs[i])}"`).join('');
    const cls = (c) => (c ? ` class="${esc(c)}"` : '');
    const html = specs.map((spec) => {
      if (!s.cells) return `<${s.tag}${cls(spec.cls[0])}${attrs(spec)}>${esc(spec.text[0])}</${s.tag}>`;
      let h = `<${s.tag}${attrs(spec)}>`;
      this.cells.forEach(([tag, fixed], i) => {
        const scope = tag === 'th' ? ' scope="row"' : '';
        h += i < this.nParts
          ? `<${tag}${scope}${cls(spec.cls[i])}>${esc(spec.text[i])}</${tag}>`
          : `<${tag}${scope}${cls(fixed)}>${spec.html}</${tag}>`;
      });
      return `${h}</${s.tag}>`;
    });
    this.template.innerHTML = html.join('');
    return [...this.template.content.children].map((el, i) => {
      const parts = s.cells ? [...el.children] : [el];
      const cell = s.html ? parts.pop() : null;
      // An empty cell has no text node after parsing: give it one to write into.
      const texts = parts.map((p) => p.firstChild || p.appendChild(document.createTextNode('')));
      return { el, parts, texts, html: cell, spec: specs[i] };
    });
  }

  // Writes what changed between the row's last spec and `spec`.
  fill(row, spec) {
    const old = row.spec;
    for (let i = 0; i < this.nParts; i++) {
      if (old.cls[i] !== spec.cls[i]) row.parts[i].className = spec.cls[i];
      if (old.text[i] !== spec.text[i]) row.texts[i].data = spec.text[i];
    }
    const names = this.shape.attrs;
    for (let i = 0; i < names.length; i++) {
      if (old.attrs[i] !== spec.attrs[i]) row.el.setAttribute(names[i], spec.attrs[i]);
    }
    if (row.html && old.html !== spec.html) row.html.innerHTML = spec.html;
    row.spec = spec;
  }

  // Draws the rows in view: those already shown are kept (and moved if their order changed),
  // those that left the view are reused for those that entered it.
  render() {
    // The scroller's own height is fixed (CSS containment: what changes inside it never makes
    // the rest of the page lay out again); it fits the rows, up to its maximum.
    let view = this.viewHeight;
    if (this.maxHeight) {
      view = Math.min(this.maxHeight, (this.keys.length + 1) * this.h + 6);
      const fit = `${view}px`;
      if (this.scroller.style.height !== fit) this.scroller.style.height = fit;
    }
    // Laying out a row costs far more than making it: only the rows in view, and one either
    // side (a sticky table header covers the first row in view).
    const first = Math.max(0, Math.floor(this.scrollTop / this.h) - 1);
    const last = Math.min(this.keys.length, Math.ceil((this.scrollTop + view) / this.h) + 1);
    const want = new Map();
    for (let i = first; i < last; i++) want.set(this.keys[i], null);
    // Rows that left the view go first, so the kept ones, still in order, stay where they are.
    for (const [k, row] of this.shown) {
      if (want.has(k)) {
        want.set(k, row);
      } else {
        row.el.remove();
        this.pool.push(row);
      }
    }
    // Kept rows and rows from the pool are written (what changed); those still missing are
    // built together.
    const missing = [];
    for (const [k, kept] of want) {
      const spec = this.make(k);
      const row = kept || this.pool.pop();
      if (row) {
        this.fill(row, spec);
        want.set(k, row);
      } else {
        missing.push([k, spec]);
      }
    }
    if (missing.length) {
      const built = this.build(missing.map(([, spec]) => spec));
      missing.forEach(([k], i) => want.set(k, built[i]));
    }
    let prev = this.top;
    for (const row of want.values()) {
      if (prev.nextSibling !== row.el) this.body.insertBefore(row.el, prev.nextSibling);
      prev = row.el;
    }
    this.shown = want;
    const above = `${first * this.h}px`;
    const below = `${(this.keys.length - last) * this.h}px`;
    if (this.top.style.height !== above) this.top.style.height = above;
    if (this.bottom.style.height !== below) this.bottom.style.height = below;
  }

  // Forgets the rows kept: the next render builds every row in view anew (the benchmark
  // measures that too: it is what the first drawing after sign-in costs).
  clear() {
    for (const row of this.shown.values()) row.el.remove();
    this.shown = new Map();
    this.pool = [];
  }

  // Writes one row again, if it is in view (only what changed).
  refresh(key) {
    const row = this.shown.get(key);
    if (row) this.fill(row, this.make(key));
  }
}

export class RequestsTable {
  // onAction(act, id) is called when a row's button is used ('cancel', 'details') or the row
  // itself is clicked ('details'); isMine(q) says whether the signed-in user made request q
  // (the server records who made each).
  constructor(tbody, scroller, onAction, isMine) {
    this.requests = new Map();
    this.now = 0;
    this.isMine = isMine;
    this.markMine = false; // the user's own marked ★, highlighted and listed first (operator)
    this.onlyMine = false;
    this.notes = new Map(); // id -> {text, cls}: the result of an action, shown in its row
    this.selected = null; // the request whose detail is open
    const shape = { tag: 'tr', cells: ['th', 'td', 'td', 'td', 'td', 'td', 'td', 'td'], attrs: ['id', 'data-status', 'data-mine', 'aria-selected', 'title'], html: true };
    this.virt = new VirtualRows(tbody, scroller, ROW_PX, shape, (id) => this.row(this.requests.get(id) || { id, status: '?' }, this.now));
    tbody.addEventListener('click', (e) => {
      const b = e.target.closest('button[data-act]');
      if (b) return onAction(b.getAttribute('data-act'), b.getAttribute('data-id'));
      const tr = e.target.closest('tr[id^="req-"]');
      if (tr) onAction('details', tr.id.slice(4));
    });
  }

  row(q, now) {
    const when = (t) => (t == null ? '—' : t > now ? `${clockText(t)} (in ${span(t - now)})` : clockText(t));
    const late = (q.status === 'delivered' || q.status === 'planned' || q.status === 'picked_up') && (q.delivery_time ?? 0) > q.latest + 0.05;
    const robots = q.robots && q.robots.length ? q.robots.join(' → ') : '—';
    const id = esc(q.id);
    const button = (act, label, aria) => `<button type="button" data-act="${act}" data-id="${id}" aria-label="${esc(aria)}">${label}</button>`;
    let html = button('details', 'Details', `Details of request ${q.id}`);
    if (LIVE.has(q.status) && q.status !== 'returning') html += button('cancel', 'Cancel', `Cancel request ${q.id}`);
    const note = this.notes.get(q.id);
    if (note) html += `<span class="note ${esc(note.cls)}" role="status">${esc(note.text)}</span>`;
    const mine = this.markMine && this.isMine(q);
    return {
      attrs: [`req-${q.id}`, String(q.status ?? ''), String(mine), String(this.selected === q.id),
        `server time: window ${serverText(q.earliest)}–${serverText(q.latest)}, pickup ${serverText(q.pickup_time)}, delivery ${serverText(q.delivery_time)}`],
      cls: ['', 'route', 'window', `status st-${q.status}${late ? ' late' : ''}`, 'robots', 'time pickup', 'time delivery'],
      text: [
        `${mine ? '★ ' : ''}${q.id ?? ''}`,
        `${q.pickup ?? ''} → ${q.dropoff ?? ''}`,
        `${clockText(q.earliest)}–${clockText(q.latest)} ${q.window ?? ''}`,
        statusText(q),
        robots,
        when(q.pickup_time),
        when(q.delivery_time),
      ],
      html,
    };
  }

  // Whether request `id` is the user's own and listed first.
  first(id) {
    return this.markMine && this.isMine(this.requests.get(id));
  }

  // Re-renders one request's row in place (a new request goes on top, after the user's own
  // when it is not theirs).
  update(q, now) {
    this.requests.set(q.id, q);
    this.now = now;
    if (!this.virt.has(q.id)) {
      if (this.onlyMine && !this.isMine(q)) return;
      const keys = this.virt.keys;
      const at = this.first(q.id) ? 0 : keys.filter((k) => this.first(k)).length;
      this.virt.setKeys([...keys.slice(0, at), q.id, ...keys.slice(at)]);
      this.virt.render();
    } else {
      this.virt.refresh(q.id);
    }
  }

  // Renders every request: the user's own first (operator), then newest first.
  render(requests, now) {
    this.requests = requests;
    this.now = now;
    let list = [...requests.values()];
    if (this.onlyMine) list = list.filter((q) => this.isMine(q));
    const mine = (q) => (this.markMine && this.isMine(q) ? 1 : 0);
    list.sort((a, b) => mine(b) - mine(a) || b.created - a.created || idNum(b.id) - idNum(a.id));
    this.virt.setKeys(list.map((q) => q.id));
    this.virt.render();
  }

  // Where request `id` is in the list (0 first), or -1.
  position(id) {
    return this.virt.keys.indexOf(id);
  }

  // Phone cards are taller than table rows (style.css: --row and --card).
  setRowHeight(px) {
    if (this.virt.h === px) return;
    this.virt.h = px;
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
    this.notes = new Map(); // id -> {text, cls}: the result of an action, shown in its row
    const shape = { tag: 'tr', cells: ['th', 'td', 'td', 'td', 'td', 'td', 'td.op-only'], attrs: ['id', 'data-status', 'data-planned', 'data-paused', 'data-reachable'], html: true };
    this.virt = new VirtualRows(tbody, scroller, ROW_PX, shape, (id) => this.row(id, this.model));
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
    const at = r.moving ? `${r.from ?? ''} → ${r.node ?? ''}` : String(r.node ?? '');
    const nextText = next ? `${next.kind.replace('_', ' ')} ${next.item ?? ''} at ${next.location ?? '—'}` : '—';
    const paused = r.paused === true;
    const reachable = r.reachable !== false;
    const button = (what, label, aria) => `<button type="button" data-act="${what}" data-robot="${esc(id)}" aria-label="${esc(aria)}">${label}</button>`;
    const resume = button('resume', 'Resume', `Resume ${id}`);
    let act = '';
    if (this.operator && r.status !== 'dead' && r.status !== 'decommissioned') {
      act = button('dead', 'Mark dead', `Mark dead: ${id}`) +
        (paused ? resume : button('pause', 'Pause', `Pause ${id}`)) +
        button('decommission', 'Decommission', `Decommission ${id}`);
    } else if (this.operator && r.status === 'dead') {
      act = '<span class="muted">back when it reports</span>' + (paused ? resume : '');
    } else if (this.operator && r.status === 'decommissioned') {
      act = button('recommission', 'Recommission', `Recommission ${id}`);
    } else if (this.operator && paused) {
      act = resume;
    }
    const note = this.notes.get(id);
    if (note) act += `<span class="note ${esc(note.cls)}" role="status">${esc(note.text)}</span>`;
    const status = String(r.status ?? '');
    // The status as the server says it, with what else holds: paused by an operator, out of
    // the server's reach (a bridge said it cannot hear the robot).
    const shown = status + (paused ? ', paused' : '') + (reachable ? '' : ', unreachable');
    return {
      attrs: [`robot-${id}`, status, String(work), String(paused), String(reachable)],
      cls: ['', `rstatus rs-${status}${paused ? ' rs-paused' : ''}${reachable ? '' : ' rs-unreachable'}`, '', 'held', 'planned', ''],
      text: [String(id), shown, at, r.held && r.held.length ? r.held.join(', ') : '—', String(work), nextText],
      html: act,
    };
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
  request_dropped: 'dropped',
  request_late: 'running late',
  plan_revised: 'plan revised',
  item_picked_up: 'picked up',
  item_transferred: 'handed over',
  item_delivered: 'delivered',
  item_returned: 'returned',
  item_lost: 'lost',
  robot_registered: 'robot joined',
  robot_decommissioned: 'decommissioned',
  robot_recommissioned: 'recommissioned',
  robot_delayed: 'delayed',
  robot_dead: 'robot dead',
  robot_back: 'robot back',
  robot_paused: 'paused',
  robot_resumed: 'resumed',
  robots_unreachable: 'cannot hear robots',
  robots_reachable: 'robots heard again',
  // What a bridge observed about a robot (the detail says what).
  load_mismatch: 'load not as expected',
  connection_online: 'robot connected',
  connection_offline: 'robot disconnected',
  connection_broken: 'robot connection broken',
  robot_error: 'robot reports an error',
  robot_error_cleared: 'robot error cleared',
  order_rejected: 'robot refused its order',
  factsheet_mismatch: 'robot differs from its registration',
  edge_blocked: 'edge blocked',
  edge_reopened: 'edge reopened',
  door_closed: 'door closed',
  door_opened: 'door opened',
  // The page's own lines, not the server's events.
  connection_lost: 'connection lost',
  resynced: 'reconnected',
};

export function eventText(e) {
  const who = [];
  if (e.item) who.push(e.item);
  if (e.robot) who.push(e.kind === 'item_transferred' ? `${e.robot} → ${e.to_robot}` : e.robot);
  const more = e.detail ? ` (${e.detail})` : '';
  const rev = e.revision ? ` r${e.revision}` : '';
  return `${clockText(e.time)}  ${WORDS[e.kind] || e.kind}  ${who.join(' ')}${rev}${more}`;
}

// Newest first. Rows are keyed by the event they show, so a new event adds one row on top
// and moves the others down; the one that leaves the view is reused.
export class EventLog {
  constructor(list, keep = 300) {
    this.keep = keep;
    this.hideRevisions = false;
    this.events = [];
    const shape = { tag: 'li', cells: null, attrs: ['data-kind'], html: false };
    this.virt = new VirtualRows(list, list, LOG_PX, shape, (e) => {
      const kind = String(e.kind ?? '');
      return { attrs: [kind], cls: [`ev ev-${kind}`], text: [eventText(e)], html: '' };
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
    this.virt.setKeys(this.events.slice().reverse());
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
