// The page draws the grasp the server computes: with the grasp scenario and the BH4 ball of
// tests/data/bh4_grasp_config.json, the ball is drawn where /scene's geometry places it, a
// contact arrow per contact the server reports, and the quality label says force closure
// once the server's quality does.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, SaveScreenshot, kToken } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data');

let browser;
before(async () => { browser = await LaunchBrowser(); });
after(async () => { if (browser) await browser.close(); });

test('the page draws the ball, the contacts and force closure of the grasp scenario', async () => {
  const server = await StartServer({
    extra: ['--source', 'synthetic:grasp', '--config', path.join(kData, 'bh4_grasp_config.json')],
  });
  let page;
  let errors;
  try {
    // Initialize at once, in the scenario's opening still phase: the start pose is captured
    // from the hand as it is, and a start pose taken mid-grasp never reaches the ball.
    const init = await fetch(`${server.origin}/api/v1/init`, {
      method: 'POST', headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' }, body: '{}',
    });
    assert.equal(init.status, 200, await init.text());
    ({ page, errors } = await OpenPage(browser, server.operatorUrl));
    // One snapshot, taken in the page at a frame that shows force closure: the scenario
    // loops (the hand opens again), so reading the drawing later could see another frame.
    const snapshot = await page.waitForFunction(() => {
      const s = window.__bh4.scene;
      const g = window.__bh4.grasp;
      if (!s || !Array.isArray(s.quality) || !s.quality[0] || !s.quality[0].force_closure || !g) return null;
      const labels = [...document.querySelectorAll('.finger-label')].map((e) => e.textContent);
      if (!labels.some((t) => t.startsWith('force closure'))) return null;
      const ball = g.objects.children[0];
      return {
        objects: g.objects.children.length,
        ball: ball ? [ball.position.x, ball.position.y, ball.position.z] : null,
        arrows: g.contacts.children.length,
        served: s,
        label: labels,
      };
    }, null, { timeout: 60000, polling: 100 });
    const drawn = await snapshot.jsonValue();
    assert.equal(drawn.objects, 1);
    const served = drawn.served.geometry.objects[0].pose.position_m;
    assert.ok(Math.hypot(...drawn.ball.map((v, i) => v - served[i])) < 1e-6, `ball drawn at ${drawn.ball}, served at ${served}`);
    assert.ok(drawn.arrows >= 3, `${drawn.arrows} contact arrows`);
    assert.ok(drawn.label.some((t) => t.startsWith('force closure')), drawn.label.join(' | '));
    await SaveScreenshot(page, 'grasp_view.png');
    assert.deepEqual(errors, []);
  } finally {
    if (page) await page.close();
    await server.Stop();
  }
});
