#!/usr/bin/env node
// Retakes docs/grasp.png, the README's picture of the page holding an object: serve
// --source synthetic:grasp with the BH4 ball (tests/data/bh4_grasp_config.json), the
// friction cones on and the view turned to the ball, shot while the hand holds it with force
// closure. Not run by CI.
//   scripts/grasp_picture.mjs [OUTPUT.png]      (needs build/bin/bh4-teleop)
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, Eventually, kToken } from '../tests/browser/helpers.mjs';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const output = path.resolve(process.argv[2] || path.join(root, 'docs/grasp.png'));

const server = await StartServer({
  extra: ['--source', 'synthetic:grasp', '--config', path.join(root, 'tests/data/bh4_grasp_config.json')],
});
const browser = await LaunchBrowser();
try {
  // Initialize in the scenario's opening still phase (frames 0-44 of each 150; the frame
  // index is the last stamp at 30 fps), as tests/browser/grasp_view.test.mjs does.
  await Eventually(async () => {
    const state = await (await fetch(`${server.origin}/api/v1/state`)).json();
    return Math.round((state.stamp_ns * 30) / 1e9) % 150 <= 20;
  }, { timeoutMs: 10000, everyMs: 50, what: 'the still phase of the grasp scenario' });
  const init = await fetch(`${server.origin}/api/v1/init`, {
    method: 'POST', headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' }, body: '{}',
  });
  if (init.status !== 200) throw new Error(`init: ${init.status} ${await init.text()}`);
  // The script can stop the page's socket from handing it messages (window.__freeze, set
  // through an init script, not the page's code): then the page keeps the frame it shows
  // while the screenshot is taken (on a loaded machine the page can lag by seconds).
  const page = await browser.newPage({ viewport: { width: 1440, height: 860 } });
  const errors = [];
  page.on('pageerror', (error) => errors.push(error.message));
  await page.addInitScript(() => {
    const Native = window.WebSocket;
    window.WebSocket = class extends Native {
      set onmessage(handler) { super.onmessage = (event) => { if (!window.__freeze) handler(event); }; }
      get onmessage() { return super.onmessage; }
    };
  });
  await page.goto(server.operatorUrl, { waitUntil: 'load' });
  await page.waitForFunction(() => window.__bh4.ready && window.__bh4.lease() && window.__bh4.lease().you,
    null, { timeout: 60000, polling: 100 });
  // The cones on; the camera panes closed (the picture is about the grasp, and stays small).
  await page.evaluate(() => {
    document.getElementById('show-cones').click();
    document.getElementById('panel-cameras').open = false;
  });
  await page.waitForFunction(() => window.__bh4.grasp.frameObjects(), null, { timeout: 30000, polling: 100 });
  // The scenario loops (closes, holds, opens): freeze at a frame with force closure, let the
  // page draw what it already has, and shoot if it still shows it.
  const closure = () => {
    // A firm hold (not the instant the hand closes), its quality from the last few frames
    // (on a loaded machine the quality thread can lag the contacts).
    const q = window.__bh4.grasp.quality[0];
    const s = window.__bh4.scene;
    return !!q && q.force_closure && q.epsilon > 0.1 && q.contacts >= 6 && s.quality_age <= 3 &&
      [...document.querySelectorAll('.grasp-label')].some((e) => e.textContent.startsWith('force closure'));
  };
  let taken = false;
  for (let attempt = 0; attempt < 10 && !taken; attempt += 1) {
    await page.evaluate(() => { window.__freeze = false; });
    await page.waitForFunction(closure, null, { timeout: 60000, polling: 50 });
    await page.evaluate(() => { window.__freeze = true; });
    await page.waitForTimeout(1500);
    if (!(await page.evaluate(closure))) continue;
    await page.screenshot({ path: output });
    taken = true;
  }
  if (!taken) throw new Error('no screenshot with force closure in 10 holds');
  if (errors.length) throw new Error(`page errors: ${errors.join(' | ')}`);
  console.log(`wrote ${output}`);
} finally {
  await browser.close();
  await server.Stop();
}
