// How fast the dashboard draws a big fleet, in Debian's headless Chromium:
//   node tests/browser/bench.mjs [--baton PATH] [--robots 80] [--requests 240] [--transfers] [--shot FILE]
// Starts `baton serve` (fresh store in a temporary folder, loopback, a free port) on the
// paper's 30×30 grid with 80 robots (`baton generate grid`), posts 240 soft-window requests
// through the API (planned with insertions only unless --transfers: with transfers the planner
// takes seconds per request at this size, see docs/server.md), opens the dashboard as the
// operator and measures, with the page's network refreshes paused:
//   - a full redraw: every pane rebuilt from the model (map base layer and overlay, timelines,
//     the requests and robots tables, the event log), forced to pixels and layout;
//   - one event applied: the model patched, its request row, robot rows and log line updated,
//     layout forced; and the same plus the frame it schedules (map and timelines redrawn);
//   - each pane alone, and the tables and log also with no rows kept (built anew, as at the
//     first sign-in; a full redraw keeps them and writes only what changed).
// Prints the figures (median, 95th percentile, max). It asserts nothing: it is a measurement.

import { chromium } from 'playwright-core';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir, loadavg, cpus } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : dflt;
};
const baton = opt('--baton', join(here, '../../target/release/baton'));
if (process.env.BATON_DASHBOARD_DIR) console.log(`page files from ${process.env.BATON_DASHBOARD_DIR}`);
const robots = +opt('--robots', 80);
const requests = +opt('--requests', 240);
const transfers = args.includes('--transfers');
const shot = opt('--shot', null); // a screenshot of the page after measuring
const chromiumPath = process.env.BATON_CHROMIUM || '/usr/bin/chromium';

const dir = mkdtempSync(join(tmpdir(), 'baton-dash-bench-'));
const scenario = join(dir, 'grid.json');
execFileSync(baton, ['generate', 'grid', '--items', String(requests), '--robots', String(robots), '--seed', '1', '--out', scenario]);
const sc = JSON.parse(readFileSync(scenario, 'utf8'));
const serveArgs = ['serve', '--map', scenario, '--fleet', scenario, '--data', join(dir, 'data'), '--addr', '127.0.0.1:0',
  // No simulated robots drive here: keep them alive and on time while the page is measured.
  '--dead-timeout', '1e9', '--delay-threshold', '1e9', '--sync', 'normal'];
if (!transfers) serveArgs.push('--no-transfers');
const server = spawn(baton, serveArgs, { stdio: ['ignore', 'ignore', 'pipe'] });
// However this script ends (an error, a signal, or its output closed early, e.g. piped into
// `head`: EPIPE), the server goes with it.
process.on('exit', () => {
  server.kill();
  rmSync(dir, { recursive: true, force: true });
});
for (const sig of ['SIGINT', 'SIGTERM', 'SIGPIPE']) process.on(sig, () => process.exit(1));
process.stdout.on('error', () => process.exit(1));
const url = await new Promise((resolve, reject) => {
  let buf = '';
  server.stderr.on('data', (d) => {
    buf += d;
    const m = buf.match(/listening on (http:\/\/[\d.:]+)/);
    if (m) resolve(m[1]);
  });
  server.on('exit', (c) => reject(new Error(`baton serve exited (${c}): ${buf}`)));
});
const op = readFileSync(join(dir, 'data', 'operator-token'), 'utf8').trim();

const stats = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const q = (p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
  return `min ${s[0].toFixed(2)} ms, median ${q(0.5).toFixed(2)} ms, p95 ${q(0.95).toFixed(2)} ms, max ${s[s.length - 1].toFixed(2)} ms (n=${s.length})`;
};

let browser;
try {
  // The requests, all live at once: windows open from now on, as in the scenario.
  const t0 = Date.now();
  const now = (await (await fetch(`${url}/api/v1/clock`)).json()).now;
  for (const it of sc.items) {
    const r = await fetch(`${url}/api/v1/requests`, {
      method: 'POST',
      headers: { Authorization: `Bearer ${op}`, 'Content-Type': 'application/json' },
      body: JSON.stringify({ pickup: it.pickup, dropoff: it.dropoff, window: 'soft', earliest: now + 60 + it.earliest, latest: now + 660 + it.latest }),
    });
    if (r.status !== 201) throw new Error(`request ${it.id}: HTTP ${r.status} ${await r.text()}`);
  }
  const stats0 = await (await fetch(`${url}/api/v1/stats`, { headers: { Authorization: `Bearer ${op}` } })).json();
  console.log(`server: ${robots} robots, ${stats0.live} live requests (posted in ${((Date.now() - t0) / 1000).toFixed(1)} s, transfers ${transfers ? 'on' : 'off'})`);

  browser = await chromium.launch({ executablePath: chromiumPath, args: ['--headless', '--no-sandbox', '--disable-gpu'] });
  const page = await browser.newPage({ viewport: { width: 1440, height: 1000 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(url);
  await page.fill('#token', op);
  await page.press('#token', 'Enter');
  await page.waitForFunction((n) => window.baton.model.requests.size >= n, requests, { timeout: 60000 });
  await page.waitForFunction((n) => window.baton.model.order.length >= n && window.baton.model.plans.size >= n, robots);
  await page.waitForTimeout(1500);
  const shape = await page.evaluate(() => {
    const m = window.baton.model;
    let actions = 0;
    for (const p of m.plans.values()) actions += p.actions.length;
    return { nodes: m.layout.nodes.length, edges: m.layout.edges.length, robots: m.order.length, requests: m.requests.size, actions };
  });
  console.log(`page: ${shape.nodes} nodes, ${shape.edges} edges, ${shape.robots} robots, ${shape.requests} requests, ${shape.actions} planned actions`);

  if (process.env.PROFILE) {
    const cdp = await page.context().newCDPSession(page);
    await cdp.send('Profiler.enable');
    await cdp.send('Profiler.setSamplingInterval', { interval: 100 });
    await cdp.send('Profiler.start');
    await page.evaluate(() => { window.baton.pause(true); for (let i = 0; i < 30; i++) { window.baton.redrawAll(); for (const c of document.querySelectorAll('canvas')) c.getContext('2d').getImageData(0, 0, 1, 1); document.body.offsetHeight; } });
    const { profile } = await cdp.send('Profiler.stop');
    const self = new Map();
    const dt = profile.timeDeltas; const byId = new Map(profile.nodes.map((n) => [n.id, n]));
    profile.samples.forEach((id, i) => { const n = byId.get(id); const k = `${n.callFrame.functionName || '(anon)'} ${n.callFrame.url.split('/').pop()}:${n.callFrame.lineNumber}`; self.set(k, (self.get(k) || 0) + (dt[i] || 0)); });
    [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 25).forEach(([k, v]) => console.log(`${(v / 1000).toFixed(1)} ms  ${k}`));
  }
  if (process.env.TRACE) {
    // Where a full redraw's time goes in the renderer (style, layout, canvas raster, script):
    // a trace of 30 redraws, each event's time summed by name, nested events counted in their
    // parents too.
    await browser.startTracing(page, { categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline', 'blink', 'cc', 'gpu', 'v8.execute'] });
    await page.evaluate(() => { window.baton.pause(true); for (let i = 0; i < 30; i++) { window.baton.redrawAll(); for (const c of document.querySelectorAll('canvas')) c.getContext('2d').getImageData(0, 0, 1, 1); document.body.offsetHeight; } });
    const trace = JSON.parse((await browser.stopTracing()).toString());
    const evs = trace.traceEvents || trace;
    const main = evs.find((e) => e.name === 'thread_name' && e.args && e.args.name === 'CrRendererMain');
    const total = new Map();
    for (const e of evs) {
      if (e.ph !== 'X' || !e.dur || (main && (e.pid !== main.pid || e.tid !== main.tid))) continue;
      total.set(e.name, (total.get(e.name) || 0) + e.dur);
    }
    [...total.entries()].sort((a, b) => b[1] - a[1]).slice(0, 30).forEach(([k, v]) => console.log(`${(v / 30000).toFixed(2)} ms/redraw  ${k}`));
  }
  const result = await page.evaluate(async ({ rounds, events }) => {
    const b = window.baton;
    b.pause(true);
    const m = b.model;
    // Make the canvases' pixels and the page's layout real before the clock stops.
    const settle = () => {
      for (const c of document.querySelectorAll('canvas')) c.getContext('2d').getImageData(0, 0, 1, 1);
      return document.body.offsetHeight;
    };
    const parts = {};
    const now = m.now();
    const one = (name, f) => { const t = performance.now(); f(); settle(); (parts[name] = parts[name] || []).push(performance.now() - t); };
    for (let i = 0; i < 10; i++) {
      one('settle', () => {});
      one('map', () => b._views.mapView.draw(m, now, true));
      one('timeline', () => b._views.timeline.draw(m, now));
      one('requests', () => b._views.requestsTable.render(m.requests, now));
      one('robots', () => b._views.robotsTable.render(m));
      one('log', () => b._views.eventLog.render(m.log));
      // The same three with no rows kept: every row in view built anew (the first drawing
      // after sign-in; a full redraw keeps the rows and writes only what changed).
      if (b._views.eventLog.virt.clear) {
        one('requests, rows new', () => { b._views.requestsTable.virt.clear(); b._views.requestsTable.render(m.requests, now); });
        one('robots, rows new', () => { b._views.robotsTable.virt.clear(); b._views.robotsTable.render(m); });
        one('log, rows new', () => { b._views.eventLog.virt.clear(); b._views.eventLog.render(m.log); });
      }
    }
    const full = [];
    for (let i = 0; i < rounds; i++) {
      const t = performance.now();
      b.redrawAll();
      settle();
      full.push(performance.now() - t);
      await new Promise((r) => setTimeout(r, 5));
    }
    // Events like the stream's, on the real requests and robots.
    const ids = [...m.requests.keys()];
    const bots = m.order;
    const kinds = ['item_picked_up', 'plan_revised', 'item_transferred', 'item_delivered', 'plan_revised', 'robot_delayed'];
    let seq = m.lastSeq;
    const apply = [];
    const withFrame = [];
    for (let i = 0; i < events; i++) {
      const kind = kinds[i % kinds.length];
      const q = m.requests.get(ids[i % ids.length]);
      const robot = (q && q.robots[0]) || bots[i % bots.length];
      const ev = { seq: ++seq, time: m.now(), kind, robot, item: kind.startsWith('item') ? q.id : undefined };
      if (kind === 'item_transferred') ev.to_robot = bots[(i * 7) % bots.length];
      if (kind === 'plan_revised') ev.revision = 1000 + i;
      const t = performance.now();
      b.applyEvent(ev);
      settle();
      const t1 = performance.now();
      b.frame();
      settle();
      const t2 = performance.now();
      apply.push(t1 - t);
      withFrame.push(t2 - t);
      await new Promise((r) => setTimeout(r, 2));
    }
    b.pause(false);
    return { full, apply, withFrame, parts };
  }, { rounds: 60, events: 600 });
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  console.log(`full redraw:            ${stats(result.full)}`);
  console.log(`one event applied:      ${stats(result.apply)}`);
  console.log(`one event + its frame:  ${stats(result.withFrame)}`);
  for (const [k, v] of Object.entries(result.parts)) console.log(`  ${k}: ${stats(v)}`);
  console.log(`machine: ${cpus().length} cores, load average ${loadavg().map((x) => x.toFixed(2)).join(' ')} (other work on the machine inflates the medians; the minimum is the least disturbed)`);
  if (errors.length) console.log(`page errors: ${errors.join('; ')}`);
} finally {
  if (browser) await browser.close();
  server.kill();
  rmSync(dir, { recursive: true, force: true });
}
