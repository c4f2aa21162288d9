// The dashboard's start-up: the views made, the controls wired, the timers that keep the page
// moving between events, and the test hooks. What each part does is in its own module:
// session.js (sign-in and out), connection.js (the stream, reloads, the banner), events.js,
// refresh.js (snapshots), frame.js (drawing once per frame), requests-view.js (the user's own
// requests, cancel, the detail), form.js, map-input.js, operator.js, alerts.js.

import { $, page, views, isMine } from './page.js';
import { MapView } from './mapview.js';
import { Timeline } from './timeline.js';
import { RequestsTable, RobotsTable, EventLog } from './lists.js';
import { AnswerLine, submitRequest } from './form.js';
import { Alerts } from './alerts.js';
import { Detail } from './detail.js';
import { Operator } from './operator.js';
import { invalidate, frameNow, redrawAll } from './frame.js';
import { applyEvent } from './events.js';
import { conn, showClock, showBanner } from './connection.js';
import { refreshSoon } from './refresh.js';
import { requestAction, detailClosed, followMine } from './requests-view.js';
import { wireMap } from './map-input.js';
import { signIn, signOut, start, hasSession } from './session.js';

const ROW_PX = 27; // --row in style.css
const CARD_PX = 50; // --card in style.css

// What the tests read of the page (window.baton).
function testHooks() {
  return {
    model: page.model,
    applyEvent,
    redrawAll,
    frame: frameNow,
    pause: (p) => { page.paused = p; },
    logText: () => views.eventLog.text(),
    // The connection as the page sees it (up, when it was lost and came back, tries).
    conn: () => conn.snapshot(),
    get _views() { return views; },
    // The map's labels as drawn in the last frame, in page pixels.
    labelBoxes: () => pageBoxes(views.mapView.labelBoxes),
    // The map's label for a place shown on hover or focus (null when none), in page pixels.
    calloutBox: () => (views.mapView.calloutBox ? pageBoxes([views.mapView.calloutBox])[0] : null),
    // Where node `id` is drawn on the map, in page pixels (for tests that click the map).
    nodePixel: (id) => {
      const L = page.model.layout;
      const n = L && L.nodes[L.index.get(id)];
      if (!n) return null;
      const box = $('map').getBoundingClientRect();
      const [x, y] = views.mapView.px(n);
      return { x: box.left + x, y: box.top + y };
    },
  };
}

function pageBoxes(boxes) {
  const box = $('map').getBoundingClientRect();
  return boxes.map((b) => ({ text: b.text, x0: box.left + b.x0, y0: box.top + b.y0, x1: box.left + b.x1, y1: box.top + b.y1 }));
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
  wireMap();
  $('only-mine').addEventListener('change', (e) => {
    views.requestsTable.onlyMine = e.target.checked;
    invalidate({ requests: true });
  });
  $('hide-revisions').addEventListener('change', (e) => {
    views.eventLog.hideRevisions = e.target.checked;
    views.eventLog.render(page.model.log);
  });
  window.addEventListener('resize', () => invalidate({ map: true, timeline: true }));
  // Phone: requests are cards, taller than table rows (style.css).
  const phone = window.matchMedia('(max-width: 760px)');
  const cards = () => views.requestsTable.setRowHeight(phone.matches ? CARD_PX : ROW_PX);
  phone.addEventListener('change', cards);
  cards();
}

function makeViews() {
  views.mapView = new MapView($('map'), $('map-base'), $('map-places'));
  views.mapView.onResize = () => invalidate({ map: true });
  views.mapView.onChange = () => invalidate({ map: true });
  views.timeline = new Timeline($('timeline'), $('tl-scroll'), $('tl-space'));
  views.timeline.onScroll = () => invalidate({ timeline: true });
  views.requestsTable = new RequestsTable($('requests').tBodies[0], $('req-scroll'), requestAction, isMine);
  views.robotsTable = new RobotsTable($('robots').tBodies[0], $('rob-scroll'), (act, id) => views.operator.robot(act, id));
  views.eventLog = new EventLog($('log'));
  views.answer = new AnswerLine($('answer'));
  views.alerts = new Alerts($('alerts'), $('alert-count'));
  views.detail = new Detail($('detail-pane'), () => page.api);
  views.detail.onClose = detailClosed;
  views.operator = new Operator({ api: () => page.api, model: () => page.model, robotsTable: views.robotsTable, refreshSoon, invalidate });
}

// Robots move between events: positions every second, planned times every few. While the
// server is unreachable neither runs: the clock shows the time it stopped at. Planned times
// say "in 3 min": the answer line and the detail say them again each second.
function timers() {
  const live = () => page.api && !page.paused && conn.up;
  setInterval(() => { if (live()) refreshSoon('schedule'); }, 1000);
  setInterval(() => {
    if (!page.api) return;
    showClock();
    if (!conn.up) showBanner();
    if (live()) invalidate({ map: true, timeline: true });
  }, 250);
  setInterval(() => { if (page.api && !page.paused) followMine(page.model.now()); }, 1000);
}

function init() {
  makeViews();
  window.baton = testHooks();
  wire();
  timers();
  if (hasSession()) start();
  else signOut();
}

init();
