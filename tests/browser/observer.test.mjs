// An observer (no token) sees the page with every control disabled, and the server
// refuses its calls anyway: REST without a token is 401, over its WebSocket 403.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug } from './helpers.mjs';

let server;
let browser;
let page;
let errors;

before(async () => {
  server = await StartServer();
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.url));
  await WaitForDebug(page, () => window.__bh4.hello && window.__bh4.jointStateCount > 0, null, 25000);
}, { timeout: 60000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('an observer sees everything with every control disabled', { timeout: 30000 }, async () => {
  assert.equal(await page.evaluate(() => window.__bh4.role), 'observer');
  assert.equal(await page.getAttribute('#role-badge', 'data-role'), 'observer');
  const controls = await page.$$eval('.control', (elements) => elements.map((e) => ({ id: e.id, disabled: e.disabled })));
  assert.ok(controls.length >= 10, `only ${controls.length} controls found`);
  for (const control of controls) assert.equal(control.disabled, true, `${control.id} is enabled for an observer`);
  for (const id of ['btn-estop', 'btn-resume', 'btn-init', 'btn-calib-capture', 'btn-source-apply', 'clutch', 'k-index']) {
    assert.equal(await page.isDisabled(`#${id}`), true, `#${id} enabled`);
  }
  // The space bar does not e-stop for an observer.
  await page.keyboard.press('Space');
  await page.waitForTimeout(500);
  const status = await page.evaluate(() => window.__bh4.status);
  assert.equal(status.estop, false);
  assert.deepEqual(errors, []);
});

test('the server refuses an observer anyway', { timeout: 30000 }, async () => {
  const rest = await page.evaluate(async () => {
    const response = await fetch('/api/v1/estop', { method: 'POST' });
    return { status: response.status, body: await response.json() };
  });
  assert.equal(rest.status, 401);
  assert.equal(rest.body.error.code, 'unauthorized');
  // Over the page's own (observer) WebSocket, a call_service is refused too.
  const ws = await page.evaluate(() => window.__bh4.call('estop', {}));
  assert.equal(ws.ok, false);
  assert.equal(ws.status, 403);
  await page.waitForTimeout(300);
  const state = await page.evaluate(async () => (await fetch('/api/v1/state')).json());
  assert.notEqual(JSON.stringify(state).includes('"estop":true'), true, 'e-stop engaged by an observer');
});
