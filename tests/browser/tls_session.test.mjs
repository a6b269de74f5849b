// The page over https:// with a certificate the browser trusts through its own store (NSS,
// as a user would: no flag that ignores certificate errors), and the token-to-cookie flow.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import https from 'node:https';
import os from 'node:os';
import path from 'node:path';
import { LaunchBrowser, OpenPage, ServerBinary, StartServer, WaitForDebug } from './helpers.mjs';

function HttpsGet(url, ca) {
  return new Promise((resolve, reject) => {
    https.get(url, { ca }, (response) => {
      let body = '';
      response.on('data', (chunk) => { body += chunk; });
      response.on('end', () => resolve({ status: response.statusCode, headers: response.headers, body }));
    }).on('error', reject);
  });
}

test('over https the token leaves the address bar for an HttpOnly cookie; control works; log out ends it', async () => {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'bh4-tls-'));
  execFileSync(ServerBinary(), ['cert', '--output', dir, '--host', '127.0.0.1', '--host', 'localhost']);
  const cert = path.join(dir, 'cert.pem');
  const home = path.join(dir, 'home');
  const nssdb = path.join(home, '.pki', 'nssdb');
  fs.mkdirSync(nssdb, { recursive: true });
  execFileSync('certutil', ['-d', `sql:${nssdb}`, '-N', '--empty-password']);
  execFileSync('certutil', ['-d', `sql:${nssdb}`, '-A', '-t', 'P,,', '-n', 'bh4-teleop', '-i', cert]);
  const audit = path.join(dir, 'audit.jsonl');
  const server = await StartServer({
    extra: ['--source', 'synthetic:idle', '--tls-cert', cert, '--tls-key', path.join(dir, 'key.pem'), '--audit', audit],
  });
  const browser = await LaunchBrowser({ env: { ...process.env, HOME: home } });
  try {
    assert.match(server.origin, /^https:/);
    // A Node client that trusts the certificate; and one that does not is refused.
    const health = await HttpsGet(`${server.origin}/healthz`, fs.readFileSync(cert));
    assert.equal(health.status, 200);
    assert.match(health.headers['content-security-policy'], /frame-ancestors 'none'/);
    await assert.rejects(HttpsGet(`${server.origin}/healthz`, undefined), /self[- ]signed|unable to verify/i);

    const { page, errors } = await OpenPage(browser, server.operatorUrl);
    await WaitForDebug(page, () => window.__bh4.role === 'operator' && window.__bh4.lease() && window.__bh4.lease().you);
    assert.doesNotMatch(page.url(), /token/, 'the token left the address bar');
    assert.equal(await page.evaluate(() => document.cookie), '', 'the session cookie is HttpOnly');
    const cookies = await page.context().cookies();
    const session = cookies.find((cookie) => cookie.name === 'bh4_session');
    assert.ok(session, 'a session cookie was set');
    assert.equal(session.httpOnly, true);
    assert.equal(session.secure, true);
    assert.equal(session.sameSite, 'Strict');
    assert.equal(await page.locator('#control-state').textContent(), 'control: you');

    const clutch = await page.evaluate(() => window.__bh4.call('clutch', { engaged: true }));
    assert.equal(clutch.status, 200, JSON.stringify(clutch));

    await page.click('#btn-logout');
    await page.waitForURL((url) => !url.hash.includes('token'));
    await WaitForDebug(page, () => window.__bh4 && window.__bh4.hello && window.__bh4.role === 'observer');
    assert.equal((await page.context().cookies()).some((cookie) => cookie.name === 'bh4_session' && cookie.value), false);
    const refused = await page.evaluate(() => window.__bh4.call('clutch', { engaged: false }));
    assert.equal(refused.status, 403);
    assert.deepEqual(errors.filter((e) => !/403|Forbidden/.test(e)), []);

    const lines = fs.readFileSync(audit, 'utf8').trim().split('\n').map((line) => JSON.parse(line));
    assert.ok(lines.some((entry) => entry.event === 'login' && entry.role === 'operator'));
    assert.ok(lines.some((entry) => entry.service === 'clutch' && entry.ok && entry.transport === 'ws'));
    assert.ok(lines.some((entry) => entry.event === 'logout'));
    assert.doesNotMatch(fs.readFileSync(audit, 'utf8'), /browser-test-token/);
  } finally {
    await browser.close();
    await server.Stop();
    fs.rmSync(dir, { recursive: true, force: true });
  }
});
