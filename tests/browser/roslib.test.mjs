// roslib (npm, the ROS JavaScript library) against a real `bh4-teleop serve`: the rosbridge v2
// part a roslib application uses, as its users would call it.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { Eventually, StartServer, WsUrl, kToken, kWebDir } from './helpers.mjs';

// roslib lives in web/node_modules (a devDependency of the page's package).
const { Ros, Topic, Service, Param } = await import(
  pathToFileURL(path.join(kWebDir, 'node_modules', 'roslib', 'dist', 'RosLib.js')).href);

let server;

/** A connected roslib Ros on the server (`token`: operator). */
function Connect(token = '') {
  const query = token ? `?token=${token}` : '';
  const ros = new Ros({ url: WsUrl(server, `/ws${query}`) });
  return new Promise((resolve, reject) => {
    ros.on('connection', () => resolve(ros));
    ros.on('error', reject);
  });
}

/** Calls `name` through roslib; resolves {ok, value} (ok: the success callback ran). */
function Call(ros, name, serviceType, request = {}) {
  const service = new Service({ ros, name, serviceType });
  return new Promise((resolve) => {
    service.callService(request, (value) => resolve({ ok: true, value }), (value) => resolve({ ok: false, value }));
  });
}

before(async () => {
  server = await StartServer({ extra: ['--source', 'synthetic:pinch'] });
});

after(async () => {
  if (server) await server.Stop();
});

test('roslib subscribes to joint states with epoch stamps and gets nothing it did not ask for', async () => {
  const ros = await Connect();
  const topics = new Set();
  const original = ros.handleMessage.bind(ros);
  ros.handleMessage = (message) => { if (message.op === 'publish') topics.add(message.topic); original(message); };
  const joints = new Topic({ ros, name: '/hand/joint_states', messageType: 'sensor_msgs/msg/JointState' });
  const received = [];
  await new Promise((resolve) => {
    joints.subscribe((msg) => { received.push(msg); if (received.length === 20) resolve(); });
  });
  joints.unsubscribe();
  const first = received[0];
  assert.ok(first.name.length > 0);
  assert.equal(first.position.length, first.name.length);
  assert.equal(first.velocity.length, first.name.length);
  assert.ok(Array.isArray(first.effort));
  assert.equal(first.header.frame_id, 'palm');
  const stamp = (m) => m.header.stamp.sec + m.header.stamp.nanosec * 1e-9;
  assert.ok(Math.abs(stamp(first) - Date.now() / 1000) < 60, `stamp ${stamp(first)} is not now`);
  for (let i = 1; i < received.length; ++i) assert.ok(stamp(received[i]) > stamp(received[i - 1]));
  assert.deepEqual([...topics], ['/hand/joint_states']);
  ros.close();
});

test('callService: a state read succeeds, an observer estop fails and changes nothing', async () => {
  const ros = await Connect();
  const state = await Call(ros, '/bh4/state/get', 'bh4_teleop/Json');
  assert.equal(state.ok, true);
  assert.equal(state.value.status.estop, false);
  const estop = await Call(ros, '/estop', 'std_srvs/Trigger');
  assert.equal(estop.ok, false, 'the failure callback must run');
  assert.match(String(estop.value), /operator/);
  const unknown = await Call(ros, '/no/such/service', 'std_srvs/Trigger');
  assert.equal(unknown.ok, false);
  const after = await Call(ros, '/bh4/state/get', 'bh4_teleop/Json');
  assert.equal(after.value.status.estop, false);
  ros.close();
  // The operator's estop succeeds (std_srvs/Trigger shape), resume undoes it.
  const operator = await Connect(kToken);
  const stopped = await Call(operator, '/estop', 'std_srvs/Trigger');
  assert.equal(stopped.ok, true);
  assert.equal(stopped.value.success, true);
  assert.equal(typeof stopped.value.message, 'string');
  assert.equal((await Call(operator, '/resume', 'std_srvs/Trigger')).ok, true);
  operator.close();
});

test('getTopics lists every topic with its type; topics_and_raw_types has definitions', async () => {
  const ros = await Connect();
  const listed = await new Promise((resolve, reject) => ros.getTopics(resolve, reject));
  const byName = Object.fromEntries(listed.topics.map((name, i) => [name, listed.types[i]]));
  assert.equal(byName['/hand/joint_states'], 'sensor_msgs/msg/JointState');
  assert.equal(byName['/tf'], 'tf2_msgs/msg/TFMessage');
  assert.equal(byName['/hand/fingertips'], 'visualization_msgs/msg/MarkerArray');
  assert.equal(byName['/camera/left/image_raw/compressed'], 'sensor_msgs/msg/CompressedImage');
  const raw = await Call(ros, '/rosapi/topics_and_raw_types', 'rosapi/TopicsAndRawTypes');
  const text = raw.value.typedefs_full_text[raw.value.topics.indexOf('/hand/joint_states')];
  assert.match(text, /^std_msgs\/Header header\n/);
  assert.match(text, /float64\[\] effort/);
  ros.close();
});

test("Param('robot_description') is the URDF the server drives", async () => {
  const ros = await Connect();
  const urdf = await new Promise((resolve, reject) => new Param({ ros, name: 'robot_description' }).get(resolve, reject));
  const file = fs.readFileSync(path.join(kWebDir, '..', 'urdf', 'bh4.urdf'), 'utf8');
  assert.equal(urdf, file);
  ros.close();
});

test('a CompressedImage arrives as base64 JSON and decodes as a JPEG', async () => {
  const ros = await Connect();
  const camera = new Topic({ ros, name: '/camera/left/image_raw/compressed', messageType: 'sensor_msgs/msg/CompressedImage' });
  const msg = await new Promise((resolve) => camera.subscribe(resolve));
  camera.unsubscribe();
  assert.equal(msg.format, 'jpeg');
  const bytes = Buffer.from(msg.data, 'base64');
  assert.ok(bytes.length > 1000);
  assert.deepEqual([...bytes.subarray(0, 3)], [0xff, 0xd8, 0xff]);  // SOI + a marker
  assert.deepEqual([...bytes.subarray(-2)], [0xff, 0xd9]);  // EOI
  ros.close();
});

test("Ros.authenticate() with rosauth's MAC of a token opens a server whose observers need one", async () => {
  const guarded = await StartServer({
    extra: ['--source', 'synthetic:pinch', '--observers', 'token', '--observer-token', 'roslib-observer-token'],
  });
  try {
    const ros = new Ros({ url: WsUrl(guarded) });
    await new Promise((resolve, reject) => { ros.on('connection', resolve); ros.on('error', reject); });
    const statuses = [];
    const original = ros.handleMessage.bind(ros);
    ros.handleMessage = (message) => { if (message.op === 'status') statuses.push(message); original(message); };
    // rosauth: sha512(secret + client + dest + rand + t + level + end), in hex.
    const Authenticate = (secret) => {
      const t = Math.floor(Date.now() / 1000), end = t + 60;
      const [client, dest, rand, level] = ['10.0.0.7', '127.0.0.1', crypto.randomUUID(), 'admin'];
      const mac = crypto.createHash('sha512').update(secret + client + dest + rand + t + level + end).digest('hex');
      ros.authenticate(mac, client, dest, rand, t, level, end);
    };
    const estop = () => Call(ros, '/estop', 'std_srvs/srv/Trigger');
    // Before authenticating nothing answers but a status error.
    const joints = new Topic({ ros, name: '/hand/joint_states', messageType: 'sensor_msgs/msg/JointState' });
    joints.subscribe(() => {});
    await Eventually(() => statuses.some((s) => s.error && s.error.code === 'unauthenticated'), { what: 'unauthenticated' });
    joints.unsubscribe();
    Authenticate('a wrong secret');
    await Eventually(() => statuses.some((s) => s.error && s.error.code === 'unauthorized'), { what: 'unauthorized' });
    Authenticate(kToken);
    await Eventually(() => statuses.some((s) => s.role === 'operator'), { what: 'operator' });
    const received = await new Promise((resolve) => {
      const topic = new Topic({ ros, name: '/hand/joint_states', messageType: 'sensor_msgs/msg/JointState' });
      topic.subscribe((msg) => { topic.unsubscribe(); resolve(msg); });
    });
    assert.ok(received.name.length > 0);
    const stopped = await estop();
    assert.equal(stopped.ok, true);
    assert.equal(stopped.value.success, true);
    ros.close();
  } finally {
    await guarded.Stop();
  }
});
