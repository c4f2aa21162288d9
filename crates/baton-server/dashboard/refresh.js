// Snapshot refreshes between events: throttled per kind (schedule ≤ 2.5/s, requests ≤ 1.5/s),
// held back while the server asks to wait (429, 503), and dropped when the page signed out or
// reloaded everything while they waited.

import { page, views } from './page.js';
import { Backoff } from './api.js';
import { LIVE } from './lists.js';
import { invalidate } from './frame.js';
import { conn, generation } from './connection.js';
import { fillNodes } from './map-input.js';
import { showRequest } from './requests-view.js';

const pending = { schedule: false, requests: false, map: false };
// Requests named by events since the last requests refresh (reloaded by id).
export const dirtyRequests = new Set();
const lastRun = { schedule: 0, requests: 0, map: 0 };
const MIN_GAP = { schedule: 400, requests: 700, map: 200 };
let holdUntil = 0; // performance.now() before which no refresh runs (the server asked to wait)
const pollRetry = new Backoff(1000, 30000);

export function refreshSoon(what, id) {
  if (id) dirtyRequests.add(id);
  if (pending[what]) return;
  pending[what] = true;
  const wait = Math.max(0, lastRun[what] + MIN_GAP[what] - performance.now(), holdUntil - performance.now());
  const session = page.api;
  const gen = generation();
  setTimeout(() => {
    pending[what] = false;
    lastRun[what] = performance.now();
    // Signed out (or in again) meanwhile: this refresh belonged to the old session. Down:
    // the reload after reconnecting brings everything.
    if (page.api && page.api === session && conn.up && gen === generation()) refresh[what](session, gen);
    else if (id && page.api === session) dirtyRequests.add(id);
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
const stale = (a, gen) => page.api !== a || gen !== generation();

const refresh = {
  async schedule(a, gen) {
    // The schedule first: the robots read after it reflect at least its last event, so an
    // event after that one (a death the stream brought meanwhile) is newer than the list.
    const s = await a.get('/api/v1/schedule');
    const r = s.ok ? await a.get('/api/v1/robots') : s;
    paced([s, r]);
    if (stale(a, gen)) return;
    const { model } = page;
    if (s.ok) model.setSchedule(s.data);
    if (r.ok) {
      model.setRobots(r.data.robots, s.data.last_event ?? 0);
      if (page.role === 'operator') views.alerts.syncRobots(model.robots, model.now());
    }
    invalidate({ map: true, timeline: true, robots: true });
  },
  async requests(a, gen) {
    const live = await a.get('/api/v1/requests?status=live');
    paced([live]);
    if (stale(a, gen) || !live.ok) return;
    const settled = await settledSince(a, live.data.requests);
    if (stale(a, gen)) return;
    const { model } = page;
    model.setRequests(live.data.requests);
    model.setRequests(settled);
    if (page.role === 'operator') views.alerts.syncRequests(model.requests, model.now());
    invalidate({ requests: true });
  },
  async map(a, gen) {
    const m = await a.get('/api/v1/map');
    if (stale(a, gen)) return;
    if (m.ok) {
      page.model.setMap(m.data);
      fillNodes();
      views.operator.blockedList();
    }
    invalidate({ map: true });
  },
};

// The requests that settled since the last refresh: named by an event, or shown as live here
// but no longer in the server's live list `live` (settled without an event).
async function settledSince(a, live) {
  const liveIds = new Set(live.map((q) => q.id));
  for (const q of page.model.requests.values()) {
    if (LIVE.has(q.status) && !liveIds.has(q.id)) dirtyRequests.add(q.id);
  }
  const gone = [...dirtyRequests].filter((id) => !liveIds.has(id));
  dirtyRequests.clear();
  // Each by id while they are few (a person's key may make about ten calls a second).
  if (gone.length > 8) {
    const all = await a.get('/api/v1/requests');
    return all.ok ? all.data.requests : [];
  }
  const got = await Promise.all(gone.map((id) => a.get(`/api/v1/requests/${encodeURIComponent(id)}`)));
  return got.filter((g) => g.ok).map((g) => g.data);
}

// One request again from the server (after a cancel it refused: the row must say why).
export async function reloadRequest(id) {
  const a = page.api;
  const r = await a.get(`/api/v1/requests/${encodeURIComponent(id)}`);
  if (page.api !== a || !r.ok) return;
  page.model.setRequests([r.data]);
  showRequest(r.data, page.model.now());
}
