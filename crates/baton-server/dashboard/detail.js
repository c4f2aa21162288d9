// The request detail: one request's whole story (GET /api/v1/requests/{id}/story: accepted,
// picked up by, handed over at, delivered at, late by), every step with its wall-clock time,
// the robots that carried it, and what is still planned. Loaded when opened and again when an
// event names the request, so it follows the request to its end.

import { clockText, serverText, span, statusText } from './state.js';
import { esc } from './lists.js';

export class Detail {
  // `pane` is the section, `api()` the signed-in Api (or null).
  constructor(pane, api) {
    this.pane = pane;
    this.api = api;
    this.id = null;
    this.story = null;
    this.loading = null;
    this.again = false;
    this.onClose = () => {};
    pane.querySelector('#detail-close').addEventListener('click', () => this.close());
  }

  // Opens request `id` (its row's view `q` shows at once; the story follows).
  open(id, q, now) {
    this.id = id;
    this.story = null;
    this.pane.hidden = false;
    this.render(q, now);
    this.pane.querySelector('h2').focus();
    this.reload();
  }

  close() {
    const id = this.id;
    this.id = null;
    this.story = null;
    this.pane.hidden = true;
    if (id) this.onClose(id);
  }

  // Loads the story again (one call at a time; asked again meanwhile: once more after it).
  async reload() {
    const a = this.api();
    if (!a || !this.id) return;
    if (this.loading) {
      this.again = true;
      return;
    }
    const id = this.id;
    this.loading = a.get(`/api/v1/requests/${encodeURIComponent(id)}/story`);
    const r = await this.loading;
    this.loading = null;
    if (this.id === id && r.ok) {
      this.story = r.data;
      this.render(r.data.request, null);
    }
    if (this.again) {
      this.again = false;
      this.reload();
    }
  }

  // Draws the panel from request `q` (the newest view the page has) and the story loaded.
  render(q, now) {
    if (!this.id || !q) return;
    now = now ?? this.now ?? q.created;
    this.now = now;
    const steps = this.story ? this.story.steps : [];
    const carried = carriers(steps, q);
    const late = q.delivery_time != null && q.delivery_time > q.latest + 0.05 ? span(q.delivery_time - q.latest) : null;
    this.pane.querySelector('h2').textContent = `Request ${q.id}`;
    const facts = [
      ['from → to', `${q.pickup} → ${q.dropoff}`],
      ['window', `${clockText(q.earliest)}–${clockText(q.latest)} (${q.window})`],
      ['status', statusText(q)],
      ['carried by', carried.length ? carried.join(' → ') : '—'],
      ['late by', late ?? (q.status === 'delivered' ? 'not late' : '—')],
    ];
    this.pane.querySelector('#detail-facts').innerHTML = facts.map(([k, v]) => `<dt>${esc(k)}</dt><dd>${esc(v)}</dd>`).join('');
    const done = steps.map((s) => step(s.time, s.text, s.kind, true));
    const ahead = planned(q, now).map(([t, text, kind]) => step(t, text, kind, false));
    this.pane.querySelector('#detail-steps').innerHTML = (done.length || ahead.length) ? [...done, ...ahead].join('')
      : `<li class="muted">${this.story ? 'nothing yet' : 'loading its story…'}</li>`;
  }
}

function step(t, text, kind, done) {
  const cls = `${done ? 'done' : 'ahead'} sk-${esc(kind)}`;
  return `<li class="${cls}" data-kind="${esc(kind)}"><time title="server time ${esc(serverText(t))}">${esc(clockText(t))}</time> ${esc(text)}</li>`;
}

// The robots that had the item, in order (who picked it up, who received it), then those
// still planned to.
function carriers(steps, q) {
  const out = [];
  const add = (r) => { if (r && !out.includes(r)) out.push(r); };
  for (const s of steps) {
    if (s.kind === 'item_picked_up') add(s.robot);
    if (s.kind === 'item_transferred') { add(s.robot); add(s.to_robot); }
  }
  if (q.status === 'planned' || q.status === 'picked_up') for (const r of q.robots || []) add(r);
  return out;
}

// What is still to happen: the planned pickup and delivery.
function planned(q, now) {
  const out = [];
  const by = (q.robots || []).join(' then ') || 'a robot';
  if (q.status === 'planned' && q.pickup_time != null) out.push([q.pickup_time, `planned: pickup at ${q.pickup} by ${q.robots[0] ?? 'a robot'}${q.pickup_time > now ? ` (in ${span(q.pickup_time - now)})` : ''}`, 'plan_pickup']);
  if ((q.status === 'planned' || q.status === 'picked_up') && q.delivery_time != null) {
    out.push([q.delivery_time, `planned: delivery at ${q.dropoff} by ${by}${q.delivery_time > now ? ` (in ${span(q.delivery_time - now)})` : ''}`, 'plan_deliver']);
  }
  return out;
}
