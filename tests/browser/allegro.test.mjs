// The Allegro hand by configuration alone: the page loads its real OBJ meshes
// (tests/data/meshes, from the dex_urdf Allegro model) for every link with a visual.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug, SaveScreenshot } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data');
const kUrdf = path.join(kData, 'allegro_hand_right.urdf');

let server;
let browser;
let page;
let errors;

/** Links of the URDF whose <visual> uses a mesh file. */
function LinksWithVisualMeshes(text) {
  const links = [];
  // A self-closing <link name="x"/> has no visual.
  for (const match of text.matchAll(/<link\s+name="([^"]+)"\s*(?:\/>|>([\s\S]*?)<\/link>)/g)) {
    if (match[2] && /<visual[\s\S]*?<mesh\s+filename="[^"]+\.obj"/i.test(match[2])) links.push(match[1]);
  }
  return links;
}

before(async () => {
  server = await StartServer({
    extra: ['--source', 'synthetic:idle', '--hand', kUrdf, '--config', path.join(kData, 'allegro_config.json')],
  });
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.operatorUrl));
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.jointStateCount > 2, null, 40000);
}, { timeout: 70000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('the page loads the Allegro OBJ meshes for every link with a visual', { timeout: 40000 }, async () => {
  const expected = LinksWithVisualMeshes(fs.readFileSync(kUrdf, 'utf8'));
  assert.ok(expected.length >= 16, `only ${expected.length} links with meshes in the URDF`);
  const { robot, stats, fingers } = await page.evaluate(() => ({
    robot: window.__bh4.robot, stats: window.__bh4.meshStats(), fingers: window.__bh4.fingers,
  }));
  assert.ok(robot.joints.some((j) => j.startsWith('joint_')), `not the Allegro joints: ${robot.joints.slice(0, 4)}`);
  assert.deepEqual(fingers.map((f) => f.tip_link).sort(), ['link_11.0_tip', 'link_15.0_tip', 'link_3.0_tip', 'link_7.0_tip']);
  for (const link of expected) {
    assert.ok(stats[link], `link ${link} missing from the page`);
    assert.ok(stats[link].meshes > 0, `link ${link}: no mesh loaded`);
    assert.ok(stats[link].vertices > 100, `link ${link}: ${stats[link].vertices} vertices`);
  }
  const coverage = await page.evaluate(() => window.__bh4.canvasCoverage());
  assert.ok(coverage.drawn > 0.02, `only ${(coverage.drawn * 100).toFixed(2)} % of the canvas drawn`);
  await SaveScreenshot(page, 'allegro.png');
  assert.deepEqual(errors, []);
});
