// The report of the demo session opened from disk in headless Chromium with
// every network request refused (docs/report.md):
// nothing is fetched, every figure renders, each kind of figure and the
// tables are there, and the PNGs in the directory exist and are not empty.
// A full-page screenshot goes to $GEARSHIFT_ARTIFACTS/report.png.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

import { chromium } from 'playwright-core';

const CLI = process.env.GEARSHIFT_CLI;
const SOURCE = process.env.GEARSHIFT_SOURCE_DIR || path.resolve(import.meta.dirname ?? '.', '..', '..');
const ARTIFACTS = process.env.GEARSHIFT_ARTIFACTS || path.resolve('test-artifacts', 'browser');
const PNG_SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

let workDir;
let reportDir;
let browser;
let context;
let page;
const refused = [];

describe('the demo report opened from disk without a network', () => {
  before(async () => {
    assert.ok(CLI, 'GEARSHIFT_CLI must name the built gearshift binary');
    workDir = fs.mkdtempSync(path.join(os.tmpdir(), 'gearshift-report-browser-'));
    reportDir = path.join(workDir, 'report');
    const log = path.join(workDir, 'demo.csv');
    // The demo session of `make demo`, then its report.
    execFileSync(CLI, ['simulate', '--gearbox', 'c635', '--grip', 'firm', '--method', 'tdpa',
      '--fault-dump', 'none', '--log', log], { stdio: ['ignore', 'ignore', 'inherit'] });
    execFileSync(CLI, ['report', log, '--recording',
      path.join(SOURCE, 'data', 'recordings', 'c635-static.csv'), '--profile', 'c635',
      '-o', reportDir], { stdio: ['ignore', 'ignore', 'inherit'] });

    browser = await chromium.launch({
      executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
      args: ['--no-sandbox'],
    });
    context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
    // Only the page itself (file:) and its embedded images (data:) may load.
    await context.route('**', (route) => {
      const url = route.request().url();
      if (url.startsWith('file:') || url.startsWith('data:')) {
        return route.continue();
      }
      refused.push(url);
      return route.abort();
    });
    await context.setOffline(true);
    page = await context.newPage();
    await page.goto(pathToFileURL(path.join(reportDir, 'report.html')).href, { waitUntil: 'load' });
  });

  after(async () => {
    await browser?.close();
    if (workDir) {
      fs.rmSync(workDir, { recursive: true, force: true });
    }
  });

  test('asks for nothing over the network', () => {
    assert.deepEqual(refused, []);
  });

  test('renders every figure', async () => {
    const images = await page.$$eval('img', (imgs) => imgs.map((img) => ({
      alt: img.alt, complete: img.complete, width: img.naturalWidth, height: img.naturalHeight,
      embedded: img.src.startsWith('data:image/png;base64,'),
    })));
    assert.ok(images.length > 0, 'no <img> in the page');
    for (const image of images) {
      assert.ok(image.complete && image.width > 0 && image.height > 0, `not rendered: ${image.alt}`);
      assert.ok(image.embedded, `not embedded as a data: URI: ${image.alt}`);
    }
  });

  test('holds a figure of every kind, one force figure per gear of c635', async () => {
    const kinds = await page.$$eval('figure[data-kind]', (figs) => figs.map((f) => f.dataset.kind));
    const count = (kind) => kinds.filter((k) => k === kind).length;
    assert.equal(count('gear-force'), 7, `kinds: ${kinds.join(', ')}`);  // 1-6 and R
    assert.ok(count('pattern') >= 1, 'no shift-pattern figure');
    assert.ok(count('time') >= 1, 'no time figure');
    assert.ok(count('zwidth') >= 1, 'no Z-width figure');
  });

  test('holds the tables', async () => {
    for (const selector of ['#inputs', '#stability-comparison', '#zwidth-table', '#rms-difference',
      'table.metrics[data-gear="1"]', 'table.metrics[data-gear="crossgate"]']) {
      const rows = await page.$$eval(`${selector} tr`, (trs) => trs.length);
      assert.ok(rows > 1, `${selector}: ${rows} rows`);
    }
    const methods = await page.$$eval('#stability-comparison tr td:first-child',
      (tds) => tds.map((td) => td.textContent.trim()));
    assert.deepEqual(methods, ['virtual coupling', 'fixed damping', 'adaptive damping', 'TDPA',
      'modified MBPA']);
  });

  test('leaves a non-empty PNG of every figure in the directory', async () => {
    const files = await page.$$eval('figure[data-file]', (figs) => figs.map((f) => f.dataset.file));
    assert.ok(files.length >= 10, `figures: ${files.join(', ')}`);
    for (const file of files) {
      const bytes = fs.readFileSync(path.join(reportDir, file));
      assert.ok(bytes.length > 1000, `${file}: ${bytes.length} bytes`);
      assert.ok(bytes.subarray(0, 8).equals(PNG_SIGNATURE), `${file} is not a PNG`);
    }
    const onDisk = fs.readdirSync(reportDir).filter((f) => f.endsWith('.png')).sort();
    assert.deepEqual(onDisk, [...files].sort());
  });

  test('saves a full-page screenshot', async () => {
    fs.mkdirSync(ARTIFACTS, { recursive: true });
    const shot = path.join(ARTIFACTS, 'report.png');
    await page.screenshot({ path: shot, fullPage: true });
    assert.ok(fs.statSync(shot).size > 10000);
  });
});
