// Wires the page: one Connection, the hand view, camera panes, panels and plots.
import { Connection, Rest, TokenFromUrl } from './connection.js';
import { HandView } from './hand_view.js';
import { CameraPanes } from './camera_panes.js';
import { CalibrationWizard } from './calibration_wizard.js';
import { InitPanel } from './init_panel.js';
import { Controls } from './controls.js';
import { Telemetry } from './telemetry.js';

const kTopics = ['/hand/joint_states', '/vision/markers', '/status', '/scene', '/stats', '/camera/left', '/camera/right'];
const kDefaultFingers = ['thumb', 'index', 'middle', 'ring'].map((name) => ({ name, tip_link: `${name}_tip` }));
const $ = (id) => document.getElementById(id);

/** State the browser tests read: what was applied, the last raw messages, counters. */
const debug = { applied: {}, lastRaw: {}, counts: {}, ready: false, role: 'observer', connection: 'connecting' };
window.__bh4 = debug;

const token = TokenFromUrl();
const connection = new Connection({ token, topics: kTopics });
// The role comes from the server's hello on the WebSocket; until then, observer.
const app = {
  debug,
  token,
  role: 'observer',
  Call: (service, args) => connection.Call(service, args),
  Subscribe: (topic) => connection.Subscribe(topic),
  Unsubscribe: (topic) => connection.Unsubscribe(topic),
};
debug.role = app.role;
debug.Call = app.Call;

const hand = new HandView($('hand-view'), debug);
const cameras = new CameraPanes($('cam-left'), $('cam-right'), $('match-table'), debug);
const wizard = new CalibrationWizard(app);
const init = new InitPanel(app);
const controls = new Controls(app);
const telemetry = new Telemetry(debug);
app.OnBoard = (msg) => cameras.SetBoard(msg);
controls.SetRole(app.role);

function Toast(text, isError) {
  const element = $('toast');
  element.textContent = text;
  element.className = `toast${isError ? ' error' : ''}`;
  element.hidden = false;
  clearTimeout(Toast.timer);
  Toast.timer = setTimeout(() => { element.hidden = true; }, 4000);
}

/** Finger table (name -> tip link) from the configuration, else the BH4 default. */
function FingersFromConfig(config) {
  const fingers = config && config.fingers;
  if (!fingers || typeof fingers !== 'object') return kDefaultFingers;
  return Object.entries(fingers).map(([name, spec]) => ({ name, tip_link: (spec && spec.tip_link) || `${name}_tip` }));
}

function ShowScene(scene) {
  const parts = [];
  if (scene.button) {
    const pressed = !!scene.button.pressed;
    parts.push(`<div>button: <span id="button-state" class="${pressed ? 'on' : ''}">${pressed ? `pressed${scene.button.by ? ` by ${scene.button.by}` : ''}` : 'released'}</span></div>`);
  }
  if (scene.pinch) {
    const closed = !!scene.pinch.closed;
    const mm = typeof scene.pinch.distance_m === 'number' ? ` ${(scene.pinch.distance_m * 1000).toFixed(1)} mm` : '';
    parts.push(`<div>pinch: <span id="pinch-state" class="${closed ? 'on' : ''}">${closed ? 'closed' : 'open'}</span>${mm}</div>`);
  }
  $('scene-readout').innerHTML = parts.join('');
}

function OnPublish({ topic, msg, raw }) {
  debug.counts[topic] = (debug.counts[topic] || 0) + 1;
  debug.lastRaw[topic] = raw;
  if (!msg || typeof msg !== 'object') return;
  switch (topic) {
    case '/hand/joint_states': hand.ApplyJointState(msg, raw); break;
    case '/vision/markers': cameras.SetMarkers(msg); break;
    case '/scene': debug.scene = msg; hand.SetScene(msg); ShowScene(msg); break;
    case '/stats': telemetry.SetStats(msg); break;
    case '/calibration/board':
      if (!wizard.open) break;
      wizard.SetLive(msg);
      cameras.SetBoard(msg);
      break;
    case '/status':
      debug.status = msg;
      controls.SetStatus(msg);
      init.SetStatus(msg);
      if (msg.fingers) hand.SetFingerStatus(FingerMap(msg.fingers));
      break;
    default: break;
  }
}

/** /status fingers as {name: info} whether the server sends an object or a list. */
function FingerMap(fingers) {
  if (!Array.isArray(fingers)) return fingers;
  const out = {};
  for (const item of fingers) if (item && item.finger) out[item.finger] = item;
  return out;
}

async function LoadInitialState() {
  const [source, mapping] = await Promise.all([Rest('GET', 'source'), Rest('GET', 'mapping')]);
  if (source.ok && source.body) controls.SetSource(source.body.source);
  if (mapping.ok) controls.SetMapping(mapping.body);
  const calibration = await wizard.Refresh();
  if (calibration && calibration.image_width) cameras.SetSourceSize(calibration.image_width, calibration.image_height);
}

app.OnSourceChanged = () => {
  LoadInitialState().catch(() => {});
  init.AfterSourceChange();
};

connection.addEventListener('state', (event) => {
  const { state, attempts } = event.detail;
  debug.connection = state;
  if (state === 'open') debug.connects = (debug.connects || 0) + 1;
  controls.SetConnection(state, attempts);
  if (state === 'open') LoadInitialState().catch(() => {});
});
connection.addEventListener('publish', (event) => OnPublish(event.detail));
connection.addEventListener('binary', (event) => cameras.SetImage(event.detail.data));
connection.addEventListener('error', (event) => {
  const error = event.detail.error || {};
  Toast(`${error.code || 'error'}: ${error.message || ''}`, true);
});
connection.addEventListener('hello', (event) => {
  debug.hello = event.detail;
  if (event.detail.role) {
    app.role = event.detail.role;
    debug.role = app.role;
    controls.SetRole(app.role);
  }
});

async function Start() {
  const config = await Rest('GET', 'config').catch(() => null);
  const body = config && config.ok ? config.body : null;
  const fingers = FingersFromConfig(body);
  debug.fingers = fingers;
  connection.connect();
  try {
    await hand.LoadRobot('/api/v1/robot/urdf', fingers);
    if (body && body.scene) hand.SetSceneConfig(body.scene);
  } catch (error) {
    Toast(String(error.message || error), true);
  }
}

Start();
