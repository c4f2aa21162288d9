// The request form: checks every field in the page before anything is sent (each problem shown
// next to its field, naming it), matches place names without regard to case, and keeps the
// answer line under the button up to date with the request it answered.

import { clockText, span, statusText } from './state.js';
import { $, page, views } from './page.js';
import { errorText } from './api.js';
import { refreshSoon } from './refresh.js';
import { syncSelection } from './map-input.js';
import { knowStatus } from './requests-view.js';

// The form's fields: input id -> the label a person reads (and the API field it becomes).
export const FIELDS = { pickup: 'Pickup', dropoff: 'Dropoff', ready: 'Ready in', within: 'Deliver within', size: 'Size' };
// The API's field names, as the server's errors give them, mapped to the form's inputs.
const API_FIELD = { pickup: 'pickup', dropoff: 'dropoff', earliest: 'ready', latest: 'within', size: 'size', window: 'within' };

// The place called `typed` on a map with node names `names`: the exact name, else the one
// name equal to it without regard to case. {name} or {error, suggestion}.
export function matchPlace(typed, names) {
  const t = typed.trim();
  if (!t) return { error: 'choose a place (type its name or click the map)' };
  if (names.has(t)) return { name: t };
  const lower = t.toLowerCase();
  const same = [...names.keys()].filter((n) => n.toLowerCase() === lower);
  if (same.length === 1) return { name: same[0] };
  const near = suggest(lower, [...names.keys()]);
  return { error: `there is no place called “${t}”${near ? `; did you mean “${near}”?` : ''}`, suggestion: near };
}

// The name most like `lower`: one it starts (or that starts it), else the nearest by edit
// distance, at most 3 edits away.
function suggest(lower, names) {
  const prefix = names.find((n) => n.toLowerCase().startsWith(lower) || lower.startsWith(n.toLowerCase()));
  if (prefix) return prefix;
  let best = null;
  let bd = 4;
  for (const n of names) {
    const d = editDistance(lower, n.toLowerCase());
    if (d < bd) { bd = d; best = n; }
  }
  return best;
}

function editDistance(a, b) {
  let prev = Array.from({ length: b.length + 1 }, (_, j) => j);
  for (let i = 1; i <= a.length; i++) {
    const cur = [i];
    for (let j = 1; j <= b.length; j++) {
      cur[j] = Math.min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] === b[j - 1] ? 0 : 1));
    }
    prev = cur;
  }
  return prev[b.length];
}

// A number field's value, or an error saying what it needs. `min` and `above` bound it.
function minutesField(id, { min, above, whole }) {
  const el = $(id);
  const raw = el.value.trim();
  if (raw === '' || el.validity.badInput) {
    return { error: whole ? 'enter a whole number, 1 or more' : `enter a number of minutes${min === 0 ? ' (0 for now)' : ''}` };
  }
  const v = Number(raw);
  if (!isFinite(v)) return { error: 'enter a number' };
  if (whole && (!Number.isInteger(v) || v < 1)) return { error: 'enter a whole number, 1 or more' };
  if (min !== undefined && v < min) return { error: 'cannot be in the past: use 0 for now, or more minutes' };
  if (above !== undefined && v <= above) return { error: `must be more than ${above} minutes` };
  return { value: v };
}

// Checks the whole form. Returns {body} ready to post, or {errors: {inputId: message}}.
// `now` is server time, `speedup` server seconds per wall second (the form's minutes are
// wall-clock minutes), `capacity` the largest robot's.
export function readForm(names, now, speedup, capacity) {
  const errors = {};
  const places = {};
  for (const id of ['pickup', 'dropoff']) {
    const m = matchPlace($(id).value, names);
    if (m.error) errors[id] = m.error;
    else places[id] = m.name;
  }
  if (places.pickup && places.pickup === places.dropoff) errors.dropoff = 'is the same place as the pickup';
  const ready = minutesField('ready', { min: 0 });
  const within = minutesField('within', { above: 0 });
  const size = minutesField('size', { whole: true });
  if (ready.error) errors.ready = ready.error;
  if (within.error) errors.within = within.error;
  if (size.error) errors.size = size.error;
  else if (capacity && size.value > capacity) errors.size = `no robot carries more than ${capacity}`;
  if (Object.keys(errors).length) return { errors };
  const earliest = now + 60 * ready.value * speedup;
  return {
    places,
    body: {
      pickup: places.pickup,
      dropoff: places.dropoff,
      window: document.querySelector('input[name=window]:checked').value,
      earliest,
      latest: earliest + 60 * within.value * speedup,
      size: size.value,
    },
  };
}

// Shows `errors` ({inputId: message}) next to their fields, clears the others, and moves focus
// to the first field with a problem.
export function showErrors(errors) {
  let first = null;
  for (const id of Object.keys(FIELDS)) {
    const el = $(id);
    const out = $(`${id}-error`);
    const msg = errors[id];
    out.textContent = msg ? `${FIELDS[id]}: ${msg}` : '';
    if (msg) el.setAttribute('aria-invalid', 'true');
    else el.removeAttribute('aria-invalid');
    if (msg && !first) first = el;
  }
  if (first) first.focus();
}

// The server's refusal as a field error when it names a field of the form: {inputId: message}
// (its pointers to the API's documents left out: a person reads the page, not the API).
export function serverFieldError(data) {
  const id = data && API_FIELD[data.field];
  if (!id) return null;
  // "`pickup`: there is no place called …" reads "Pickup: there is no place called …".
  const msg = String(data.message || '').replace(/\s*\(see GET [^)]*\)/g, '').replace(/;? ?see GET \S+/g, '').replace(/^`[^`]+`:?\s*/, '');
  return { [id]: msg };
}

// Everything a person typed, and what the page answered them, gone (sign-out).
export function clearForm() {
  $('request-form').reset();
  showErrors({});
  document.activeElement?.blur?.();
}

// The largest robot's capacity (no request may be bigger).
function capacity() {
  let c = 0;
  for (const r of page.model.robots.values()) c = Math.max(c, r.capacity || 0);
  return c;
}

// The form sent: checked in the page first (nothing is sent while a field is wrong), then
// posted with an idempotency key; the answer line says what the server answered.
export async function submitRequest(e) {
  e.preventDefault();
  const { model } = page;
  const names = model.layout ? model.layout.index : new Map();
  const got = readForm(names, model.now(), model.clock.speedup || 1, capacity());
  const { answer } = views;
  if (got.errors) {
    showErrors(got.errors);
    answer.say('error', `Not sent: ${Object.keys(got.errors).length === 1 ? 'one field needs' : 'some fields need'} changing (see above).`);
    return;
  }
  showErrors({});
  // The names as the map spells them ("Lab" is lab).
  $('pickup').value = got.places.pickup;
  $('dropoff').value = got.places.dropoff;
  syncSelection();
  $('submit').disabled = true;
  answer.say('', 'asking the planner…');
  const key = crypto.randomUUID ? crypto.randomUUID() : `k${Date.now()}${Math.random()}`;
  const a = page.api;
  const r = await a.post('/api/v1/requests', got.body, { 'Idempotency-Key': key });
  $('submit').disabled = false;
  if (page.api !== a) return; // signed out meanwhile
  if (r.ok && r.data && r.data.id) accepted(r.data);
  else refused(r);
}

// The server answered with the request `q` (accepted or rejected): listed, and followed.
function accepted(q) {
  const { model } = page;
  model.setRequests([q]);
  knowStatus(q);
  views.requestsTable.update(q, model.now());
  views.answer.show(q, model.now());
  refreshSoon('schedule');
}

// The server refused the call: under the field it names, else on the answer line.
function refused(r) {
  const field = serverFieldError(r.data);
  if (field) {
    showErrors(field);
    views.answer.say('error', 'Not sent: the server refused a field (see above).');
  } else {
    views.answer.say('error', `Not sent — ${errorText(r)}`);
  }
}

// The line under the button: what happened to the request just made, kept up to date from the
// request's row (its status, robots and times as the server says them now).
export class AnswerLine {
  constructor(el) {
    this.el = el;
    this.id = null;
  }

  clear() {
    this.id = null;
    this.el.className = '';
    this.el.textContent = '';
    this.el.removeAttribute('data-request');
  }

  say(cls, text) {
    this.id = null;
    this.el.removeAttribute('data-request');
    this.el.className = cls;
    this.el.textContent = text;
  }

  // Shows request `q` (the answer to a post, or the same request later) at server time `now`.
  show(q, now) {
    this.id = q.id;
    this.el.setAttribute('data-request', q.id);
    this.el.className = q.accepted ? (q.status === 'lost' || q.status === 'rejected' ? 'error' : 'ok') : 'error';
    this.el.textContent = q.accepted ? `Accepted ${q.id} — ${present(q, now)}` : `Rejected ${q.id}: ${q.reason || 'no robot can do it'}.`;
  }

  // The request changed (or time passed): say it again if it is the one shown.
  update(q, now) {
    if (q && q.id === this.id) this.show(q, now);
  }
}

// What a request is doing now, in a sentence, with wall-clock times.
function present(q, now) {
  const at = (t) => (t == null ? 'a time not known yet' : t > now ? `${clockText(t)} (in ${span(t - now)})` : clockText(t));
  const late = q.delivery_time != null && q.delivery_time > q.latest + 0.05 ? `, ${span(q.delivery_time - q.latest)} late` : '';
  const by = q.robots && q.robots.length ? q.robots.join(' then ') : 'a robot';
  switch (q.status) {
    case 'planned':
      return `${by} picks it up at ${at(q.pickup_time)} and delivers at ${at(q.delivery_time)}${late}.`;
    case 'picked_up':
      return `${statusText(q)}, aboard ${q.robots[0] ?? 'a robot'}; delivery expected at ${at(q.delivery_time)}${late}.`;
    case 'delivered':
      return `delivered at ${clockText(q.delivery_time)}${late || ', on time'}.`;
    default:
      return `${statusText(q)}${q.reason && q.status !== 'rejected' ? `: ${q.reason}` : ''}.`;
  }
}
