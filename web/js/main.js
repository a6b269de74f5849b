// Wires the page: one Connection, the hand view, camera panes, panels and plots.
import { Connection, rest, startSession, tokenFromUrl } from './connection.js';
import { ControlLease } from './control_lease.js';
import { HandView } from './hand_view.js';
import { GraspView } from './grasp_view.js';
import { GraspLibrary } from './grasp_library.js';
import { ObjectPanel } from './object_panel.js';
import { installTestProbes } from './test_probes.js';
import { CameraPanes } from './camera_panes.js';
import { CalibrationWizard } from './calibration_wizard.js';
import { InitPanel } from './init_panel.js';
import { Controls } from './controls.js';
import { Telemetry } from './telemetry.js';
import { RobotPanel } from './robot_panel.js';

const kTopics = ['/hand/joint_states', '/vision/markers', '/status', '/scene', '/stats', '/camera/left', '/camera/right'];
const kDefaultFingers = ['thumb', 'index', 'middle', 'ring'].map((name) => ({ name, tip_link: `${name}_tip`, tip_offset_m: [0, 0, 0] }));
const $ = (id) => document.getElementById(id);

/** State the browser tests read: the last raw messages, counters, role; the hand view's probes. */
const debug = { lastRaw: {}, counts: {}, role: 'observer', connection: 'connecting' };
window.__bh4 = debug;

// A token in the link is exchanged once for a session cookie and leaves the address bar; the
// cookie then authenticates the REST calls and the WebSocket (it keeps the token only if the
// exchange failed, e.g. an older server).
let token = tokenFromUrl();
if (token) {
  const session = await startSession(token);
  debug.session = session;
  if (session.ok || session.status === 403 || session.status === 429) token = '';
}
const connection = new Connection({ token, topics: kTopics });
// The role comes from the server's hello on the WebSocket; until then, observer.
const app = {
  debug,
  token,
  role: 'observer',
  call: (service, args) => connection.call(service, args),
  subscribe: (topic) => connection.subscribe(topic),
  unsubscribe: (topic) => connection.unsubscribe(topic),
};
debug.role = app.role;
debug.call = app.call;

const hand = new HandView($('hand-view'));
const grasp = new GraspView(hand);
debug.grasp = grasp;
const graspLibrary = new GraspLibrary(app, hand);
debug.graspLibrary = graspLibrary;
const objectPanel = new ObjectPanel(app);
debug.objectPanel = objectPanel;
$('btn-object-view').addEventListener('click', () => grasp.frameObjects());
$('show-cones').addEventListener('change', (event) => grasp.showCones(event.target.checked));
installTestProbes(debug, hand);
const cameras = new CameraPanes($('cam-left'), $('cam-right'), $('match-table'), debug);
const wizard = new CalibrationWizard(app);
const init = new InitPanel(app);
const controls = new Controls(app);
const telemetry = new Telemetry(debug);
const robotPanel = new RobotPanel($('panel-robot'), $('robot-link'), $('robot-table'));
debug.robotPanel = robotPanel;
app.onBoard = (msg) => cameras.setBoard(msg);
controls.setRole(app.role);
const lease = new ControlLease(app);
debug.lease = () => lease.state;

function toast(text, isError) {
  const element = $('toast');
  element.textContent = text;
  element.className = `toast${isError ? ' error' : ''}`;
  element.hidden = false;
  clearTimeout(toast.timer);
  toast.timer = setTimeout(() => { element.hidden = true; }, 4000);
}

/** Finger table (name -> tip link, tip offset in it) from the configuration, else the BH4 default. */
function fingersFromConfig(config) {
  const fingers = config && config.fingers;
  if (!fingers || typeof fingers !== 'object') return kDefaultFingers;
  return Object.entries(fingers).map(([name, spec]) => ({
    name,
    tip_link: (spec && spec.tip_link) || `${name}_tip`,
    tip_offset_m: spec && Array.isArray(spec.tip_offset_m) ? spec.tip_offset_m : [0, 0, 0],
  }));
}

/** A readout line "LABEL: <span id=ID class=on?>STATE</span>EXTRA", every string as text. */
function readoutLine(label, id, on, state, extra = '') {
  const line = document.createElement('div');
  const value = document.createElement('span');
  value.id = id;
  value.className = on ? 'on' : '';
  value.textContent = state;
  line.append(`${label}: `, value, extra);
  return line;
}

function showScene(scene) {
  const lines = [];
  if (scene.button) {
    const pressed = !!scene.button.pressed;
    const by = typeof scene.button.by === 'string' && scene.button.by ? ` by ${scene.button.by}` : '';
    lines.push(readoutLine('button', 'button-state', pressed, pressed ? `pressed${by}` : 'released'));
  }
  if (scene.pinch) {
    const closed = !!scene.pinch.closed;
    const mm = typeof scene.pinch.distance_m === 'number' ? ` ${(scene.pinch.distance_m * 1000).toFixed(1)} mm` : '';
    lines.push(readoutLine('pinch', 'pinch-state', closed, closed ? 'closed' : 'open', mm));
  }
  $('scene-readout').replaceChildren(...lines);
}

function onPublish({ topic, msg, raw }) {
  debug.counts[topic] = (debug.counts[topic] || 0) + 1;
  debug.lastRaw[topic] = raw;
  if (!msg || typeof msg !== 'object') return;
  switch (topic) {
    case '/hand/joint_states': hand.applyJointState(msg); break;
    case '/vision/markers': cameras.setMarkers(msg); break;
    case '/scene': debug.scene = msg; hand.setScene(msg); grasp.setScene(msg); objectPanel.setScene(msg); showScene(msg); break;
    case '/stats': telemetry.setStats(msg); break;
    case '/calibration/board':
      if (!wizard.open) break;
      wizard.setLive(msg);
      cameras.setBoard(msg);
      break;
    case '/status':
      debug.status = msg;
      controls.setStatus(msg);
      init.setStatus(msg);
      robotPanel.setStatus(msg);
      if (msg.fingers) hand.setFingerStatus(fingerMap(msg.fingers));
      showPalmMotion(msg.palm_motion);
      break;
    default: break;
  }
}

/** The palm-still warning: the whole hand moved since initialization (/status palm_motion). */
function showPalmMotion(palm) {
  const banner = document.getElementById('palm-banner');
  const moved = !!(palm && palm.moved);
  banner.hidden = !moved;
  if (!moved) return;
  const mm = (Number(palm.shift_m) * 1000).toFixed(0);
  banner.textContent = palm.auto_clutch
    ? `The whole hand moved ${mm} mm: clutched until it settles, then re-anchored there.`
    : `The whole hand moved ${mm} mm since initialization: keep the palm still (or clutch and re-initialize).`;
}

/** /status fingers as {name: info} whether the server sends an object or a list. */
function fingerMap(fingers) {
  if (!Array.isArray(fingers)) return fingers;
  const out = {};
  for (const item of fingers) if (item && item.finger) out[item.finger] = item;
  return out;
}

async function loadInitialState() {
  const [source, mapping] = await Promise.all([rest('GET', 'source'), rest('GET', 'mapping')]);
  if (source.ok && source.body) controls.setSource(source.body.source);
  if (mapping.ok) controls.setMapping(mapping.body);
  const calibration = await wizard.refresh();
  if (calibration && calibration.image_width) cameras.setSourceSize(calibration.image_width, calibration.image_height);
}

app.onSourceChanged = () => {
  loadInitialState().catch(() => {});
  init.afterSourceChange();
};

connection.addEventListener('state', (event) => {
  const { state, attempts } = event.detail;
  debug.connection = state;
  if (state === 'open') debug.connects = (debug.connects || 0) + 1;
  controls.setConnection(state, attempts);
  if (state === 'open') {
    loadInitialState().catch(() => {});
    graspLibrary.refresh().catch(() => {});
  }
});
connection.addEventListener('publish', (event) => onPublish(event.detail));
connection.addEventListener('binary', (event) => cameras.setImage(event.detail.data));
connection.addEventListener('error', (event) => {
  const error = event.detail.error || {};
  toast(`${error.code || 'error'}: ${error.message || ''}`, true);
});
connection.addEventListener('hello', (event) => {
  debug.hello = event.detail;
  if (event.detail.role) {
    app.role = event.detail.role;
    debug.role = app.role;
    controls.setRole(app.role);
    objectPanel.setRole(app.role);
    lease.setRole(app.role);
  }
});

/** Titles the page and its logo after the driven hand (the URDF's robot name). */
function nameTheHand(name) {
  if (!name) return;
  const label = /^bh4$/i.test(name) ? 'BH4' : name;
  document.title = `${label} teleoperation`;
  const logo = document.querySelector('.logo');
  if (logo) logo.textContent = label;
}

async function start() {
  const [config, state] = await Promise.all([rest('GET', 'config'), rest('GET', 'state')].map((p) => p.catch(() => null)));
  const body = config && config.ok ? config.body : null;
  const fingers = fingersFromConfig(body);
  debug.fingers = fingers;
  // The pose the server holds now, until the WebSocket brings newer ones (never zeros).
  if (state && state.ok && state.body) hand.applyJointState(state.body.joint_state);
  connection.connect();
  try {
    const robot = await hand.loadRobot('/api/v1/robot/urdf', fingers);
    nameTheHand(robot && robot.robotName);
  } catch (error) {
    toast(String(error.message || error), true);
  }
}

start();
