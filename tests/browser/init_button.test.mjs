// Initialization from the page, then the button-press scenario shows the button pressed.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, SaveScreenshot } from './helpers.mjs';

let server;
let browser;
let page;
let errors;

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:idle'] });
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.operatorUrl));
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.role === 'operator' && window.__bh4.status, null, 25000);
}, { timeout: 60000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('initialization from the page shows progress and completes', { timeout: 30000 }, async () => {
  await page.evaluate(() => { window.__bh4.sawInitializing = false; });
  await page.click('#btn-init');
  await WaitForDebug(page, () => window.__bh4.sawInitializing === true, null, 10000);
  await WaitForDebug(page, () => window.__bh4.status.initialized === true && !window.__bh4.status.initializing, null, 20000);
  await page.waitForFunction(() => document.getElementById('init-state').textContent.startsWith('initialized'), null, { timeout: 5000 });
  assert.equal(await page.textContent('#flag-initialized'), 'initialized');
});

test('the button-press scenario shows the button pressed', { timeout: 30000 }, async () => {
  // The source control switches scenarios; the press itself is checked on a server that
  // starts in button-press, where initialization happens while the hand is still.
  await page.selectOption('#source-kind', 'synthetic');
  await page.selectOption('#source-scenario', 'button-press');
  await page.click('#btn-source-apply');
  await page.waitForFunction(() => document.getElementById('source-label').textContent.includes('button-press'), null, { timeout: 10000 });
  await server.Stop();
  server = await StartServer({ extra: ['--source', 'synthetic:button-press'] });
  await page.goto(server.operatorUrl);
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.status && window.__bh4.status.initialized, null, 15000);
  // The readout and the 3D label both show the press while the server says pressed.
  await WaitForDebug(page, () => window.__bh4.scene && window.__bh4.scene.button.pressed === true
    && document.getElementById('button-state').textContent.startsWith('pressed by index'), null, 15000);
  await SaveScreenshot(page, 'button-press.png');
  assert.deepEqual(errors.filter((e) => !e.includes('WebSocket')), []);
});
