// The connection. While the server answers, the page follows the event stream and polls
// snapshots. When a call gets no answer or the stream breaks, the page is down: the banner
// says so, the clock stops at the server time last heard, polling stops, and the page tries
// again after waits that grow (Backoff: 0.5 s doubling to 5 s, jittered). A try reloads every
// snapshot; when one succeeds the page shows exactly the server's state (whatever happened
// meanwhile, a restart included), the stream resumes from the snapshot's last event, and the
// banner goes.

import { $, page, views } from './page.js';
import { Backoff, Connection } from './api.js';
import { clockText, serverText, duration } from './state.js';
import { redrawAll } from './frame.js';
import { applyEvent, logLine } from './events.js';
import { dirtyRequests } from './refresh.js';
import { fillNodes } from './map-input.js';
import { followMine } from './requests-view.js';
import { signOut } from './session.js';

export const conn = new Connection();
const retry = new Backoff(500, 5000);
let streamCtl = null; // aborts the open event stream (when a call finds the server gone)
let gen = 0; // bumped at each reload: answers asked for before it are dropped
const STEADY_MS = 10000; // a stream open this long resets the backoff

// Which reload the page is at (refreshes asked for before it are dropped).
export const generation = () => gen;

conn.onLost = (why) => {
  const { model } = page;
  model.freeze(model.timeAt(conn.heardAt));
  if (streamCtl) streamCtl.abort();
  logLine('connection_lost', why);
  if (page.role === 'operator') views.alerts.raise('connection', 'server', `the server does not answer (${why}); the page may be out of date`, model.now());
  $('conn').textContent = 'disconnected';
  showClock();
  showBanner();
};

// The wall-clock time the page is at (in the viewer's zone), server time only as a tooltip.
export function showClock() {
  const { model } = page;
  const speed = model.clock.speedup !== 1 ? ` · demo time ×${model.clock.speedup}` : '';
  const now = model.now();
  $('clock').textContent = `${clockText(now)}${conn.up ? speed : ' — stopped'}`;
  $('clock').title = `server time ${serverText(now)}`;
  $('clock').classList.toggle('stopped', !conn.up);
}

export function showBanner() {
  const b = $('banner');
  if (conn.up) {
    if (b.dataset.state === 'down') {
      b.dataset.state = 'up';
      const note = Object.assign(document.createElement('span'), { className: 'sr', textContent: 'Reconnected: the page shows the server\'s state again.' });
      b.replaceChildren(note);
    }
    return;
  }
  if (b.dataset.state !== 'down') downBanner(b);
  const wait = conn.nextTry == null ? null : Math.max(0, Math.ceil((conn.nextTry - Date.now()) / 1000));
  b.querySelector('.retry').textContent = wait == null || wait === 0 ? 'Trying now…' : `Next try in ${wait} s (tried ${conn.tries} time${conn.tries === 1 ? '' : 's'}).`;
}

// The banner's text while the server cannot be reached.
function downBanner(b) {
  b.dataset.state = 'down';
  const since = new Date(conn.heardAt).toLocaleTimeString();
  const head = Object.assign(document.createElement('strong'), { textContent: 'Disconnected — reconnecting…' });
  const body = Object.assign(document.createElement('span'), {
    className: 'why',
    textContent: `No answer from the server since ${since} (${conn.why}). The server clock is stopped at ${clockText(page.model.now())}; ` +
      'what this page shows may be out of date until it reconnects, and nothing can be sent meanwhile.',
  });
  // The countdown changes every second: kept out of what a screen reader announces.
  const next = Object.assign(document.createElement('span'), { className: 'retry' });
  next.setAttribute('aria-hidden', 'true');
  b.replaceChildren(head, ' ', body, ' ', next);
}

// Clears the banner (sign-out).
export function clearBanner() {
  $('banner').dataset.state = '';
  $('banner').replaceChildren();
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
export async function listen(a, signal) {
  let waitFirst = false;
  for (;;) {
    const after = await reload(a, signal, waitFirst);
    if (after == null) return;
    const opened = performance.now();
    const why = await follow(a, after, signal);
    if (why == null || signal.aborted || page.api !== a) return;
    const lasted = performance.now() - opened;
    if (lasted >= STEADY_MS) retry.reset();
    // A stream that ends at once from a server that answers (a connection limit, say) is
    // not opened again at once: the next try waits its turn.
    waitFirst = lasted < STEADY_MS / 5;
    if (conn.up) $('conn').textContent = `reconnecting (${why})…`;
  }
}

// Follows the stream after event `after` until it ends; returns why it ended, or null when
// the session ended (signed out, or the key is no longer known).
async function follow(a, after, signal) {
  streamCtl = new AbortController();
  const stop = () => streamCtl.abort();
  signal.addEventListener('abort', stop, { once: true });
  let why = 'the server closed the event stream';
  try {
    $('conn').textContent = 'live';
    await a.stream(after, applyEvent, streamCtl.signal);
  } catch (e) {
    if (signal.aborted) return null;
    if (e.status === 401) {
      signOut('the server no longer knows this key');
      return null;
    }
    why = e.status === 0 ? 'the event stream broke' : e.message;
    if (e.status === 0) conn.lost(why);
  }
  signal.removeEventListener('abort', stop);
  return why;
}

// Reloads every snapshot until it succeeds (tries after the first wait their backoff);
// returns the event id to resume the stream after, or null when signed out meanwhile.
async function reload(a, signal, waitFirst) {
  let wait = waitFirst ? retry.next() : 0;
  for (;;) {
    if (wait > 0) await pause(wait, signal);
    if (signal.aborted || page.api !== a) return null;
    if (!conn.up) conn.tries += 1;
    conn.nextTry = null;
    if (!conn.up) showBanner();
    const got = await a.snapshots();
    if (signal.aborted || page.api !== a) return null;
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
  const { model } = page;
  gen += 1;
  const after = model.resync(got);
  dirtyRequests.clear();
  fillNodes();
  redrawAll();
  followMine(model.now());
  if (page.role === 'operator') {
    views.alerts.syncRobots(model.robots, model.now());
    views.alerts.syncRequests(model.requests, model.now());
  }
  views.operator.blockedList();
  if (!conn.up) {
    // Back after an outage: the next one starts with short waits again. (A stream that keeps
    // ending at once while the server answers never gets here: its waits keep growing.)
    retry.reset();
    const down = conn.back();
    logLine('resynced', `the server was unreachable for ${duration(down / 1000)}; everything reloaded from it`);
    showClock();
    showBanner();
    views.alerts.resolve('connection', 'server');
  }
  return after;
}
