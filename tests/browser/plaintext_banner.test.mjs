// The page warns when it came over plain HTTP from another machine (a server started with
// --allow-plaintext beyond loopback): the browser resolves a lab host name to this server, so
// the page sees http://bh4-lab.test while the server stays on loopback. Over https:// (the
// suite's TLS run) or from 127.0.0.1 the banner stays hidden.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { LaunchBrowser, OpenPage, StartServer, WaitForDebug, kTls } from './helpers.mjs';

let server;
let browser;

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:idle'] });
  browser = await LaunchBrowser({ args: ['--host-resolver-rules=MAP bh4-lab.test 127.0.0.1'] });
}, { timeout: 60000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

async function BannerShown(url) {
  const { page, errors } = await OpenPage(browser, url);
  await WaitForDebug(page, () => window.__bh4.hello && window.__bh4.jointStateCount > 0, null, 25000);
  const shown = await page.isVisible('#plaintext-banner');
  const text = await page.textContent('#plaintext-banner');
  await page.close();
  return { shown, text, errors };
}

test('plain HTTP from another host shows the banner; loopback does not', { skip: kTls && 'the TLS run: no plain HTTP' }, async () => {
  const remote = await BannerShown(`http://bh4-lab.test:${server.port}/`);
  assert.equal(remote.shown, true);
  assert.match(remote.text, /Unencrypted connection/);
  assert.match(remote.text, /--tls-cert/);
  assert.deepEqual(remote.errors, []);
  const local = await BannerShown(server.url);
  assert.equal(local.shown, false);
});

test('over https:// the banner stays hidden', { skip: !kTls && 'the plain run' }, async () => {
  const secure = await BannerShown(server.url);
  assert.ok(server.url.startsWith('https://'));
  assert.equal(secure.shown, false);
  assert.deepEqual(secure.errors, []);
});
