// The dashboard in real headless Chromium against a running `baton serve --demo`:
//   node tests/browser/dashboard.mjs URL DATA_DIR [SCREENSHOT_DIR]
// Signs in (a wrong key is refused first), requests a delivery through the form (dropoff picked
// on the map), sees it accepted and delivered by the demo fleet, cancels another, then as the
// operator marks the busy robot dead and sees it leave the plan with its work re-planned.
// Exits non-zero with the reason on the first failed expectation. Started by
// crates/baton-cli/tests/dashboard.rs.

import { chromium } from 'playwright-core';
import { readFileSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';

const [url, dataDir, shots] = process.argv.slice(2);
if (!url || !dataDir) {
  console.error('usage: node dashboard.mjs URL DATA_DIR [SCREENSHOT_DIR]');
  process.exit(2);
}
const chromiumPath = process.env.BATON_CHROMIUM || '/usr/bin/chromium';
const personKey = readFileSync(join(dataDir, 'demo-person-key'), 'utf8').trim();
const operatorToken = readFileSync(join(dataDir, 'operator-token'), 'utf8').trim();

let step = 'start';
const t0 = Date.now();
function say(s) {
  step = s;
  console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s] ${s}`);
}
function expect(cond, what) {
  if (!cond) throw new Error(`expected ${what}`);
}

const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu'],
});
const errors = [];
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('dialog', (d) => d.accept());
  page.setDefaultTimeout(20000);

  say('the page asks for a key, and refuses a wrong one');
  await page.goto(url);
  await page.waitForSelector('#signin:not([hidden])');
  expect(await page.isHidden('#app'), 'the dashboard hidden before signing in');
  await signIn(page, 'pk_not-a-key');
  await page.waitForFunction(() => document.querySelector('#signin-error').textContent.includes('does not know'));
  expect(await page.isHidden('#app'), 'the dashboard still hidden after a wrong key');

  say('sign in with the demo person key');
  await signIn(page, personKey);
  await page.waitForSelector('#app:not([hidden])');
  await page.waitForFunction(() => document.querySelectorAll('#nodes option').length > 10);
  expect(await page.isHidden('#edge-form'), 'no operator controls for a person');
  expect((await page.$$('#robots button')).length === 0, 'no robot buttons for a person');

  say('request mailroom → R204: pickup typed, dropoff clicked on the map');
  await page.fill('#pickup', 'mailroom');
  await page.focus('#dropoff');
  const at = await page.evaluate(() => window.baton.nodePixel('R204'));
  expect(at, 'R204 drawn on the map');
  await page.mouse.click(at.x, at.y);
  expect((await page.inputValue('#dropoff')) === 'R204', `the map click to choose R204 (got ${await page.inputValue('#dropoff')})`);
  await page.click('#submit');
  await page.waitForFunction(() => /^Accepted m\d+/.test(document.querySelector('#answer').textContent));
  const first = await page.getAttribute('#answer', 'data-request');
  console.log(`  answer: ${await page.textContent('#answer')}`);
  await page.waitForSelector(`#req-${first}`);

  say(`see ${first} picked up and delivered by the demo fleet`);
  await page.waitForSelector(`#req-${first}[data-status=delivered]`, { timeout: 60000 });
  const status = await page.textContent(`#req-${first} .status`);
  expect(/^delivered (on time|late by )/.test(status), `a delivered status with its lateness (got "${status}")`);
  const log = await page.evaluate(() => window.baton.logText());
  expect(log.includes(`picked up  ${first}`) && log.includes(`delivered  ${first}`), `the log to show ${first} picked up and delivered`);

  say('request another, ready in 5 minutes, and cancel it from the list');
  const second = await request(page, 'kitchen', 'lab', 5);
  await page.click(`#req-${second} button[data-act=cancel]`);
  await page.waitForSelector(`#req-${second}[data-status=cancelled]`);
  expect((await page.textContent(`#req-${second} .note`)) === 'cancelled', 'the cancellation confirmed in its row');
  expect((await page.$(`#req-${second} button[data-act=cancel]`)) === null, 'no Cancel button on a cancelled request');

  say('a bad request names the field: unknown node');
  await page.fill('#pickup', 'nowhere');
  await page.fill('#dropoff', 'lab');
  await page.click('#submit');
  await page.waitForFunction(() => document.querySelector('#pickup-error').textContent.startsWith('Pickup:'));
  expect((await page.textContent('#pickup-error')).includes('no place called'), 'the page\'s reason for the unknown place, next to the field');

  say('sign out, sign in as the operator');
  await page.click('#signout');
  await page.waitForSelector('#signin:not([hidden])');
  expect(await page.evaluate(() => sessionStorage.length === 0), 'the key forgotten on sign-out');
  await signIn(page, operatorToken);
  await page.waitForSelector('#app:not([hidden])');
  await page.waitForSelector('#robots button[data-act=dead]');
  expect(await page.isVisible('#edge-form'), 'operator controls for the operator');

  say('two requests ready in 10 minutes; mark their robot dead');
  const a = await request(page, 'R101', 'R203', 10);
  const b = await request(page, 'R102', 'meeting', 10);
  const robotsOf = async (id) => (await page.textContent(`#req-${id} .robots`)).split(' → ').map((s) => s.trim());
  const victim = (await robotsOf(a))[0];
  expect(/^bot-\d$/.test(victim), `a robot planned for ${a} (got "${victim}")`);
  // Watch the victim's row from now on: it must at some moment be dead with nothing planned
  // (the demo robot keeps running, so it reports again soon after and rejoins for new work).
  await page.evaluate((id) => {
    window.__seenGone = false;
    const check = () => {
      const tr = document.getElementById(`robot-${id}`);
      if (tr && tr.dataset.status === 'dead' && tr.dataset.planned === '0') window.__seenGone = true;
    };
    new MutationObserver(check).observe(document.querySelector('#robots tbody'), { subtree: true, childList: true, attributes: true });
  }, victim);
  // Its planned route is drawn once the page has the new schedule.
  await waitFor(page, `a planned route for ${victim} on the map`, (id) => window.baton.model.route(id).length > 1, victim);
  await page.click(`#robot-${victim} button[data-act=dead]`);
  await waitFor(page, 'the operator told the robot is marked dead', () => /marked dead/.test(document.querySelector('#op-answer').textContent));
  // The demo robot reports again within a server second of being marked dead and is back at
  // once; when both events reach the page in one chunk (a busy machine), the row goes from
  // working to working and never shows the death. Then the log must show it dead and back.
  await waitFor(page, `${victim}'s row dead with nothing planned, or the log showing it dead and back`, (id) => {
    if (window.__seenGone === true) return true;
    const lines = window.baton.logText().split('\n');
    const dead = lines.findIndex((l) => l.includes(`robot dead  ${id}`));
    const back = lines.findIndex((l) => l.includes(`robot back  ${id}`));
    return dead >= 0 && back >= 0 && back < dead;
  }, victim);
  await waitFor(page, 'the death in the event log', (id) => window.baton.logText().includes(`robot dead  ${id}`), victim);
  await waitFor(page, 'the death on the timeline', (id) => (window.baton.model.marks.get(id) || []).some((m) => m.kind === 'dead'), victim);
  say(`${victim} left the plan; wait for ${a} and ${b} to be re-planned on other robots`);
  for (const id of [a, b]) {
    await page.waitForFunction(({ id, victim }) => {
      const tr = document.getElementById(`req-${id}`);
      if (!tr || tr.dataset.status !== 'planned') return false;
      const robots = tr.querySelector('.robots').textContent;
      return robots !== '—' && !robots.split(' → ').includes(victim);
    }, { id, victim });
    console.log(`  ${id} now with ${(await robotsOf(id)).join(' → ')}`);
  }
  // And the schedule the page draws has them in another robot's plan, none in the victim's.
  await page.waitForFunction(({ ids, victim }) => {
    const plans = [...window.baton.model.plans.values()];
    return ids.every((id) => {
      const holders = plans.filter((p) => p.actions.some((x) => x.item === id)).map((p) => p.robot);
      return holders.length > 0 && !holders.includes(victim);
    });
  }, { ids: [a, b], victim });

  say('block an edge chosen on the map, see it marked, reopen it');
  await page.check('#edge-mode');
  await page.locator('#map').scrollIntoViewIfNeeded();
  const p1 = await page.evaluate(() => window.baton.nodePixel('cs3'));
  const p2 = await page.evaluate(() => window.baton.nodePixel('cx'));
  await page.mouse.click((p1.x + p2.x) / 2, (p1.y + p2.y) / 2);
  const edge = [await page.inputValue('#edge-from'), await page.inputValue('#edge-to')].sort().join(' ');
  expect(edge === 'cs3 cx', `the click to choose the edge cs3–cx (got "${edge}")`);
  await page.click('#block');
  await page.waitForFunction(() => / blocked\.$/.test(document.querySelector('#op-answer').textContent));
  await page.waitForFunction(() => window.baton.model.layout.blocked.size === 1);
  await page.waitForFunction(() => window.baton.logText().includes('edge blocked'));
  await page.click('#block');
  await page.waitForFunction(() => document.querySelector('#op-answer').textContent.startsWith('Block:'));
  console.log(`  blocking it twice: ${await page.textContent('#op-answer')}`);
  await page.click('#reopen');
  await page.waitForFunction(() => / reopened\.$/.test(document.querySelector('#op-answer').textContent));
  await page.waitForFunction(() => window.baton.model.layout.blocked.size === 0);
  await page.uncheck('#edge-mode');

  if (shots) {
    say(`screenshots to ${shots}`);
    mkdirSync(shots, { recursive: true });
    // A busier floor for the pictures: requests across the building keep every robot busy.
    for (const [p, d] of [['mailroom', 'meeting'], ['reception', 'lab'], ['R101', 'R204'], ['R201', 'R104'], ['lab', 'reception'], ['meeting', 'mailroom'], ['R203', 'R102']]) {
      await request(page, p, d, 0);
    }
    await page.waitForTimeout(4000);
    await page.locator('#map-pane').screenshot({ path: join(shots, 'dashboard-map.png') });
    await page.locator('#timeline-pane').screenshot({ path: join(shots, 'dashboard-timelines.png') });
    await page.setViewportSize({ width: 390, height: 844 });
    await page.waitForTimeout(500);
    await page.screenshot({ path: join(shots, 'dashboard-phone.png') });
  }
  expect(errors.length === 0, `no script errors on the page (got ${errors.join('; ')})`);
  console.log(`dashboard browser test: all steps passed in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
} catch (e) {
  console.error(`FAILED at "${step}": ${e.message}`);
  if (errors.length) console.error(`page errors: ${errors.join('; ')}`);
  process.exitCode = 1;
} finally {
  await browser.close();
}

// page.waitForFunction that fails saying what it waited for.
async function waitFor(page, what, fn, arg) {
  try {
    await page.waitForFunction(fn, arg);
  } catch (e) {
    throw new Error(`expected ${what} (${e.message.split('\n')[0]})`);
  }
}

async function signIn(page, token) {
  await page.fill('#token', token);
  await page.press('#token', 'Enter');
}

// Requests pickup → dropoff through the form, ready in `ready` minutes; returns its id.
async function request(page, pickup, dropoff, ready) {
  await page.fill('#pickup', pickup);
  await page.fill('#dropoff', dropoff);
  await page.fill('#ready', String(ready));
  await page.evaluate(() => { document.querySelector('#answer').textContent = ''; });
  await page.click('#submit');
  await page.waitForFunction(() => /^(Accepted|Rejected|Not sent)/.test(document.querySelector('#answer').textContent));
  const text = await page.textContent('#answer');
  expect(text.startsWith('Accepted'), `${pickup} → ${dropoff} accepted (got "${text}")`);
  const id = await page.getAttribute('#answer', 'data-request');
  await page.waitForSelector(`#req-${id}`);
  await page.fill('#ready', '0');
  return id;
}
