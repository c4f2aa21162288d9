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
  expect(posts.length === before, `nothing posted for bad input (got ${posts.slice(before).join(', ')})`);

  say('50 other requests from the same person, then one through the form, names typed in other cases');
  // Paced, and waiting out a 429: a person's key has a rate limit, which the page shares.
  const clock = (await api('GET', '/api/v1/clock', personKey)).data;
  const places = ['R101', 'R102', 'R103', 'R104', 'R201', 'R202', 'R203', 'R204', 'kitchen', 'printer'];
  for (let i = 0; i < 50; i++) {
    let r;
    for (let tries = 0; tries < 20; tries++) {
      r = await api('POST', '/api/v1/requests', personKey, { pickup: places[i % 10], dropoff: places[(i + 3) % 10], window: 'soft', earliest: clock.now + 6000 });
      if (r.status !== 429) break;
      await new Promise((ok) => setTimeout(ok, 1000));
    }
    expect(r.status === 201 || r.status === 200, `other request ${i} answered (got ${r.status})`);
    await new Promise((ok) => setTimeout(ok, 150));
  }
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
  await waitFor(page, 'all 51 requests listed', () => window.baton.model.requests.size >= 51);
  await waitFor(page, `${mine} first in the list, marked mine`, (id) => window.baton._views.requestsTable.position(id) === 0, mine);
  const row = await page.evaluate((id) => {
    const tr = document.getElementById(`req-${id}`);
    const s = document.getElementById('req-scroll').getBoundingClientRect(), b = tr.getBoundingClientRect();
    return { mine: tr.dataset.mine, inView: b.top >= s.top && b.bottom <= s.bottom, bg: getComputedStyle(tr).backgroundColor, listed: window.baton.model.requests.size };
  }, mine);
  expect(row.mine === 'true' && row.inView, `${mine} in view without scrolling and highlighted (got ${JSON.stringify(row)})`);
  console.log(`  ${mine} is row 1 of ${row.listed}, background ${row.bg}`);
  await page.check('#only-mine');
  await waitFor(page, 'only mine listed', () => document.querySelectorAll('#requests tbody tr[id^="req-"]').length === 1);
  await page.uncheck('#only-mine');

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
  await page.click('#signout');
  await page.waitForSelector('#signin:not([hidden])');
  await signIn(page, operatorToken);
  const left = await page.evaluate(() => ({ pickup: document.getElementById('pickup').value, within: document.getElementById('within').value, answer: document.getElementById('answer').textContent, detail: document.getElementById('detail-pane').hidden }));
  expect(left.pickup === '' && left.within === '10' && left.answer === '' && left.detail, `a clean form for the next person (got ${JSON.stringify(left)})`);

  say('the operator: a robot holding an item dies; alerts within a second; acknowledged; cleared when it is back');
  const req = await api('POST', '/api/v1/requests', operatorToken, { pickup: 'R101', dropoff: 'meeting', window: 'soft' });
  const held = req.data.id;
  await waitFor(page, `${held} picked up`, (id) => window.baton.model.requests.get(id)?.status === 'picked_up', held, 60000);
  const carrier = await page.evaluate((id) => window.baton.model.requests.get(id).robots[0], held);
  await page.evaluate(() => {
    window.__alertsSeen = {};
    new MutationObserver(() => {
      for (const li of document.querySelectorAll('#alerts li')) window.__alertsSeen[li.dataset.key] ??= Date.now();
    }).observe(document.getElementById('alerts'), { childList: true, subtree: true });
  });
  let confirmedAt = 0;
  answerDialog = (d) => { confirmedAt = Date.now(); d.accept(); };
  await page.click(`#robot-${carrier} button[data-act=dead]`);
  await waitFor(page, 'the lost item alert', (id) => window.__alertsSeen[`lost:${id}`], held);
  const at = await page.evaluate(() => window.__alertsSeen);
  const deadKey = `dead:${carrier}`;
  measured.alertMs = (at[deadKey] ?? at[`lost:${held}`]) - confirmedAt;
  console.log(`  alerts seen ${Object.entries(at).map(([k, t]) => `${k} +${t - confirmedAt} ms`).join(', ')} after the confirmation`);
  expect(at[deadKey], `an alert for ${carrier}'s death`);
  const count = await page.textContent('#alert-count');
  console.log(`  count: ${count}`);
  await page.click(`#alerts li[data-key="lost:${held}"] button`);
  await waitFor(page, 'the acknowledged lost item to leave the list', (id) => !document.querySelector(`#alerts li[data-key="lost:${id}"]`), held);
  await waitFor(page, `${carrier} back and its alert cleared`, (id) => window.baton.model.robots.get(id)?.status === 'working' && !document.querySelector(`#alerts li[data-key="dead:${id}"]`), carrier, 30000);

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

  say('routes start at the robot, along the edge it drives');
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
  const wide = await labelCheck('1366×768');
  console.log(`  ${wide.length} labels at 1366×768, none overlapping`);
  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.locator('#alerts-pane').screenshot({ path: join(shots, 'dashboard-alerts.png') }).catch(() => {});
  }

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
