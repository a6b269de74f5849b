// Initialization from the page, then the button-press scenario shows the button pressed, and
// palm-shift (the whole hand moves 40 mm) raises the palm banner and, with auto_clutch, holds.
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

test('initialization from the page shows progress and completes', { timeout: 60000 }, async () => {
  await page.evaluate(() => { window.__bh4.sawInitializing = false; });
  await page.click('#btn-init');
  await WaitForDebug(page, () => window.__bh4.sawInitializing === true, null, 10000);
  await WaitForDebug(page, () => window.__bh4.status.initialized === true && !window.__bh4.status.initializing, null, 20000);
  await page.waitForFunction(() => document.getElementById('init-state').textContent.startsWith('initialized'), null, { timeout: 5000 });
  assert.equal(await page.textContent('#flag-initialized'), 'initialized');
});

test('after initialization the target markers are where the server sent them', { timeout: 60000 }, async () => {
  await WaitForDebug(page, () => {
    const raw = window.__bh4.lastRaw['/status'];
    return raw && JSON.parse(raw).msg.fingers.every((f) => Array.isArray(f.target_in_palm_m));
  }, null, 15000);
  // One evaluation: the last /status and the markers it placed, with no message in between.
  const { raw, markers } = await page.evaluate(() => ({
    raw: window.__bh4.lastRaw['/status'], markers: window.__bh4.targetMarkers(),
  }));
  const fingers = JSON.parse(raw).msg.fingers;
  assert.deepEqual(fingers.map((f) => f.finger).sort(), ['index', 'middle', 'ring', 'thumb']);
  const hues = { thumb: 0x4ea1ff, index: 0x3ecf8e, middle: 0xf5b942, ring: 0xff7ab8 };
  const states = { held: 0xf5b942, lost: 0xff5d5d, out_of_workspace: 0xc77dff };
  for (const finger of fingers) {
    const marker = markers[finger.finger];
    assert.ok(marker && marker.visible, `${finger.finger}: target marker not shown`);
    assert.ok(marker.parentIsRobot, `${finger.finger}: marker not in the robot's root frame`);
    finger.target_in_palm_m.forEach((v, axis) => {
      assert.ok(Math.abs(marker.position[axis] - v) < 1e-9, `${finger.finger}[${axis}]: marker ${marker.position[axis]} sent ${v}`);
    });
    // A target within ~20 cm of the palm: metres, not millimetres.
    assert.ok(Math.hypot(...finger.target_in_palm_m) < 0.3, `${finger.finger}: target ${finger.target_in_palm_m}`);
    assert.equal(marker.colour, states[finger.state] ?? hues[finger.finger], `${finger.finger} (${finger.state}) colour`);
  }
});

async function SwitchScenario(scenario) {
  await page.selectOption('#source-kind', 'synthetic');
  await page.selectOption('#source-scenario', scenario);
  await page.click('#btn-source-apply');
  await page.waitForFunction((name) => document.getElementById('source-label').textContent.includes(name), scenario, { timeout: 10000 });
}

test('a scenario without a hand: the page says initialization is needed', { timeout: 60000 }, async () => {
  await SwitchScenario('calibration');
  await page.waitForFunction(() => document.getElementById('init-state').textContent.startsWith('source changed: press Initialize'),
    null, { timeout: 20000 });
  assert.equal(await page.textContent('#flag-initialized'), 'initialization needed');
  assert.equal(await page.evaluate(() => document.getElementById('btn-init').classList.contains('attention')), true);
});

test('switching to button-press re-initializes, then the button is pressed', { timeout: 40000 }, async () => {
  await SwitchScenario('button-press');
  // No restart and no click on Initialize: the page initializes again while the hand is still.
  await WaitForDebug(page, () => window.__bh4.initState && window.__bh4.initState.reinit === null
    && window.__bh4.status.initialized && !window.__bh4.status.initializing, null, 20000);
  assert.equal(await page.textContent('#flag-initialized'), 'initialized');
  assert.equal(await page.evaluate(() => document.getElementById('btn-init').classList.contains('attention')), false);
  // The readout and the 3D label both show the press while the server says pressed.
  await WaitForDebug(page, () => window.__bh4.scene && window.__bh4.scene.button.pressed === true
    && document.getElementById('button-state').textContent.startsWith('pressed by index'), null, 15000);
  await SaveScreenshot(page, 'button-press.png');
  assert.deepEqual(errors, []);
});

test('the whole hand moving shows the palm banner; auto_clutch holds the robot', { timeout: 60000 }, async () => {
  await SwitchScenario('palm-shift');
  await WaitForDebug(page, () => window.__bh4.initState && window.__bh4.initState.reinit === null
    && window.__bh4.status.initialized && !window.__bh4.status.initializing, null, 20000);
  // palm-shift moves every fingertip 40 mm after 1.5 s still; the threshold is 15 mm.
  const warned = await page.waitForFunction(() => {
    const banner = document.getElementById('palm-banner');
    const palm = window.__bh4.status.palm_motion;
    return !banner.hidden && palm && palm.moved && { text: banner.textContent, palm };
  }, null, { timeout: 15000 });
  const { text, palm } = await warned.jsonValue();
  assert.ok(palm.shift_m >= 0.015 && palm.shift_m <= 0.045, `shift ${palm.shift_m} m`);
  assert.match(text, /^The whole hand moved \d+ mm since initialization: keep the palm still/);
  assert.equal(palm.auto_clutch, false);

  // The page holds the control lease: the change goes through its socket.
  const put = await page.evaluate(() => window.__bh4.call('config.put', { palm_motion: { auto_clutch: true } }));
  assert.ok(put.ok, JSON.stringify(put));
  assert.equal(put.body.palm_motion.auto_clutch, true);
  // The next whole-hand move clutches: two different joint-state messages while clutched carry
  // the same positions, and the banner says it is clutched.
  await page.evaluate(() => { window.__bh4.heldFrom = null; });
  const held = await page.waitForFunction(() => {
    const s = window.__bh4.status;
    const banner = document.getElementById('palm-banner');
    if (!(s.clutch && s.palm_motion.auto_clutch && !banner.hidden)) {
      window.__bh4.heldFrom = null;
      return false;
    }
    const raw = window.__bh4.lastJointState;
    if (!window.__bh4.heldFrom) window.__bh4.heldFrom = { raw, text: banner.textContent };
    return raw !== window.__bh4.heldFrom.raw && { first: window.__bh4.heldFrom, last: raw };
  }, null, { timeout: 20000 });
  const { first, last } = await held.jsonValue();
  assert.match(first.text, /clutched until it settles/);
  const a = JSON.parse(first.raw).msg, b = JSON.parse(last).msg;
  assert.notDeepEqual(a.header.stamp, b.header.stamp);
  // Held: unchanged to the micro-radian (unheld, a 40 mm hand motion moves joints by ~0.1 rad;
  // the release's re-anchor may differ in the last digits if it lands between the two).
  assert.deepEqual(b.name, a.name);
  a.position.forEach((v, i) => assert.ok(Math.abs(b.position[i] - v) < 1e-6, `${a.name[i]}: ${v} then ${b.position[i]}`));
  assert.deepEqual(errors, []);
});
