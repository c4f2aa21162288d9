// Drawing at most once per frame: events and refreshes mark parts of the page dirty, and one
// requestAnimationFrame redraws what is dirty. redrawAll draws every pane now (sign-in, a
// reload, and what the benchmark calls a full redraw).

import { page, views } from './page.js';
import { followMine } from './requests-view.js';

const dirty = { map: false, timeline: false, requests: false, robots: false, log: false };
let frameQueued = false;

export function invalidate(parts) {
  Object.assign(dirty, parts);
  if (!frameQueued) {
    frameQueued = true;
    requestAnimationFrame(frame);
  }
}

export function frame() {
  frameQueued = false;
  const { model } = page;
  const now = model.now();
  if (dirty.map) views.mapView.draw(model, now);
  if (dirty.timeline) views.timeline.draw(model, now);
  if (dirty.requests) {
    views.requestsTable.render(model.requests, now);
    followMine(now);
  }
  if (dirty.robots) views.robotsTable.render(model);
  if (dirty.log) views.eventLog.render(model.log);
  for (const k of Object.keys(dirty)) dirty[k] = false;
}

// The map and timelines drawn now (tests read what the last frame drew).
export function frameNow() {
  Object.assign(dirty, { map: true, timeline: true });
  frame();
}

// Every pane from the model, now.
export function redrawAll() {
  const { model } = page;
  const now = model.now();
  views.mapView.draw(model, now, true);
  views.timeline.draw(model, now);
  views.requestsTable.render(model.requests, now);
  views.robotsTable.render(model);
  views.eventLog.render(model.log);
}
