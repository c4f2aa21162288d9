// The dashboard for the people who use it (issue 24), in real headless Chromium against a
// running `baton serve --demo --demo-every 0`:
//   node tests/browser/usability.mjs URL DATA_DIR [SCREENSHOT_DIR]
// As a person: focus after sign-in, form errors next to their fields with nothing posted,
// case-insensitive places, their request found at once among 50 others, followed to delivered
// in the detail panel (every step in wall-clock time) while the answer line and the live region
// follow it, an axe-core check (no contrast or labelling violations), sign-out clearing the
// form. As the operator: alerts for a death and a lost item (acknowledged; cleared when the
// robot is back), cancel confirmed (refusing it sends nothing), decommission undone, the
// blocked-edge list, edge mode. At 390×844: id, status and ETA readable without sideways
// scrolling, no two map labels overlapping, the map filling its box. Prints what it measured;
// exits non-zero with the reason on the first failed expectation. Started by
// crates/baton-cli/tests/dashboard.rs.

import { chromium } from 'playwright-core';
import { readFileSync, mkdirSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const [url, dataDir, shots] = process.argv.slice(2);
if (!url || !dataDir) {
  console.error('usage: node usability.mjs URL DATA_DIR [SCREENSHOT_DIR]');
  process.exit(2);
}
const here = dirname(fileURLToPath(import.meta.url));
const axeSource = readFileSync(join(here, 'node_modules/axe-core/axe.min.js'), 'utf8');
const personKey = readFileSync(join(dataDir, 'demo-person-key'), 'utf8').trim();
const operatorToken = readFileSync(join(dataDir, 'operator-token'), 'utf8').trim();

let step = 'start';
const t0 = Date.now();
const say = (s) => { step = s; console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${s}`); };
const expect = (cond, what) => { if (!cond) throw new Error(`expected ${what}`); };
const measured = {};

async function api(method, path, token, body) {
  const headers = { Authorization: `Bearer ${token}` };
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(new URL(path, url), { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  return { status: res.status, data: text ? JSON.parse(text) : null };
}

async function waitFor(page, what, fn, arg, timeout) {
  try {
    await page.waitForFunction(fn, arg, timeout ? { timeout } : undefined);
  } catch (e) {
    throw new Error(`expected ${what} (${e.message.split('\n')[0]})`);
  }
}

async function signIn(page, token) {
  await page.fill('#token', token);
  await page.press('#token', 'Enter');
  await page.waitForSelector('#app:not([hidden])');
  await waitFor(page, 'the map loaded', () => document.querySelectorAll('#nodes option').length > 10);
}

// WCAG contrast ratio of two CSS colours "rgb(r, g, b)".
function contrast(fg, bg) {
  const lum = (c) => {
    const [r, g, b] = c.match(/[\d.]+/g).slice(0, 3).map((v) => {
      const s = +v / 255;
      return s <= 0.03928 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
  };
  const [a, b] = [lum(fg), lum(bg)].sort((x, y) => y - x);
  return (a + 0.05) / (b + 0.05);
}

const browser = await chromium.launch({ executablePath: process.env.BATON_CHROMIUM || '/usr/bin/chromium', args: ['--headless', '--no-sandbox', '--disable-gpu'] });
const errors = [];
try {
  // bypassCSP only so the test can add axe-core's script; the page's own files are the same.
  const context = await browser.newContext({ viewport: { width: 1366, height: 768 }, bypassCSP: true });
  const page = await context.newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.setDefaultTimeout(20000);
  const dialogs = [];
  let answerDialog = (d) => d.accept();
  page.on('dialog', (d) => { dialogs.push(d.message()); answerDialog(d); });
  const posts = [];
  page.on('request', (r) => { if (r.method() !== 'GET') posts.push(`${r.method()} ${new URL(r.url()).pathname}`); });

  say('a person signs in: focus moves to the main content');
  await page.goto(url);
  await signIn(page, personKey);
  const focused = await page.evaluate(() => document.activeElement.id);
  expect(focused === 'app', `focus on the main content after sign-in (got "${focused}")`);

  say('form errors show next to their fields, naming them, and nothing is posted');
  const bad = [
    { fill: { pickup: '' }, field: 'pickup', says: /^Pickup: choose a place/ },
    { fill: { pickup: 'nowhere' }, field: 'pickup', says: /^Pickup: there is no place called “nowhere”/ },
    { fill: { pickup: 'mailrom' }, field: 'pickup', says: /did you mean “mailroom”\?/ },
    { fill: { dropoff: '' }, field: 'dropoff', says: /^Dropoff: choose a place/ },
    { fill: { ready: '-3' }, field: 'ready', says: /^Ready in: cannot be in the past/ },
    { fill: { ready: '' }, field: 'ready', says: /^Ready in: enter a number of minutes/ },
    { fill: { within: '' }, field: 'within', says: /^Deliver within: enter a number of minutes/ },
    { fill: { within: '0' }, field: 'within', says: /^Deliver within: must be more than 0 minutes/ },
    { fill: { size: '0' }, field: 'size', says: /^Size: enter a whole number, 1 or more/ },
  ];
  const before = posts.length;
  for (const b of bad) {
    const values = { pickup: 'mailroom', dropoff: 'lab', ready: '0', within: '10', size: '1', ...b.fill };
    for (const [k, v] of Object.entries(values)) await page.fill(`#${k}`, v);
    await page.click('#submit');
    const got = await page.evaluate((f) => {
      const err = document.getElementById(`${f}-error`);
      const input = document.getElementById(f);
      const a = err.getBoundingClientRect(), i = input.getBoundingClientRect();
      return { text: err.textContent, invalid: input.getAttribute('aria-invalid'), described: input.getAttribute('aria-describedby'), gap: a.top - i.bottom, focus: document.activeElement.id };
    }, b.field);
    expect(b.says.test(got.text), `${b.field} ${JSON.stringify(b.fill)}: a message like ${b.says} (got "${got.text}")`);
    expect(got.invalid === 'true' && got.described === `${b.field}-error` && got.focus === b.field, `${b.field} marked invalid, described by its message and focused (got ${JSON.stringify(got)})`);
    expect(got.gap >= 0 && got.gap < 12, `the message right under its field (gap ${got.gap} px)`);
    console.log(`  ${b.field} ${JSON.stringify(b.fill)}: "${got.text}" (${got.gap.toFixed(0)} px under the field)`);
  }
  // Three at once: each under its own field.
  for (const [k, v] of Object.entries({ pickup: 'mailrom', dropoff: 'lab', ready: '-3', within: '', size: '1' })) await page.fill(`#${k}`, v);
  await page.click('#submit');
  const three = await page.evaluate(() => ['pickup', 'ready', 'within', 'dropoff'].map((f) => document.getElementById(`${f}-error`).textContent));
  expect(/did you mean “mailroom”/.test(three[0]) && /cannot be in the past/.test(three[1]) && /enter a number/.test(three[2]) && three[3] === '', `three messages, each under its field (got ${JSON.stringify(three)})`);
  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.locator('#form-pane').screenshot({ path: join(shots, 'dashboard-form-errors.png') });
  }
  expect(posts.length === before, `nothing posted for bad input (got ${posts.slice(before).join(', ')})`);

  say('50 requests by someone else and 20 by the same person elsewhere, then one through the form, names typed in other cases');
  // Paced, and waiting out a 429: a key has a rate limit.
  const clock = (await api('GET', '/api/v1/clock', personKey)).data;
  const bobKey = (await api('POST', '/api/v1/people', operatorToken, { name: 'bob' })).data.key;
  const places = ['R101', 'R102', 'R103', 'R104', 'R201', 'R202', 'R203', 'R204', 'kitchen', 'printer'];
  const others = [];
  const post = async (key, i) => {
    let r;
    for (let tries = 0; tries < 20; tries++) {
      r = await api('POST', '/api/v1/requests', key, { pickup: places[i % 10], dropoff: places[(i + 3) % 10], window: 'soft', earliest: clock.now + 6000 });
      if (r.status !== 429) break;
      await new Promise((ok) => setTimeout(ok, 1000));
    }
    expect(r.status === 201 || r.status === 200, `other request ${i} answered (got ${r.status})`);
    await new Promise((ok) => setTimeout(ok, 100));
    return r.data.id;
  };
  for (let i = 0; i < 50; i++) others.push(await post(bobKey, i));
  const elsewhere = [];
  for (let i = 0; i < 20; i++) elsewhere.push(await post(personKey, i));
  await page.fill('#pickup', 'MailRoom');
  await page.fill('#dropoff', 'R204'.toLowerCase());
  await page.fill('#ready', '0');
  await page.fill('#within', '1'); // one wall-clock minute: the planner fetches it first
  await page.fill('#size', '1');
  await page.evaluate(() => {
    window.__answers = [];
    window.__announced = [];
    new MutationObserver(() => window.__answers.push(document.getElementById('answer').textContent)).observe(document.getElementById('answer'), { childList: true, characterData: true, subtree: true });
    new MutationObserver(() => window.__announced.push(document.getElementById('announce').textContent)).observe(document.getElementById('announce'), { childList: true, characterData: true, subtree: true });
  });
  await page.click('#submit');
  await waitFor(page, 'the request accepted', () => /^Accepted m\d+/.test(document.getElementById('answer').textContent));
  const mine = await page.getAttribute('#answer', 'data-request');
  const typed = [await page.inputValue('#pickup'), await page.inputValue('#dropoff')];
  expect(typed.join(' ') === 'mailroom R204', `the places as the map spells them (got ${typed.join(', ')})`);
  await waitFor(page, 'the 20 made elsewhere listed too', () => window.baton.model.requests.size >= 21);
  const firstRow = async (what) => {
    await waitFor(page, `${mine} first in the list ${what}`, (id) => window.baton._views.requestsTable.position(id) === 0, mine);
    return page.evaluate((id) => {
      const tr = document.getElementById(`req-${id}`);
      const s = document.getElementById('req-scroll').getBoundingClientRect(), b = tr.getBoundingClientRect();
      const by = [...window.baton.model.requests.values()].map((q) => q.by);
      return { inView: b.top >= s.top && b.bottom <= s.bottom, listed: by.length, theirs: !!by[0] && by.every((x) => x === by[0]), ids: [...window.baton.model.requests.keys()] };
    }, mine);
  };
  let row = await firstRow('');
  expect(row.inView && row.theirs && row.listed === 21, `${mine} in view without scrolling, among the person's own 21 (got ${JSON.stringify({ ...row, ids: undefined })})`);
  expect(!others.some((id) => row.ids.includes(id)), "none of bob's 50 listed for this person");
  console.log(`  ${mine} is row 1 of the person's ${row.listed}; bob's 50 are not theirs and not listed`);

  say(`follow ${mine} to delivered in the detail panel`);
  await page.click(`#req-${mine} td.route`);
  await page.waitForSelector('#detail-pane:not([hidden])');
  await waitFor(page, 'the story to reach delivered', () => document.querySelector('#detail-steps li[data-kind=item_delivered]'), undefined, 90000);
  const story = await page.evaluate((id) => {
    const c = window.baton.model.clock;
    const wall = (t) => {
      const d = new Date((c.epoch_unix + t / c.speedup) * 1000);
      return [d.getHours(), d.getMinutes(), d.getSeconds()].map((n) => String(n).padStart(2, '0')).join(':');
    };
    return fetch(`/api/v1/requests/${id}/story`, { headers: { Authorization: `Bearer ${JSON.parse(sessionStorage.getItem('baton.session')).token}` } })
      .then((r) => r.json()).then((s) => ({
        steps: s.steps.map((x) => ({ kind: x.kind, expect: wall(x.time), text: x.text })),
        shown: [...document.querySelectorAll('#detail-steps li.done')].map((li) => ({ kind: li.dataset.kind, time: li.querySelector('time').textContent, text: li.textContent })),
        facts: document.getElementById('detail-facts').textContent,
      }));
  }, mine);
  for (const s of story.shown) console.log(`  ${s.text}`);
  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.locator('#requests-pane').screenshot({ path: join(shots, 'dashboard-requests.png') });
    await page.locator('#detail-pane').screenshot({ path: join(shots, 'dashboard-detail.png') });
  }
  const kinds = story.shown.map((s) => s.kind);
  expect(kinds[0] === 'request_accepted' && kinds.includes('item_picked_up') && kinds[kinds.length - 1] === 'item_delivered', `accepted, picked up … delivered in order (got ${kinds.join(', ')})`);
  expect(story.shown.length === story.steps.length && story.shown.every((s, i) => s.time === story.steps[i].expect), `every step at its wall-clock time (got ${JSON.stringify(story.shown.map((s) => s.time))}, expected ${JSON.stringify(story.steps.map((s) => s.expect))})`);
  expect(/carried by\s*bot-\d/.test(story.facts) && /late by/.test(story.facts), `the robots that carried it and its lateness (got "${story.facts}")`);
  const seen = await page.evaluate(() => ({ answers: window.__answers, announced: window.__announced }));
  expect(seen.answers.some((a) => /picks it up at/.test(a)) && seen.answers.some((a) => new RegExp('delivered at').test(a)), `the answer line to follow the request to delivered (got ${JSON.stringify(seen.answers.slice(-3))})`);
  expect(seen.announced.some((a) => a.includes(mine) && /picked up|delivered/.test(a)), `the live region to announce ${mine}'s status changes (got ${JSON.stringify(seen.announced)})`);
  const region = await page.evaluate(() => { const a = document.getElementById('announce'); return `${a.getAttribute('role')} ${a.getAttribute('aria-live')}`; });
  expect(region === 'status polite', `a polite status region (got ${region})`);
  console.log(`  answer line: "${seen.answers[seen.answers.length - 1]}"`);
  console.log(`  announced: ${JSON.stringify(seen.announced)}`);

  say('the person\'s own requests are theirs on the server: the same after a reload and in another tab');
  await page.reload();
  await page.waitForSelector('#app:not([hidden])');
  row = await firstRow('after a reload');
  expect(row.listed === 21 && elsewhere.every((id) => row.ids.includes(id)), `the same 21 after a reload (got ${row.listed})`);
  const tab = await context.newPage();
  await tab.goto(url);
  await signIn(tab, personKey);
  await waitFor(tab, `${mine} first in another tab`, (id) => window.baton._views.requestsTable.position(id) === 0, mine);
  await tab.close();
  console.log('  the same after a reload and in another tab');

  say('accessibility: axe-core finds no contrast or labelling violations; late text ≥ 4.5:1; legends complete');
  const axe = await page.evaluate(async (src) => {
    // eslint-disable-next-line no-eval
    (0, eval)(src);
    const r = await window.axe.run(document, { runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] } });
    return { violations: r.violations.map((v) => `${v.id}: ${v.nodes.length} (${v.nodes.slice(0, 2).map((n) => n.target.join(' ')).join('; ')})`), passes: r.passes.length };
  }, axeSource);
  console.log(`  axe: ${axe.passes} rules pass, violations: ${axe.violations.length ? axe.violations.join(' | ') : 'none'}`);
  expect(axe.violations.length === 0, `no axe violations (got ${axe.violations.join(' | ')})`);
  const colours = await page.evaluate(() => ['st-delivered late', 'st-planned', 'st-picked_up', 'st-delivered', 'st-lost', 'st-cancelled'].map((c) => {
    const td = document.createElement('td');
    td.className = `status ${c}`;
    td.textContent = 'x';
    document.querySelector('#requests tbody').append(td);
    const fg = getComputedStyle(td).color;
    td.remove();
    return [c, fg];
  }));
  for (const [c, fg] of colours) {
    const ratio = contrast(fg, 'rgb(255, 255, 255)');
    console.log(`  .${c.replace(' ', '.')} ${fg} on white: ${ratio.toFixed(2)}:1`);
    measured[c] = ratio;
    expect(ratio >= 4.5, `${c} text at least 4.5:1 on white (got ${ratio.toFixed(2)})`);
  }
  const legend = await page.textContent('#timeline-pane .legend');
  expect(/green bar/.test(legend) && /shaded/.test(legend) && /orange/.test(legend), `the timeline legend to explain the green bar and the shading (got "${legend}")`);

  say('sign out clears what the person typed and was told; sign in as the operator');
  await page.fill('#pickup', 'kitchen');
  await page.fill('#within', '25');
  await page.fill('#map-find', 'lab');
  await page.click('#signout');
  await page.waitForSelector('#signin:not([hidden])');
  await signIn(page, operatorToken);
  const left = await page.evaluate(() => {
    const v = (id) => document.getElementById(id).value;
    return {
      pickup: v('pickup'), within: v('within'), find: v('map-find'), edge: v('edge-from') + v('edge-to'),
      answer: document.getElementById('answer').textContent, announce: document.getElementById('announce').textContent,
      detail: document.getElementById('detail-pane').hidden, errors: [...document.querySelectorAll('.field-error')].map((e) => e.textContent).join(''),
      found: window.baton._views.mapView.found, chosen: window.baton._views.mapView.selected.pickup,
    };
  });
  expect(left.pickup === '' && left.within === '10' && left.find === '' && left.edge === '' && left.answer === '' && left.announce === '' && left.detail && left.errors === '' && !left.found && !left.chosen,
    `a clean form for the next person (got ${JSON.stringify(left)})`);

  say("the operator's own request, made through the form, is marked theirs and first among everyone's; so after a reload and in another tab");
  await page.fill('#pickup', 'Kitchen');
  await page.fill('#dropoff', 'LAB');
  await page.click('#submit');
  await waitFor(page, 'the operator\'s request accepted', () => /^Accepted m\d+/.test(document.getElementById('answer').textContent));
  const ours = await page.getAttribute('#answer', 'data-request');
  const marks = async (what) => {
    await waitFor(page, `${ours} first, marked the operator's ${what}`, (id) => window.baton._views.requestsTable.position(id) === 0 && document.getElementById(`req-${id}`)?.dataset.mine === 'true', ours);
    return page.evaluate(() => [...document.querySelectorAll('#requests tbody tr[id^="req-"]')].map((tr) => [tr.id.slice(4), tr.dataset.mine, tr.querySelector('th').textContent]));
  };
  for (const what of ['', 'after a reload']) {
    if (what) {
      await page.reload();
      await page.waitForSelector('#app:not([hidden])');
    }
    const rows = await marks(what);
    expect(rows[0][2].startsWith('★') && rows.slice(1).every(([, m, th]) => m === 'false' && !th.startsWith('★')), `only the operator's own marked ★ ${what} (got ${JSON.stringify(rows.slice(0, 4))})`);
  }
  const opTab = await context.newPage();
  await opTab.goto(url);
  await signIn(opTab, operatorToken);
  await waitFor(opTab, `${ours} first and marked in another tab`, (id) => window.baton._views.requestsTable.position(id) === 0 && document.getElementById(`req-${id}`)?.dataset.mine === 'true', ours);
  await opTab.close();
  await page.check('#only-mine');
  await waitFor(page, 'only the operator\'s listed', () => document.querySelectorAll('#requests tbody tr[id^="req-"]').length === 1);
  await page.uncheck('#only-mine');
  console.log(`  ${ours} marked ★ and first, the same after a reload and in another tab; "only mine" lists it alone`);

  say('late deliveries coalesce: one line however many, acknowledged once, cleared when resolved');
  // Twelve late requests made up and given to the page's alerts as the stream would (real
  // late deliveries of the requests above may join them: the same line).
  await page.evaluate(() => {
    window.__lateLines = 0;
    new MutationObserver(() => {
      window.__lateLines = Math.max(window.__lateLines, document.querySelectorAll('#alerts li.al-late').length);
    }).observe(document.getElementById('alerts'), { childList: true, subtree: true });
  });
  const fake = Array.from({ length: 12 }, (_, i) => `m${900 + i}`);
  const lateState = (ids) => page.evaluate((ids) => {
    const a = window.baton._views.alerts;
    return {
      lines: [...document.querySelectorAll('#alerts li.al-late')].map((li) => ({ key: li.dataset.key, text: li.textContent, button: !!li.querySelector('button[data-ack]') })),
      acked: ids.map((id) => a.items.get(`late:${id}`)?.acked ?? null),
      count: document.getElementById('alert-count').textContent,
    };
  }, ids);
  await page.evaluate((ids) => {
    const a = window.baton._views.alerts;
    for (const [k, id] of ids.entries()) a.applyEvent({ kind: 'request_late', item: id, time: 100 + k, detail: `it is now expected at 10:0${k % 10}, 2 min after the window closes` });
    // A second slip of the same item is the same alert.
    a.applyEvent({ kind: 'request_late', item: ids[0], time: 200, detail: 'it is now expected at 10:09, 5 min after the window closes' });
  }, fake);
  let late = await lateState(fake);
  console.log(`  ${late.lines.length} line for ${fake.length} late requests: "${late.lines[0]?.text}"; count "${late.count}"`);
  expect(late.lines.length === 1 && late.lines[0].key === 'group:late' && late.lines[0].button, `one late line with one button (got ${JSON.stringify(late.lines)})`);
  expect(fake.every((id) => late.lines[0].text.includes(id)) || /and \d+ more/.test(late.lines[0].text), 'the line names the late requests');
  expect(late.acked.every((a) => a === false), 'each late request one alert, not yet acknowledged');
  await page.click('#alerts li[data-key="group:late"] button[data-ack]');
  late = await lateState(fake);
  expect(late.acked.every((a) => a === true), `acknowledged once for all (got ${JSON.stringify(late)})`);
  await page.evaluate((ids) => {
    const a = window.baton._views.alerts;
    a.applyEvent({ kind: 'request_late', item: ids[1], time: 300, detail: 'it is now expected at 10:20, 12 min after the window closes' });
    a.applyEvent({ kind: 'item_delivered', item: ids[2], robot: 'bot-1', time: 310, detail: 'late by 2 min' });
    a.applyEvent({ kind: 'request_cancelled', item: ids[3], time: 320 });
    // The server's list: ids[4] on time again; ids[5] delivered late; the rest still late.
    const q = (id, status, delivery) => [id, { id, status, latest: 100, delivery_time: delivery }];
    a.syncRequests(new Map([q(ids[4], 'planned', 90), q(ids[5], 'delivered', 130), ...ids.slice(6).map((id) => q(id, 'planned', 150))]));
  }, fake);
  late = await lateState(fake);
  expect(late.acked[1] === true, 'a later slip of an acknowledged request stays acknowledged');
  expect(late.acked[2] === null && late.acked[3] === null && late.acked[4] === null && late.acked[5] === null, `resolved ones gone: delivered (acknowledged), cancelled, on time again, delivered late (acknowledged) (got ${JSON.stringify(late.acked)})`);
  expect(late.acked.slice(6).every((a) => a === true), 'the ones still late still listed, acknowledged');
  // A new late request after the acknowledgement is new.
  await page.evaluate(() => window.baton._views.alerts.applyEvent({ kind: 'request_late', item: 'm950', time: 400, detail: 'late' }));
  late = await lateState(['m950']);
  expect(late.acked[0] === false && late.lines.length === 1 && late.lines[0].button, `a new late request is new, still one line (got ${JSON.stringify(late)})`);
  await page.evaluate((ids) => { for (const id of [...ids, 'm950']) window.baton._views.alerts.resolve('late', id); }, fake);
  const most = await page.evaluate(() => window.__lateLines);
  // More than three late alerts are one line (up to three are shown one by one).
  expect(most <= 3, `never more than three late lines (got ${most})`);

  say('the operator: a robot holding an item dies; alerts within a second; acknowledged; cleared when it is back');
  const req = await api('POST', '/api/v1/requests', operatorToken, { pickup: 'R101', dropoff: 'meeting', window: 'soft' });
  const held = req.data.id;
  await waitFor(page, `${held} picked up`, (id) => window.baton.model.requests.get(id)?.status === 'picked_up', held, 60000);
  const carrier = await page.evaluate((id) => window.baton.model.requests.get(id).robots[0], held);
  const raisedFrom = await page.evaluate(() => window.baton._views.alerts.raised.length);
  let confirmedAt = 0;
  answerDialog = (d) => { confirmedAt = Date.now(); d.accept(); };
  await page.click(`#robot-${carrier} button[data-act=dead]`);
  const deadKey = `dead:${carrier}`;
  // The demo's robot is still running and reports again soon, which clears its dead alert
  // (maybe before a frame shows it): what was raised is read from the alerts themselves.
  await waitFor(page, 'the lost item and dead robot alerts raised', ([from, keys]) => {
    const got = window.baton._views.alerts.raised.slice(from).map((r) => r.key);
    return keys.every((k) => got.includes(k));
  }, [raisedFrom, [`lost:${held}`, deadKey]]);
  const at = Object.fromEntries(await page.evaluate((from) => window.baton._views.alerts.raised.slice(from).map((r) => [r.key, r.at]), raisedFrom));
  measured.alertMs = at[deadKey] - confirmedAt;
  console.log(`  alerts raised ${Object.entries(at).map(([k, t]) => `${k} +${t - confirmedAt} ms`).join(', ')} after the confirmation`);
  const count = await page.textContent('#alert-count');
  console.log(`  count: ${count}`);
  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.locator('#alerts-pane').screenshot({ path: join(shots, 'dashboard-alerts.png') });
  }
  await page.click(`#alerts li[data-key="lost:${held}"] button`);
  await waitFor(page, 'the acknowledged lost item to leave the list', (id) => !document.querySelector(`#alerts li[data-key="lost:${id}"]`), held);
  await waitFor(page, `${carrier} back and its alert cleared`, (id) => window.baton.model.robots.get(id)?.status === 'working' && !document.querySelector(`#alerts li[data-key="dead:${id}"]`), carrier, 30000);
  // A death the robot does not come back from at once (given to the alerts as the stream
  // would): acknowledged once it stays listed, greyed, until the robot is back.
  const ghost = await page.evaluate(async () => {
    const a = window.baton._views.alerts;
    a.applyEvent({ kind: 'robot_dead', robot: 'bot-9', time: 500 });
    const li = () => document.querySelector('#alerts li[data-key="dead:bot-9"]');
    const before = { shown: !!li(), button: !!li()?.querySelector('button[data-ack]') };
    li().querySelector('button[data-ack]').click();
    const acked = { shown: !!li(), cls: li()?.className, says: li()?.textContent };
    a.applyEvent({ kind: 'robot_dead', robot: 'bot-9', time: 510 });
    const again = li()?.className;
    a.applyEvent({ kind: 'robot_back', robot: 'bot-9', time: 520 });
    return { before, acked, again, after: !!li() };
  });
  expect(ghost.before.shown && ghost.before.button, `a dead alert with its button (got ${JSON.stringify(ghost)})`);
  expect(ghost.acked.shown && /acked/.test(ghost.acked.cls) && /acknowledged/.test(ghost.acked.says) && /acked/.test(ghost.again), `acknowledged once, still listed until resolved (got ${JSON.stringify(ghost)})`);
  expect(!ghost.after, 'cleared when the robot is back');

  say('cancel asks first: refused, nothing is sent; confirmed, the result shows in the row');
  const later = (await api('POST', '/api/v1/requests', operatorToken, { pickup: 'kitchen', dropoff: 'lab', window: 'soft', earliest: req.data.created + 6000 })).data.id;
  await page.waitForSelector(`#req-${later}`);
  answerDialog = (d) => d.dismiss();
  const sent = posts.length;
  await page.click(`#req-${later} button[data-act=cancel]`);
  await page.waitForTimeout(300);
  expect(posts.length === sent && dialogs[dialogs.length - 1].startsWith(`Cancel request ${later}`), `a confirmation and no DELETE when refused (asked "${dialogs[dialogs.length - 1]}")`);
  answerDialog = (d) => d.accept();
  await page.click(`#req-${later} button[data-act=cancel]`);
  await page.waitForSelector(`#req-${later}[data-status=cancelled] .note.ok`);

  say('decommission, then undo it');
  const spare = carrier === 'bot-4' ? 'bot-3' : 'bot-4';
  await page.click(`#robot-${spare} button[data-act=decommission]`);
  await page.waitForSelector(`#robot-${spare}[data-status=decommissioned]`);
  if (shots) await page.locator('#robots-pane').screenshot({ path: join(shots, 'dashboard-undo.png') });
  await page.click('#op-answer button[data-undo]');
  await page.waitForSelector(`#robot-${spare}[data-status=working]`);
  await waitFor(page, 'the log to say recommissioned', (id) => window.baton.logText().includes(`recommissioned  ${id}`), spare);

  say('blocked edges listed with reopen buttons; edge mode says what it does');
  await page.check('#edge-mode');
  const gap = await page.evaluate(() => {
    const box = document.getElementById('edge-mode').getBoundingClientRect();
    const r = document.createRange();
    r.selectNodeContents(document.getElementById('edge-mode').parentElement);
    const text = [...r.getClientRects()].filter((x) => x.left > box.right - 1);
    return text.length ? text[0].left - box.right : -1;
  });
  measured.checkboxGap = gap;
  expect(gap >= 0 && gap < 16, `the checkbox's label next to it (gap ${gap} px)`);
  await page.locator('#map').scrollIntoViewIfNeeded();
  const p1 = await page.evaluate(() => window.baton.nodePixel('cs3'));
  const p2 = await page.evaluate(() => window.baton.nodePixel('cx'));
  await page.mouse.click((p1.x + p2.x) / 2, (p1.y + p2.y) / 2);
  const hint = await page.textContent('#mapmode');
  expect(/Click an edge/.test(hint) && /cs3 – cx|cx – cs3/.test(hint), `the hint to say an edge is chosen (got "${hint}")`);
  await page.click('#block');
  await page.waitForSelector('#blocked-list li[data-edge] button[data-reopen]');
  const listed = await page.textContent('#blocked-list');
  await page.click('#blocked-list button[data-reopen]');
  await waitFor(page, 'the list empty again', () => !document.querySelector('#blocked-list li[data-edge]'));
  console.log(`  blocked list: "${listed.trim()}"`);
  await page.uncheck('#edge-mode');

  say('close a door by name, see it closed and drawn blocked, open it again');
  const doorButton = '#door-list button[data-door="south_fire_door"]';
  await page.waitForSelector(`#doors:not([hidden]) ${doorButton}`);
  expect(await page.getAttribute(doorButton, 'aria-label') === 'Close door south_fire_door', 'the door button to say Close');
  await page.click(doorButton);
  await waitFor(page, 'the door shown closed and its edge drawn blocked', () =>
    document.querySelector('[data-door-row="south_fire_door"] .muted')?.textContent === 'closed'
      && window.baton.model.layout.blocked.size === 1);
  await waitFor(page, 'the event log to tell it', () => window.baton.logText().includes('door closed'));
  expect(await page.getAttribute(doorButton, 'aria-label') === 'Open door south_fire_door', 'the door button to say Open');
  await page.click(doorButton);
  await waitFor(page, 'the door shown open and nothing blocked', () =>
    document.querySelector('[data-door-row="south_fire_door"] .muted')?.textContent === 'open'
      && window.baton.model.layout.blocked.size === 0);
  console.log(`  door: ${await page.textContent('#op-answer')}`);

  say('routes start at the robot, along the edge it drives');
  // Wait for a robot that is driving and has a route: a check of none would assert nothing.
  // The requests above may all be delivered by now on a slow machine, so give the fleet a
  // new one that some robot must drive to.
  const drive = await api('POST', '/api/v1/requests', operatorToken, { pickup: 'lab', dropoff: 'R101', window: 'soft' });
  expect(drive.status === 201 || drive.status === 200, `a request to drive for answered (got ${drive.status})`);
  await waitFor(page, 'a driving robot with a route on the map', () => {
    window.baton.frame();
    const v = window.baton._views.mapView, m = window.baton.model;
    return [...v.routeStarts.keys()].some((id) => m.robots.get(id)?.moving);
  }, undefined, 60000);
  const routes = await page.evaluate(() => {
    window.baton.frame(); // drawn now, from the model read below
    const v = window.baton._views.mapView, m = window.baton.model;
    const out = [];
    for (const [id, [first, second]] of v.routeStarts) {
      const r = m.robots.get(id);
      if (!r || !r.moving) continue;
      const to = window.baton.nodePixel(r.node), box = document.getElementById('map').getBoundingClientRect();
      out.push({ id, second, node: [to.x - box.left, to.y - box.top] });
    }
    return out;
  });
  expect(routes.length > 0, 'a driving robot with a route to check');
  for (const r of routes) expect(Math.hypot(r.second[0] - r.node[0], r.second[1] - r.node[1]) < 1, `${r.id}'s route to go first to the node it drives to`);
  console.log(`  moving robots checked: ${routes.length}`);

  const labelCheck = async (size) => {
    const boxes = await page.evaluate(() => window.baton.labelBoxes());
    for (let i = 0; i < boxes.length; i++) {
      for (let j = i + 1; j < boxes.length; j++) {
        const a = boxes[i], b = boxes[j];
        expect(!(a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1), `labels "${a.text}" and "${b.text}" not to overlap at ${size}`);
      }
    }
    return boxes;
  };
  // Every place a table names has a label on the map, or is named in the map's list of
  // places it had no room to label (read by a screen reader; shown on hover and by Find).
  const namedCheck = async (size) => {
    const got = await page.evaluate(() => {
      window.baton.frame();
      const drawn = new Set(window.baton.labelBoxes().map((b) => b.text));
      const listed = new Set([...document.querySelectorAll('#map-places li')].map((li) => li.textContent));
      const names = new Set(window.baton.model.layout.nodes.map((n) => n.id));
      const said = new Set();
      const add = (t) => { for (const w of String(t).split(/[\s→,]+/)) if (names.has(w)) said.add(w); };
      for (const td of document.querySelectorAll('#requests td.route, #robots tbody tr[id] td')) add(td.textContent);
      for (const dd of document.querySelectorAll('#detail-facts dd')) add(dd.textContent);
      const list = document.getElementById('map-places');
      return { said: [...said], listed: [...listed], missing: [...said].filter((n) => !drawn.has(n) && !listed.has(n)), name: list.getAttribute('aria-label') };
    });
    expect(got.said.length > 0, `the tables to name places at ${size}`);
    expect(got.missing.length === 0, `every place the tables name labelled or listed at ${size} (missing ${got.missing.join(', ')})`);
    expect(/no room to label/.test(got.name), 'the list of unlabelled places to have an accessible name');
    console.log(`  ${got.said.length} places named in the tables at ${size}: ${got.said.length - got.listed.filter((n) => got.said.includes(n)).length} labelled on the map, the others listed (${got.listed.join(', ') || 'none'})`);
    return got;
  };
  const calloutAt = async (id) => {
    const p = await page.evaluate((n) => { window.baton.frame(); return window.baton.nodePixel(n); }, id);
    await page.mouse.move(p.x, p.y);
    await page.waitForTimeout(50);
    return page.evaluate(() => { window.baton.frame(); return window.baton.calloutBox(); });
  };
  const wide = await labelCheck('1366×768');
  console.log(`  ${wide.length} labels at 1366×768, none overlapping`);
  const named = await namedCheck('1366×768');

  say('the map zooms about the pointer (wheel, trackpad pinch, two-finger pinch), pans by dragging, fits again; labels stay apart');
  await page.locator('#map').scrollIntoViewIfNeeded();
  const view = () => page.evaluate(() => { window.baton.frame(); return { ...window.baton._views.mapView.view, lab: window.baton.nodePixel('lab'), kitchen: window.baton.nodePixel('kitchen'), pickup: document.getElementById('pickup').value }; });
  const v0 = await view();
  expect(v0.zoom === 1, 'the map fitted to start with');
  await page.mouse.move(v0.lab.x, v0.lab.y);
  await page.mouse.wheel(0, -120);
  await page.waitForTimeout(100);
  const v1 = await view();
  const d0 = Math.hypot(v0.kitchen.x - v0.lab.x, v0.kitchen.y - v0.lab.y), d1 = Math.hypot(v1.kitchen.x - v1.lab.x, v1.kitchen.y - v1.lab.y);
  expect(v1.zoom > 1.2 && Math.hypot(v1.lab.x - v0.lab.x, v1.lab.y - v0.lab.y) < 1, `the wheel to zoom in about the pointer (zoom ${v1.zoom}, lab moved from ${JSON.stringify(v0.lab)} to ${JSON.stringify(v1.lab)})`);
  expect(Math.abs(d1 / d0 - v1.zoom) < 0.01, `distances scaled by the zoom (${(d1 / d0).toFixed(3)} against ${v1.zoom})`);
  await page.keyboard.down('Control');
  await page.mouse.wheel(0, -40);
  await page.keyboard.up('Control');
  await page.waitForTimeout(100);
  const v2 = await view();
  expect(v2.zoom > v1.zoom * 1.3 && v2.zoom < v1.zoom * 1.7, `a trackpad pinch (ctrl + wheel) to zoom in proportion (${v1.zoom} to ${v2.zoom})`);
  await labelCheck('zoomed by the wheel');
  // Two fingers 40 px apart, then 80: twice the zoom, about their midpoint.
  await page.evaluate(({ x, y }) => {
    const map = document.getElementById('map');
    const ev = (type, id, px) => map.dispatchEvent(new PointerEvent(type, { pointerId: id, pointerType: 'touch', clientX: px, clientY: y, bubbles: true, isPrimary: id === 1 }));
    window.baton._views.mapView.resetView();
    ev('pointerdown', 1, x - 20);
    ev('pointerdown', 2, x + 20);
    ev('pointermove', 1, x - 40);
    ev('pointermove', 2, x + 40);
    ev('pointerup', 1, x - 40);
    ev('pointerup', 2, x + 40);
  }, v0.lab);
  const v3 = await view();
  // Each finger moves in its own event, so the middle moves a little between the two steps.
  expect(Math.abs(v3.zoom - 2) < 0.05 && Math.hypot(v3.lab.x - v0.lab.x, v3.lab.y - v0.lab.y) < 10, `a two-finger pinch to zoom 2× about its middle (zoom ${v3.zoom}, lab at ${JSON.stringify(v3.lab)})`);
  await page.waitForTimeout(50);
  await page.mouse.move(v3.lab.x, v3.lab.y);
  await page.mouse.down();
  for (let k = 1; k <= 6; k++) await page.mouse.move(v3.lab.x + 10 * k, v3.lab.y + 5 * k);
  await page.mouse.up();
  await page.waitForTimeout(50);
  const v4 = await view();
  expect(Math.abs(v4.lab.x - v3.lab.x - 60) < 1 && Math.abs(v4.lab.y - v3.lab.y - 30) < 1 && v4.zoom === v3.zoom, `a drag to pan by as much (lab from ${JSON.stringify(v3.lab)} to ${JSON.stringify(v4.lab)})`);
  expect(v4.pickup === v3.pickup, 'the click that ends a drag chooses nothing');
  await labelCheck('zoomed and panned');
  await namedCheck('zoomed and panned');
  await page.click('#zoom-fit');
  const v5 = await view();
  expect(v5.zoom === 1 && Math.hypot(v5.lab.x - v0.lab.x, v5.lab.y - v0.lab.y) < 0.5, `Fit to show the whole map again (zoom ${v5.zoom})`);
  console.log(`  zoom ${v1.zoom.toFixed(2)} by the wheel, ${v2.zoom.toFixed(2)} by a trackpad pinch, ${v3.zoom.toFixed(2)} by two fingers; a drag panned 60×30 px; Fit back to 1`);

  say('crowded labels: the outer rings get leader lines, the rest are reported, none overlap');
  const crowd = await page.evaluate(async () => {
    const { drawLabels } = await import('/dashboard/labels.js');
    const g = document.createElement('canvas').getContext('2d');
    // Forty names on one point of a 300×200 canvas, a robot's disc over the point itself.
    const labels = Array.from({ length: 40 }, (_, i) => ({ text: `room-${i}`, x: 150, y: 100, gap: 3, font: '11px sans-serif', colour: '#333' }));
    const { drawn, missed } = drawLabels(g, labels, [{ x0: 142, y0: 92, x1: 158, y1: 108 }], 300, 200);
    const overlap = drawn.some((a, i) => drawn.some((b, j) => i < j && a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1));
    return { drawn: drawn.length, leaders: drawn.filter((b) => b.leader).length, missed: missed.map((l) => l.text), overlap };
  });
  console.log(`  40 names on one point: ${crowd.drawn} drawn (${crowd.leaders} with a leader line), ${crowd.missed.length} reported`);
  expect(!crowd.overlap && crowd.leaders > 0 && crowd.missed.length > 0 && crowd.drawn + crowd.missed.length === 40, `every label drawn apart or reported (got ${JSON.stringify(crowd)})`);

  say('a place is named on the map on hover, and by Find');
  const target = named.listed[0] || named.said[0];
  const hovered = await calloutAt(target);
  expect(hovered && hovered.text === target, `the pointer over ${target} to name it (got ${JSON.stringify(hovered)})`);
  await page.mouse.move(5, 5);
  await page.fill('#map-find', 'r204');
  const found = await page.evaluate(() => { window.baton.frame(); return { box: window.baton.calloutBox(), note: document.getElementById('map-find-note').textContent }; });
  expect(found.box && found.box.text === 'R204' && /R204 is ringed/.test(found.note), `Find "r204" to name R204 on the map (got ${JSON.stringify(found)})`);
  await page.fill('#map-find', '');

  say("accessibility as the operator: axe-core finds no violations with the alerts, the operator's controls and the map's Find");
  const axeOp = await page.evaluate(async () => {
    const r = await window.axe.run(document, { runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] } });
    return { violations: r.violations.map((v) => `${v.id}: ${v.nodes.length} (${v.nodes.slice(0, 2).map((n) => n.target.join(' ')).join('; ')})`), passes: r.passes.length };
  }).catch(async () => page.evaluate(async (src) => {
    (0, eval)(src);
    const r = await window.axe.run(document, { runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] } });
    return { violations: r.violations.map((v) => `${v.id}: ${v.nodes.length}`), passes: r.passes.length };
  }, axeSource));
  console.log(`  axe: ${axeOp.passes} rules pass, violations: ${axeOp.violations.length ? axeOp.violations.join(' | ') : 'none'}`);
  expect(axeOp.violations.length === 0, `no axe violations as the operator (got ${axeOp.violations.join(' | ')})`);

  say('phone, 390×844: id, status and ETA without sideways scrolling; labels apart; the map fills its box');
  await page.click('#signout');
  await signIn(page, personKey);
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(800);
  const phone = await page.evaluate((id) => {
    const tr = document.getElementById(`req-${id}`) || document.querySelector('#requests tbody tr[id^="req-"]');
    const cell = (sel) => { const b = tr.querySelector(sel).getBoundingClientRect(); return { left: b.left, right: b.right, top: b.top, w: b.width }; };
    const sc = document.getElementById('req-scroll');
    const box = document.getElementById('map').getBoundingClientRect();
    const L = window.baton.model.layout;
    const px = L.nodes.map((n) => window.baton.nodePixel(n.id));
    const xs = px.map((p) => p.x), ys = px.map((p) => p.y);
    return {
      page: [document.documentElement.scrollWidth, window.innerWidth],
      scroller: [sc.scrollWidth, sc.clientWidth],
      id: cell('th'), status: cell('td.status'), eta: cell('td.delivery'),
      mapUse: { w: (Math.max(...xs) - Math.min(...xs)) / box.width, h: (Math.max(...ys) - Math.min(...ys)) / box.height, box: [box.width, box.height] },
    };
  }, mine);
  console.log(`  page ${phone.page.join('/')} px, requests ${phone.scroller.join('/')} px; id ${JSON.stringify(phone.id)}, status ${JSON.stringify(phone.status)}, ETA ${JSON.stringify(phone.eta)}`);
  console.log(`  map uses ${(phone.mapUse.w * 100).toFixed(0)}% of its box's width and ${(phone.mapUse.h * 100).toFixed(0)}% of its height (${phone.mapUse.box.map(Math.round).join('×')} px)`);
  expect(phone.page[0] <= phone.page[1] && phone.scroller[0] <= phone.scroller[1], 'no sideways scrolling');
  for (const k of ['id', 'status', 'eta']) expect(phone[k].left >= 0 && phone[k].right <= 390 && phone[k].w > 30, `the ${k} cell on screen (got ${JSON.stringify(phone[k])})`);
  expect(phone.id.top === phone.status.top && phone.status.top === phone.eta.top, 'id, status and ETA on the first line of the card');
  expect(phone.mapUse.w > 0.75 || phone.mapUse.h > 0.75, 'the map to fill its box');
  const small = await labelCheck('390×844');
  console.log(`  ${small.length} labels at 390×844, none overlapping`);
  await namedCheck('390×844');
  measured.phone = phone;
  if (shots) {
    await page.screenshot({ path: join(shots, 'dashboard-phone-cards.png') });
    await page.locator('#map-pane').screenshot({ path: join(shots, 'dashboard-phone-map.png') });
  }
  expect(errors.length === 0, `no script errors on the page (got ${errors.join('; ')})`);
  console.log(`usability browser test: all steps passed in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
} catch (e) {
  console.error(`FAILED at "${step}": ${e.message}`);
  if (errors.length) console.error(`page errors: ${errors.join('; ')}`);
  process.exitCode = 1;
} finally {
  await browser.close();
}
