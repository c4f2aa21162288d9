// The dashboard's wiring: sign-in, loading snapshots from the API, the live event stream,
// the request form, cancelling, operator actions, and drawing at most once per frame.

import { Api, errorText } from './api.js';
import { Model, clockText, duration } from './state.js';
import { MapView } from './mapview.js';
import { Timeline } from './timeline.js';
import { RequestsTable, RobotsTable, EventLog } from './lists.js';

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
// rows and the log line it concerns; the canvases are redrawn in the next frame.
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
    if (out.requests || out.request) refreshSoon('requests', out.request);
    if (out.map) refreshSoon('map');
  }
}

async function listen() {
  abort = new AbortController();
  const signal = abort.signal;
  let backoff = 500;
  while (!signal.aborted) {
    try {
      $('conn').textContent = 'live';
      await api.stream(model.lastSeq, applyEvent, signal);
      backoff = 500;
    } catch (e) {
      if (signal.aborted) return;
      if (e.status === 401) return signOut('the server no longer knows this key');
    }
    if (signal.aborted) return;
    $('conn').textContent = 'reconnecting…';
    await new Promise((r) => setTimeout(r, backoff));
    backoff = Math.min(8000, backoff * 2);
    refreshSoon('schedule');
    refreshSoon('requests');
  }
}

// ---- snapshots ----------------------------------------------------------------------------

const pending = { schedule: false, requests: false, map: false };
const dirtyRequests = new Set();
const lastRun = { schedule: 0, requests: 0, map: 0 };
const MIN_GAP = { schedule: 400, requests: 700, map: 200 };

function refreshSoon(what, id) {
  if (id) dirtyRequests.add(id);
  if (pending[what]) return;
  pending[what] = true;
  const wait = Math.max(0, lastRun[what] + MIN_GAP[what] - performance.now());
  const session = api;
  setTimeout(() => {
    pending[what] = false;
    lastRun[what] = performance.now();
    // Signed out (or in again) meanwhile: this refresh belonged to the old session.
    if (api && api === session) refresh[what](session);
  }, wait);
}

// Each refresh runs for the session `a` it was asked in, and drops its answer if the page
// signed out (or in as someone else) while it waited.
const refresh = {
  async schedule(a) {
    const [s, r] = await Promise.all([a.get('/api/v1/schedule'), a.get('/api/v1/robots')]);
    if (api !== a) return;
    if (s.ok) model.setSchedule(s.data);
    if (r.ok) model.setRobots(r.data.robots);
    invalidate({ map: true, timeline: true, robots: true });
  },
  async requests(a) {
    // The live ones (their planned times move), and those just settled.
    const ids = [...dirtyRequests];
    dirtyRequests.clear();
    const live = await a.get('/api/v1/requests?status=live');
    const liveIds = new Set(live.ok ? live.data.requests.map((q) => q.id) : []);
    const gone = ids.filter((id) => !liveIds.has(id));
    let settled = [];
    if (gone.length > 30) {
      const all = await a.get('/api/v1/requests');
      if (all.ok) settled = all.data.requests;
    } else {
      const got = await Promise.all(gone.map((id) => a.get(`/api/v1/requests/${encodeURIComponent(id)}`)));
      settled = got.filter((g) => g.ok).map((g) => g.data);
    }
    if (api !== a) return;
    if (live.ok) model.setRequests(live.data.requests);
    model.setRequests(settled);
    invalidate({ requests: true });
  },
  async map(a) {
    const m = await a.get('/api/v1/map');
    if (api !== a) return;
    if (m.ok) {
      model.setMap(m.data);
      fillNodes();
    }
    invalidate({ map: true });
  },
};

async function loadAll() {
  const [clock, map, sched, robots, reqs] = await Promise.all([
    api.get('/api/v1/clock'),
    api.get('/api/v1/map'),
    api.get('/api/v1/schedule'),
    api.get('/api/v1/robots'),
    api.get('/api/v1/requests'),
  ]);
  for (const r of [sched, robots, reqs]) {
    if (r.status === 401) return signOut('the server does not know this key');
    if (!r.ok) throw new Error(errorText(r));
  }
  if (clock.ok) model.setClock(clock.data);
  if (map.ok) model.setMap(map.data);
  model.setRobots(robots.data.robots);
  model.setSchedule(sched.data);
  model.setRequests(reqs.data.requests);
  fillNodes();
  redrawAll();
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
  }
}

// ---- operator actions ---------------------------------------------------------------------

async function robotAction(act, id) {
  const what = act === 'dead' ? `Mark ${id} dead? Items aboard are lost; its other work is re-planned.` : `Decommission ${id}? It delivers what it holds and takes no new work.`;
  if (!window.confirm(what)) return;
  const r = await api.post(`/api/v1/robots/${encodeURIComponent(id)}/${act}`);
  const out = $('op-answer');
  if (r.ok) {
    out.className = 'ok';
    out.textContent = `${id} ${act === 'dead' ? 'marked dead' : 'decommissioned'}; re-planned: ${r.data.revised.join(', ') || 'nobody'}.`;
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
  role = s.role;
  model = new Model();
  window.baton.model = model;
  document.body.classList.toggle('operator', role === 'operator');
  robotsTable.operator = role === 'operator';
  $('who').textContent = role === 'operator' ? 'signed in as the operator' : `signed in as ${s.role} ${s.id}`;
  $('signin').hidden = true;
  $('app').hidden = false;
  $('signout').hidden = false;
  try {
    await loadAll();
  } catch (e) {
    $('answer').className = 'error';
    $('answer').textContent = `Could not load: ${e.message}`;
  }
  listen();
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
  setInterval(() => { if (api && !paused) refreshSoon('schedule'); }, 1000);
  setInterval(() => {
    if (!api) return;
    $('clock').textContent = `server time ${clockText(model.now())}${model.clock.speedup !== 1 ? ` (×${model.clock.speedup})` : ''}`;
    if (!paused) invalidate({ map: true, timeline: true });
  }, 250);
  if (sessionStorage.getItem(KEY)) start();
  else signOut();
}

init();
