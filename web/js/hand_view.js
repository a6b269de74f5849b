// The 3D view: the robot hand from the server's URDF, animated by joint states,
// with finger targets, finger state colours and labels, the virtual button and
// the pinch (DESIGN.md §7 /hand/joint_states, /status, /scene).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';
import URDFLoader from 'urdf-loader';

const kStateColours = { held: 0xf5b942, lost: 0xff5d5d, clamped: 0xc77dff };
const kFingerHues = { thumb: 0x4ea1ff, index: 0x3ecf8e, middle: 0xf5b942, ring: 0xff7ab8 };
const kFilesPrefix = '/api/v1/robot/files/';

/** Loads OBJ meshes with three's OBJLoader, everything else with urdf-loader's default. */
function LoadMesh(loader, path, manager, material, done) {
  if (!/\.obj$/i.test(path)) {
    loader.defaultMeshLoader(path, manager, material, done);
    return;
  }
  new OBJLoader(manager).load(path, (group) => {
    group.traverse((child) => {
      if (child.isMesh) child.material = material || new THREE.MeshPhongMaterial({ color: 0xb8c0cc });
    });
    done(group);
  }, undefined, (error) => done(null, error));
}

export class HandView {
  constructor(container, debug) {
    this.container = container;
    this.debug = debug;
    this.robot = null;
    this.fingers = [];        // [{name, tip_link}]
    this.fingerLinks = {};    // name -> [URDFLink]
    this.fingerState = {};    // name -> 'ok'|'held'|'lost'|'clamped'
    this.targets = {};        // name -> Mesh
    this.labels = {};         // name -> CSS2DObject
    this.reachLines = {};     // name -> Line (target -> clamped tip)
    debug.TargetMarkers = () => this.TargetMarkers();
    debug.MeshStats = () => this.MeshStats();
    this.InitScene();
  }

  InitScene() {
    const width = this.container.clientWidth || 800;
    const height = this.container.clientHeight || 600;
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, width / height, 0.005, 20);
    this.camera.position.set(0.28, 0.22, 0.32);
    this.renderer = new THREE.WebGLRenderer({ antialias: true, alpha: true, preserveDrawingBuffer: true });
    this.renderer.setClearColor(0x000000, 0);
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 1.5));
    this.renderer.setSize(width, height);
    this.container.appendChild(this.renderer.domElement);
    this.labelRenderer = new CSS2DRenderer();
    this.labelRenderer.setSize(width, height);
    Object.assign(this.labelRenderer.domElement.style, { position: 'absolute', top: '0', left: '0', pointerEvents: 'none' });
    this.container.appendChild(this.labelRenderer.domElement);

    this.scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x1a1d22, 0.9));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(0.5, 1.0, 0.6);
    this.scene.add(key);
    const fill = new THREE.DirectionalLight(0x9fb8ff, 0.6);
    fill.position.set(-0.6, 0.3, -0.4);
    this.scene.add(fill);
    this.grid = new THREE.GridHelper(0.6, 24, 0x3a4452, 0x232a33);
    this.scene.add(this.grid);

    // Robot palm frame R (URDF: z up) shown in three.js (y up).
    this.root = new THREE.Group();
    this.root.rotation.x = -Math.PI / 2;
    this.scene.add(this.root);
    this.root.add(new THREE.AxesHelper(0.04));

    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0.08, 0);
    this.controls.enableDamping = true;
    this.controls.update();

    this.BuildSceneObjects();
    this.debug.CanvasCoverage = () => this.Coverage();
    new ResizeObserver(() => this.Resize()).observe(this.container);
    // Render on demand, at most ~30 Hz: software GL in CI and on shared machines is slow.
    this.dirty = true;
    this.lastRender = 0;
    this.controls.addEventListener('change', () => { this.dirty = true; });
    const loop = (now) => {
      requestAnimationFrame(loop);
      if (this.controls.update()) this.dirty = true;
      if (!this.dirty || now - this.lastRender < 30) return;
      this.dirty = false;
      this.lastRender = now;
      this.UpdatePinch();
      this.renderer.render(this.scene, this.camera);
      this.labelRenderer.render(this.scene, this.camera);
      this.debug.renders = (this.debug.renders || 0) + 1;
    };
    requestAnimationFrame(loop);
  }

  /** Renders now and measures the drawn pixels: {drawn (fraction), greyVariance}. */
  Coverage() {
    this.renderer.render(this.scene, this.camera);
    const gl = this.renderer.getContext();
    const width = gl.drawingBufferWidth;
    const height = gl.drawingBufferHeight;
    const pixels = new Uint8Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    let drawn = 0, sum = 0, sum2 = 0;
    for (let i = 0; i < pixels.length; i += 4) {
      const grey = 0.299 * pixels[i] + 0.587 * pixels[i + 1] + 0.114 * pixels[i + 2];
      if (pixels[i + 3] > 0) drawn += 1;
      sum += grey;
      sum2 += grey * grey;
    }
    const n = width * height;
    return { width, height, drawn: drawn / n, greyVariance: sum2 / n - (sum / n) ** 2 };
  }

  Resize() {
    const width = this.container.clientWidth;
    const height = this.container.clientHeight;
    if (!width || !height) return;
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.renderer.setSize(width, height);
    this.labelRenderer.setSize(width, height);
    this.dirty = true;
  }

  /** Virtual button (a base and a cap that travels) and the pinch line, in frame R. */
  BuildSceneObjects() {
    this.button = new THREE.Group();
    this.buttonBase = new THREE.Mesh(new THREE.BoxGeometry(1, 1, 1),
      new THREE.MeshStandardMaterial({ color: 0x2b323c, roughness: 0.7 }));
    this.buttonCap = new THREE.Mesh(new THREE.BoxGeometry(1, 1, 1),
      new THREE.MeshStandardMaterial({ color: 0x8a94a3, roughness: 0.4, emissive: 0x000000 }));
    this.button.add(this.buttonBase, this.buttonCap);
    this.button.visible = false;
    this.root.add(this.button);
    this.buttonLabel = this.MakeLabel('button');
    this.button.add(this.buttonLabel);
    this.buttonGeometry = null;

    const lineGeometry = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
    this.pinchLine = new THREE.Line(lineGeometry, new THREE.LineDashedMaterial({ color: 0x8b95a3, dashSize: 0.004, gapSize: 0.003 }));
    this.pinchLine.visible = false;
    this.scene.add(this.pinchLine);
    this.pinchLabel = this.MakeLabel('pinch');
    this.scene.add(this.pinchLabel);
    this.pinchLabel.visible = false;
    this.pinch = { closed: false, distance_m: null };
    this.pinchFingers = ['thumb', 'index'];
  }

  MakeLabel(text) {
    const element = document.createElement('div');
    element.className = 'finger-label';
    element.textContent = text;
    return new CSS2DObject(element);
  }

  /** Loads the URDF from `url`; mesh paths resolve under /api/v1/robot/files/. */
  async LoadRobot(url, fingers) {
    this.fingers = fingers;
    const response = await fetch(url);
    if (!response.ok) throw new Error(`GET ${url}: ${response.status}`);
    const text = await response.text();
    return new Promise((resolve) => {
      const manager = new THREE.LoadingManager();
      const loader = new URDFLoader(manager);
      // The server rewrites mesh paths to /api/v1/robot/files/...; relative ones go there too.
      loader.packages = () => kFilesPrefix.slice(0, -1);
      loader.loadMeshCb = (path, mgr, material, done) => {
        const resolved = path.startsWith('/') || path.includes('://') ? path : `${kFilesPrefix}${path}`;
        LoadMesh(loader, resolved, mgr, material, done);
      };
      let robot = null;
      let loads = 0;
      manager.onStart = () => { loads += 1; };
      manager.onLoad = () => { if (robot) this.OnRobotReady(robot, resolve); };
      robot = loader.parse(text, '');
      this.root.add(robot);
      // A URDF without meshes starts no loads, so manager.onLoad never fires.
      if (!loads) setTimeout(() => this.OnRobotReady(robot, resolve), 0);
    });
  }

  OnRobotReady(robot, resolve) {
    if (this.robot) return;
    this.robot = robot;
    this.debug.robot = { name: robot.robotName, joints: Object.keys(robot.joints), links: Object.keys(robot.links) };
    this.SetupFingers();
    this.PlaceButton();
    this.Frame();
    this.debug.ready = true;
    resolve(robot);
  }

  SetupFingers() {
    for (const finger of this.fingers) {
      const tip = this.robot.links[finger.tip_link];
      if (!tip) continue;
      this.fingerLinks[finger.name] = this.ChainLinks(tip);
      // Drawn on top of the hand: a tracked target sits inside the robot's fingertip.
      const target = new THREE.Mesh(new THREE.SphereGeometry(0.0035, 20, 14),
        new THREE.MeshBasicMaterial({ color: kFingerHues[finger.name] || 0x4ea1ff, transparent: true, opacity: 0.9, depthTest: false }));
      target.renderOrder = 10;
      target.visible = false;
      target.name = `target:${finger.name}`;
      this.robot.add(target);
      this.targets[finger.name] = target;
      // Clamped: a line from the target to the nearest reachable tip the robot is sent to.
      const reach = new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]),
        new THREE.LineBasicMaterial({ color: kStateColours.clamped, depthTest: false }));
      reach.renderOrder = 10;
      reach.visible = false;
      this.robot.add(reach);
      this.reachLines[finger.name] = reach;
      const label = this.MakeLabel(finger.name);
      label.position.set(0, 0, 0.012);
      tip.add(label);
      this.labels[finger.name] = label;
      for (const link of this.fingerLinks[finger.name]) {
        link.traverse((child) => {
          if (child.isMesh && child.material) child.material = child.material.clone();
        });
      }
    }
  }

  /** Links from the tip up to (not including) the first link that branches. */
  ChainLinks(tip) {
    const links = [];
    let link = tip;
    while (link && link !== this.robot) {
      links.push(link);
      const joint = link.parent;
      const parent = joint && joint.parent;
      if (!parent || !parent.isURDFLink) break;
      const childJoints = parent.children.filter((c) => c.isURDFJoint);
      if (childJoints.length > 1) break;
      link = parent;
    }
    return links;
  }

  /** Points the camera at the whole hand. */
  Frame() {
    this.scene.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(this.robot);
    if (box.isEmpty()) return;
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    this.grid.position.y = box.min.y - 0.002;
    this.controls.target.copy(center);
    const direction = new THREE.Vector3(0.75, 0.55, 0.95).normalize();
    this.camera.position.copy(center).addScaledVector(direction, size * 1.25);
    this.camera.near = size / 100;
    this.camera.far = size * 50;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.debug.view = { box: [box.min.toArray(), box.max.toArray()], center: center.toArray(), size, camera: this.camera.position.toArray() };
    this.dirty = true;
  }

  /**
   * Applies a /hand/joint_states message by joint name (mimic joints follow their
   * source, as in the URDF); records the resulting value of every named joint.
   */
  ApplyJointState(msg, raw) {
    if (!this.robot || !msg || !Array.isArray(msg.name) || !Array.isArray(msg.position)) return;
    msg.name.forEach((name, i) => {
      const joint = this.robot.joints[name];
      const value = msg.position[i];
      if (joint && !joint.isURDFMimicJoint && typeof value === 'number') joint.setJointValue(value);
    });
    const applied = {};
    for (const name of msg.name) {
      const joint = this.robot.joints[name];
      if (joint && joint.jointValue.length) applied[name] = joint.jointValue[0];
    }
    this.debug.applied = applied;
    this.debug.lastJointState = raw;
    this.debug.jointStateCount = (this.debug.jointStateCount || 0) + 1;
    this.dirty = true;
  }

  /** Colours and labels fingers from /status fingers ({name: {state, ...}}); shows targets. */
  SetFingerStatus(fingers) {
    const names = { tracked: 'ok', out_of_workspace: 'clamped', held: 'held', lost: 'lost' };
    for (const finger of this.fingers) {
      const info = fingers[finger.name];
      if (!info) continue;
      let state = names[info.state] || 'ok';
      if (!info.state && info.out_of_workspace) state = 'clamped';
      this.SetFingerState(finger.name, state, info);
      this.SetTarget(finger.name, state, info.target_in_palm_m, info.tip_in_palm_m);
    }
  }

  /**
   * Places a finger's target point (frame R = the URDF root, where /status gives it),
   * coloured by state; hidden until initialized (no target sent). Clamped: a line to
   * the commanded tip.
   */
  SetTarget(name, state, target, tip) {
    const marker = this.targets[name];
    const reach = this.reachLines[name];
    if (!marker) return;
    const valid = Array.isArray(target) && target.length === 3 && target.every(Number.isFinite);
    if (marker.visible !== valid) this.dirty = true;
    marker.visible = valid;
    reach.visible = false;
    if (!valid) return;
    marker.position.set(target[0], target[1], target[2]);
    marker.material.color.setHex(kStateColours[state] || kFingerHues[name] || 0x4ea1ff);
    if (state === 'clamped' && Array.isArray(tip) && tip.length === 3) {
      reach.geometry.setFromPoints([marker.position, new THREE.Vector3(tip[0], tip[1], tip[2])]);
      reach.visible = true;
    }
    this.dirty = true;
  }

  /** Per URDF link, the meshes its visuals loaded: {link: {meshes, vertices}} (tests). */
  MeshStats() {
    const out = {};
    if (!this.robot) return out;
    for (const [name, link] of Object.entries(this.robot.links)) {
      let meshes = 0, vertices = 0;
      for (const visual of link.children.filter((c) => c.isURDFVisual)) {
        visual.traverse((child) => {
          if (!child.isMesh || !child.geometry) return;
          meshes += 1;
          const position = child.geometry.getAttribute('position');
          vertices += position ? position.count : 0;
        });
      }
      out[name] = { meshes, vertices };
    }
    return out;
  }

  /** Read-only view of the target markers for tests: {name: {visible, position (frame R), colour}}. */
  TargetMarkers() {
    const out = {};
    for (const [name, marker] of Object.entries(this.targets)) {
      out[name] = {
        visible: marker.visible,
        parentIsRobot: marker.parent === this.robot,
        position: marker.position.toArray(),
        colour: marker.material.color.getHex(),
        state: this.fingerState[name] || null,
      };
    }
    return out;
  }

  SetFingerState(name, state, info = {}) {
    const clampMm = state === 'clamped' && typeof info.clamp_distance_m === 'number'
      ? ` (${(info.clamp_distance_m * 1000).toFixed(1)} mm)` : '';
    const label = this.labels[name];
    if (label && state === 'clamped') label.element.textContent = `${name}: out of workspace${clampMm}`;
    if (this.fingerState[name] === state) return;
    this.dirty = true;
    this.fingerState[name] = state;
    this.debug.fingerState = { ...this.fingerState };
    const colour = kStateColours[state];
    for (const link of this.fingerLinks[name] || []) {
      link.traverse((child) => {
        if (!child.isMesh || !child.material || !child.material.emissive) return;
        child.material.emissive.setHex(colour ? colour : 0x000000);
        child.material.emissiveIntensity = colour ? 0.75 : 0;
      });
    }
    if (label) {
      const words = { ok: name, held: `${name}: held`, lost: `${name}: lost`, clamped: `${name}: out of workspace${clampMm}` };
      label.element.textContent = words[state];
      label.element.className = `finger-label ${state}`;
    }
  }

  /**
   * Sets the scene geometry from the configuration's "scene" block (server/config.h):
   * button top_center_m / push_axis, or placed like mapping/scene.cpp does: offset_m
   * beyond the home tip of `finger` along its flexion direction.
   */
  SetSceneConfig(scene) {
    const button = (scene && scene.button) || {};
    if (scene && scene.pinch && Array.isArray(scene.pinch.fingers)) this.pinchFingers = scene.pinch.fingers;
    this.sceneConfig = button;
    if (this.robot) this.PlaceButton();
  }

  PlaceButton() {
    const options = { finger: 'index', offset_m: 0.005, half_width_m: 0.015, travel_m: 0.008, ...this.sceneConfig };
    let axis = Array.isArray(options.push_axis) ? new THREE.Vector3(...options.push_axis).normalize() : null;
    let center = Array.isArray(options.top_center_m) ? new THREE.Vector3(...options.top_center_m) : null;
    if (!axis || !center) {
      const home = this.HomeTipAndFlexion(options.finger);
      if (!home) return;
      axis = axis || home.direction;
      center = center || home.tip.clone().addScaledVector(axis, options.offset_m);
    }
    const width = 2 * options.half_width_m;
    const travel = options.travel_m;
    this.buttonGeometry = { center, axis, width, travel };
    this.button.position.copy(center);
    this.button.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), axis.clone().negate());
    // Local +z is the top face normal; the cap is pushed along -z, the base lies below.
    this.buttonCap.scale.set(width, width, 0.004);
    this.buttonCap.position.z = -0.002;
    this.buttonBase.scale.set(width * 1.35, width * 1.35, travel + 0.006);
    this.buttonBase.position.z = -(travel + 0.004) / 2 - 0.004;
    // Beside the button, away from the finger labels at the tips above it.
    this.buttonLabel.position.set(width * 0.9, 0, -travel);
    this.button.visible = true;
    this.dirty = true;
  }

  /** Home tip (all joints 0 clamped into limits) and its flexion direction, frame R. */
  HomeTipAndFlexion(fingerName) {
    const tip = this.TipLink(fingerName);
    if (!tip) return null;
    const joints = [];
    for (let node = tip.parent; node && node !== this.robot; node = node.parent) {
      if (node.isURDFJoint && node.jointType !== 'fixed' && !node.isURDFMimicJoint) joints.unshift(node);
    }
    const saved = Object.fromEntries(Object.entries(this.robot.joints).map(([n, j]) => [n, [...j.jointValue]]));
    const TipNow = () => {
      this.robot.updateMatrixWorld(true);
      return this.robot.worldToLocal(tip.getWorldPosition(new THREE.Vector3()));
    };
    for (const joint of Object.values(this.robot.joints)) if (joint.jointType !== 'fixed') joint.setJointValue(0);
    const home = TipNow();
    const step = 1e-3;
    joints.slice(joints.length > 1 ? 1 : 0).forEach((joint) => joint.setJointValue(joint.jointValue[0] + step));
    const delta = TipNow().sub(home);
    for (const [name, value] of Object.entries(saved)) if (value.length) this.robot.joints[name].setJointValue(...value);
    this.robot.updateMatrixWorld(true);
    const direction = delta.length() < 1e-9 ? new THREE.Vector3(0, 0, -1) : delta.normalize();
    return { tip: home, direction };
  }

  /** Shows the /scene button (pressed, by, depression_m) and pinch state. */
  SetScene(scene) {
    const button = scene.button;
    if (button) {
      if (!this.buttonGeometry && this.robot) this.PlaceButton();
      const travel = this.buttonGeometry ? this.buttonGeometry.travel : 0.008;
      const depth = Math.max(0, Math.min(button.depression_m ?? 0, travel));
      this.buttonCap.position.z = -0.002 - depth;
      this.buttonCap.material.color.setHex(button.pressed ? 0x3ecf8e : 0x8a94a3);
      this.buttonCap.material.emissive.setHex(button.pressed ? 0x1d6b48 : 0x000000);
      this.buttonLabel.element.textContent = button.pressed ? `button: pressed${button.by ? ` by ${button.by}` : ''}` : 'button';
      this.buttonLabel.element.className = `finger-label${button.pressed ? ' held' : ''}`;
    }
    if (scene.pinch) this.pinch = scene.pinch;
    this.dirty = true;
  }

  /** Dashed line between the two pinch fingertips, coloured when the pinch is closed. */
  UpdatePinch() {
    const thumb = this.TipLink(this.pinchFingers[0]);
    const index = this.TipLink(this.pinchFingers[1]);
    if (!thumb || !index || this.pinch.distance_m == null || this.pinch.distance_m < 0) {
      this.pinchLine.visible = false;
      this.pinchLabel.visible = false;
      return;
    }
    const a = thumb.getWorldPosition(new THREE.Vector3());
    const b = index.getWorldPosition(new THREE.Vector3());
    this.pinchLine.geometry.setFromPoints([a, b]);
    this.pinchLine.computeLineDistances();
    this.pinchLine.material.color.setHex(this.pinch.closed ? 0x3ecf8e : 0x8b95a3);
    this.pinchLine.visible = true;
    // The distance is in the readout; in the view the label only marks a closed pinch
    // (an open one's label sat on the finger labels).
    this.pinchLabel.position.copy(a).lerp(b, 0.5);
    this.pinchLabel.visible = this.pinch.closed;
    const mm = (this.pinch.distance_m * 1000).toFixed(1);
    this.pinchLabel.element.textContent = this.pinch.closed ? `pinch: closed ${mm} mm` : `pinch ${mm} mm`;
    this.pinchLabel.element.className = `finger-label${this.pinch.closed ? ' held' : ''}`;
  }

  TipLink(name) {
    const finger = this.fingers.find((f) => f.name === name);
    return finger && this.robot ? this.robot.links[finger.tip_link] : null;
  }
}
