// The page names the hand it drives (its title and logo from the URDF's robot name) and
// loads binary glTF meshes: tests/data/glb_hand is the BH4 renamed 'glb_test_hand' whose
// palm is drawn from palm.glb (an 8-vertex box written by make_glb.py).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, WaitForDebug } from './helpers.mjs';

const kData = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../data/glb_hand');
const kUrdf = path.join(kData, 'glb_hand.urdf');
const kGlb = path.join(kData, 'palm.glb');

let server;
let browser;
let page;
let errors;

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:idle', '--hand', kUrdf] });
  browser = await LaunchBrowser();
  ({ page, errors } = await OpenPage(browser, server.operatorUrl));
  await WaitForDebug(page, () => window.__bh4.ready && window.__bh4.jointStateCount > 2, null, 40000);
}, { timeout: 70000 });

after(async () => {
  if (browser) await browser.close();
  if (server) await server.Stop();
});

test('the page is titled after the URDF robot name, not BH4', { timeout: 20000 }, async () => {
  const { title, logo } = await page.evaluate(() => ({
    title: document.title, logo: document.querySelector('.logo')?.textContent,
  }));
  assert.equal(title, 'glb_test_hand teleoperation');
  assert.equal(logo, 'glb_test_hand');
});

test('the .glb mesh is served as model/gltf-binary and loaded into the scene', { timeout: 30000 }, async () => {
  const urdf = await (await fetch(`${server.origin}/api/v1/robot/urdf`)).text();
  const match = urdf.match(/filename="([^"]+\.glb)"/);
  assert.ok(match, 'the served URDF names no .glb mesh');
  const response = await fetch(new URL(match[1], server.origin));
  assert.equal(response.status, 200);
  assert.equal(response.headers.get('content-type'), 'model/gltf-binary');
  const bytes = Buffer.from(await response.arrayBuffer());
  assert.deepEqual(bytes, fs.readFileSync(kGlb));
  // The palm's visual holds the GLB's mesh: 8 vertices (a box primitive would have 24).
  await WaitForDebug(page, () => (window.__bh4.meshStats().palm || {}).meshes > 0, null, 20000);
  const palm = await page.evaluate(() => window.__bh4.meshStats().palm);
  assert.deepEqual(palm, { meshes: 1, vertices: 8 });
  assert.deepEqual(errors, []);
});
