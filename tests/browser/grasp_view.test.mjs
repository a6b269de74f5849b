// The page draws the grasp the server computes: with the grasp scenario and the BH4 ball of
// tests/data/bh4_grasp_config.json, the ball is drawn where /scene's geometry places it, a
// contact arrow per contact the server reports, and the quality label says force closure
// once the server's quality does.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, SaveScreenshot } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data');

let browser;
before(async () => { browser = await LaunchBrowser(); });
after(async () => { if (browser) await browser.close(); });

test('the page draws the ball, the contacts and force closure of the grasp scenario', async () => {
  const server = await StartServer({
    extra: ['--source', 'synthetic:grasp', '--config', path.join(kData, 'bh4_grasp_config.json')],
  });
  const { page, errors } = await OpenPage(browser, server.operatorUrl);
  try {
    await page.evaluate(() => window.__bh4.call('init', {}));
    await WaitForDebug(page, () => {
      const s = window.__bh4.scene;
      return s && Array.isArray(s.quality) && s.quality[0] && s.quality[0].force_closure;
    }, null, 60000);
    const drawn = await page.evaluate(() => {
      const g = window.__bh4.grasp;
      const ball = g.objects.children[0];
      return {
        objects: g.objects.children.length,
        ball: ball ? [ball.position.x, ball.position.y, ball.position.z] : null,
        arrows: g.contacts.children.length,
        served: window.__bh4.scene,
        label: document.querySelector('.finger-label') ? [...document.querySelectorAll('.finger-label')].map((e) => e.textContent) : [],
      };
    });
    assert.equal(drawn.objects, 1);
    const served = drawn.served.geometry.objects[0].pose.position_m;
    assert.ok(Math.hypot(...drawn.ball.map((v, i) => v - served[i])) < 1e-6, `ball drawn at ${drawn.ball}, served at ${served}`);
    assert.ok(drawn.arrows >= 3, `${drawn.arrows} contact arrows`);
    assert.ok(drawn.label.some((t) => t.startsWith('force closure')), drawn.label.join(' | '));
    await SaveScreenshot(page, 'grasp_view.png');
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
    await server.Stop();
  }
});
