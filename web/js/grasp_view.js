// Scene objects, contacts and grasp quality in the hand view, drawn from /scene
// (server/app/pipeline.h SceneGeometryJson's "objects"; grasp_monitor.h GraspStateJson's
// "contacts", "squeeze_m", "quality"). The server computes everything; this only draws.
import * as THREE from 'three';
import { CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';

const kNormalLengthM = 0.02;
const kClosureColour = 0x3ecf8e;
const kOpenColour = 0xf5b942;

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

/**
 * Objects, contact points with their normals and the quality label, under the hand view's
 * palm-frame root. Public: setScene(msg), showCones(bool); `objects`, `contacts` (groups),
 * `quality` (the last quality array) for whoever inspects them.
 */
export class GraspView {
  constructor(handView) {
    this._view = handView;
    this.objects = new THREE.Group();
    this.contacts = new THREE.Group();
    this.quality = [];
    handView.root.add(this.objects, this.contacts);
    const element = document.createElement('div');
    element.className = 'finger-label';
    this._label = new CSS2DObject(element);
    this._label.visible = false;
    handView.root.add(this._label);
    this._objectsKey = '';
  }

  /** Shows a /scene message's objects, contacts and quality (nothing when it has no objects). */
  setScene(scene) {
    const objects = (scene.geometry && Array.isArray(scene.geometry.objects)) ? scene.geometry.objects : [];
    this._setObjects(objects);
    this.quality = Array.isArray(scene.quality) ? scene.quality : [];
    const closure = this.quality.some((q) => q.force_closure);
    this._setContacts(Array.isArray(scene.contacts) ? scene.contacts : [], closure);
    for (const mesh of this.objects.children) {
      mesh.material.color.setHex(closure ? kClosureColour : 0x8a94a3);
    }
    const first = this.quality[0];
    this._label.visible = !!first && objects.length > 0;
    if (first && objects[0] && isVector3(objects[0].pose.position_m)) {
      const p = objects[0].pose.position_m;
      this._label.position.set(p[0], p[1], p[2] + 0.04);
      const squeeze = Object.entries(scene.squeeze_m || {}).filter(([, m]) => m > 0)
        .map(([finger, m]) => `${finger} ${(m * 1000).toFixed(1)} mm`).join(', ');
      this._label.element.textContent = `${first.force_closure ? 'force closure' : 'no force closure'}` +
        ` · ε ${first.epsilon.toFixed(3)} · ${first.contacts} contacts${squeeze ? ` · squeeze ${squeeze}` : ''}`;
      this._label.element.className = `finger-label${first.force_closure ? '' : ' held'}`;
    }
    this._view.invalidate();
  }

  _setObjects(objects) {
    const key = JSON.stringify(objects);
    if (key === this._objectsKey) return;
    this._objectsKey = key;
    for (const mesh of this.objects.children) mesh.geometry.dispose();
    this.objects.clear();
    for (const object of objects) {
      const geometry = objectGeometry(object);
      if (!geometry || !object.pose) continue;
      const material = new THREE.MeshPhongMaterial({ color: 0x8a94a3, transparent: true, opacity: 0.55 });
      const mesh = new THREE.Mesh(geometry, material);
      const [x, y, z] = object.pose.position_m;
      const [qx, qy, qz, qw] = object.pose.quaternion_xyzw;
      mesh.position.set(x, y, z);
      mesh.quaternion.set(qx, qy, qz, qw);
      mesh.name = object.name;
      this.objects.add(mesh);
    }
  }

  _setContacts(contacts, closure) {
    for (const child of this.contacts.children) child.dispose?.();
    this.contacts.clear();
    const colour = closure ? kClosureColour : kOpenColour;
    for (const c of contacts) {
      if (!isVector3(c.point_m) || !isVector3(c.normal)) continue;
      const origin = new THREE.Vector3(...c.point_m);
      const arrow = new THREE.ArrowHelper(new THREE.Vector3(...c.normal).normalize(), origin, kNormalLengthM, colour, 0.005, 0.003);
      arrow.name = c.link;
      this.contacts.add(arrow);
    }
  }
}
