// The 3D view: the robot hand from the server's URDF, drawn at the joint states the
// server sends, with finger targets, finger state colours and labels, and the virtual
// button and the pinch drawn from the geometry every /scene message carries
// (DESIGN.md §7 /hand/joint_states, /status, /scene; server/app/pipeline.h SceneMsg).
// The view computes no scene geometry of its own: the server owns it.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';
import URDFLoader from 'urdf-loader';

const kStateColours = { held: 0xf5b942, lost: 0xff5d5d, clamped: 0xc77dff };
const kFingerHues = { thumb: 0x4ea1ff, index: 0x3ecf8e, middle: 0xf5b942, ring: 0xff7ab8 };
const kFilesPrefix = '/api/v1/robot/files/';
const kCapThicknessM = 0.004;

/**
 * Loads OBJ meshes with three's OBJLoader, glTF/GLB with its GLTFLoader (their own
 * materials kept), STL and DAE with urdf-loader's default.
 */
function loadMesh(loader, path, manager, material, done) {
  if (/\.(glb|gltf)$/i.test(path)) {
    new GLTFLoader(manager).load(path, (gltf) => done(gltf.scene), undefined, (error) => done(null, error));
    return;
  }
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

/** A unit cylinder whose axis is local z (three's own is y), for the round button. */
function zCylinder() {
  return new THREE.CylinderGeometry(1, 1, 1, 48).rotateX(Math.PI / 2);
}

function isVector3(value) {
  return Array.isArray(value) && value.length === 3 && value.every(Number.isFinite);
}

/**
 * The hand view. Public: loadRobot, applyJointState, setFingerStatus, setScene; the
 * three.js objects (scene, camera, renderer, root, robot, button) for whoever inspects
 * them (buttonCap: the part that travels). Events: 'ready' once the robot is loaded.
 */
export class HandView extends EventTarget {
  constructor(container) {
    super();
    this.container = container;
    this.robot = null;
    this.fingers = [];        // [{name, tip_link, tip_offset_m}]
    this.fingerState = {};    // name -> 'ok'|'held'|'lost'|'clamped'
    this.targets = {};        // name -> Mesh
    this.geometry = null;     // the last /scene geometry (server/app/pipeline.h SceneGeometryJson)
    this.lastJointState = null;  // the last /hand/joint_states message applied or waiting for the robot
    this.appliedCount = 0;    // joint state messages applied to the robot
    this._fingerLinks = {};   // name -> [URDFLink]
    this._labels = {};        // name -> CSS2DObject
    this._reachLines = {};    // name -> Line (target -> clamped tip)
    this._geometryKey = '';
    this._initScene();
  }

  _initScene() {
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
    this._labelRenderer = new CSS2DRenderer();
    this._labelRenderer.setSize(width, height);
    Object.assign(this._labelRenderer.domElement.style, { position: 'absolute', top: '0', left: '0', pointerEvents: 'none' });
    this.container.appendChild(this._labelRenderer.domElement);

    this.scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x1a1d22, 0.9));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(0.5, 1.0, 0.6);
    this.scene.add(key);
    const fill = new THREE.DirectionalLight(0x9fb8ff, 0.6);
    fill.position.set(-0.6, 0.3, -0.4);
    this.scene.add(fill);
    this._grid = new THREE.GridHelper(0.6, 24, 0x3a4452, 0x232a33);
    this.scene.add(this._grid);

    // Robot palm frame R (URDF: z up) shown in three.js (y up).
    this.root = new THREE.Group();
    this.root.rotation.x = -Math.PI / 2;
    this.scene.add(this.root);
    this.root.add(new THREE.AxesHelper(0.04));

    this._controls = new OrbitControls(this.camera, this.renderer.domElement);
    this._controls.target.set(0, 0.08, 0);
    this._controls.enableDamping = true;
    this._controls.update();

    this._buildSceneObjects();
    new ResizeObserver(() => this._resize()).observe(this.container);
    // Render on demand, at most ~30 Hz: software GL in CI and on shared machines is slow.
    this._dirty = true;
    this._lastRender = 0;
    this._controls.addEventListener('change', () => { this._dirty = true; });
    const loop = (now) => {
      requestAnimationFrame(loop);
      if (this._controls.update()) this._dirty = true;
      if (!this._dirty || now - this._lastRender < 30) return;
      this._dirty = false;
      this._lastRender = now;
      this._updatePinch();
      this.renderer.render(this.scene, this.camera);
      this._labelRenderer.render(this.scene, this.camera);
    };
    requestAnimationFrame(loop);
  }

  _resize() {
    const width = this.container.clientWidth;
    const height = this.container.clientHeight;
    if (!width || !height) return;
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.renderer.setSize(width, height);
    this._labelRenderer.setSize(width, height);
    this._dirty = true;
  }

  /** Virtual button (a base and a round cap that travels) and the pinch line, in frame R. */
  _buildSceneObjects() {
    // Origin: the top face centre at rest; local +z: out of the button (-push_axis).
    this.button = new THREE.Group();
    this.button.name = 'button';
    this._buttonBase = new THREE.Mesh(zCylinder(), new THREE.MeshStandardMaterial({ color: 0x2b323c, roughness: 0.7 }));
    this.buttonCap = new THREE.Mesh(zCylinder(),
      new THREE.MeshStandardMaterial({ color: 0x8a94a3, roughness: 0.4, emissive: 0x000000 }));
    this.button.add(this._buttonBase, this.buttonCap);
    this.button.visible = false;
    this.root.add(this.button);
    this._buttonLabel = this._makeLabel('button');
    this.button.add(this._buttonLabel);

    const lineGeometry = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
    this._pinchLine = new THREE.Line(lineGeometry, new THREE.LineDashedMaterial({ color: 0x8b95a3, dashSize: 0.004, gapSize: 0.003 }));
    this._pinchLine.visible = false;
    this.scene.add(this._pinchLine);
    this._pinchLabel = this._makeLabel('pinch');
    this.scene.add(this._pinchLabel);
    this._pinchLabel.visible = false;
    this._pinch = { closed: false, distance_m: null };
  }

  _makeLabel(text) {
    const element = document.createElement('div');
    element.className = 'finger-label';
    element.textContent = text;
    return new CSS2DObject(element);
  }

  /** Loads the URDF from `url`; mesh paths resolve under /api/v1/robot/files/. */
  async loadRobot(url, fingers) {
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
        loadMesh(loader, resolved, mgr, material, done);
      };
      let robot = null;
      let loads = 0;
      manager.onStart = () => { loads += 1; };
      manager.onLoad = () => { if (robot) this._onRobotReady(robot, resolve); };
      robot = loader.parse(text, '');
      this.root.add(robot);
      // A URDF without meshes starts no loads, so manager.onLoad never fires.
      if (!loads) setTimeout(() => this._onRobotReady(robot, resolve), 0);
    });
  }

  _onRobotReady(robot, resolve) {
    if (this.robot) return;
    this.robot = robot;
    this._setupFingers();
    // Until a joint state arrives, the pose the server placed the scene from (never zeros).
    if (this.lastJointState) this.applyJointState(this.lastJointState);
    else if (this.geometry) this._applyPose(this.geometry.home);
    this._frame();
    this.dispatchEvent(new Event('ready'));
    resolve(robot);
  }

  _setupFingers() {
    for (const finger of this.fingers) {
      const tip = this.robot.links[finger.tip_link];
      if (!tip) continue;
      this._fingerLinks[finger.name] = this._chainLinks(tip);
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
      this._reachLines[finger.name] = reach;
      const label = this._makeLabel(finger.name);
      label.position.set(0, 0, 0.012);
      tip.add(label);
      this._labels[finger.name] = label;
      for (const link of this._fingerLinks[finger.name]) {
        link.traverse((child) => {
          if (child.isMesh && child.material) child.material = child.material.clone();
        });
      }
    }
  }

  /** Links from the tip up to (not including) the first link that branches. */
  _chainLinks(tip) {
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
  _frame() {
    this.scene.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(this.robot);
    if (box.isEmpty()) return;
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    this._grid.position.y = box.min.y - 0.002;
    this.lookAt(center, size * 1.25);
  }

  /** Turns the camera to `center` (three.js world, m) from `distance` (m) along `direction`. */
  lookAt(center, distance, direction = new THREE.Vector3(0.75, 0.55, 0.95)) {
    this._controls.target.copy(center);
    this.camera.position.copy(center).addScaledVector(direction.clone().normalize(), distance);
    this.camera.near = distance / 125;
    this.camera.far = distance * 40;
    this.camera.updateProjectionMatrix();
    this._controls.update();
    this._dirty = true;
  }

  /**
   * Applies a /hand/joint_states message by joint name. Mimic joints follow their source
   * as the URDF says (urdf-loader applies the rule), whether or not the message lists them.
   * Before the robot is loaded the message is kept and applied once it is.
   */
  applyJointState(msg) {
    if (!msg || !Array.isArray(msg.name) || !Array.isArray(msg.position)) return;
    this.lastJointState = msg;
    if (!this.robot) return;
    this._applyPose(msg);
    this.appliedCount += 1;
  }

  /** Sets the independent joints of {name: [...], position: [...]}. */
  _applyPose(pose) {
    if (!pose || !Array.isArray(pose.name) || !Array.isArray(pose.position)) return;
    pose.name.forEach((name, i) => {
      const joint = this.robot.joints[name];
      const value = pose.position[i];
      if (joint && !joint.isURDFMimicJoint && typeof value === 'number') joint.setJointValue(value);
    });
    this._dirty = true;
  }

  /** Colours and labels fingers from /status fingers ({name: {state, ...}}); shows targets. */
  setFingerStatus(fingers) {
    const names = { tracked: 'ok', out_of_workspace: 'clamped', held: 'held', lost: 'lost' };
    for (const finger of this.fingers) {
      const info = fingers[finger.name];
      if (!info) continue;
      let state = names[info.state] || 'ok';
      if (!info.state && info.out_of_workspace) state = 'clamped';
      this._setFingerState(finger.name, state, info);
      this._setTarget(finger.name, state, info.target_in_palm_m, info.tip_in_palm_m);
    }
  }

  /**
   * Places a finger's target point (frame R = the URDF root, where /status gives it),
   * coloured by state; hidden until initialized (no target sent). Clamped: a line to
   * the commanded tip.
   */
  _setTarget(name, state, target, tip) {
    const marker = this.targets[name];
    const reach = this._reachLines[name];
    if (!marker) return;
    const valid = isVector3(target);
    if (marker.visible !== valid) this._dirty = true;
    marker.visible = valid;
    reach.visible = false;
    if (!valid) return;
    marker.position.set(target[0], target[1], target[2]);
    marker.material.color.setHex(kStateColours[state] || kFingerHues[name] || 0x4ea1ff);
    if (state === 'clamped' && isVector3(tip)) {
      reach.geometry.setFromPoints([marker.position, new THREE.Vector3(tip[0], tip[1], tip[2])]);
      reach.visible = true;
    }
    this._dirty = true;
  }

  _setFingerState(name, state, info = {}) {
    const clampMm = state === 'clamped' && typeof info.clamp_distance_m === 'number'
      ? ` (${(info.clamp_distance_m * 1000).toFixed(1)} mm)` : '';
    const label = this._labels[name];
    if (label && state === 'clamped') label.element.textContent = `${name}: out of workspace${clampMm}`;
    if (this.fingerState[name] === state) return;
    this._dirty = true;
    this.fingerState[name] = state;
    const colour = kStateColours[state];
    for (const link of this._fingerLinks[name] || []) {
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

  /** Asks for a redraw on the next animation frame (for components drawing under root). */
  invalidate() {
    this._dirty = true;
  }

  /** Shows a /scene message: its geometry, the button (pressed, by, depression_m), the pinch. */
  setScene(scene) {
    if (scene.geometry) this._setGeometry(scene.geometry);
    const button = scene.button;
    if (button && this.geometry) {
      const travel = this.geometry.button.travel_m;
      const depth = Math.max(0, Math.min(button.depression_m ?? 0, travel));
      this.buttonCap.position.z = -kCapThicknessM / 2 - depth;
      this.buttonCap.material.color.setHex(button.pressed ? 0x3ecf8e : 0x8a94a3);
      this.buttonCap.material.emissive.setHex(button.pressed ? 0x1d6b48 : 0x000000);
      this._buttonLabel.element.textContent = button.pressed ? `button: pressed${button.by ? ` by ${button.by}` : ''}` : 'button';
      this._buttonLabel.element.className = `finger-label${button.pressed ? ' held' : ''}`;
    }
    if (scene.pinch) this._pinch = scene.pinch;
    this._dirty = true;
  }

  /** Takes the server's scene geometry (re-placed only when it changed). */
  _setGeometry(geometry) {
    const key = JSON.stringify(geometry);
    if (key === this._geometryKey) return;
    const button = geometry.button;
    if (!button || !isVector3(button.top_center_m) || !isVector3(button.push_axis)) return;
    const first = !this.geometry;
    this._geometryKey = key;
    this.geometry = geometry;
    if (first && this.robot && !this.lastJointState) this._applyPose(geometry.home);
    this._placeButton();
  }

  /** Poses the button where the geometry says: top face centre, push axis, radius, travel. */
  _placeButton() {
    const { top_center_m: center, push_axis: axis, half_width_m: radius, travel_m: travel } = this.geometry.button;
    this.button.position.set(center[0], center[1], center[2]);
    const out = new THREE.Vector3(axis[0], axis[1], axis[2]).normalize().negate();
    this.button.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), out);
    // Local +z is the top face normal; the cap is pushed along -z, the base lies below.
    this.buttonCap.scale.set(radius, radius, kCapThicknessM);
    this.buttonCap.position.z = -kCapThicknessM / 2;
    this._buttonBase.scale.set(radius * 1.35, radius * 1.35, travel + 0.006);
    this._buttonBase.position.z = -(travel + 0.004) / 2 - kCapThicknessM;
    // Beside the button, away from the finger labels at the tips above it.
    this._buttonLabel.position.set(radius * 1.8, 0, -travel);
    this.button.visible = true;
    this._dirty = true;
  }

  /** Dashed line between the two pinch fingertips, coloured when the pinch is closed. */
  _updatePinch() {
    const fingers = this.geometry && this.geometry.pinch && this.geometry.pinch.fingers;
    const pa = fingers && this.tipPoint(fingers[0]);
    const pb = fingers && this.tipPoint(fingers[1]);
    if (!pa || !pb || this._pinch.distance_m == null || this._pinch.distance_m < 0) {
      this._pinchLine.visible = false;
      this._pinchLabel.visible = false;
      return;
    }
    this._pinchLine.geometry.setFromPoints([pa, pb]);
    this._pinchLine.computeLineDistances();
    this._pinchLine.material.color.setHex(this._pinch.closed ? 0x3ecf8e : 0x8b95a3);
    this._pinchLine.visible = true;
    // The distance is in the readout; in the view the label only marks a closed pinch
    // (an open one's label sat on the finger labels).
    this._pinchLabel.position.copy(pa).lerp(pb, 0.5);
    this._pinchLabel.visible = this._pinch.closed;
    const mm = (this._pinch.distance_m * 1000).toFixed(1);
    this._pinchLabel.element.textContent = this._pinch.closed ? `pinch: closed ${mm} mm` : `pinch ${mm} mm`;
    this._pinchLabel.element.className = `finger-label${this._pinch.closed ? ' held' : ''}`;
  }

  /** The URDF link object of finger `name`'s tip, or null. */
  tipLink(name) {
    const finger = this.fingers.find((f) => f.name === name);
    return finger && this.robot ? this.robot.links[finger.tip_link] || null : null;
  }

  /** Finger `name`'s fingertip point (its tip link's origin plus tip_offset_m), world frame, or null. */
  tipPoint(name) {
    const link = this.tipLink(name);
    if (!link) return null;
    const finger = this.fingers.find((f) => f.name === name);
    const offset = finger.tip_offset_m || [0, 0, 0];
    link.updateWorldMatrix(true, false);
    return link.localToWorld(new THREE.Vector3(offset[0], offset[1], offset[2]));
  }
}
