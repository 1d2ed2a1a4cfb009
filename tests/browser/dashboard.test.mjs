// The live dashboard in headless Chromium against a real `gearshift serve`
// on loopback (docs/dashboard.md).
//
// The tests share one server and run in order: each starts from the state
// the previous one left (c635 in neutral -> 3 engaged -> recorded shift to 4 -> c514 with R engaged
// -> stability specs -> fault and reset -> refused commands -> a drag back to
// neutral). Screenshots of each step go to $GEARSHIFT_ARTIFACTS. Every
// request the page makes off 127.0.0.1 is blocked and fails the file.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

import { launchChromium, loopbackOnlyContext } from './lib/browser.mjs';
import { getJson, postJson, startServe } from './lib/serve.mjs';

const TOKEN = 'TESTTOKEN';
const ARTIFACTS = process.env.GEARSHIFT_ARTIFACTS || path.resolve('test-artifacts', 'browser');
const C635_GEARS = ['1', '2', '3', '4', '5', '6', 'R'];
const C514_GEARS = ['1', '2', '3', '4', '5', 'R'];
const SHIFT_TIMEOUT_MS = 10000;

const sorted = (names) => [...names].sort();
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

let server;
let recordDir;  // where the Record button's files go (serve --record-dir)
let gearboxDir;  // serve --gearbox-dir: one profile file, mine.toml (c510's, named "Mine")
let browser;
let context;
let offLoopback;
let page;
const pageErrors = [];

async function screenshot(p, name) {
  await p.screenshot({ path: path.join(ARTIFACTS, name), fullPage: true });
}

// Waits until `predicate(arg)` holds in the page; on time-out the error says
// what the page and the server showed instead.
async function waitInPage(p, what, predicate, arg, timeout = SHIFT_TIMEOUT_MS) {
  try {
    await p.waitForFunction(predicate, arg, { timeout, polling: 50 });
  } catch (err) {
    const shown = await p.evaluate(() => ({
      engaged: document.querySelector('#engaged-gear')?.textContent,
      lifecycle: document.querySelector('#lifecycle')?.textContent,
      fault: document.querySelector('#fault-cause')?.textContent,
      gears: [...document.querySelectorAll('#gear-names li')].map((li) => li.textContent),
      status: document.querySelector('#status')?.textContent,
    })).catch(() => ({}));
    const state = await getJson(server.origin, '/api/state').catch((e) => String(e));
    throw new Error(`timed out waiting for ${what}\npage: ${JSON.stringify(shown)}\n` +
      `server state: ${JSON.stringify(state)}\n${err.message}`);
  }
}

const waitForText = (p, selector, text, timeout) => waitInPage(p, `${selector} to read "${text}"`,
  ([s, t]) => document.querySelector(s)?.textContent.trim() === t, [selector, text], timeout);

const gearNamesShown = (p) => p.$$eval('#gear-names li', (items) => items.map((li) => li.textContent.trim()));

const waitForGearNames = (p, names) => waitInPage(p, `the gear names ${names.join(',')}`,
  (want) => {
    const shown = [...document.querySelectorAll('#gear-names li')].map((li) => li.textContent.trim());
    return shown.length === want.length && [...shown].sort().join() === want.join();
  }, sorted(names));

// The knob marker's position: metres as the page took them from the state,
// and where it is drawn (SVG user units).
const knobMarker = (p) => p.$eval('#knob-marker', (el) => ({
  sel_m: Number(el.dataset.knobSelM),
  eng_m: Number(el.dataset.knobEngM),
  cx: Number(el.getAttribute('cx')),
  cy: Number(el.getAttribute('cy')),
}));

// Client (screen) coordinates of a knob position on the pattern.
const clientPointOf = (p, selM, engM) => p.evaluate(([sel, eng]) => {
  const svg = document.querySelector('#pattern');
  const k = Number(svg.dataset.pxPerM);
  const local = new DOMPoint((sel - Number(svg.dataset.x0M)) * k, (Number(svg.dataset.ytopM) - eng) * k);
  const screen = local.matrixTransform(svg.getScreenCTM());
  return { x: screen.x, y: screen.y };
}, [selM, engM]);

// Without real-time scheduling on a loaded machine (a shared CI runner, the
// browser itself starting up) the wall-clock driver can miss five deadlines in
// a row and latch overrun_burst, or be held off its CPU past the 10 ms stall
// limit and latch control_stall (control/drivers.hpp). lib/serve.mjs starts
// the session with --overrun-limit 0 --stall-limit 0 (these tests are about
// the page, not the machine's timing), so that cannot happen here; should it
// ever, a test says so in a diagnostic, resets it through the API and tries
// again. Any other fault fails the test.
const TIMING_FAULT = 'overrun_burst';
const MAX_TIMING_RETRIES = 3;

async function clearTimingFault(t) {
  const state = await getJson(server.origin, '/api/state');
  if (state.fault === 'none') return;
  assert.equal(state.fault, TIMING_FAULT, `unexpected fault latched: ${JSON.stringify(state)}`);
  t.diagnostic(`${TIMING_FAULT} latched by machine load (overruns ${state.timing.overruns}, ` +
    `max wake-up ${state.timing.max_wakeup_us.toFixed(0)} us): reset through the API`);
  const reset = await postJson(server.origin, '/api/reset', {}, TOKEN);
  assert.equal(reset.status, 200, JSON.stringify(reset.body));
  const deadline = Date.now() + 2000;
  while (Date.now() < deadline) {
    const now = await getJson(server.origin, '/api/state');
    if (now.lifecycle === 'active') return;
    await sleep(20);
  }
  assert.fail('the session did not come back to active after the reset');
}

// Runs `step` (which must be repeatable from wherever the knob is); when it
// fails while a timing fault is latched, clears it and runs it again.
async function withTimingFaultRetry(t, step) {
  for (let attempt = 0; ; ++attempt) {
    await clearTimingFault(t);
    try {
      return await step();
    } catch (err) {
      const state = await getJson(server.origin, '/api/state');
      if (state.fault !== TIMING_FAULT || attempt >= MAX_TIMING_RETRIES) throw err;
      t.diagnostic(`attempt ${attempt + 1} met a latched ${TIMING_FAULT}; retrying`);
    }
  }
}

// Clicks a "shift to" button and waits until the page shows the gear engaged;
// gives up early when a timing fault latches meanwhile (for the retry above).
async function shiftWithButton(p, gear) {
  await p.click(`#btn-shift-${gear}`);
  await waitInPage(p, `#engaged-gear to read "${gear}"`, ([g, timing]) =>
    document.querySelector('#engaged-gear')?.textContent.trim() === g ||
    document.querySelector('#fault-cause')?.textContent.trim() === timing, [gear, TIMING_FAULT]);
  const shown = (await p.textContent('#engaged-gear')).trim();
  assert.equal(shown, gear, `engaged gear shown (fault: ${await p.textContent('#fault-cause')})`);
}

function gearOf(box, name) {
  const gear = box.gears.find((g) => g.name === name);
  assert.ok(gear, `gear ${name} in ${box.name}`);
  return gear;
}

// The marker sits in `gear`'s gate, past its synchronizer.
function assertMarkerInGear(marker, gear, grid) {
  assert.ok(Math.abs(marker.sel_m - gear.selection_m) <= grid.gate_half_width_m,
    `marker selection ${marker.sel_m} m within the gate of ${gear.name} at ${gear.selection_m} m`);
  assert.ok(gear.direction * marker.eng_m > gear.sync_end_m,
    `marker engagement ${marker.eng_m} m past the synchronizer of ${gear.name}`);
}

describe('gearshift dashboard', () => {
  before(async () => {
    fs.mkdirSync(ARTIFACTS, { recursive: true });
    recordDir = fs.mkdtempSync(path.join(os.tmpdir(), 'gearshift-records-'));
    gearboxDir = fs.mkdtempSync(path.join(os.tmpdir(), 'gearshift-gearboxes-'));
    const c510 = fs.readFileSync(path.join(process.env.GEARSHIFT_SOURCE_DIR, 'data', 'gearboxes', 'c510.toml'), 'utf8');
    fs.writeFileSync(path.join(gearboxDir, 'mine.toml'), c510.replace(/^name = "C510"$/m, 'name = "Mine"'));
    server = await startServe({
      token: TOKEN, gearbox: 'c635', extraArgs: ['--record-dir', recordDir, '--gearbox-dir', gearboxDir],
    });
    browser = await launchChromium();
    ({ context, offLoopback } = await loopbackOnlyContext(browser));
    context.on('page', (p) => p.on('pageerror', (err) => pageErrors.push(`${p.url()}: ${err.message}`)));
    page = await context.newPage();
  });

  after(async () => {
    if (browser) await browser.close();
    if (server) {
      // Throws (fails the file) unless it exits within 10 s of SIGINT.
      const stopped = await server.stop();
      assert.equal(stopped.code, 0, `gearshift serve exit status after SIGINT\n${stopped.stderr}`);
    }
    if (recordDir) fs.rmSync(recordDir, { recursive: true, force: true });
    if (gearboxDir) fs.rmSync(gearboxDir, { recursive: true, force: true });
  });

  test('the page loads and shows the c635 shift pattern with its gear names', async (t) => {
    assert.equal(server.printedToken, TOKEN, 'the printed address carries the token');
    await page.goto(server.pageUrl(true));
    await waitForGearNames(page, C635_GEARS);
    assert.deepEqual(sorted(await gearNamesShown(page)), sorted(C635_GEARS));

    // The pattern: one gear name per gate, the lane and a gate per gear drawn.
    const labels = await page.$$eval('#pattern .gear-label', (ts) => ts.map((t) => t.textContent));
    assert.deepEqual(sorted(labels), sorted(C635_GEARS));
    assert.equal(await page.locator('#pattern .slot').count(), 1 + C635_GEARS.length);

    // Odd gears up, even gears down, as in the car: 1 drawn above 2.
    const labelY = async (g) => Number(await page.locator(`#pattern .gear-label[data-gear="${g}"]`).getAttribute('y'));
    assert.ok(await labelY('1') < await labelY('2'), '1 above 2');
    assert.ok(await labelY('5') < await labelY('6'), '5 above 6');

    await waitInPage(page, 'the connection to go live',
      () => document.querySelector('#connection')?.dataset.state === 'live');
    // Enabled on start, in neutral, no fault: all three shown at the same time.
    await withTimingFaultRetry(t, async () => {
      await waitInPage(page, 'the page to show an active session in neutral', (timing) => {
        const text = (id) => document.querySelector(id)?.textContent.trim();
        return (text('#lifecycle') === 'active' && text('#fault-cause') === 'none' &&
          text('#engaged-gear') === 'N') || text('#fault-cause') === timing;
      }, TIMING_FAULT);
      assert.equal((await page.textContent('#fault-cause')).trim(), 'none');
    });
    assert.equal((await page.textContent('#lifecycle')).trim(), 'active');
    assert.equal((await page.textContent('#engaged-gear')).trim(), 'N');
    for (const g of [...C635_GEARS, 'N']) {
      assert.equal(await page.locator(`#btn-shift-${g}`).count(), 1, `a "shift to ${g}" button`);
    }
    await waitInPage(page, 'trace points to arrive',
      () => Number(document.querySelector('#trace-position')?.dataset.points) > 10);
    const tick = await page.textContent('#timing-last-tick');
    assert.match(tick, /µs$/, 'tick timing with its unit');
    await screenshot(page, 'dashboard-loaded.png');
  });

  test('the knob marker moves into gear 3 when the simulated operator shifts there', async (t) => {
    const box = await getJson(server.origin, '/api/gearbox');
    const before = await knobMarker(page);
    await withTimingFaultRetry(t, () => shiftWithButton(page, '3'));
    await waitForText(page, '#engagement-state', 'engaged');
    const afterShift = await knobMarker(page);
    assertMarkerInGear(afterShift, gearOf(box, '3'), box.grid);
    assert.ok(Math.hypot(afterShift.sel_m - before.sel_m, afterShift.eng_m - before.eng_m) > 0.03,
      `the marker moved from ${JSON.stringify(before)} to ${JSON.stringify(afterShift)}`);
    assert.ok(afterShift.cy < before.cy - 50, 'drawn upward (3 is an odd gear)');
    const state = await getJson(server.origin, '/api/state');
    assert.equal(state.gear, '3');
    assert.match(await page.textContent('#status'), /shift to 3: done/);
    await screenshot(page, 'dashboard-shifted-3.png');
  });

  test('the Record button records every control cycle of a shift to a CSV log beside the loop', async (t) => {
    const box = await getJson(server.origin, '/api/gearbox');
    const info = await getJson(server.origin, '/api/info');
    const period = 1 / info.control_rate_hz;
    // The same time without a recording first: what this machine overruns by itself.
    const WINDOW_MS = 1500;
    const s0 = await getJson(server.origin, '/api/state');
    await sleep(WINDOW_MS);
    const s1 = await getJson(server.origin, '/api/state');

    await page.click('#btn-record');
    await waitInPage(page, 'the recording to start', () =>
      document.querySelector('#recording')?.dataset.active === 'true' &&
      document.querySelector('#btn-record')?.textContent.trim() === 'Stop recording');
    const started = Date.now();
    await withTimingFaultRetry(t, () => shiftWithButton(page, '4'));
    await sleep(Math.max(0, WINDOW_MS - (Date.now() - started)));
    await page.click('#btn-record');
    await waitInPage(page, 'the recording to be saved', () =>
      /^saved gearshift-session-\d{8}-\d{6}\.csv: \d+ cycles$/.test(document.querySelector('#recording')?.textContent.trim()));
    const s2 = await getJson(server.origin, '/api/state');
    await screenshot(page, 'dashboard-recorded.png');

    const files = fs.readdirSync(recordDir);
    assert.equal(files.length, 1, `one complete file and no .partial: ${files}`);
    assert.equal(files[0], s2.recording.file);
    const lines = fs.readFileSync(path.join(recordDir, files[0]), 'utf8').trim().split('\n');
    const meta = Object.fromEntries(lines.filter((l) => l.startsWith('# ')).map((l) => {
      const at = l.indexOf(': ');
      return [l.slice(2, at), l.slice(at + 2)];
    }));
    assert.equal(meta.gearbox, 'c635');
    assert.equal(meta.device, info.device);
    assert.equal(meta.recording, "the dashboard's record button");
    const rows = lines.filter((l) => !l.startsWith('#')).slice(1).map((l) => l.split(',').map(Number));
    const header = lines.find((l) => !l.startsWith('#')).split(',');
    assert.equal(rows.length, s2.recording.rows, 'every row the page reported');
    // Every cycle the loop ran from the first recorded to the last.
    const r = s2.recording;
    assert.equal(rows.length, r.last_tick - r.first_tick + 1,
      `${rows.length} rows for ticks ${r.first_tick}..${r.last_tick}`);
    assert.ok(rows.length * period >= 0.9 * WINDOW_MS / 1000, `${rows.length} cycles in ${WINDOW_MS} ms`);
    // A step of time_s longer than a period is a deadline the loop missed (no
    // cycle ran then, the counter says so), never a row left out.
    const time = header.indexOf('time_s');
    let skippedPeriods = 0;
    for (let i = 1; i < rows.length; ++i) {
      const step = rows[i][time] - rows[i - 1][time];
      const periods = Math.round(step / period);
      assert.ok(periods >= 1 && Math.abs(step - periods * period) < 1e-6,
        `time_s steps by ${step} s after t = ${rows[i - 1][time]} s`);
      skippedPeriods += periods - 1;
    }
    const missed = s2.timing.missed_deadlines - s0.timing.missed_deadlines;
    assert.ok(skippedPeriods <= missed, `${skippedPeriods} periods without a row, ${missed} deadlines missed`);
    // The shift from 3 into 4 is in it: the knob went to 4's end of the gate.
    const gear4 = gearOf(box, '4');
    const engagement = header.indexOf('engagement_m');
    assert.ok(rows.some((r) => gear4.direction * r[engagement] > gear4.sync_end_m), 'the knob reached gear 4 in the log');
    assert.equal(s2.recording.dropped, 0, 'no sample lost by the recording');
    assert.equal(s2.timing.telemetry_dropped, s0.timing.telemetry_dropped, 'none lost by the pump');
    // The recording runs beside the loop, never in it (its ring is filled by
    // the pump thread). The overruns of this ordinary thread on a loaded
    // machine are shown for comparison, not judged: without real-time
    // scheduling they come at some 20 per second whether or not a recording
    // runs. What a recording costs the loop is measured by make bench
    // (scripts/bench-dashboard.sh, real-time, with and without one).
    const before = s1.timing.overruns - s0.timing.overruns;
    const during = s2.timing.overruns - s1.timing.overruns;
    t.diagnostic(`overruns: ${before} in ${WINDOW_MS} ms before the recording, ${during} while it ran; ` +
      `${skippedPeriods} periods without a cycle while recording`);
  });

  test('a gearbox chosen in the UI (c514) replaces the gear names and a later shift engages a c514 gear', async (t) => {
    const generationBefore = (await getJson(server.origin, '/api/state')).gearbox_generation;
    await page.selectOption('#gearbox-select', 'c514');
    await waitForGearNames(page, C514_GEARS);
    const state = await getJson(server.origin, '/api/state');
    assert.ok(state.gearbox_generation > generationBefore, 'the session took a new gearbox');
    const box = await getJson(server.origin, '/api/gearbox');
    assert.deepEqual(sorted(box.gears.map((g) => g.name)), sorted(C514_GEARS));
    assert.equal(await page.inputValue('#gearbox-select'), 'c514');
    for (const g of C514_GEARS) assert.equal(await page.locator(`#btn-shift-${g}`).count(), 1);
    assert.equal(await page.locator('#btn-shift-6').count(), 0, 'no 6th gear in c514');

    // R of c514 is right-rear, in a plane c635 does not have.
    const reverse = gearOf(box, 'R');
    await withTimingFaultRetry(t, () => shiftWithButton(page, 'R'));
    assertMarkerInGear(await knobMarker(page), reverse, box.grid);
    await screenshot(page, 'dashboard-c514.png');
  });

  test('the stability control sends method:parameters, shows the server\'s 400 error, and a valid spec is taken', async () => {
    await page.selectOption('#stability-select', 'fixed');
    await page.fill('#stability-params', 'b=soft');
    await page.click('#btn-apply-stability');
    await waitInPage(page, 'the status line to show the 400',
      () => document.querySelector('#status')?.dataset.httpStatus === '400');
    // The same body sent directly: the page shows the server's own words.
    const direct = await postJson(server.origin, '/api/params', { stability: 'fixed:b=soft' }, TOKEN);
    assert.equal(direct.status, 400);
    const status = await page.textContent('#status');
    assert.ok(status.includes('stability fixed:b=soft: rejected as malformed (HTTP 400)'), status);
    assert.ok(status.includes(direct.body.error), `${status} shows "${direct.body.error}"`);
    assert.equal((await getJson(server.origin, '/api/state')).stability, 'tdpa', 'nothing changed');

    await page.fill('#stability-params', 'b=20');
    await page.press('#stability-params', 'Enter');
    await waitForText(page, '#stability-current', 'fixed:b=20');
    assert.equal((await getJson(server.origin, '/api/state')).stability, 'fixed:b=20');
    await page.selectOption('#stability-select', 'tdpa');
    await page.fill('#stability-params', '');
    await page.click('#btn-apply-stability');
    await waitForText(page, '#stability-current', 'tdpa');
  });

  test('a fault injected through the test hook shows its cause, and Reset clears it', async (t) => {
    await clearTimingFault(t);
    const injected = await postJson(server.origin, '/api/test/fault', { cause: 'drive_fault' }, TOKEN);
    assert.equal(injected.status, 200, JSON.stringify(injected.body));
    await waitForText(page, '#fault-cause', 'drive_fault');
    await waitForText(page, '#lifecycle', 'fault');
    assert.equal(await page.getAttribute('#fault-box', 'data-fault'), 'drive_fault');
    assert.match(await page.textContent('#fault-description'), /drive/);

    // A shift is refused while the fault is latched, and the page says why.
    await page.click('#btn-shift-N');
    await waitInPage(page, 'the status line to show the 409',
      () => document.querySelector('#status')?.dataset.httpStatus === '409');
    assert.match(await page.textContent('#status'), /shift to N: refused in the current state \(HTTP 409\)/);
    await screenshot(page, 'dashboard-fault.png');

    await page.click('#btn-reset');
    await waitForText(page, '#fault-cause', 'none');
    await waitForText(page, '#lifecycle', 'active');
    assert.match(await page.textContent('#status'), /reset: done/);
    const state = await getJson(server.origin, '/api/state');
    assert.equal(state.fault, 'none');
    assert.equal(state.lifecycle, 'active');
    await screenshot(page, 'dashboard-reset.png');
  });

  test('commands from a page opened without the token are refused, the status line says so, and nothing changes', async (t) => {
    const tokenless = await context.newPage();
    try {
      await tokenless.goto(server.pageUrl(false));
      await waitForGearNames(tokenless, C514_GEARS);
      assert.ok(await tokenless.isVisible('#token-warning'), 'the page warns that it has no token');
      await waitForText(tokenless, '#engaged-gear', 'R');
      await clearTimingFault(t);
      const before = await getJson(server.origin, '/api/state');

      const expectRefused = async (what, action) => {
        await action();
        await waitInPage(tokenless, `the status line to report "${what}" refused`,
          (label) => {
            const status = document.querySelector('#status');
            return status?.dataset.httpStatus === '403' && status.textContent.includes(label);
          }, what);
        assert.match(await tokenless.textContent('#status'), /refused: missing or wrong token \(HTTP 403\)/);
      };
      await expectRefused('gearbox c635', () => tokenless.selectOption('#gearbox-select', 'c635'));
      await expectRefused('shift to 1', () => tokenless.click('#btn-shift-1'));
      await expectRefused('disable', () => tokenless.click('#btn-disable'));
      await expectRefused('stability', async () => {
        await tokenless.selectOption('#stability-select', 'fixed');
        await tokenless.fill('#stability-params', 'b=20');
        await tokenless.click('#btn-apply-stability');
      });
      await screenshot(tokenless, 'dashboard-no-token.png');

      await sleep(500);  // anything that had been taken would show by now
      const afterRefusals = await getJson(server.origin, '/api/state');
      for (const key of ['gearbox', 'gearbox_generation', 'gear', 'stability']) {
        assert.deepEqual(afterRefusals[key], before[key], `${key} unchanged`);
      }
      // The refused disable did not take (a timing fault may have latched meanwhile).
      if (afterRefusals.fault === TIMING_FAULT) {
        t.diagnostic(`${TIMING_FAULT} latched during the refusals; lifecycle compared as not inactive`);
        assert.notEqual(afterRefusals.lifecycle, 'inactive', 'still enabled');
      } else {
        assert.equal(afterRefusals.lifecycle, before.lifecycle, 'lifecycle unchanged');
        assert.equal(afterRefusals.fault, before.fault, 'fault unchanged');
      }
      assert.equal(afterRefusals.operator.mode, before.operator.mode, 'operator mode unchanged');
      await waitInPage(tokenless, 'the gearbox select to show the session\'s gearbox again',
        () => document.querySelector('#gearbox-select').value === 'c514');
    } finally {
      await tokenless.close();
    }
  });

  test('dragging on the pattern pulls the knob through the pointer at most ~30 times a second and mouseup lets go', async (t) => {
    const box = await getJson(server.origin, '/api/gearbox');
    // Drag from the knob (in R) to the neutral lane at the 3-4 plane.
    const plane34 = box.planes.find((p) => p.name === '3-4');
    assert.ok(plane34, 'c514 has a 3-4 plane');

    const pointerPosts = [];
    const onRequest = (request) => {
      if (request.method() === 'POST' && request.url().endsWith('/api/operator')) {
        pointerPosts.push(request.postDataJSON());
      }
    };
    let dragSeconds = 0;
    await withTimingFaultRetry(t, async () => {
      pointerPosts.length = 0;
      const start = await knobMarker(page);
      const from = await clientPointOf(page, start.sel_m, start.eng_m);
      const to = await clientPointOf(page, plane34.selection_m, 0);
      page.on('request', onRequest);
      await page.mouse.move(from.x, from.y);
      await page.mouse.down();
      const dragStart = Date.now();
      try {
        const steps = 40;
        for (let i = 1; i <= steps; ++i) {
          await page.mouse.move(from.x + ((to.x - from.x) * i) / steps, from.y + ((to.y - from.y) * i) / steps);
          await sleep(10);  // mouse events at up to ~100 Hz, faster than the page may send
        }
        // Hold at the target until the hand has pulled the knob out of gear.
        await waitInPage(page, 'the knob to be pulled out to neutral', (timing) =>
          document.querySelector('#engaged-gear')?.textContent.trim() === 'N' ||
          document.querySelector('#fault-cause')?.textContent.trim() === timing, TIMING_FAULT);
        assert.equal((await page.textContent('#engaged-gear')).trim(), 'N', 'pulled out of gear');
        // The last, throttled pointer update lands a little after the last mouse move.
        const onTarget = (st) => st.operator.mode === 'pointer' &&
          Math.hypot(st.operator.target_m[0] - plane34.selection_m, st.operator.target_m[1]) < 0.0005;
        let held = await getJson(server.origin, '/api/state');
        for (const deadline = Date.now() + 2000; !onTarget(held) && Date.now() < deadline; await sleep(20)) {
          held = await getJson(server.origin, '/api/state');
        }
        assert.ok(onTarget(held), `the pointer target ${JSON.stringify(held.operator)} is where the mouse is ` +
          `(${plane34.selection_m}, 0) m`);
        dragSeconds = (Date.now() - dragStart) / 1000;
      } finally {
        await page.mouse.up();
        await waitInPage(page, 'the hand to let go',
          () => document.querySelector('#operator-mode')?.textContent === 'idle');
        page.off('request', onRequest);
      }
    });

    const pointers = pointerPosts.filter((b) => b.mode === 'pointer');
    assert.ok(pointers.length >= 3, `pointer updates sent (${pointers.length})`);
    assert.ok(pointers.length <= 35 * dragSeconds + 2,
      `${pointers.length} pointer updates in ${dragSeconds.toFixed(2)} s: at most ~30 Hz`);
    assert.deepEqual(pointerPosts.at(-1), { mode: 'release' }, 'mouseup sends release, last');
    const state = await getJson(server.origin, '/api/state');
    assert.equal(state.operator.mode, 'idle');
    assert.equal(state.gear, null);
  });

  test('a profile from a file shows under its own name in the gearbox list, not as a shipped one', async () => {
    const answer = await postJson(server.origin, '/api/gearbox', { gearbox: 'mine.toml' }, TOKEN);
    assert.equal(answer.status, 200, JSON.stringify(answer.body));
    await waitInPage(page, 'the list to show Mine', () => {
      const select = document.querySelector('#gearbox-select');
      return select.selectedOptions[0]?.textContent === 'Mine (a file)';
    });
    const shown = await page.$eval('#gearbox-select', (s) => ({
      value: s.value, disabled: s.selectedOptions[0].disabled,
      others: [...s.options].filter((o) => o.dataset.other).length,
    }));
    assert.deepEqual(shown, { value: '', disabled: true, others: 1 });
    // A shipped one chosen again takes the file's entry away.
    await page.selectOption('#gearbox-select', 'c635');
    await waitForGearNames(page, C635_GEARS);
    await waitInPage(page, 'the file entry to go', () =>
      !document.querySelector('#gearbox-select option[data-other]') &&
      document.querySelector('#gearbox-select').value === 'c635');
  });

  test('a trace answer that left points out makes the page start its traces over and say so', async () => {
    // The server leaves points out only when the page has fallen 10 s behind
    // (a hidden tab): here one answer is made to say so.
    let injected = false;
    const pattern = '**/api/trace?*';
    await page.route(pattern, async (route) => {
      const response = await route.fetch();
      const doc = await response.json();
      if (!injected && doc.points.length > 0) {
        injected = true;
        doc.skipped = 7;
      }
      await route.fulfill({ response, json: doc });
    });
    try {
      await waitInPage(page, 'the page to count the points left out',
        () => document.querySelector('#trace-position')?.dataset.skipped === '7');
      await waitInPage(page, 'the status line to say so',
        () => document.querySelector('#status')?.textContent.includes('7 points left out'));
    } finally {
      // Waits for a handler still fetching: unrouted under it, its fulfill
      // would meet a request already handled (an unhandled rejection).
      await page.unrouteAll({ behavior: 'wait' });
    }
    await waitInPage(page, 'the traces to be drawn again',
      () => Number(document.querySelector('#trace-position')?.dataset.points) > 10);
  });

  test('no request left the loopback address', () => {
    assert.deepEqual(offLoopback, []);
  });

  test('the page raised no script errors', () => {
    assert.deepEqual(pageErrors, []);
  });
});
