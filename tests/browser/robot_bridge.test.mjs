// --robot foxglove:/rosbridge: against robot-side bridges: the FoxgloveServer of
// @foxglove/ws-protocol (npm, Foxglove's implementation of the server side, with client
// publishing) and a small rosbridge stand-in on `ws` (no rosbridge server runs here).
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { Eventually, LaunchBrowser, OpenPage, StartServer, WaitForDebug, kToken, kWebDir } from './helpers.mjs';

const require = createRequire(path.join(kWebDir, 'package.json'));
const { FoxgloveServer } = require('@foxglove/ws-protocol');
const { WebSocketServer } = require('ws');

const kRateHz = 40;
const kJoints = ['index_proximal', 'thumb_abduction', 'index_middle'];
const kOffset = { index_proximal: 1.0 };
const kScale = { thumb_abduction: -2.0 };
const Offset = (joint) => kOffset[joint] ?? 0;
const Scale = (joint) => kScale[joint] ?? 1;

/** The BH4's joint limits, read from the URDF here: {joint: [lower, upper]}. */
function Limits() {
  const urdf = fs.readFileSync(path.join(kWebDir, '..', 'urdf', 'bh4.urdf'), 'utf8');
  const limits = {};
  for (const m of urdf.matchAll(/<joint name="([^"]+)"[\s\S]*?<\/joint>/g)) {
    const limit = m[0].match(/<limit lower="([^"]+)" upper="([^"]+)"/);
    if (limit) limits[m[1]] = [Number(limit[1]), Number(limit[2])];
  }
  return limits;
}

/** A --config file with a robot_output section; returns its path. */
function WriteConfig(robotOutput) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'bh4-robot-bridge-'));
  const file = path.join(dir, 'config.json');
  fs.writeFileSync(file, JSON.stringify({ robot_output: robotOutput }));
  return file;
}

const StampNs = (msg) => BigInt(msg.header.stamp.sec) * 1000000000n + BigInt(msg.header.stamp.nanosec);
const Sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

async function Rest(server, method, route, body) {
  const response = await fetch(`${server.origin}/api/v1/${route}`, {
    method,
    headers: { Authorization: `Bearer ${kToken}`, 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  return { status: response.status, ...(await response.json()) };
}

/** A FoxgloveServer on 127.0.0.1 (ephemeral port) that accepts client publishing and offers
 *  the driver's measured joint states on /hand/measured. */
async function StartFoxgloveBridge() {
  const bridge = new FoxgloveServer({ name: 'robot-bridge', capabilities: ['clientPublish'], supportedEncodings: ['json'] });
  const wss = new WebSocketServer({ host: '127.0.0.1', port: 0, handleProtocols: (protocols) => bridge.handleProtocols(protocols) });
  const state = { advertised: [], messages: [], measuredSubscribed: false };
  wss.on('connection', (conn, req) => bridge.handleConnection(conn, `${req.socket.remoteAddress}:${req.socket.remotePort}`));
  bridge.on('advertise', (channel) => state.advertised.push(channel));
  bridge.on('message', ({ channel, data }) => {
    state.messages.push({ at: performance.now(), topic: channel.topic, msg: JSON.parse(new TextDecoder().decode(data)) });
  });
  const measured = bridge.addChannel({ topic: '/hand/measured', encoding: 'json', schemaName: 'sensor_msgs/msg/JointState', schema: '{}', schemaEncoding: 'jsonschema' });
  bridge.on('subscribe', (channelId) => { if (channelId === measured) state.measuredSubscribed = true; });
  state.publishMeasured = (msg) => bridge.sendMessage(measured, BigInt(Date.now()) * 1000000n, new TextEncoder().encode(JSON.stringify(msg)));
  await new Promise((resolve) => wss.on('listening', resolve));
  state.port = wss.address().port;
  state.close = () => new Promise((resolve) => { for (const c of wss.clients) c.terminate(); wss.close(resolve); });
  return state;
}

const cleanups = [];
after(async () => { for (const cleanup of cleanups.reverse()) await cleanup(); });

test('foxglove: advertised with the schema name, published at the rate, in the joint order, with offset/scale, within limits; e-stop freezes it; measured comes back', async (t) => {
  const bridge = await StartFoxgloveBridge();
  cleanups.push(bridge.close);
  const config = WriteConfig({ type: 'sensor_msgs/msg/JointState', joints: kJoints, offset: kOffset, scale: kScale,
    rate_hz: kRateHz, measured_topic: '/hand/measured' });
  const server = await StartServer({ extra: ['--source', 'synthetic:pinch', '--config', config,
    '--robot', `foxglove:ws://127.0.0.1:${bridge.port}/allegro_hand_position_controller/commands`] });
  cleanups.push(server.Stop);

  await Eventually(() => bridge.advertised.length > 0, { what: 'a client channel advertised' });
  const channel = bridge.advertised[0];
  assert.equal(channel.topic, '/allegro_hand_position_controller/commands');
  assert.equal(channel.schemaName, 'sensor_msgs/msg/JointState');
  assert.equal(channel.encoding, 'json');

  // The rate over two seconds of the stream.
  await Eventually(() => bridge.messages.length > 0, { what: 'the first command' });
  const start = bridge.messages.length;
  const t0 = performance.now();
  await Sleep(2000);
  const window = bridge.messages.slice(start);
  const rate = window.length / ((performance.now() - t0) / 1000);
  t.diagnostic(`foxglove: ${window.length} commands in 2 s: ${rate.toFixed(1)} Hz (configured ${kRateHz})`);
  assert.ok(Math.abs(rate - kRateHz) < 0.25 * kRateHz, `rate ${rate.toFixed(1)} Hz, configured ${kRateHz}`);

  const limits = Limits();
  let previous = 0n;
  for (const { msg } of window) {
    assert.deepEqual(msg.name, kJoints);
    assert.equal(msg.position.length, kJoints.length);
    assert.deepEqual(msg.effort, []);
    const stamp = StampNs(msg);
    assert.ok(stamp > previous, 'stamps rise');
    previous = stamp;
    kJoints.forEach((joint, i) => {
      const urdf = (msg.position[i] - Offset(joint)) / Scale(joint);  // back to the URDF's convention
      const [lower, upper] = limits[joint];
      assert.ok(urdf >= lower - 1e-9 && urdf <= upper + 1e-9, `${joint} ${urdf} outside [${lower}, ${upper}]`);
    });
  }
  const nowNs = BigInt(Date.now()) * 1000000n;
  assert.ok(nowNs - previous < 5000000000n && previous - nowNs < 5000000000n, 'stamps on the Unix epoch');

  // Motion: the pinch scenario moves the index (checked over the stream until it shows).
  await Eventually(() => {
    const values = bridge.messages.map((m) => m.msg.position[0]);
    return Math.max(...values) - Math.min(...values) > 0.02;
  }, { what: 'the index moving in the commands' });

  // E-stop: the commands keep coming at the rate, frozen at the state's joint positions.
  assert.equal((await Rest(server, 'POST', 'estop', {})).status, 200);
  const frozen = await Eventually(async () => {
    const state = await Rest(server, 'GET', 'state');
    return state.status.estop ? state.joint_state : null;
  }, { what: 'e-stop in the state' });
  await Sleep(200);  // a command composed before the e-stop may still be on its way
  const before = bridge.messages.length;
  await Sleep(600);
  const stopped = bridge.messages.slice(before);
  assert.ok(stopped.length >= 0.5 * 0.6 * kRateHz, `${stopped.length} commands in 600 ms of e-stop`);
  for (const { msg } of stopped) {
    kJoints.forEach((joint, i) => {
      const expected = Offset(joint) + Scale(joint) * frozen.position[frozen.name.indexOf(joint)];
      assert.ok(Math.abs(msg.position[i] - expected) < 1e-9, `${joint}: ${msg.position[i]} while frozen at ${expected}`);
    });
  }

  // Measured joint states through the same bridge, shown in /status beside the commanded ones.
  await Eventually(() => bridge.measuredSubscribed, { what: 'a subscription to /hand/measured' });
  const measured = { header: { stamp: { sec: 1700000000, nanosec: 5 }, frame_id: '' }, name: kJoints, position: [0.5, -0.25, 0.125] };
  bridge.publishMeasured(measured);
  const robot = await Eventually(async () => {
    const { status } = await Rest(server, 'GET', 'state');
    return status.robot && status.robot.measured ? status.robot : null;
  }, { what: 'the measured joint states in /status' });
  assert.deepEqual(robot.measured.position, measured.position);
  assert.deepEqual(robot.measured.name, kJoints);
  assert.equal(robot.measured.stamp_ns, 1700000000000000005);
  assert.deepEqual(robot.commanded.name, kJoints);
  assert.equal(robot.connected, true);

  // The page's Robot panel: one row per commanded joint, the measured value beside it.
  const browser = await LaunchBrowser();
  cleanups.push(() => browser.close());
  const { page, errors } = await OpenPage(browser, server.url);
  await WaitForDebug(page, () => window.__bh4.robotPanel && window.__bh4.robotPanel.rows.some((r) => r.measured !== null));
  const rows = await page.evaluate(() => window.__bh4.robotPanel.rows);
  assert.deepEqual(rows.map((r) => r.name), kJoints);
  assert.deepEqual(rows.map((r) => r.measured), measured.position);
  assert.equal(await page.locator('#panel-robot').isVisible(), true);
  assert.equal(await page.locator('#robot-table tr').count(), kJoints.length);
  assert.equal(await page.locator('#robot-table tr').nth(2).locator('td').nth(2).textContent(), '0.125');
  assert.deepEqual(errors, []);
  await browser.close();

  // The server gone: the stream stops (what a driver's watchdog sees).
  await server.Stop();
  const last = bridge.messages.length;
  await Sleep(300);
  assert.equal(bridge.messages.length, last);
});

test('rosbridge: advertise, then publish ops of Float64MultiArray with a rising sequence at the rate; measured joint states subscribed', async (t) => {
  const wss = new WebSocketServer({ host: '127.0.0.1', port: 0 });
  await new Promise((resolve) => wss.on('listening', resolve));
  cleanups.push(() => new Promise((resolve) => { for (const c of wss.clients) c.terminate(); wss.close(resolve); }));
  const ops = [];
  wss.on('connection', (conn) => conn.on('message', (data) => {
    const op = JSON.parse(data.toString());
    ops.push({ at: performance.now(), op });
    if (op.op === 'subscribe') {  // what rosbridge does for a subscriber: publish ops of the topic
      conn.send(JSON.stringify({ op: 'publish', topic: op.topic, msg: { name: ['index_proximal'], position: [0.75] } }));
    }
  }));
  const config = WriteConfig({ type: 'std_msgs/msg/Float64MultiArray', joints: kJoints, offset: kOffset, scale: kScale,
    rate_hz: kRateHz, measured_topic: '/joint_states' });
  const server = await StartServer({ extra: ['--source', 'synthetic:pinch', '--config', config,
    '--robot', `rosbridge:ws://127.0.0.1:${wss.address().port}/allegro_hand_position_controller/commands`] });
  cleanups.push(server.Stop);

  await Eventually(() => ops.filter((o) => o.op.op === 'publish').length >= 40, { what: '40 publish ops' });
  assert.deepEqual(ops[0].op, { op: 'advertise', id: 'bh4-advertise', topic: '/allegro_hand_position_controller/commands',
    type: 'std_msgs/msg/Float64MultiArray' });
  const subscribe = ops.find((o) => o.op.op === 'subscribe').op;
  assert.equal(subscribe.topic, '/joint_states');
  const timed = ops.filter((o) => o.op.op === 'publish');
  const rate = (timed.length - 1) / ((timed.at(-1).at - timed[0].at) / 1000);
  t.diagnostic(`rosbridge: ${timed.length} publish ops: ${rate.toFixed(1)} Hz (configured ${kRateHz})`);
  assert.ok(Math.abs(rate - kRateHz) < 0.25 * kRateHz, `rate ${rate.toFixed(1)} Hz, configured ${kRateHz}`);
  const publishes = timed.map((o) => o.op);
  let previous = 0;
  for (const publish of publishes) {
    assert.equal(publish.topic, '/allegro_hand_position_controller/commands');
    assert.equal(publish.msg.data.length, kJoints.length);
    const dim = publish.msg.layout.dim[0];
    assert.equal(dim.size, kJoints.length);
    const seq = Number(dim.label.match(/^seq=(\d+)$/)[1]);
    assert.ok(seq > previous, 'the sequence rises');
    previous = seq;
  }
  const state = await Eventually(async () => {
    const { status } = await Rest(server, 'GET', 'state');
    return status.robot && status.robot.measured ? status.robot : null;
  }, { what: 'the measured joint states in /status' });
  assert.deepEqual(state.measured.position, [0.75]);
  assert.equal(state.spec, `rosbridge:ws://127.0.0.1:${wss.address().port}/allegro_hand_position_controller/commands`);
});
