// The grasp library from the page: while the grasp scenario holds the BH4 ball (the clutch
// keeps the robot there), "Save grasp" saves it, the list shows it with force closure and its epsilon, "Execute" plays it, and
// the joint states the server publishes reach the saved joint positions.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, kToken } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data');

let browser;
before(async () => { browser = await LaunchBrowser(); });
after(async () => { if (browser) await browser.close(); });

test('save a held grasp, see it listed with its quality, execute it, reach it', async () => {
  const grasps = fs.mkdtempSync(path.join(os.tmpdir(), 'bh4-grasps-'));
  const server = await StartServer({
    extra: ['--source', 'synthetic:grasp', '--config', path.join(kData, 'bh4_grasp_config.json'), '--grasps', grasps],
  });
  let page;
  let errors;
  try {
    // Initialize in the scenario's opening still phase (as grasp_view.test.mjs does).
    const init = await fetch(`${server.origin}/api/v1/init`, {
      method: 'POST', headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' }, body: '{}',
    });
    assert.equal(init.status, 200, await init.text());
    ({ page, errors } = await OpenPage(browser, server.operatorUrl));
    await WaitForDebug(page, () => window.__bh4.role === 'operator' && window.__bh4.lease() && window.__bh4.lease().you);
    // At a frame whose /scene shows force closure the clutch holds the robot there (the
    // scenario loops and opens the hand again), then the page's button saves it. The quality
    // runs on its own thread and the page may lag: if the held pose has no force closure once
    // the quality has caught up, the clutch is released and taken again at the next closure.
    for (let attempt = 1; ; ++attempt) {
      await WaitForDebug(page, () => {
        const q = window.__bh4.scene && window.__bh4.scene.quality;
        if (!(Array.isArray(q) && q[0] && q[0].force_closure)) return false;
        if (!window.__clutched) window.__clutched = window.__bh4.call('clutch', { engaged: true });
        return true;
      }, null, 30000).catch(async (e) => {
        const seen = await page.evaluate(() => JSON.stringify({
          quality: window.__bh4.scene && window.__bh4.scene.quality,
          contacts: window.__bh4.scene && window.__bh4.scene.contacts && window.__bh4.scene.contacts.length,
          status: window.__bh4.status && {
            initialized: window.__bh4.status.initialized, hold: window.__bh4.status.hold_reason, clutch: window.__bh4.status.clutch,
          },
          age: window.__bh4.scene && window.__bh4.scene.quality_age,
        }));
        throw new Error(`${e.message}; no force closure seen; last: ${seen.slice(0, 1500)}`);
      });
      assert.ok((await page.evaluate(() => window.__clutched)).ok);
      const held = await page.waitForFunction(() => {
        const status = window.__bh4.status;
        const q = window.__bh4.scene && window.__bh4.scene.quality;
        if (!(status && status.clutch && Array.isArray(q) && q[0])) return null;
        // A second (ten polls) after the clutch took hold: the quality of the held pose.
        window.__heldScenes = (window.__heldScenes || 0) + 1;
        return window.__heldScenes >= 10 ? { closure: !!q[0].force_closure } : null;
      }, null, { timeout: 20000, polling: 100 }).catch(async (e) => {
        const seen = await page.evaluate(() => JSON.stringify({
          clutched: window.__clutched, polls: window.__heldScenes,
          status: window.__bh4.status && { clutch: window.__bh4.status.clutch, hold: window.__bh4.status.hold_reason, stamp: window.__bh4.status.stamp_ns },
          quality: window.__bh4.scene && window.__bh4.scene.quality,
        }));
        throw new Error(`${e.message}; the clutch did not show as held; last: ${seen.slice(0, 1500)}`);
      });
      if ((await held.jsonValue()).closure) break;
      assert.ok(attempt < 3, 'the clutched pose never kept force closure');
      await page.evaluate(async () => {
        await window.__bh4.call('clutch', { engaged: false });
        window.__clutched = null;
        window.__heldScenes = 0;
      });
    }
    await page.fill('#grasp-name', 'Ball hold');
    await page.click('#btn-grasp-save');
    await page.waitForSelector('#grasp-list tr[data-id="ball-hold"]', { timeout: 20000 }).catch(async (e) => {
      const message = await page.textContent('#grasp-message');
      throw new Error(`${e.message}; the panel says: ${message}; files: ${fs.readdirSync(grasps)}`);
    });
    const row = await page.textContent('#grasp-list tr[data-id="ball-hold"]');
    const file = JSON.parse(fs.readFileSync(path.join(grasps, 'ball-hold.json'), 'utf8'));
    assert.equal(file.name, 'Ball hold');
    assert.ok(file.quality.force_closure, JSON.stringify(file.quality));
    assert.ok(row.includes('closure') && row.includes(`ε ${file.quality.epsilon.toFixed(3)}`), row);

    // Preview draws a ghost hand; Execute plays the grasp; the published joints reach it.
    await page.click('#grasp-list tr[data-id="ball-hold"] .grasp-preview');
    await WaitForDebug(page, () => !!window.__bh4.graspLibrary.ghost);
    await page.click('#grasp-list tr[data-id="ball-hold"] .grasp-execute');
    // The server answered that it plays (it lasts about half a second: /status may not show it).
    await page.waitForFunction(() => document.getElementById('grasp-message').textContent.startsWith('executing ball-hold'),
      null, { timeout: 20000 }).catch(async (e) => {
      throw new Error(`${e.message}; the panel says: ${await page.textContent('#grasp-message')}`);
    });
    const reached = await page.waitForFunction((saved) => {
      const raw = window.__bh4.lastRaw['/hand/joint_states'];
      const msg = raw && JSON.parse(raw).msg;
      if (!msg) return null;
      let worst = 0;
      saved.name.forEach((name, i) => {
        const at = msg.name.indexOf(name);
        worst = Math.max(worst, at < 0 ? Infinity : Math.abs(msg.position[at] - saved.position[i]));
      });
      return worst < 1e-3 ? { worst } : null;  // an object: a worst of 0 is reached too
    }, file.joint_state, { timeout: 20000, polling: 50 });
    assert.ok((await reached.jsonValue()).worst < 1e-3);
    await WaitForDebug(page, () => window.__bh4.status && window.__bh4.status.playing === false, null, 20000);
    assert.deepEqual(errors, []);
  } finally {
    if (page) await page.close();
    await server.Stop();
    fs.rmSync(grasps, { recursive: true, force: true });
  }
});
