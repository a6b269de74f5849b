// The page draws the grasp the server computes: with the grasp scenario and the BH4 ball of
// tests/data/bh4_grasp_config.json, the ball is drawn where /scene's geometry places it, a
// contact arrow per contact the server reports, and the quality label says force closure
// once the server's quality does. The friction cones toggle draws one 8-edge cone per
// contact at atan(mu); the Objects panel adds a box, moves it, has a bad size refused with
// the server's message (nothing changes) and removes it, all through config.put.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { StartServer, LaunchBrowser, OpenPage, SaveScreenshot, Eventually, kToken } from './helpers.mjs';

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
    await InitWhileStill(server.origin);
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

    await CheckFrictionCones(page);
    await CheckObjectControls(page, server.origin, drawn.served.geometry.objects[0]);
    // The refused PUT of a negative size is the one failed request chromium logs.
    assert.deepEqual(errors.filter((e) => !e.includes('responded with a status of 400')), []);
  } finally {
    if (page) await page.close();
    await server.Stop();
  }
});

/**
 * Initializes in the grasp scenario's opening still phase (frames 0-44 of each 150, the
 * hand open; initialization averages 15 frames): the start pose is captured from the hand as
 * it is, and one taken mid-grasp never reaches the ball. The frame index is the last
 * frame's stamp at 30 fps (vision/synthetic_source.cpp).
 */
async function InitWhileStill(origin) {
  await Eventually(async () => {
    const state = await (await fetch(`${origin}/api/v1/state`)).json();
    return Math.round((state.stamp_ns * 30) / 1e9) % 150 <= 20;
  }, { timeoutMs: 10000, everyMs: 50, what: 'the still phase of the grasp scenario' });
  const init = await fetch(`${origin}/api/v1/init`, {
    method: 'POST', headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' }, body: '{}',
  });
  assert.equal(init.status, 200, await init.text());
}

/**
 * With the toggle on, one cone per contact of the same /scene message, apex at the contact,
 * 8 edges each at atan(0.5) = 26.565 deg (the ball's friction) from the inward normal.
 */
async function CheckFrictionCones(page) {
  await Toggle(page, '#show-cones', true);
  const snapshot = await page.waitForFunction(() => {
    const g = window.__bh4.grasp;
    const s = window.__bh4.scene;
    if (!g.cones.visible || !s || !Array.isArray(s.contacts) || s.contacts.length === 0) return null;
    if (g.cones.children.length !== s.contacts.length) return null;
    return g.cones.children.map((cone, i) => {
      const edges = cone.getObjectByName('edges');
      const p = edges.geometry.getAttribute('position');
      const at = (k) => [p.getX(k), p.getY(k), p.getZ(k)];
      const segments = [];
      for (let k = 0; k < p.count; k += 4) segments.push([at(k), at(k + 1)]);  // apex -> edge end
      return { segments, contact: s.contacts[i], edges: cone.userData.edges };
    });
  }, null, { timeout: 10000, polling: 100 });
  const cones = await snapshot.jsonValue();
  const expected = Math.atan(0.5);
  for (const { segments, contact, edges } of cones) {
    assert.equal(edges, 8);
    assert.equal(segments.length, 8);
    const normal = contact.normal.map((v) => v / Math.hypot(...contact.normal));
    for (const [apex, end] of segments) {
      assert.ok(Math.hypot(...apex.map((v, i) => v - contact.point_m[i])) < 1e-6, `apex ${apex} off ${contact.point_m}`);
      const edge = end.map((v, i) => v - apex[i]);
      const cos = -edge.reduce((sum, v, i) => sum + v * normal[i], 0) / Math.hypot(...edge);
      assert.ok(Math.abs(Math.acos(Math.min(1, cos)) - expected) < 1e-5, `edge at ${Math.acos(cos)} rad, want ${expected}`);
    }
  }
  await Toggle(page, '#show-cones', false);
  await page.waitForFunction(() => !window.__bh4.grasp.cones.visible && window.__bh4.grasp.cones.children.length === 0,
    null, { timeout: 5000, polling: 100 });
}

/** The served objects, the drawn meshes and the list's rows, once `predicate(served)` holds. */
async function SceneObjects(page, predicate) {
  return Eventually(async () => {
    const snapshot = await page.evaluate(() => {
      const s = window.__bh4.scene;
      const served = s && s.geometry && s.geometry.objects;
      const meshes = window.__bh4.grasp.objects.children;
      if (!served || meshes.length !== served.length) return null;
      return {
        served,
        drawn: meshes.map((m) => ({ name: m.name, position: m.position.toArray(), parameters: m.geometry.parameters })),
        rows: document.querySelectorAll('#object-list tr').length,
      };
    });
    if (snapshot && predicate(snapshot.served) && snapshot.rows === snapshot.served.length) return snapshot;
    throw new Error(`page says "${await page.textContent('#object-message')}"; served ${JSON.stringify(snapshot && snapshot.served)}`);
  }, { timeoutMs: 45000, everyMs: 100, what: 'the scene objects' });
}

/** Checks or unchecks a checkbox as a click would (its change event). */
async function Toggle(page, selector, on) {
  await page.evaluate(([sel, checked]) => {
    const box = document.querySelector(sel);
    if (box.checked !== checked) box.click();
  }, [selector, on]);
}

/** Sets the form's fields ({id: value}) and clicks `button`, in one step in the page. */
async function Act(page, values, button) {
  await page.evaluate(([fields, selector]) => {
    for (const [id, value] of Object.entries(fields)) {
      const element = document.getElementById(id);
      element.value = String(value);
      element.dispatchEvent(new Event('change'));
    }
    document.querySelector(selector).click();
  }, [values, button]);
}

function near(a, b, tolerance = 1e-6) {
  return Math.hypot(...a.map((v, i) => v - b[i])) < tolerance;
}

/**
 * Adds a 30 x 20 x 10 mm box 80 mm to the side of the home fingertips (where the ball's
 * placement puts their centroid: its served position minus its configured offset), moves it
 * by a nudge and by the position fields, has a negative size refused, removes it; an
 * observer's PUT is refused.
 */
async function CheckObjectControls(page, origin, ball) {
  const centroid = ball.pose.position_m.map((v, i) => v - [-0.030, -0.018, -0.039][i]);
  await Act(page, {
    'object-name': 'crate', 'object-shape': 'box', 'object-size-x': 30, 'object-size-y': 20, 'object-size-z': 10,
    'object-x': 0, 'object-y': -80, 'object-z': 0, 'object-friction': 0.8,
  }, '#btn-object-add');
  let want = centroid.map((v, i) => v + [0, -0.08, 0][i]);
  let scene = await SceneObjects(page, (o) => o.length === 2);
  const box = scene.drawn[1];
  assert.equal(box.name, 'crate');
  assert.deepEqual([box.parameters.width, box.parameters.height, box.parameters.depth], [0.03, 0.02, 0.01]);
  assert.ok(near(box.position, want), `box drawn at ${box.position}, want ${want}`);
  assert.ok(near(scene.served[1].pose.position_m, want));
  assert.equal(scene.served[1].friction, 0.8);
  assert.ok(near(scene.drawn[0].position, ball.pose.position_m), 'the ball moved');

  // Selected after the add: a +z nudge of 5 mm, then x = 10 mm in the fields.
  await Act(page, {}, '#object-nudge button[data-axis="z"][data-sign="1"]');
  want = centroid.map((v, i) => v + [0, -0.08, 0.005][i]);
  scene = await SceneObjects(page, (o) => o.length === 2 && near(o[1].pose.position_m, want));
  assert.ok(near(scene.drawn[1].position, want), `nudged to ${scene.drawn[1].position}, want ${want}`);
  await Act(page, { 'object-x': 10 }, '#btn-object-apply');
  want = centroid.map((v, i) => v + [0.010, -0.08, 0][i]);
  scene = await SceneObjects(page, (o) => o.length === 2 && near(o[1].pose.position_m, want));
  assert.ok(near(scene.drawn[1].position, want), `moved to ${scene.drawn[1].position}, want ${want}`);

  // A negative size: the server's one message on the page, and nothing changes.
  const before = await (await fetch(`${origin}/api/v1/config`)).json();
  await Act(page, { 'object-size-x': -5 }, '#btn-object-apply');
  await page.waitForFunction(() => document.getElementById('object-message').textContent.startsWith('refused'),
    null, { timeout: 30000 });
  const message = await page.textContent('#object-message');
  assert.ok(message.includes('scene.objects[1].size_m') && message.includes('> 0'), message);
  const after = await (await fetch(`${origin}/api/v1/config`)).json();
  assert.deepEqual(after.scene.objects, before.scene.objects);
  scene = await SceneObjects(page, (o) => o.length === 2);
  assert.ok(near(scene.drawn[1].position, want));
  assert.equal(scene.drawn[1].parameters.width, 0.03);

  // An observer (no token) cannot change the objects.
  const refused = await fetch(`${origin}/api/v1/config`, {
    method: 'PUT', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ scene: { objects: [] } }),
  });
  assert.equal(refused.status, 401);

  await Act(page, {}, '#btn-object-remove');
  scene = await SceneObjects(page, (o) => o.length === 1);
  assert.equal(scene.served[0].name, 'ball');
  assert.equal(scene.rows, 1);
}
