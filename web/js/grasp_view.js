// Scene objects, contacts and grasp quality in the hand view, drawn from /scene
// (server/app/pipeline.h SceneGeometryJson's "objects"; grasp_monitor.h GraspStateJson's
// "contacts", "squeeze_m", "quality"). The server computes everything; this only draws.
import * as THREE from 'three';
import { CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';

const kNormalLengthM = 0.02;
const kConeHeightM = 0.015;  // a friction cone's height along its normal
const kConeEdges = 8;        // grasp/grasp_quality.h QualityOptions::cone_edges
const kClosureColour = 0x3ecf8e;
const kOpenColour = 0xf5b942;
const kObjectColour = 0x8a94a3;
const kFreshFrames = 3;  // a quality older than this many frames is labelled with its age

function isVector3(value) {
  return Array.isArray(value) && value.length === 3 && value.every(Number.isFinite);
}

/** The three.js geometry of one placed object (object frame; cylinders along local z). */
function objectGeometry(object) {
  switch (object.shape) {
    case 'sphere': return new THREE.SphereGeometry(object.radius_m, 32, 16);
    case 'box': return new THREE.BoxGeometry(...object.size_m);
    case 'cylinder':
      return new THREE.CylinderGeometry(object.radius_m, object.radius_m, object.length_m, 40).rotateX(Math.PI / 2);
    default: return null;  // meshes: drawn as their bounding sphere is not honest, so not drawn
  }
}

/** How far above its origin an object's label goes (m): just over its top. */
function labelHeight(object) {
  if (object.shape === 'box' && isVector3(object.size_m)) return Math.max(...object.size_m) * 0.5 + 0.012;
  if (object.shape === 'cylinder') return Math.max(object.radius_m, object.length_m * 0.5) + 0.012;
  return (Number(object.radius_m) || 0.02) + 0.012;
}

/**
 * The edge directions of a contact's friction cone as the quality linearises it
 * (grasp/grasp_quality.cpp ContactWrenches, the same tangents): the finger pushes along
 * -normal + mu (cos a t1 + sin a t2), a = 2 pi k / 8, into the object.
 */
function coneEdges(normal, mu) {
  const push = normal.clone().negate();
  const helper = Math.abs(push.x) < 0.9 ? new THREE.Vector3(1, 0, 0) : new THREE.Vector3(0, 1, 0);
  const t1 = push.clone().cross(helper).normalize();
  const t2 = push.clone().cross(t1);
  const edges = [];
  for (let k = 0; k < kConeEdges; k += 1) {
    const angle = (2 * Math.PI * k) / kConeEdges;
    edges.push(push.clone().addScaledVector(t1, mu * Math.cos(angle)).addScaledVector(t2, mu * Math.sin(angle)));
  }
  return edges;
}

/**
 * One contact's friction cone, apex at the contact, opening into the object (seen through
 * it): its 8 edges, their rim and translucent faces; a frictionless contact is one line.
 */
function makeCone(apex, normal, mu, colour) {
  const group = new THREE.Group();
  group.userData = { halfAngle: Math.atan(mu), mu, edges: mu > 0 ? kConeEdges : 1 };
  if (!(mu > 0)) {
    const line = new THREE.BufferGeometry().setFromPoints([apex, apex.clone().addScaledVector(normal, -kConeHeightM)]);
    group.add(new THREE.Line(line, new THREE.LineBasicMaterial({ color: colour })));
    return group;
  }
  const ends = coneEdges(normal, mu).map((e) => apex.clone().addScaledVector(e, kConeHeightM));
  const lines = [];
  const faces = [];
  ends.forEach((end, k) => {
    const next = ends[(k + 1) % ends.length];
    lines.push(apex, end, end, next);
    faces.push(apex, end, next);
  });
  const edges = new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(lines),
    new THREE.LineBasicMaterial({ color: colour, transparent: true, opacity: 0.9 }));
  edges.name = 'edges';
  const surface = new THREE.Mesh(new THREE.BufferGeometry().setFromPoints(faces),
    new THREE.MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.18, side: THREE.DoubleSide, depthWrite: false }));
  group.add(edges, surface);
  return group;
}

function disposeTree(object) {
  object.traverse((child) => {
    child.geometry?.dispose();
    child.material?.dispose();
  });
}

/**
 * Objects, contact points with their normals, friction cones (on request) and one quality
 * label per object, under the hand view's palm-frame root. Public: setScene(msg),
 * showCones(bool), frameObjects(direction); `objects`, `contacts`, `cones` (groups; a
 * cone's userData has halfAngle (rad), mu, edges), `quality` (the last quality array) for
 * whoever inspects them.
 */
export class GraspView {
  constructor(handView) {
    this._view = handView;
    this.objects = new THREE.Group();
    this.contacts = new THREE.Group();
    this.cones = new THREE.Group();
    this.cones.visible = false;
    this.quality = [];
    this._labels = [];
    this._placed = [];
    this._lastScene = null;
    handView.root.add(this.objects, this.contacts, this.cones);
    this._objectsKey = '';
  }

  /** Shows (or hides) each contact's friction cone from the next /scene on. */
  showCones(on) {
    this.cones.visible = !!on;
    if (this._lastScene) this.setScene(this._lastScene);
  }

  /**
   * Turns the hand view's camera to the objects from `direction` (three.js world axes, y up;
   * by default from the fingertips' side, a little above), close enough that the contacts
   * show; false when no object is drawn.
   */
  frameObjects(direction = new THREE.Vector3(1, 0.25, 0.35)) {
    if (this.objects.children.length === 0) return false;
    this._view.scene.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(this.objects);
    this._view.lookAt(box.getCenter(new THREE.Vector3()), box.getSize(new THREE.Vector3()).length() * 2.8, direction);
    return true;
  }

  /** Shows a /scene message's objects, contacts and quality (nothing when it has no objects). */
  setScene(scene) {
    this._lastScene = scene;
    const objects = (scene.geometry && Array.isArray(scene.geometry.objects)) ? scene.geometry.objects : [];
    this._setObjects(objects);
    this.quality = Array.isArray(scene.quality) ? scene.quality : [];
    const closure = objects.map((_, i) => this.quality.some((q) => q.object === i && q.force_closure));
    const contacts = Array.isArray(scene.contacts) ? scene.contacts : [];
    this._setContacts(contacts, closure);
    this.objects.children.forEach((mesh) => {
      mesh.material.color.setHex(closure[mesh.userData.index] ? kClosureColour : kObjectColour);
    });
    this._setLabels(objects, scene.squeeze_m || {}, Number(scene.quality_age) || 0);
    this._view.invalidate();
  }

  _setObjects(objects) {
    const key = JSON.stringify(objects);
    if (key === this._objectsKey) return;
    this._objectsKey = key;
    this._placed = objects;
    for (const mesh of this.objects.children) disposeTree(mesh);
    this.objects.clear();
    for (const label of this._labels) label.parent?.remove(label);
    this._labels = objects.map((object) => {
      const element = document.createElement('div');
      element.className = 'finger-label';
      const label = new CSS2DObject(element);
      label.visible = false;
      if (object.pose && isVector3(object.pose.position_m)) {
        const [x, y, z] = object.pose.position_m;
        label.position.set(x, y, z + labelHeight(object));
      }
      this._view.root.add(label);
      return label;
    });
    objects.forEach((object, index) => {
      const geometry = objectGeometry(object);
      if (!geometry || !object.pose) return;
      const material = new THREE.MeshPhongMaterial({ color: kObjectColour, transparent: true, opacity: 0.55, depthWrite: false });
      const mesh = new THREE.Mesh(geometry, material);
      const [x, y, z] = object.pose.position_m;
      const [qx, qy, qz, qw] = object.pose.quaternion_xyzw;
      mesh.position.set(x, y, z);
      mesh.quaternion.set(qx, qy, qz, qw);
      mesh.name = object.name;
      mesh.userData.index = index;
      this.objects.add(mesh);
    });
  }

  /**
   * One label per object: force closure, epsilon, contacts (and the squeeze on the held one);
   * a quality the server's quality thread computed `age` frames ago says so.
   */
  _setLabels(objects, squeeze, age) {
    const quality = objects.map((_, i) => this.quality.find((q) => q.object === i));
    let held = -1;
    quality.forEach((q, i) => { if (q && q.contacts > 0 && (held < 0 || q.contacts > quality[held].contacts)) held = i; });
    const squeezeText = Object.entries(squeeze).filter(([, m]) => m > 0)
      .map(([finger, m]) => `${finger} ${(m * 1000).toFixed(1)} mm`).join(', ');
    this._labels.forEach((label, i) => {
      const q = quality[i];
      label.visible = !!q;
      if (!q) return;
      const name = objects.length > 1 ? `${objects[i].name}: ` : '';
      const extra = (i === held && squeezeText ? ` · squeeze ${squeezeText}` : '') +
        (age > kFreshFrames ? ` · ${age} frames old` : '');
      label.element.textContent = `${name}${q.force_closure ? 'force closure' : 'no force closure'}` +
        ` · ε ${Number(q.epsilon).toFixed(3)} · ${q.contacts} contacts${extra}`;
      label.element.className = `finger-label grasp-label${q.force_closure ? '' : ' held'}`;
    });
  }

  _setContacts(contacts, closure) {
    for (const child of this.contacts.children) child.dispose?.();
    this.contacts.clear();
    for (const cone of this.cones.children) disposeTree(cone);
    this.cones.clear();
    for (const c of contacts) {
      if (!isVector3(c.point_m) || !isVector3(c.normal)) continue;
      const colour = closure[c.object] ? kClosureColour : kOpenColour;
      const origin = new THREE.Vector3(...c.point_m);
      const normal = new THREE.Vector3(...c.normal).normalize();
      const arrow = new THREE.ArrowHelper(normal, origin, kNormalLengthM, colour, 0.005, 0.003);
      arrow.name = c.link;
      this.contacts.add(arrow);
      if (!this.cones.visible) continue;
      const object = this._placed[c.object];
      const mu = object && Number.isFinite(object.friction) ? Math.max(0, object.friction) : 0;
      const cone = makeCone(origin, normal, mu, colour);
      cone.name = `cone:${c.link}`;
      this.cones.add(cone);
    }
  }
}
