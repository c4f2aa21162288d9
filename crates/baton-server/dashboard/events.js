// The event stream applied to the page: the model first, then the one request row, the robot
// rows, the log line and the alerts an event concerns; the canvases are redrawn in the next
// frame, and the snapshots it makes stale are refreshed soon.

import { page, views } from './page.js';
import { invalidate } from './frame.js';
import { refreshSoon } from './refresh.js';
import { showRequest } from './requests-view.js';

// Applies one event from the stream. Any event naming an item reloads that request (its
// status, robots and times are the server's).
export function applyEvent(ev) {
  const { model, role } = page;
  const out = model.applyEvent(ev);
  if (!out) return;
  const live = ev.seq > model.snapshotSeq;
  // The backlog on first connect can be thousands of events: their log lines wait for the
  // next frame (one render for all); live events show at once.
  if (live) views.eventLog.add(ev);
  else invalidate({ log: true });
  // Alerts are for what happens while the page watches: not the backlog replayed after a
  // reload, but every event after it, even one a snapshot refreshed since already reflects
  // (a refresh can answer before the stream brings the event).
  if (ev.seq > model.backlogSeq && role === 'operator') views.alerts.applyEvent(ev);
  const now = model.now();
  if (out.request) {
    const q = model.requests.get(out.request);
    if (q) showRequest(q, now);
    if (views.detail.id === out.request) views.detail.reload();
  }
  for (const id of out.robots) if (id) views.robotsTable.update(id, model);
  invalidate({ map: true, timeline: out.timeline || out.map });
  if (!page.paused) {
    if (out.schedule) refreshSoon('schedule');
    if (out.requests || ev.item) refreshSoon('requests', ev.item);
    if (out.map) refreshSoon('map');
  }
}

// A line of the page's own in the log (the connection lost, the state reloaded).
export function logLine(kind, detail) {
  const line = { seq: null, time: page.model.now(), kind, detail };
  page.model.log.push(line);
  views.eventLog.add(line);
}
