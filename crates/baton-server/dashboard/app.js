// The dashboard's wiring: sign-in, loading snapshots from the API, the live event stream,
// the request form, cancelling, operator actions, and drawing at most once per frame.

import { Api, Backoff, Connection, errorText } from './api.js';
import { Model, clockText, serverText, duration, statusText } from './state.js';
import { MapView } from './mapview.js';
import { Timeline } from './timeline.js';
import { RequestsTable, RobotsTable, EventLog, LIVE } from './lists.js';
import { readForm, showErrors, serverFieldError, clearForm, AnswerLine } from './form.js';
import { Alerts } from './alerts.js';
import { Detail } from './detail.js';
import { Operator } from './operator.js';

const $ = (id) => document.getElementById(id);
const KEY = 'baton.session';

let api = null;
let role = 'person';
let model = new Model();
let mapView, timeline, requestsTable, robotsTable, eventLog, answer, alerts, detail, operator;
let me = null; // {role, id} of the signed-in key
const told = new Map(); // request id -> the status last announced (the person's own requests)
let abort = null;
let paused = false; // the benchmark pauses network refreshes to measure drawing alone
const dirty = { map: false, timeline: false, requests: false, robots: false, log: false };
let frameQueued = false;
let clickTarget = 'pickup';

// ---- drawing ------------------------------------------------------------------------------

function invalidate(parts) {
  Object.assign(dirty, parts);
  if (!frameQueued) {
    frameQueued = true;
    requestAnimationFrame(frame);
  }
}

function frame() {
  frameQueued = false;
  const now = model.now();
  if (dirty.map) mapView.draw(model, now);
  if (dirty.timeline) timeline.draw(model, now);
  if (dirty.requests) {
    requestsTable.render(model.requests, now);
    followMine(now);
  }
  if (dirty.robots) robotsTable.render(model);
  if (dirty.log) eventLog.render(model.log);
  for (const k of Object.keys(dirty)) dirty[k] = false;
}

// Every pane from the model, now (what the benchmark calls a full redraw).
function redrawAll() {
  const now = model.now();
  mapView.draw(model, now, true);
  timeline.draw(model, now);
  requestsTable.render(model.requests, now);
  robotsTable.render(model);
  eventLog.render(model.log);
}

// ---- events -------------------------------------------------------------------------------

// Applies one event from the stream: the model first, then the one request row, the robot
// rows and the log line it concerns; the canvases are redrawn in the next frame. Any event
// naming an item reloads that request (its status, robots and times are the server's).
function applyEvent(ev) {
  const out = model.applyEvent(ev);
  if (!out) return;
  // The backlog on first connect can be thousands of events: their log lines wait for the
  // next frame (one render for all); live events show at once.
  if (ev.seq <= model.snapshotSeq) invalidate({ log: true });
  else eventLog.add(ev);
  const now = model.now();
  const live = ev.seq > model.snapshotSeq;
  if (live && role === 'operator') alerts.applyEvent(ev);
  if (out.request) {
    const q = model.requests.get(out.request);
    if (q) showRequest(q, now);
    if (detail.id === out.request) detail.reload();
  }
  for (const id of out.robots) if (id) robotsTable.update(id, model);
  invalidate({ map: true, timeline: out.timeline || out.map });
  if (!paused) {
    if (out.schedule) refreshSoon('schedule');
    if (out.requests || ev.item) refreshSoon('requests', ev.item);
    if (out.map) refreshSoon('map');
  }
}

// One request's row, the answer line, the detail and the announcement, from its view `q`.
function showRequest(q, now) {
  requestsTable.update(q, now);
  answer.update(q, now);
  if (detail.id === q.id) detail.render(q, now);
  announce(q);
}

// Tells a screen reader (the polite live region) when one of the person's own requests
// changes status.
function announce(q) {
  if (!requestsTable.mine.has(q.id)) return;
  const text = statusText(q);
  const before = told.get(q.id);
  told.set(q.id, text);
  if (before === undefined || before === text) return;
  $('announce').textContent = `Request ${q.id} (${q.pickup} to ${q.dropoff}): ${text}.`;
}

// After the requests changed in bulk (a refresh): the person's own requests followed.
function followMine(now) {
  for (const id of requestsTable.mine) {
    const q = model.requests.get(id);
    if (!q) continue;
    answer.update(q, now);
    if (detail.id === id) detail.render(q, now);
    announce(q);
  }
  const q = detail.id && !requestsTable.mine.has(detail.id) && model.requests.get(detail.id);
  if (q) detail.render(q, now);
}

// A line of the page's own in the log (the connection lost, the state reloaded).
function logLine(kind, detail) {
  const line = { seq: null, time: model.now(), kind, detail };
  model.log.push(line);
  eventLog.add(line);
}

// ---- the connection -----------------------------------------------------------------------
//
// While the server answers, the page follows the event stream and polls snapshots. When a
// call gets no answer or the stream breaks, the page is down: the banner says so, the clock
// stops at the server time last heard, polling stops, and the page tries again after waits
// that grow (Backoff: 0.5 s doubling to 5 s, jittered). A try reloads every snapshot; when
// one succeeds the page shows exactly the server's state (whatever happened meanwhile, a
// restart included), the stream resumes from the snapshot's last event, and the banner goes.

const conn = new Connection();
const retry = new Backoff(500, 5000);
let streamCtl = null; // aborts the open event stream (when a call finds the server gone)
let generation = 0; // bumped at each reload: answers asked for before it are dropped
const STEADY_MS = 10000; // a stream open this long resets the backoff

conn.onLost = (why) => {
  model.freeze(model.timeAt(conn.heardAt));
  if (streamCtl) streamCtl.abort();
  logLine('connection_lost', why);
  if (role === 'operator') alerts.raise('connection', 'server', `the server does not answer (${why}); the page may be out of date`, model.now());
  $('conn').textContent = 'disconnected';
  showClock();
  showBanner();
};

// The wall-clock time the page is at (in the viewer's zone), server time only as a tooltip.
function showClock() {
  const speed = model.clock.speedup !== 1 ? ` · demo time ×${model.clock.speedup}` : '';
  const now = model.now();
  $('clock').textContent = `${clockText(now)}${conn.up ? speed : ' — stopped'}`;
  $('clock').title = `server time ${serverText(now)}`;
  $('clock').classList.toggle('stopped', !conn.up);
}

function showBanner() {
  const b = $('banner');
  if (conn.up) {
    if (b.dataset.state === 'down') {
      b.dataset.state = 'up';
      const note = Object.assign(document.createElement('span'), { className: 'sr', textContent: 'Reconnected: the page shows the server\'s state again.' });
      b.replaceChildren(note);
    }
    return;
  }
  if (b.dataset.state !== 'down') {
    b.dataset.state = 'down';
    const since = new Date(conn.heardAt).toLocaleTimeString();
    const head = Object.assign(document.createElement('strong'), { textContent: 'Disconnected — reconnecting…' });
    const body = Object.assign(document.createElement('span'), {
      className: 'why',
      textContent: `No answer from the server since ${since} (${conn.why}). The server clock is stopped at ${clockText(model.now())}; ` +
        'what this page shows may be out of date until it reconnects, and nothing can be sent meanwhile.',
    });
    // The countdown changes every second: kept out of what a screen reader announces.
    const next = Object.assign(document.createElement('span'), { className: 'retry' });
    next.setAttribute('aria-hidden', 'true');
    b.replaceChildren(head, ' ', body, ' ', next);
  }
  const wait = conn.nextTry == null ? null : Math.max(0, Math.ceil((conn.nextTry - Date.now()) / 1000));
  b.querySelector('.retry').textContent = wait == null || wait === 0 ? 'Trying now…' : `Next try in ${wait} s (tried ${conn.tries} time${conn.tries === 1 ? '' : 's'}).`;
}

function pause(ms, signal) {
  conn.nextTry = Date.now() + ms;
  return new Promise((resolve) => {
    const t = setTimeout(resolve, ms);
    signal.addEventListener('abort', () => { clearTimeout(t); resolve(); }, { once: true });
  });
}

// The event stream for session `a`, for as long as it is signed in: loads the state, follows
// the stream from there, and on any break reloads and follows again.
async function listen(a, signal) {
  let waitFirst = false;
  for (;;) {
    const after = await reload(a, signal, waitFirst);
    if (after == null) return;
    streamCtl = new AbortController();
    const stop = () => streamCtl.abort();
    signal.addEventListener('abort', stop, { once: true });
    const opened = performance.now();
    let why = 'the server closed the event stream';
    try {
      $('conn').textContent = 'live';
      await a.stream(after, applyEvent, streamCtl.signal);
    } catch (e) {
      if (signal.aborted) return;
      if (e.status === 401) return signOut('the server no longer knows this key');
      why = e.status === 0 ? 'the event stream broke' : e.message;
      if (e.status === 0) conn.lost(why);
    }
    signal.removeEventListener('abort', stop);
    if (signal.aborted || api !== a) return;
    const lasted = performance.now() - opened;
    if (lasted >= STEADY_MS) retry.reset();
    // A stream that ends at once from a server that answers (a connection limit, say) is
    // not opened again at once: the next try waits its turn.
    waitFirst = lasted < STEADY_MS / 5;
    if (conn.up) $('conn').textContent = `reconnecting (${why})…`;
  }
}

// Reloads every snapshot until it succeeds (tries after the first wait their backoff);
// returns the event id to resume the stream after, or null when signed out meanwhile.
async function reload(a, signal, waitFirst) {
  let wait = waitFirst ? retry.next() : 0;
  for (;;) {
    if (wait > 0) await pause(wait, signal);
    if (signal.aborted || api !== a) return null;
    if (!conn.up) conn.tries += 1;
    conn.nextTry = null;
    if (!conn.up) showBanner();
    const got = await a.snapshots();
    if (signal.aborted || api !== a) return null;
    if (got.signOut) {
      signOut(got.why);
      return null;
    }
    if (got.ok) return resynced(got);
    if (got.retryAfter != null && conn.up) {
      // Reachable, only asking to slow down (a rate limit): wait as told, no banner.
      wait = got.retryAfter * 1000;
      continue;
    }
    conn.lost(got.why);
    wait = retry.next();
  }
}

// Applies a full set of snapshots; back up if the page was down. Returns the resume id.
function resynced(got) {
  generation += 1;
  const after = model.resync(got);
  dirtyRequests.clear();
  fillNodes();
  redrawAll();
  followMine(model.now());
  if (role === 'operator') alerts.syncRobots(model.robots, model.now());
  operator.blockedList();
  if (!conn.up) {
    // Back after an outage: the next one starts with short waits again. (A stream that keeps
    // ending at once while the server answers never gets here: its waits keep growing.)
    retry.reset();
    const down = conn.back();
    logLine('resynced', `the server was unreachable for ${duration(down / 1000)}; everything reloaded from it`);
    showClock();
    showBanner();
    alerts.resolve('connection', 'server');
  }
  return after;
}

// ---- snapshots ----------------------------------------------------------------------------

const pending = { schedule: false, requests: false, map: false };
const dirtyRequests = new Set();
const lastRun = { schedule: 0, requests: 0, map: 0 };
const MIN_GAP = { schedule: 400, requests: 700, map: 200 };
let holdUntil = 0; // performance.now() before which no refresh runs (the server asked to wait)
const pollRetry = new Backoff(1000, 30000);

function refreshSoon(what, id) {
  if (id) dirtyRequests.add(id);
  if (pending[what]) return;
  pending[what] = true;
  const wait = Math.max(0, lastRun[what] + MIN_GAP[what] - performance.now(), holdUntil - performance.now());
  const session = api;
  const gen = generation;
  setTimeout(() => {
    pending[what] = false;
    lastRun[what] = performance.now();
    // Signed out (or in again) meanwhile: this refresh belonged to the old session. Down:
    // the reload after reconnecting brings everything.
    if (api && api === session && conn.up && gen === generation) refresh[what](session, gen);
    else if (id && api === session) dirtyRequests.add(id);
  }, wait);
}

// After each refresh: an answer that says "later" (429, 503) holds refreshes back for its
// Retry-After or a growing wait; a good one lets them run at their pace again.
function paced(answers) {
  const slow = answers.find((r) => r.status === 429 || r.status === 503);
  if (!slow) {
    if (answers.every((r) => r.ok)) pollRetry.reset();
    return;
  }
  const ms = slow.retryAfter != null ? slow.retryAfter * 1000 : pollRetry.next();
  holdUntil = performance.now() + ms;
}

// Each refresh runs for the session `a` it was asked in, and drops its answer if the page
// signed out (or in as someone else), or reloaded everything, while it waited.
const stale = (a, gen) => api !== a || gen !== generation;
const refresh = {
  async schedule(a, gen) {
    const [s, r] = await Promise.all([a.get('/api/v1/schedule'), a.get('/api/v1/robots')]);
    paced([s, r]);
    if (stale(a, gen)) return;
    if (s.ok) model.setSchedule(s.data);
    if (r.ok) {
      model.setRobots(r.data.robots);
      if (role === 'operator') alerts.syncRobots(model.robots, model.now());
    }
    invalidate({ map: true, timeline: true, robots: true });
  },
  async requests(a, gen) {
    // The live ones (their planned times move), and those that settled: named by an event,
    // or shown as live here but no longer live on the server (settled without an event).
    const live = await a.get('/api/v1/requests?status=live');
    paced([live]);
    if (stale(a, gen)) return;
    if (!live.ok) return;
    const liveIds = new Set(live.data.requests.map((q) => q.id));
    for (const q of model.requests.values()) {
      if (LIVE.has(q.status) && !liveIds.has(q.id)) dirtyRequests.add(q.id);
    }
    const gone = [...dirtyRequests].filter((id) => !liveIds.has(id));
    dirtyRequests.clear();
    let settled = [];
    // Each by id while they are few (a person's key may make about ten calls a second).
    if (gone.length > 8) {
      const all = await a.get('/api/v1/requests');
      if (all.ok) settled = all.data.requests;
    } else {
      const got = await Promise.all(gone.map((id) => a.get(`/api/v1/requests/${encodeURIComponent(id)}`)));
      settled = got.filter((g) => g.ok).map((g) => g.data);
    }
    if (stale(a, gen)) return;
    model.setRequests(live.data.requests);
    model.setRequests(settled);
    invalidate({ requests: true });
  },
  async map(a, gen) {
    const m = await a.get('/api/v1/map');
    if (stale(a, gen)) return;
    if (m.ok) {
      model.setMap(m.data);
      fillNodes();
      operator.blockedList();
    }
    invalidate({ map: true });
  },
};

// One request again from the server (after a cancel it refused: the row must say why).
async function reloadRequest(id) {
  const a = api;
  const r = await a.get(`/api/v1/requests/${encodeURIComponent(id)}`);
  if (api !== a || !r.ok) return;
  model.setRequests([r.data]);
  showRequest(r.data, model.now());
}

function fillNodes() {
  const L = model.layout;
  if (!L) return;
  const frag = document.createDocumentFragment();
  const names = L.nodes.map((n) => n.id).sort((a, b) => a.localeCompare(b, undefined, { numeric: true }));
  for (const id of names) {
    const o = document.createElement('option');
    o.value = id;
    frag.append(o);
  }
  $('nodes').replaceChildren(frag);
  // The map box takes the map's shape, so the map fills it (up to a height; style.css).
  const b = L.box;
  const aspect = Math.max(0.5, Math.min(4, (b.maxX - b.minX) / (b.maxY - b.minY || 1)));
  document.querySelector('.mapbox').style.setProperty('--map-aspect', aspect.toFixed(3));
}

// ---- the request form ---------------------------------------------------------------------

// The largest robot's capacity (no request may be bigger).
function capacity() {
  let c = 0;
  for (const r of model.robots.values()) c = Math.max(c, r.capacity || 0);
  return c;
}

async function submitRequest(e) {
  e.preventDefault();
  const L = model.layout;
  const names = L ? L.index : new Map();
  const got = readForm(names, model.now(), model.clock.speedup || 1, capacity());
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
  const a = api;
  const r = await a.post('/api/v1/requests', got.body, { 'Idempotency-Key': key });
  $('submit').disabled = false;
  if (api !== a) return; // signed out meanwhile
  if (r.ok && r.data && r.data.id) {
    const q = r.data;
    addMine(q.id);
    model.setRequests([q]);
    told.set(q.id, statusText(q));
    requestsTable.update(q, model.now());
    answer.show(q, model.now());
    refreshSoon('schedule');
  } else {
    const field = serverFieldError(r.data);
    if (field) {
      showErrors(field);
      answer.say('error', 'Not sent: the server refused a field (see above).');
    } else {
      answer.say('error', `Not sent — ${errorText(r)}`);
    }
  }
}

// The requests made from this tab while signed in (kept across a reload, forgotten at
// sign-out): the person's own, first in the list.
function mineKey() {
  return me ? `baton.mine.${me.role}.${me.id}` : null;
}
function addMine(id) {
  requestsTable.mine.add(id);
  const k = mineKey();
  if (k) sessionStorage.setItem(k, JSON.stringify([...requestsTable.mine]));
}

async function requestAction(act, id) {
  if (act === 'details') return openDetail(id);
  if (act !== 'cancel') return;
  const q = model.requests.get(id);
  const what = q ? `${q.pickup} → ${q.dropoff}, ${statusText(q)}` : id;
  const aboard = q && q.status === 'picked_up';
  if (!window.confirm(`Cancel request ${id} (${what})? ${aboard ? 'It is aboard: the robot takes it back to its pickup.' : 'No robot will fetch it.'}`)) return;
  const r = await api.del(`/api/v1/requests/${encodeURIComponent(id)}`);
  if (r.ok) {
    requestsTable.notes.set(id, { cls: 'ok', text: 'cancelled' });
    model.setRequests([r.data]);
    showRequest(r.data, model.now());
  } else {
    requestsTable.notes.set(id, { cls: 'error', text: `not cancelled: ${errorText(r)}` });
    requestsTable.update(model.requests.get(id) || { id, status: '?' }, model.now());
    // Refused because it is settled (dropped, delivered…): the row shows what it is now.
    if (r.status !== 0) reloadRequest(id);
  }
}

function openDetail(id) {
  const q = model.requests.get(id);
  if (!q) return;
  const was = requestsTable.selected;
  requestsTable.selected = id;
  if (was) requestsTable.virt.refresh(was);
  requestsTable.virt.refresh(id);
  detail.open(id, q, model.now());
}

// ---- the map's clicks, zoom and pan -------------------------------------------------------

function mapClick(e) {
  const L = model.layout;
  if (!L || drag.moved) return;
  const box = $('map').getBoundingClientRect();
  const x = e.clientX - box.left, y = e.clientY - box.top;
  if (edgeMode()) {
    const edge = mapView.edgeAt(L, x, y);
    if (!edge) return;
    [$('edge-from').value, $('edge-to').value] = edge;
    mapView.selected.edge = edge;
    showMapMode();
  } else {
    const n = mapView.nodeAt(L, x, y);
    if (!n) return;
    $(clickTarget).value = n;
    setClickTarget(clickTarget === 'pickup' ? 'dropoff' : 'pickup');
    syncSelection();
  }
  invalidate({ map: true });
}

const drag = { on: false, moved: false, x: 0, y: 0 };

// Dragging pans (a move of more than 4 px is a drag, not a click); the wheel zooms about the
// pointer.
function mapPointer(e) {
  if (e.type === 'pointerdown') Object.assign(drag, { on: true, moved: false, x: e.clientX, y: e.clientY });
  else if (e.type === 'pointermove' && drag.on) {
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 4) return;
    drag.moved = true;
    mapView.panBy(dx, dy);
    drag.x = e.clientX;
    drag.y = e.clientY;
    invalidate({ map: true });
  } else if (e.type === 'pointerup' || e.type === 'pointercancel') {
    drag.on = false;
    // The click that follows a drag is not a choice; the next one is.
    setTimeout(() => { drag.moved = false; }, 0);
  }
}

function zoom(f, e) {
  const box = $('map').getBoundingClientRect();
  const cx = e ? e.clientX - box.left : box.width / 2;
  const cy = e ? e.clientY - box.top : box.height / 2;
  if (f === 0) mapView.resetView();
  else mapView.zoomAt(f, cx, cy);
  invalidate({ map: true });
}

const edgeMode = () => $('edge-mode').checked && role === 'operator';

function setClickTarget(t) {
  clickTarget = t;
  showMapMode();
}

// The hint under the map says what a click does now.
function showMapMode() {
  const el = $('mapmode');
  const b = (text) => Object.assign(document.createElement('b'), { textContent: text });
  if (edgeMode()) {
    const e = mapView.selected.edge;
    el.replaceChildren('Click an edge to choose it for ', b('Block'), ' or ', b('Reopen'),
      e ? `; chosen: ${e[0]} – ${e[1]} (orange).` : '.');
  } else {
    el.replaceChildren('Click the map to choose the ', b(clickTarget), '.');
  }
}

function syncSelection() {
  mapView.selected.pickup = $('pickup').value.trim();
  mapView.selected.dropoff = $('dropoff').value.trim();
  invalidate({ map: true });
}

// ---- sign-in ------------------------------------------------------------------------------

async function signIn(token) {
  const probe = new Api(token);
  const who = await probe.get('/api/v1/stats');
  if (who.status === 401) return 'the server does not know this key or token';
  if (!who.ok) return errorText(who);
  const m = await probe.get('/api/v1/me');
  if (!m.ok) return errorText(m);
  sessionStorage.setItem(KEY, JSON.stringify({ token, role: m.data.role, id: m.data.id }));
  start();
  // Focus to the main content, so the keyboard and a screen reader start there.
  $('app').focus();
  return null;
}

// Signed out: the key forgotten, and everything the person typed or was told cleared, so the
// next person to sign in on this tab sees none of it.
function signOut(why) {
  sessionStorage.removeItem(KEY);
  const mk = mineKey();
  if (mk) sessionStorage.removeItem(mk);
  if (abort) abort.abort();
  api = null;
  me = null;
  conn.reset();
  model.freeze(null);
  clearForm();
  answer.clear();
  detail.close();
  alerts.clear();
  told.clear();
  requestsTable.mine.clear();
  requestsTable.notes.clear();
  robotsTable.notes.clear();
  for (const id of ['edge-from', 'edge-to']) $(id).value = '';
  $('edge-mode').checked = false;
  Object.assign(mapView.selected, { pickup: null, dropoff: null, edge: null });
  for (const id of ['op-answer', 'announce']) $(id).textContent = '';
  $('banner').dataset.state = '';
  $('banner').replaceChildren();
  $('app').hidden = true;
  $('signin').hidden = false;
  $('signout').hidden = true;
  $('who').textContent = '';
  $('conn').textContent = 'not connected';
  $('signin-error').textContent = why || '';
  document.body.classList.remove('operator');
  $('token').focus();
}

function start() {
  const s = JSON.parse(sessionStorage.getItem(KEY) || 'null');
  if (!s) return signOut();
  api = new Api(s.token);
  api.onContact = (ok) => conn.contact(ok);
  role = s.role;
  me = { role: s.role, id: s.id };
  model = new Model();
  window.baton.model = model;
  const mine = JSON.parse(sessionStorage.getItem(mineKey()) || '[]');
  requestsTable.mine = new Set(mine);
  document.body.classList.toggle('operator', role === 'operator');
  robotsTable.operator = role === 'operator';
  $('who').textContent = role === 'operator' ? 'signed in as the operator' : `signed in as ${s.role} ${s.id}`;
  $('signin').hidden = true;
  $('app').hidden = false;
  $('signout').hidden = false;
  $('conn').textContent = 'connecting…';
  showMapMode();
  abort = new AbortController();
  listen(api, abort.signal);
  return null;
}

// ---- start-up -----------------------------------------------------------------------------

// What the tests read of the page (window.baton).
function testHooks() {
  return {
    model,
    applyEvent,
    redrawAll,
    frame: () => { Object.assign(dirty, { map: true, timeline: true }); frame(); },
    pause: (p) => { paused = p; },
    logText: () => eventLog.text(),
    // The connection as the page sees it (up, when it was lost and came back, tries).
    conn: () => conn.snapshot(),
    get _views() { return { mapView, timeline, requestsTable, robotsTable, eventLog, alerts, detail }; },
    // The map's labels as drawn in the last frame, in page pixels.
    labelBoxes: () => {
      const box = $('map').getBoundingClientRect();
      return mapView.labelBoxes.map((b) => ({ text: b.text, x0: box.left + b.x0, y0: box.top + b.y0, x1: box.left + b.x1, y1: box.top + b.y1 }));
    },
    // Where node `id` is drawn on the map, in page pixels (for tests that click the map).
    nodePixel: (id) => {
      const L = model.layout;
      const n = L && L.nodes[L.index.get(id)];
      if (!n) return null;
      const box = $('map').getBoundingClientRect();
      const [x, y] = mapView.px(n);
      return { x: box.left + x, y: box.top + y };
    },
  };
}

function wire() {
  $('signin-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    $('signin-error').textContent = '';
    const why = await signIn($('token').value.trim());
    if (why) $('signin-error').textContent = why;
    else $('token').value = '';
  });
  $('signout').addEventListener('click', () => signOut());
  $('request-form').addEventListener('submit', submitRequest);
  $('map').addEventListener('click', mapClick);
  for (const t of ['pointerdown', 'pointermove', 'pointerup', 'pointercancel']) $('map').addEventListener(t, mapPointer);
  $('map').addEventListener('wheel', (e) => { e.preventDefault(); zoom(e.deltaY < 0 ? 1.25 : 0.8, e); }, { passive: false });
  $('zoom-in').addEventListener('click', () => zoom(1.5));
  $('zoom-out').addEventListener('click', () => zoom(1 / 1.5));
  $('zoom-fit').addEventListener('click', () => zoom(0));
  for (const id of ['pickup', 'dropoff']) {
    $(id).addEventListener('focus', () => setClickTarget(id));
    $(id).addEventListener('input', syncSelection);
  }
  $('edge-mode').addEventListener('change', (e) => {
    if (!e.target.checked) mapView.selected.edge = null;
    showMapMode();
    invalidate({ map: true });
  });
  $('only-mine').addEventListener('change', (e) => {
    requestsTable.onlyMine = e.target.checked;
    invalidate({ requests: true });
  });
  $('hide-revisions').addEventListener('change', (e) => {
    eventLog.hideRevisions = e.target.checked;
    eventLog.render(model.log);
  });
  window.addEventListener('resize', () => invalidate({ map: true, timeline: true }));
  // Phone: requests are cards, taller than table rows (style.css).
  const phone = window.matchMedia('(max-width: 760px)');
  const cards = () => requestsTable.setRowHeight(phone.matches ? CARD_PX : ROW_PX);
  phone.addEventListener('change', cards);
  cards();
}

const ROW_PX = 27; // --row in style.css
const CARD_PX = 50; // --card in style.css

function init() {
  mapView = new MapView($('map'), $('map-base'));
  mapView.onResize = () => invalidate({ map: true });
  timeline = new Timeline($('timeline'), $('tl-scroll'), $('tl-space'));
  timeline.onScroll = () => invalidate({ timeline: true });
  requestsTable = new RequestsTable($('requests').tBodies[0], $('req-scroll'), requestAction);
  robotsTable = new RobotsTable($('robots').tBodies[0], $('rob-scroll'), (act, id) => operator.robot(act, id));
  eventLog = new EventLog($('log'));
  answer = new AnswerLine($('answer'));
  alerts = new Alerts($('alerts'), $('alert-count'));
  detail = new Detail($('detail-pane'), () => api);
  detail.onClose = (id) => {
    requestsTable.selected = null;
    requestsTable.virt.refresh(id);
  };
  operator = new Operator({ api: () => api, model: () => model, robotsTable, refreshSoon, invalidate });
  window.baton = testHooks();
  wire();
  // Robots move between events: positions every second, planned times every few.
  // While the server is unreachable neither runs: the clock shows the time it stopped at.
  setInterval(() => { if (api && !paused && conn.up) refreshSoon('schedule'); }, 1000);
  setInterval(() => {
    if (!api) return;
    showClock();
    if (!conn.up) showBanner();
    if (!paused && conn.up) invalidate({ map: true, timeline: true });
  }, 250);
  // Planned times say "in 3 min": the answer line and the detail say them again each second.
  setInterval(() => { if (api && !paused) followMine(model.now()); }, 1000);
  if (sessionStorage.getItem(KEY)) start();
  else signOut();
}

init();
