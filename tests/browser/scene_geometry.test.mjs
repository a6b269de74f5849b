// The page draws the scene the server publishes: the button the three.js view draws is
// where the /scene geometry says (robot palm frame, within 1 mm), and the hand it draws
// at the received joint states puts every fingertip where the server's kinematics do
// (so the button cannot float away from the press the server detects). For the Allegro,
// whose configuration sets robot.home, and for the BH4 default (mimic joints).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, kToken } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data');
const kAllegroConfig = path.join(kData, 'allegro_config.json');
const kToleranceM = 0.001;

let browser;

before(async () => { browser = await LaunchBrowser(); });
after(async () => { if (browser) await browser.close(); });

function distance(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

/** Serves `extra`, opens the operator page, runs `check(page, server)`, cleans up. */
async function WithPage(extra, check) {
  const server = await StartServer({ extra: ['--source', 'synthetic:idle', ...extra] });
  const { page, errors } = await OpenPage(browser, server.operatorUrl);
  try {
    await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.jointStateCount > 2
      && window.__bh4.scene && window.__bh4.scene.geometry, null, 40000);
    await check(page, server);
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
    await server.Stop();
  }
}

/** The last /scene geometry the server sent and what the page draws, read together. */
async function GeometryAndDrawing(page) {
  const { raw, drawn } = await page.evaluate(() => ({
    raw: window.__bh4.lastRaw['/scene'], drawn: window.__bh4.drawnScene(),
  }));
  const message = JSON.parse(raw);
  assert.equal(message.topic, '/scene');
  return { geometry: message.msg.geometry, drawn };
}

function AssertButtonDrawnWhereServerSays(geometry, drawn) {
  const served = geometry.button;
  assert.ok(drawn.button && drawn.button.visible, 'the page draws no button');
  const offset = distance(drawn.button.top_center_m, served.top_center_m);
  assert.ok(offset < kToleranceM,
    `button drawn at ${drawn.button.top_center_m}, server says ${served.top_center_m} (${(offset * 1000).toFixed(3)} mm)`);
  const cosine = drawn.button.push_axis.reduce((sum, v, i) => sum + v * served.push_axis[i], 0)
    / Math.hypot(...served.push_axis);
  assert.ok(cosine > Math.cos(1e-3), `push axis drawn ${drawn.button.push_axis}, server says ${served.push_axis}`);
  assert.ok(Math.abs(drawn.button.radius_m - served.half_width_m) < 1e-4,
    `button radius drawn ${drawn.button.radius_m} m, server says ${served.half_width_m} m`);
}

/** Freezes the hand (e-stop), then compares the drawn tips with the server's /status tips. */
async function AssertTipsDrawnWhereServerComputes(page, server) {
  await WaitForDebug(page, () => window.__bh4.status && window.__bh4.status.initialized
    && !window.__bh4.status.initializing, null, 30000);
  const response = await fetch(`${server.origin}/api/v1/estop`, {
    method: 'POST', headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' }, body: '{}',
  });
  assert.equal(response.status, 200);
  await WaitForDebug(page, () => window.__bh4.status.estop === true, null, 10000);
  // Two frames after the e-stop, every message carries the frozen pose.
  const count = await page.evaluate(() => window.__bh4.jointStateCount);
  await WaitForDebug(page, (n) => window.__bh4.jointStateCount > n + 2, count, 10000);
  const { status, drawn, joints } = await page.evaluate(() => ({
    status: JSON.parse(window.__bh4.lastRaw['/status']).msg,
    drawn: window.__bh4.drawnScene(),
    joints: JSON.parse(window.__bh4.lastJointState).msg,
  }));
  joints.name.forEach((name, i) => {
    assert.ok(Math.abs(drawn.joints[name] - joints.position[i]) < 1e-9, `${name}: drawn ${drawn.joints[name]}, sent ${joints.position[i]}`);
  });
  for (const finger of status.fingers) {
    const tip = drawn.tips[finger.finger];
    assert.ok(tip, `${finger.finger}: no tip drawn`);
    const error = distance(tip, finger.tip_in_palm_m);
    assert.ok(error < kToleranceM,
      `${finger.finger}: tip drawn at ${tip}, server computes ${finger.tip_in_palm_m} (${(error * 1000).toFixed(3)} mm)`);
  }
}

/**
 * tests/data/allegro_config.json with each finger's tip link replaced by its distal link and
 * the fingertip given as tip_offset_m (the fixed link_N_tip joints' origins): the fingertips,
 * and so the button and every check below, are the same, and the page must draw the tips at
 * the offset points, not at the distal links' origins.
 */
function AllegroConfigWithTipOffsets() {
  const config = JSON.parse(fs.readFileSync(kAllegroConfig, 'utf8'));
  for (const finger of Object.values(config.fingers)) {
    finger.tip_offset_m = [0, 0, finger.tip_link === 'link_15.0_tip' ? 0.0543 : 0.0387];
    finger.tip_link = finger.tip_link.replace('_tip', '');
  }
  const file = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'bh4-allegro-')), 'config.json');
  fs.writeFileSync(file, JSON.stringify(config));
  return { config, file };
}

test('Allegro with robot.home and tip offsets: the button and the hand are drawn where the server has them', { timeout: 90000 }, async () => {
  const { config, file } = AllegroConfigWithTipOffsets();
  const home = config.robot.home;
  await WithPage(['--hand', path.join(kData, 'allegro_hand_right.urdf'), '--config', file], async (page, server) => {
    const { geometry, drawn } = await GeometryAndDrawing(page);
    // The server says which start pose it placed the button from: the configured one.
    for (const [joint, value] of Object.entries(home)) {
      const i = geometry.home.name.indexOf(joint);
      assert.ok(i >= 0, `${joint} missing from the geometry's home`);
      assert.ok(Math.abs(geometry.home.position[i] - value) < 1e-12, `${joint}: home ${geometry.home.position[i]}, configured ${value}`);
    }
    assert.equal(geometry.button.placed_for, 'index');
    AssertButtonDrawnWhereServerSays(geometry, drawn);
    await AssertTipsDrawnWhereServerComputes(page, server);
  });
});

test('BH4 default: the button and the hand (mimic joints) are drawn where the server has them', { timeout: 90000 }, async () => {
  await WithPage([], async (page, server) => {
    const { geometry, drawn } = await GeometryAndDrawing(page);
    assert.deepEqual(geometry.pinch.fingers, ['thumb', 'index']);
    AssertButtonDrawnWhereServerSays(geometry, drawn);
    await AssertTipsDrawnWhereServerComputes(page, server);
    // The distal joints are mimic joints the messages never name: drawn by the URDF rule.
    const joints = await page.evaluate(() => window.__bh4.drawnScene().joints);
    assert.ok(Math.abs(joints.index_distal - 0.8 * joints.index_middle) < 1e-9,
      `index_distal ${joints.index_distal}, index_middle ${joints.index_middle}`);
  });
});
