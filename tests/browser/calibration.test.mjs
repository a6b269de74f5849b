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

test('the wizard captures board pairs, solves and shows the RMS', { timeout: 30000 }, async () => {
  await page.click('#panel-calibration > summary');
  assert.equal(await page.isVisible('#btn-calib-capture'), true);
  let captured = 0;
  for (let attempt = 0; attempt < 30 && captured < 8; attempt++) {
    await page.click('#btn-calib-capture');
    await page.waitForFunction(() => document.getElementById('calib-message').textContent !== '', null, { timeout: 5000 });
    captured = await CapturedPairs();
    await page.waitForTimeout(250);  // the synthetic board moves to another pose
  }
  assert.ok(captured >= 8, `only ${captured} pairs captured`);
  assert.equal(await page.evaluate(() => window.__bh4.boardSeen), true);
  const coverage = await page.$eval('#calib-cov-x', (e) => parseFloat(e.style.width));
  assert.ok(coverage > 0, 'x coverage bar empty');
  await page.click('#btn-calib-solve');
  await page.waitForFunction(() => document.getElementById('calib-message').textContent.startsWith('solved'), null, { timeout: 20000 });
  const rms = parseFloat(await page.textContent('#calib-rms'));
  assert.ok(rms > 0 && rms < 1.0, `RMS ${rms} px`);
  assert.match(await page.textContent('#calib-epi'), /^\d+\.\d+ px$/);
  const served = await page.evaluate(() => window.__bh4.calibrationRms);
  assert.ok(Math.abs(served - rms) < 0.001, `page shows ${rms}, the server said ${served}`);
  await SaveScreenshot(page, 'calibration.png');
});

test('the calibration file downloads', { timeout: 30000 }, async () => {
  const [download] = await Promise.all([page.waitForEvent('download', { timeout: 10000 }), page.click('#btn-calib-download')]);
  const file = await download.path();
  const text = fs.readFileSync(file, 'utf8');
  assert.match(text, /M1/);
  assert.match(text, /rms/);
  assert.deepEqual(errors, []);
});
