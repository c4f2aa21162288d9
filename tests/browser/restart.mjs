// The dashboard after outages, in real headless Chromium against `baton serve --demo`:
//   node tests/browser/restart.mjs URL DATA_DIR [SCREENSHOT_DIR]
// Started by crates/baton-cli/tests/dashboard_restart.rs, which owns the server: this script
// asks it to kill and to start the server by printing `@@ kill` or `@@ start` on stdout and
// reads `ok …` (or `error …`) on stdin.
//
// With the page open and signed in as the operator and requests live:
//  1. the page loses the network (Chromium offline) while the server carries on: an edge is
//     blocked that cuts off a hard-window request's dropoff, so re-planning drops it, and
//     another request is cancelled; the page must show the banner and a stopped clock, and
//     once back online every request row must equal the server's within 5 s, the dropped
//     one saying so;
//  2. the server is killed (SIGKILL) and kept down a few seconds: the banner shows, the clock
//     stands still; it is started again on the same data folder, and within 5 s of the page
//     reconnecting every request row (and robot row) equals the server's and the banner is
//     gone.
// Exits non-zero with the reason on the first failed expectation.

import { chromium } from 'playwright-core';
import { readFileSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { createInterface } from 'node:readline';

const [url, dataDir, shots] = process.argv.slice(2);
if (!url || !dataDir) {
  console.error('usage: node restart.mjs URL DATA_DIR [SCREENSHOT_DIR]');
  process.exit(2);
}
const chromiumPath = process.env.BATON_CHROMIUM || '/usr/bin/chromium';
const personKey = readFileSync(join(dataDir, 'demo-person-key'), 'utf8').trim();
const operatorToken = readFileSync(join(dataDir, 'operator-token'), 'utf8').trim();
// How soon after reconnecting the page must equal the server (the issue's bound).
const SYNC_BOUND_MS = 5000;
// The page's reconnect backoff caps its wait at 5 s (app.js): it must be back within that and
// its reload after the server listens again; 5 s more allows for a busy machine.
const RECONNECT_BOUND_MS = 10000;

let step = 'start';
const t0 = Date.now();
function say(s) {
  step = s;
  console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${s}`);
}
function expect(cond, what) {
  if (!cond) throw new Error(`expected ${what}`);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// ---- the server's side, through the API ---------------------------------------------------

async function api(method, path, token, body) {
  const headers = { Authorization: `Bearer ${token}` };
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(new URL(path, url), { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  return { status: res.status, data: text ? JSON.parse(text) : null };
}

async function serverNow() {
  return (await api('GET', '/api/v1/clock', operatorToken)).data.now;
}

// Posts a request as the demo person; returns its RequestView (accepted or not).
async function post(pickup, dropoff, readyMin, withinMin, window = 'soft') {
  const now = await serverNow();
  const earliest = now + 60 * readyMin;
  const r = await api('POST', '/api/v1/requests', personKey, { pickup, dropoff, window, earliest, latest: earliest + 60 * withinMin, size: 1 });
  expect(r.status === 201 || r.status === 200, `the request ${pickup} → ${dropoff} answered (got ${r.status} ${JSON.stringify(r.data)})`);
  return r.data;
}

async function serverRequests() {
  const r = await api('GET', '/api/v1/requests', operatorToken);
  expect(r.status === 200, `GET /api/v1/requests answered (got ${r.status})`);
  return new Map(r.data.requests.map((q) => [q.id, q]));
}

async function serverRobots() {
  const r = await api('GET', '/api/v1/robots', operatorToken);
  expect(r.status === 200, `GET /api/v1/robots answered (got ${r.status})`);
  return new Map(r.data.robots.map((x) => [x.id, x.status]));
}

// The server's events after `after`, read from the stream until it goes quiet.
async function serverEvents(after) {
  const ctl = new AbortController();
  const res = await fetch(new URL('/api/v1/events', url), {
    headers: { Authorization: `Bearer ${operatorToken}`, 'Last-Event-ID': String(after) },
    signal: ctl.signal,
  });
  const reader = res.body.getReader();
  const dec = new TextDecoder();
  let text = '';
  for (;;) {
    const quiet = sleep(800).then(() => null);
    const got = await Promise.race([reader.read(), quiet]);
    if (!got || got.done) break;
    text += dec.decode(got.value, { stream: true });
  }
  ctl.abort();
  return text.split('\n').filter((l) => l.startsWith('data:')).map((l) => JSON.parse(l.slice(5)));
}

// ---- the test's owner (the Rust test): kill and start the server --------------------------

const lines = createInterface({ input: process.stdin });
const answers = [];
let waiting = null;
lines.on('line', (l) => {
  if (waiting) {
    const w = waiting;
    waiting = null;
    w(l);
  } else answers.push(l);
});
async function owner(what) {
  console.log(`@@ ${what}`);
  const line = answers.length ? answers.shift() : await new Promise((r) => { waiting = r; });
  expect(line.startsWith('ok'), `the test to ${what} the server (got "${line}")`);
  return line;
}

// ---- the page -----------------------------------------------------------------------------

// What the page shows against what the server says: a list of differences (empty: equal).
// Requests: the model's (every one) and each rendered row's id and status; all of them must
// be rendered (there are few enough to fit the list). Robots: each row's status.
async function differences(page) {
  const [server, robots] = [await serverRequests(), await serverRobots()];
  const shown = await page.evaluate(() => ({
    model: [...window.baton.model.requests.values()].map((q) => [q.id, q.status]),
    rows: [...document.querySelectorAll('#requests tbody tr[id^="req-"]')].map((tr) => [tr.id.slice(4), tr.dataset.status]),
    robots: [...document.querySelectorAll('#robots tbody tr[id^="robot-"]')].map((tr) => [tr.id.slice(6), tr.dataset.status]),
  }));
  const diff = [];
  const model = new Map(shown.model);
  const rows = new Map(shown.rows);
  for (const [id, q] of server) {
    if (model.get(id) !== q.status) diff.push(`${id}: server ${q.status}, page model ${model.get(id) ?? 'missing'}`);
    if (rows.get(id) !== q.status) diff.push(`${id}: server ${q.status}, row ${rows.get(id) ?? 'missing'}`);
  }
  for (const id of model.keys()) if (!server.has(id)) diff.push(`${id}: on the page, not on the server`);
  for (const [id, st] of robots) {
    const row = shown.robots.find(([r]) => r === id);
    if (!row || row[1] !== st) diff.push(`robot ${id}: server ${st}, row ${row ? row[1] : 'missing'}`);
  }
  return diff;
}

// Waits until the page equals the server; returns the ms it took. Fails after `bound` ms with
// the differences last seen.
async function equalWithin(page, bound, what) {
  const start = Date.now();
  let diff = [];
  while (Date.now() - start < bound) {
    diff = await differences(page);
    if (diff.length === 0) return Date.now() - start;
    await sleep(100);
  }
  throw new Error(`expected ${what} within ${bound} ms; still different: ${diff.join('; ')}`);
}

async function banner(page) {
  return page.evaluate(() => {
    const b = document.getElementById('banner');
    if (!b) return { state: null, text: '', role: null, live: null, height: 0 };
    const box = b.getBoundingClientRect();
    return { state: b.dataset.state, text: b.textContent, role: b.getAttribute('role'), live: b.getAttribute('aria-live'), height: box.height };
  });
}

// The page's clock, read twice `ms` apart: the model's time and the header's text.
async function clockTwice(page, ms) {
  const read = () => page.evaluate(() => ({ now: window.baton.model.now(), text: document.getElementById('clock').textContent }));
  const a = await read();
  await sleep(ms);
  const b = await read();
  return [a, b];
}

async function expectDown(page, what) {
  await waitFor(page, `the disconnected banner (${what})`, () => document.getElementById('banner')?.dataset.state === 'down');
  const b = await banner(page);
  expect(b.role === 'status' && b.live === 'polite', `the banner to be a polite status region (role ${b.role}, aria-live ${b.live})`);
  expect(/Disconnected — reconnecting…/.test(b.text) && b.height > 20, `the banner to say it is reconnecting, visibly (got "${b.text}", ${b.height} px)`);
  await waitFor(page, 'the clock to say it is stopped', () => /stopped/.test(document.getElementById('clock').textContent));
  const [c1, c2] = await clockTwice(page, 2000);
  // At ×20 a running clock moves 40 s in 2 s; stopped, it does not move at all.
  expect(c1.now === c2.now && c1.text === c2.text, `the clock stopped (${c1.text} → ${c2.text})`);
  expect(/stopped/.test(c2.text), `the clock to say it is stopped (got "${c2.text}")`);
  console.log(`  banner: ${b.text}`);
  console.log(`  clock: ${c2.text}`);
}

async function waitFor(page, what, fn, arg, timeout) {
  try {
    await page.waitForFunction(fn, arg, timeout ? { timeout } : undefined);
  } catch (e) {
    throw new Error(`expected ${what} (${e.message.split('\n')[0]})`);
  }
}

const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu'],
});
const errors = [];
try {
  const context = await browser.newContext({ viewport: { width: 1366, height: 768 } });
  const page = await context.newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.setDefaultTimeout(20000);

  say('sign in as the operator');
  await page.goto(url);
  await page.fill('#token', operatorToken);
  await page.press('#token', 'Enter');
  await page.waitForSelector('#app:not([hidden])');
  await page.waitForSelector('#robots button[data-act=dead]');
  expect((await banner(page)).state !== 'down', 'no banner while connected');

  say('requests: three now (robots busy at the kill), three in 20 minutes, one hard to R204');
  const soon = [await post('mailroom', 'lab', 0, 10), await post('reception', 'R203', 0, 10), await post('R101', 'meeting', 0, 10)];
  const later = [await post('kitchen', 'R102', 20, 10), await post('printer', 'R201', 20, 10), await post('dock', 'R104', 20, 10)];
  const hard = await post('R202', 'R204', 20, 15, 'hard');
  for (const q of [...soon, ...later, hard]) expect(q.accepted, `${q.id} accepted (${q.reason || ''})`);
  const ids = [...soon, ...later, hard].map((q) => q.id);
  await waitFor(page, 'every request in the list', (ids) => ids.every((id) => document.getElementById(`req-${id}`)), ids);
  await waitFor(page, 'a request picked up', () => document.querySelector('#requests tr[data-status=picked_up]'), undefined, 60000);
  await equalWithin(page, SYNC_BOUND_MS, 'the page to equal the server before any outage');

  say('the page goes offline; meanwhile R204 is cut off (the hard request dropped) and a request cancelled');
  const seqBefore = await page.evaluate(() => window.baton.model.lastSeq);
  await context.setOffline(true);
  await expectDown(page, 'offline');
  const blocked = await api('POST', '/api/v1/map/edges/block', operatorToken, { from: 'R204', to: 'cn5' });
  expect(blocked.status === 200, `the edge R204–cn5 blocked (got ${blocked.status} ${JSON.stringify(blocked.data)})`);
  const cancelled = await api('DELETE', `/api/v1/requests/${later[0].id}`, personKey);
  expect(cancelled.status === 200, `${later[0].id} cancelled (got ${cancelled.status})`);
  const dropped = (await serverRequests()).get(hard.id);
  console.log(`  on the server: ${hard.id} ${dropped.status}${dropped.reason ? ` (${dropped.reason})` : ''}, ${later[0].id} ${cancelled.data.status}`);
  expect(dropped.status === 'rejected', `re-planning to drop ${hard.id}, whose dropoff is cut off (got ${dropped.status})`);
  const missed = await serverEvents(seqBefore);
  const dropEvent = missed.find((e) => e.item === hard.id && (e.kind === 'request_dropped' || e.kind === 'request_rejected'));
  console.log(`  events the page missed: ${missed.map((e) => `${e.kind}${e.item ? ` ${e.item}` : ''}`).join(', ')}`);
  await sleep(1500);
  expect((await page.getAttribute(`#req-${hard.id}`, 'data-status')) === 'planned', `${hard.id} still planned on the offline page`);

  say('back online: every row as on the server within 5 s, the dropped one saying so');
  await context.setOffline(false);
  await waitFor(page, 'the banner gone after going online', () => window.baton.conn().up, undefined, RECONNECT_BOUND_MS);
  const back1 = await page.evaluate(() => window.baton.conn().backAt);
  const took1 = await equalWithin(page, SYNC_BOUND_MS - (Date.now() - back1), 'every row to equal the server within 5 s of reconnecting');
  console.log(`  equal ${Date.now() - back1} ms after the page reconnected (${took1} ms of checking)`);
  const dropText = await page.textContent(`#req-${hard.id} .status`);
  expect(/^dropped/.test(dropText), `the dropped request's row to say dropped (got "${dropText}")`);
  if (dropEvent) {
    const logged = await page.evaluate(() => window.baton.logText());
    const words = dropEvent.kind === 'request_dropped' ? 'dropped' : 'rejected';
    expect(logged.split('\n').some((l) => l.includes(`${words}  ${hard.id}`)), `the log to show ${hard.id} ${words}`);
    if (dropEvent.detail) expect(logged.includes(dropEvent.detail), `the log to give the reason "${dropEvent.detail}"`);
  } else {
    console.log(`  (the server sent no event for ${hard.id}'s drop)`);
  }
  expect((await banner(page)).state !== 'down', 'the banner gone');
  const reopened = await api('POST', '/api/v1/map/edges/reopen', operatorToken, { from: 'R204', to: 'cn5' });
  expect(reopened.status === 200, `the edge reopened (got ${reopened.status})`);

  say('kill the server (SIGKILL) with requests live');
  const live = [...(await serverRequests()).values()].filter((q) => ['planned', 'picked_up'].includes(q.status));
  expect(live.length >= 2, `requests live at the kill (got ${live.map((q) => `${q.id} ${q.status}`).join(', ')})`);
  console.log(`  live: ${live.map((q) => `${q.id} ${q.status}`).join(', ')}`);
  await owner('kill');
  const killedAt = Date.now();
  await expectDown(page, 'server killed');
  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.screenshot({ path: join(shots, 'banner-1366x768.png') });
    await page.setViewportSize({ width: 390, height: 844 });
    await sleep(300);
    await page.screenshot({ path: join(shots, 'banner-390x844.png') });
    await page.setViewportSize({ width: 1366, height: 768 });
  }
  const tries = (await page.evaluate(() => window.baton.conn())).tries;
  expect(tries >= 2, `the page to have tried again while the server was down (tried ${tries} times)`);
  await sleep(Math.max(0, 5000 - (Date.now() - killedAt)));
  const c = await clockTwice(page, 500);
  expect(c[0].now === c[1].now, 'the clock still stopped just before the restart');

  say(`restart the server on the same data (down ${((Date.now() - killedAt) / 1000).toFixed(1)} s)`);
  await owner('start');
  const startedAt = Date.now();
  await waitFor(page, 'the page to reconnect', (n) => window.baton.conn().up && window.baton.conn().reconnects > n, 1, RECONNECT_BOUND_MS);
  const back2 = await page.evaluate(() => window.baton.conn().backAt);
  console.log(`  reconnected ${back2 - startedAt} ms after the server listened again`);
  const took2 = await equalWithin(page, SYNC_BOUND_MS - (Date.now() - back2), 'every row to equal the server within 5 s of reconnecting');
  console.log(`  equal ${Date.now() - back2} ms after the page reconnected (${took2} ms of checking)`);
  const b = await banner(page);
  expect(b.state !== 'down' && b.height < 1, `the banner gone (state ${b.state}, ${b.height} px)`);
  const [r1, r2] = await clockTwice(page, 1000);
  expect(r2.now > r1.now, `the clock running again (${r1.text} → ${r2.text})`);
  const log = await page.evaluate(() => window.baton.logText());
  expect(/connection lost/.test(log) && /reconnected/.test(log), 'the log to show the connection lost and the page reconnected');

  say('the stream carries on after the restart: a new request shows, and goes on as the server says');
  const after = await post('lab', 'mailroom', 0, 10);
  await waitFor(page, `${after.id} in the list`, (id) => document.getElementById(`req-${id}`), after.id);
  await equalWithin(page, SYNC_BOUND_MS, 'the page to equal the server after a new request');

  expect(errors.length === 0, `no script errors on the page (got ${errors.join('; ')})`);
  console.log(`dashboard restart test: all steps passed in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
} catch (e) {
  console.error(`FAILED at "${step}": ${e.message}`);
  if (errors.length) console.error(`page errors: ${errors.join('; ')}`);
  process.exitCode = 1;
} finally {
  await browser.close();
  lines.close();
}
