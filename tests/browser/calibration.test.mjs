// The calibration wizard on the synthetic calibration source: the board is seen,
// pairs are captured with the page's button, solve shows the RMS and epipolar error,
// and the calibration file downloads.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, SaveScreenshot } from './helpers.mjs';

let server;
let browser;
let page;
let errors;

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:calibration'] });
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.operatorUrl));
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.role === 'operator', null, 25000);
}, { timeout: 60000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

async function CapturedPairs() {
  return Number(await page.textContent('#calib-pairs'));
}

test('the open wizard shows the live board corners on both cameras before any capture', { timeout: 60000 }, async () => {
  assert.equal(await page.evaluate(() => window.__bh4.liveBoards), 0, 'board messages while the wizard is closed');
  await page.click('#panel-calibration > summary');
  assert.equal(await page.isVisible('#btn-calib-capture'), true);
  // The synthetic board holds each pose for 10 of 15 frames: wait for one seen by both.
  await WaitForDebug(page, () => window.__bh4.liveBoard && window.__bh4.liveBoard.left && window.__bh4.liveBoard.right
    && window.__bh4.boardDrawn && window.__bh4.boardDrawn.left === 54 && window.__bh4.boardDrawn.right === 54, null, 20000);
  assert.equal(await CapturedPairs(), 0);
  assert.match(await page.textContent('#calib-detect'), /seen by both cameras/);
  // The corners the server sent are drawn on the canvas: the image is grey, the overlay
  // coloured. Read in one evaluation so no redraw comes in between.
  const board = JSON.parse(await page.evaluate(() => window.__bh4.lastRaw['/calibration/board'])).msg;
  assert.deepEqual(board.left.image_size, [1280, 720]);
  const drawn = await page.evaluate(() => ['left', 'right'].map((camera) => {
    const corners = window.__bh4.boardDrawnCorners[camera];
    const ctx = document.getElementById(`cam-${camera}`).getContext('2d');
    return { camera, count: corners.length, saturation: [corners[0], corners[corners.length - 1]].map(([u, v]) => {
      const [r, g, b] = ctx.getImageData(Math.round(u), Math.round(v), 1, 1).data;
      return Math.max(r, g, b) - Math.min(r, g, b);
    }) };
  }));
  for (const { camera, count, saturation } of drawn) {
    assert.equal(count, 54, camera);
    for (const s of saturation) assert.ok(s > 60, `${camera}: no overlay colour at a corner (saturation ${s})`);
  }
  await SaveScreenshot(page, 'calibration-live.png');
});

test('the wizard captures board pairs, solves and shows the RMS', { timeout: 60000 }, async () => {
  let captured = 0;
  for (let attempt = 0; attempt < 30 && captured < 8; attempt++) {
    await page.click('#btn-calib-capture');
    await page.waitForFunction(() => document.getElementById('calib-message').textContent !== '', null, { timeout: 5000 });
    captured = await CapturedPairs();
    await page.waitForTimeout(250);  // the synthetic board moves to another pose
  }
  assert.ok(captured >= 8, `only ${captured} pairs captured`);
  assert.equal(await page.evaluate(() => window.__bh4.boardSeen), true);
  // The coverage bars follow the server's coverage of the captured pairs.
  const served = await page.evaluate(() => window.__bh4.coverage);
  for (const key of ['x', 'y', 'size', 'skew']) {
    const width = await page.$eval(`#calib-cov-${key}`, (e) => parseFloat(e.style.width));
    assert.equal(width, Math.round(Math.max(0, Math.min(1, served[key])) * 100), `${key} bar ${width}% vs ${served[key]}`);
  }
  assert.ok(served.x > 0 && served.y > 0 && served.size > 0, `coverage ${JSON.stringify(served)}`);
  await page.click('#btn-calib-solve');
  await page.waitForFunction(() => document.getElementById('calib-message').textContent.startsWith('solved'), null, { timeout: 20000 });
  const rms = parseFloat(await page.textContent('#calib-rms'));
  assert.ok(rms > 0 && rms < 1.0, `RMS ${rms} px`);
  assert.match(await page.textContent('#calib-epi'), /^\d+\.\d+ px$/);
  const servedRms = await page.evaluate(() => window.__bh4.calibrationRms);
  assert.ok(Math.abs(servedRms - rms) < 0.001, `page shows ${rms}, the server said ${servedRms}`);
  // The solve's report: the chosen distortion models, the predicted error, every warning listed.
  const report = await page.evaluate(() => window.__bh4.calibrationReport);
  assert.ok(report && report.cameras.left && report.cameras.right, `report ${JSON.stringify(report)}`);
  const models = ['none', 'k1', 'k1,k2', 'k1,k2,p1,p2', 'rational'];
  assert.ok(models.includes(report.cameras.left.model), report.cameras.left.model);
  assert.match(await page.textContent('#calib-model'), /^(none|k1|k1,k2|k1,k2,p1,p2|rational)( \/ .+)?$/);
  assert.match(await page.textContent('#calib-predicted'), /^\d+\.\d\d mm at 0\.50 m$/);
  assert.deepEqual(await page.$$eval('#calib-warnings li', (items) => items.map((e) => e.textContent)), report.warnings);
  await SaveScreenshot(page, 'calibration.png');
});

test('the calibration file downloads', { timeout: 60000 }, async () => {
  const [download] = await Promise.all([page.waitForEvent('download', { timeout: 10000 }), page.click('#btn-calib-download')]);
  const file = await download.path();
  const text = fs.readFileSync(file, 'utf8');
  assert.match(text, /M1/);
  assert.match(text, /rms/);
  assert.deepEqual(errors, []);
});
