// The page survives a server restart: it reconnects by itself to a new server on the
// same port and follows the new server's joint states.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug } from './helpers.mjs';

let server;
let browser;

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('the page reconnects after the server restarts on the same port', { timeout: 45000 }, async () => {
  server = await StartServer();
  browser = await LaunchBrowser();
  const { page } = await OpenPage(browser, server.operatorUrl);
  await WaitForDebug(page, () => window.__bh4.connects === 1 && window.__bh4.jointStateCount > 0, null, 20000);
  const port = server.port;
  await server.Stop();
  await WaitForDebug(page, () => window.__bh4.connection !== 'open', null, 10000);
  assert.notEqual(await page.textContent('#conn-state'), 'connected');
  const before = await page.evaluate(() => window.__bh4.jointStateCount);
  server = await StartServer({ port });
  await WaitForDebug(page, () => window.__bh4.connects >= 2 && window.__bh4.connection === 'open', null, 15000);
  await WaitForDebug(page, (count) => window.__bh4.jointStateCount > count + 3, before, 10000);
  assert.equal(await page.textContent('#conn-state'), 'connected');
  assert.equal(await page.evaluate(() => window.__bh4.role), 'operator');
});
