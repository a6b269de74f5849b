// The page against the real server on the synthetic demo: loads cleanly, draws the
// hand, applies exactly the joint values the server sent, overlays all four fingers.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import {
  StartServer, LaunchBrowser, OpenPage, WaitForDebug, SaveScreenshot, DecodePng, GreyVariance,
} from './helpers.mjs';

let server;
let browser;
let page;
let errors;

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:demo'] });
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.operatorUrl));
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.jointStateCount > 3, null, 25000);
}, { timeout: 60000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('the page loads with no console errors and connects as operator', { timeout: 30000 }, async () => {
  await WaitForDebug(page, () => window.__bh4.connection === 'open' && window.__bh4.role === 'operator');
  assert.equal(await page.textContent('#conn-state'), 'connected');
  assert.equal(await page.getAttribute('#role-badge', 'data-role'), 'operator');
  assert.equal(await page.isDisabled('#btn-estop'), false);
  assert.deepEqual(errors, []);
});

test('the 3D canvas is not blank', { timeout: 30000 }, async () => {
  const coverage = await page.evaluate(() => window.__bh4.canvasCoverage());
  assert.ok(coverage.drawn > 0.02, `only ${(coverage.drawn * 100).toFixed(2)} % of the canvas drawn`);
  assert.ok(coverage.greyVariance > 20, `grey variance ${coverage.greyVariance}`);
  const file = await SaveScreenshot(page, 'page.png');
  const shot = DecodePng(fs.readFileSync(file));
  const view = await page.locator('#hand-view').boundingBox();
  assert.ok(view.width > 400 && view.height > 300, `3D view ${view.width}x${view.height}`);
  assert.ok(GreyVariance(shot) > 50, 'screenshot looks uniform');
});

test('the joints the page applies are the ones the server sent', { timeout: 30000 }, async () => {
  // Take the message, the applied values and the page's joints in one evaluation, once
  // the message holds a pose away from zero (the demo presses the button, then goes
  // home), so an unapplied message (URDF joints start at 0) cannot pass, and a later
  // message back at home cannot arrive between the wait and the read.
  const snapshot = await page.waitForFunction(() => {
    const probe = window.__bh4;
    const last = probe.lastJointState;
    if (!last || !JSON.parse(last).msg.position.some((v) => Math.abs(v) > 0.05)) return null;
    return { raw: last, applied: probe.applied, joints: probe.robot.joints };
  }, null, { timeout: 20000, polling: 100 });
  const { raw, applied, joints } = await snapshot.jsonValue();
  const message = JSON.parse(raw);
  assert.equal(message.op, 'publish');
  assert.equal(message.topic, '/hand/joint_states');
  const { name, position, header } = message.msg;
  assert.ok(Number.isInteger(header.stamp.sec) && Number.isInteger(header.stamp.nanosec));
  assert.ok(name.length >= 4, `only ${name.length} joints`);
  for (const joint of name) assert.ok(joints.includes(joint), `server joint ${joint} is not in the page's URDF`);
  assert.ok(position.some((v) => Math.abs(v) > 0.05), 'every joint near zero');
  name.forEach((joint, i) => {
    assert.ok(joint in applied, `joint ${joint} not applied`);
    assert.ok(Math.abs(applied[joint] - position[i]) < 1e-12, `${joint}: applied ${applied[joint]} sent ${position[i]}`);
  });
  // The hand moves in the demo: a later message differs and is applied too.
  await WaitForDebug(page, (first) => window.__bh4.lastJointState !== first, raw);
});

test('overlays appear for all four fingers in both camera panes', { timeout: 30000 }, async () => {
  const fingers = ['index', 'middle', 'ring', 'thumb'];
  await WaitForDebug(page, (names) => ['left', 'right'].every((cam) =>
    names.every((n) => (window.__bh4.overlays[cam] || []).includes(n))), fingers, 20000);
  await WaitForDebug(page, (names) => names.every((n) => (window.__bh4.matched || []).includes(n)), fingers, 20000);
  const rows = await page.locator('#match-table tr').count();
  assert.ok(rows >= 4, `${rows} matched rows`);
  assert.deepEqual(errors, []);
});
