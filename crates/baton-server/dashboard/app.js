// The dashboard's wiring: sign-in, loading snapshots from the API, the live event stream,
// the request form, cancelling, operator actions, and drawing at most once per frame.

import { Api, Backoff, Connection, errorText } from './api.js';
import { Model, clockText, duration } from './state.js';
import { MapView } from './mapview.js';
import { Timeline } from './timeline.js';
import { RequestsTable, RobotsTable, EventLog, LIVE } from './lists.js';

const $ = (id) => document.getElementById(id);
const KEY = 'baton.session';

let api = null;
let role = 'person';
let model = new Model();
let mapView, timeline, requestsTable, robotsTable, eventLog;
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
  if (dirty.requests) requestsTable.render(model.requests, now);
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
  if (out.request) {
    const q = model.requests.get(out.request);
    if (q) requestsTable.update(q, now);
  }
  for (const id of out.robots) if (id) robotsTable.update(id, model);
  invalidate({ map: true, timeline: out.timeline || out.map });
  if (!paused) {
    if (out.schedule) refreshSoon('schedule');
    if (out.requests || ev.item) refreshSoon('requests', ev.item);
    if (out.map) refreshSoon('map');
  }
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
  $('conn').textContent = 'disconnected';
  showClock();
  showBanner();
};

function showClock() {
  const speed = model.clock.speedup !== 1 ? ` (×${model.clock.speedup})` : '';
  $('clock').textContent = `server time ${clockText(model.now())}${conn.up ? speed : ' — stopped'}`;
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
  if (!conn.up) {
    // Back after an outage: the next one starts with short waits again. (A stream that keeps
    // ending at once while the server answers never gets here: its waits keep growing.)
    retry.reset();
    const down = conn.back();
    logLine('resynced', `the server was unreachable for ${duration(down / 1000)}; everything reloaded from it`);
    showClock();
    showBanner();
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
    if (r.ok) model.setRobots(r.data.robots);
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
  requestsTable.update(r.data, model.now());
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
}

// ---- the request form ---------------------------------------------------------------------

function minutes(id, fallback) {
  const v = parseFloat($(id).value);
  return isFinite(v) ? v : fallback;
}

async function submitRequest(e) {
  e.preventDefault();
  const out = $('answer');
  const pickup = $('pickup').value.trim();
  const dropoff = $('dropoff').value.trim();
  if (!pickup || !dropoff) {
    out.className = 'error';
    out.textContent = `${!pickup ? 'pickup' : 'dropoff'}: choose a place (type its name or click the map)`;
    ($(!pickup ? 'pickup' : 'dropoff')).focus();
    return;
  }
  const now = model.now();
  const earliest = now + 60 * Math.max(0, minutes('ready', 0));
  const latest = earliest + 60 * Math.max(0.5, minutes('within', 10));
  const body = {
    pickup,
    dropoff,
    window: document.querySelector('input[name=window]:checked').value,
    earliest,
    latest,
    size: Math.max(1, Math.round(minutes('size', 1))),
  };
  $('submit').disabled = true;
  out.className = '';
  out.textContent = 'asking the planner…';
  const key = crypto.randomUUID ? crypto.randomUUID() : `k${Date.now()}${Math.random()}`;
  const r = await api.post('/api/v1/requests', body, { 'Idempotency-Key': key });
  $('submit').disabled = false;
  if (r.ok && r.data && r.data.id) {
    const q = r.data;
    model.setRequests([q]);
    requestsTable.update(q, model.now());
    if (q.accepted) {
      const by = q.robots.join(' then ');
      out.className = 'ok';
      out.textContent = `Accepted ${q.id}: ${by} picks it up at ${clockText(q.pickup_time)} and delivers at ${clockText(q.delivery_time)}` +
        ` (in ${duration(q.delivery_time - model.now())}${q.delivery_time > q.latest ? `, ${duration(q.delivery_time - q.latest)} late` : ''}).`;
    } else {
      out.className = 'error';
      out.textContent = `Rejected ${q.id}: ${q.reason || 'no robot can do it'}.`;
    }
    out.setAttribute('data-request', q.id);
    refreshSoon('schedule');
  } else {
    out.className = 'error';
    out.textContent = `Not sent — ${errorText(r)}`;
    const field = r.data && r.data.field;
    if (field && $(field)) $(field).focus();
  }
}

async function cancelRequest(id) {
  const r = await api.del(`/api/v1/requests/${encodeURIComponent(id)}`);
  const out = $('answer');
  if (r.ok) {
    model.setRequests([r.data]);
    requestsTable.update(r.data, model.now());
    out.className = 'ok';
    out.textContent = `Cancelled ${id}.`;
  } else {
    out.className = 'error';
    out.textContent = `Could not cancel ${id}: ${errorText(r)}`;
    // Refused because it is settled (dropped, delivered…): the row shows what it is now.
    if (r.status !== 0) reloadRequest(id);
  }
}

// ---- operator actions ---------------------------------------------------------------------

// What each robot action asks before it is sent, and what it says once done.
const ROBOT_ACTS = {
  dead: { ask: (id) => `Mark ${id} dead? Items aboard are lost; its other work is re-planned.`, done: 'marked dead' },
  decommission: { ask: (id) => `Decommission ${id}? It delivers what it holds and takes no new work.`, done: 'decommissioned' },
  pause: {
    ask: (id) => `Pause ${id}? It stops once it reaches the next node or finishes what it is doing, and begins nothing new until resumed. ` +
      'The planner is not told: if it stays paused past the delay threshold, its work not yet aboard is re-planned.',
    done: 'paused',
  },
  resume: { ask: (id) => `Resume ${id}? It carries on with its plan.`, done: 'resumed' },
};

async function robotAction(act, id) {
  const what = ROBOT_ACTS[act];
  if (!what || !window.confirm(what.ask(id))) return;
  const r = await api.post(`/api/v1/robots/${encodeURIComponent(id)}/${act}`);
  const out = $('op-answer');
  if (r.ok) {
    out.className = 'ok';
    if (act === 'pause' || act === 'resume') {
      // The answer is the robot: its row shows it at once, before the event arrives.
      if (r.data && r.data.id) model.setRobots([r.data]);
      const p = model.plans.get(id);
      if (p) p.paused = act === 'pause';
      robotsTable.update(id, model);
      out.textContent = `${id} ${what.done}.`;
    } else {
      out.textContent = `${id} ${what.done}; re-planned: ${r.data.revised.join(', ') || 'nobody'}.`;
    }
  } else {
    out.className = 'error';
    out.textContent = `${id}: ${errorText(r)}`;
  }
  refreshSoon('schedule');
  refreshSoon('requests');
}

async function edgeAction(block) {
  const from = $('edge-from').value.trim();
  const to = $('edge-to').value.trim();
  const out = $('op-answer');
  const r = await api.post(`/api/v1/map/edges/${block ? 'block' : 'reopen'}`, { from, to });
  if (r.ok) {
    model.setMap(r.data);
    out.className = 'ok';
    out.textContent = `${from} – ${to} ${block ? 'blocked' : 'reopened'}.`;
    invalidate({ map: true });
  } else {
    out.className = 'error';
    out.textContent = `${block ? 'Block' : 'Reopen'}: ${errorText(r)}`;
  }
}

// ---- the map's clicks ---------------------------------------------------------------------

function mapClick(e) {
  const L = model.layout;
  if (!L) return;
  const box = $('map').getBoundingClientRect();
  const x = e.clientX - box.left, y = e.clientY - box.top;
  if ($('edge-mode').checked && role === 'operator') {
    const edge = mapView.edgeAt(L, x, y);
    if (!edge) return;
    [$('edge-from').value, $('edge-to').value] = edge;
    mapView.selected.edge = edge;
  } else {
    const n = mapView.nodeAt(L, x, y);
    if (!n) return;
    $(clickTarget).value = n;
    setClickTarget(clickTarget === 'pickup' ? 'dropoff' : 'pickup');
    syncSelection();
  }
  invalidate({ map: true });
}

function setClickTarget(t) {
  clickTarget = t;
  $('mapmode').innerHTML = '';
  $('mapmode').append('Click the map to choose the ', Object.assign(document.createElement('b'), { textContent: t }), '.');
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
  const me = await probe.get('/api/v1/me');
  if (!me.ok) return errorText(me);
  sessionStorage.setItem(KEY, JSON.stringify({ token, role: me.data.role, id: me.data.id }));
  return start();
}

function signOut(why) {
  sessionStorage.removeItem(KEY);
  if (abort) abort.abort();
  api = null;
  conn.reset();
  model.freeze(null);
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

async function start() {
  const s = JSON.parse(sessionStorage.getItem(KEY) || 'null');
  if (!s) return signOut();
  api = new Api(s.token);
  api.onContact = (ok) => conn.contact(ok);
  role = s.role;
  model = new Model();
  window.baton.model = model;
  document.body.classList.toggle('operator', role === 'operator');
  robotsTable.operator = role === 'operator';
  $('who').textContent = role === 'operator' ? 'signed in as the operator' : `signed in as ${s.role} ${s.id}`;
  $('signin').hidden = true;
  $('app').hidden = false;
  $('signout').hidden = false;
  $('conn').textContent = 'connecting…';
  abort = new AbortController();
  listen(api, abort.signal);
  return null;
}

// ---- start-up -----------------------------------------------------------------------------

function init() {
  mapView = new MapView($('map'), $('map-base'));
  mapView.onResize = () => invalidate({ map: true });
  timeline = new Timeline($('timeline'), $('tl-scroll'), $('tl-space'));
  timeline.onScroll = () => invalidate({ timeline: true });
  requestsTable = new RequestsTable($('requests').tBodies[0], $('req-scroll'), cancelRequest);
  robotsTable = new RobotsTable($('robots').tBodies[0], $('rob-scroll'), robotAction);
  eventLog = new EventLog($('log'));
  window.baton = {
    model,
    applyEvent,
    redrawAll,
    frame: () => { Object.assign(dirty, { map: true, timeline: true }); frame(); },
    pause: (p) => { paused = p; },
    logText: () => eventLog.text(),
    // The connection as the page sees it (up, when it was lost and came back, tries).
    conn: () => conn.snapshot(),
    get _views() { return { mapView, timeline, requestsTable, robotsTable, eventLog }; },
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
  for (const id of ['pickup', 'dropoff']) {
    $(id).addEventListener('focus', () => setClickTarget(id));
    $(id).addEventListener('input', syncSelection);
  }
  $('edge-mode').addEventListener('change', (e) => {
    if (!e.target.checked) mapView.selected.edge = null;
    invalidate({ map: true });
  });
  $('block').addEventListener('click', () => edgeAction(true));
  $('reopen').addEventListener('click', () => edgeAction(false));
  $('hide-revisions').addEventListener('change', (e) => {
    eventLog.hideRevisions = e.target.checked;
    eventLog.render(model.log);
  });
  window.addEventListener('resize', () => invalidate({ map: true, timeline: true }));
  // Robots move between events: positions every second, planned times every few.
  // While the server is unreachable neither runs: the clock shows the time it stopped at.
  setInterval(() => { if (api && !paused && conn.up) refreshSoon('schedule'); }, 1000);
  setInterval(() => {
    if (!api) return;
    showClock();
    if (!conn.up) showBanner();
    if (!paused && conn.up) invalidate({ map: true, timeline: true });
  }, 250);
  if (sessionStorage.getItem(KEY)) start();
  else signOut();
}

init();
