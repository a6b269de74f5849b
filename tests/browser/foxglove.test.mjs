// @foxglove/ws-protocol's client (npm, Foxglove's own implementation of the protocol) against a
// real `bh4-teleop serve`: what Foxglove's app does on a "Foxglove WebSocket" connection.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { Eventually, StartServer, WsUrl, kToken, kWebDir } from './helpers.mjs';

const require = createRequire(path.join(kWebDir, 'package.json'));
const { FoxgloveClient } = require('@foxglove/ws-protocol');
const WebSocket = require('ws');

let server;

/** A connected FoxgloveClient on the server's root; resolves once channels and services came. */
function Connect(query = '') {
  const ws = new WebSocket(WsUrl(server, `/${query}`), [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const state = { ws, client, serverInfo: null, channels: [], services: [], statuses: [], messages: [] };
  client.on('serverInfo', (info) => { state.serverInfo = info; });
  client.on('advertise', (channels) => state.channels.push(...channels));
  client.on('advertiseServices', (services) => state.services.push(...services));
  client.on('status', (status) => state.statuses.push(status));
  client.on('message', (message) => state.messages.push(message));
  return new Promise((resolve, reject) => {
    client.on('error', reject);
    client.on('advertiseServices', () => resolve(state));
  });
}

const Channel = (state, topic) => state.channels.find((c) => c.topic === topic);
const Service = (state, name) => state.services.find((s) => s.name === name);
const Json = (data) => JSON.parse(new TextDecoder().decode(data));

/** Calls service `name` with `request`; resolves {ok, response | message}. */
function Call(state, name, request = {}) {
  const service = Service(state, name);
  const callId = Math.floor(Math.random() * 1e9);
  return new Promise((resolve) => {
    state.client.on('serviceCallResponse', (r) => { if (r.callId === callId) resolve({ ok: true, response: Json(r.data) }); });
    state.client.on('serviceCallFailure', (f) => { if (f.callId === callId) resolve({ ok: false, message: f.message }); });
    state.client.sendServiceCallRequest({
      serviceId: service.id, callId, encoding: 'json', data: new TextEncoder().encode(JSON.stringify(request)),
    });
  });
}

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:pinch'] });
});

after(async () => {
  if (server) await server.Stop();
});

test('the subprotocol is negotiated and every topic a Foxglove panel reads is advertised with its schema', async () => {
  const state = await Connect();
  assert.equal(state.ws.protocol, 'foxglove.websocket.v1');
  assert.equal(state.serverInfo.name, 'bh4-teleop');
  assert.ok(state.serverInfo.capabilities.includes('services'));
  assert.ok(state.serverInfo.capabilities.includes('parameters'));
  const expected = {
    '/hand/joint_states': 'sensor_msgs/msg/JointState',
    '/tf': 'tf2_msgs/msg/TFMessage',
    '/hand/fingertips': 'visualization_msgs/msg/MarkerArray',
    '/camera/left/image_raw/compressed': 'sensor_msgs/msg/CompressedImage',
    '/camera/right/image_raw/compressed': 'sensor_msgs/msg/CompressedImage',
  };
  for (const [topic, schemaName] of Object.entries(expected)) {
    const channel = Channel(state, topic);
    assert.ok(channel, `${topic} not advertised`);
    assert.equal(channel.schemaName, schemaName);
    assert.equal(channel.encoding, 'json');
    assert.equal(channel.schemaEncoding, 'jsonschema');
    assert.equal(typeof JSON.parse(channel.schema), 'object');
  }
  assert.equal(Channel(state, '/camera/left'), undefined);  // the page's own binary frames
  for (const name of ['/estop', '/resume', '/bh4/init']) assert.ok(Service(state, name), `${name} not advertised`);
  state.client.close();
});

test('JointState arrives at the source rate with epoch stamps that match its header', async () => {
  const state = await Connect();
  const channel = Channel(state, '/hand/joint_states');
  const subscription = state.client.subscribe(channel.id);
  await new Promise((r) => setTimeout(r, 200));
  const start = state.messages.length;
  await new Promise((r) => setTimeout(r, 1000));
  const received = state.messages.slice(start).filter((m) => m.subscriptionId === subscription);
  state.client.unsubscribe(subscription);
  assert.ok(received.length >= 20, `only ${received.length} joint states in 1 s`);
  const last = received.at(-1);
  const msg = Json(last.data);
  assert.ok(msg.name.length > 0);
  assert.equal(msg.position.length, msg.name.length);
  const stampNs = BigInt(msg.header.stamp.sec) * 1000000000n + BigInt(msg.header.stamp.nanosec);
  assert.equal(last.timestamp, stampNs);
  assert.ok(Math.abs(Number(last.timestamp / 1000000n) - Date.now()) < 60000, 'timestamp is not now');
  for (let i = 1; i < received.length; ++i) assert.ok(received[i].timestamp >= received[i - 1].timestamp);
  // Unsubscribed: nothing more of it.
  await new Promise((r) => setTimeout(r, 300));
  const after = state.messages.length;
  await new Promise((r) => setTimeout(r, 300));
  assert.equal(state.messages.slice(after).filter((m) => m.subscriptionId === subscription).length, 0);
  state.client.close();
});

test('a camera arrives as a CompressedImage whose base64 data is a JPEG; TF and markers decode', async () => {
  const state = await Connect();
  const ids = {};
  for (const topic of ['/camera/left/image_raw/compressed', '/tf', '/hand/fingertips'])
    ids[state.client.subscribe(Channel(state, topic).id)] = topic;
  const first = {};
  await Eventually(() => {
    for (const m of state.messages) if (ids[m.subscriptionId] && !first[ids[m.subscriptionId]]) first[ids[m.subscriptionId]] = Json(m.data);
    return Object.keys(first).length === 3;
  }, { what: 'a camera image, a TF and a marker array' });
  const image = first['/camera/left/image_raw/compressed'];
  assert.equal(image.format, 'jpeg');
  const bytes = Buffer.from(image.data, 'base64');
  assert.deepEqual([...bytes.subarray(0, 2)], [0xff, 0xd8]);
  assert.ok(first['/tf'].transforms.length > 3);
  assert.ok(first['/hand/fingertips'].markers.length > 0);
  state.client.close();
});

test('/robot_description is the URDF the server drives', async () => {
  const state = await Connect();
  const values = await new Promise((resolve) => {
    state.client.on('parameterValues', resolve);
    state.client.getParameters(['/robot_description'], 'p1');
  });
  assert.equal(values.id, 'p1');
  const file = fs.readFileSync(path.join(kWebDir, '..', 'urdf', 'bh4.urdf'), 'utf8');
  assert.equal(values.parameters[0].value, file);
  state.client.close();
});

test('fetchAsset (capability "assets") answers a robot file by package:// URI and refuses others', async () => {
  const state = await Connect();
  assert.ok(state.serverInfo.capabilities.includes('assets'));
  const Fetch = (uri, requestId) => new Promise((resolve) => {
    state.client.on('fetchAssetResponse', (r) => { if (r.requestId === requestId) resolve(r); });
    state.client.fetchAsset(uri, requestId);
  });
  // The BH4 URDF draws primitives only, so the one file under its folder a URI can name is the URDF.
  const ok = await Fetch('package://bh4_description/bh4.urdf', 11);
  assert.equal(ok.status, 0);
  const file = fs.readFileSync(path.join(kWebDir, '..', 'urdf', 'bh4.urdf'));
  assert.deepEqual(Buffer.from(ok.data.buffer, ok.data.byteOffset, ok.data.byteLength), file);
  for (const [uri, id] of [['package://bh4_description/meshes/none.stl', 12], ['http://example.com/a.stl', 13],
    ['package://bh4_description/../../etc/passwd', 14]]) {
    const refused = await Fetch(uri, id);
    assert.equal(refused.status, 1, uri);
    assert.match(refused.error, /no robot file/);
  }
  state.client.close();
});

test('estop needs the operator token: refused without it, done with it', async () => {
  const observer = await Connect();
  const refused = await Call(observer, '/estop');
  assert.equal(refused.ok, false);
  assert.match(refused.message, /operator/);
  const state = await Call(observer, '/bh4/state/get');
  assert.equal(state.ok, true);
  assert.equal(state.response.status.estop, false);
  observer.client.close();

  const operator = await Connect(`?token=${kToken}`);
  const stopped = await Call(operator, '/estop');
  assert.equal(stopped.ok, true);
  assert.equal(stopped.response.success, true);
  // The pipeline applies it at its next frame.
  await Eventually(async () => (await Call(operator, '/bh4/state/get')).response.status.estop === true, { what: 'e-stop in the state' });
  assert.equal((await Call(operator, '/resume')).ok, true);
  operator.client.close();

  // A wrong token: the handshake is refused.
  const ws = new WebSocket(WsUrl(server, '/?token=wrong'), [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const status = await new Promise((resolve) => {
    ws.on('unexpected-response', (request, response) => resolve(response.statusCode));
    ws.on('open', () => resolve(101));
  });
  assert.equal(status, 403);
});
