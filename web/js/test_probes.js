// Read-only probes of the hand view for the browser tests (tests/browser/), kept out of
// the view classes: getters and functions on the page's debug object (window.__bh4)
// that read the view's public state only when a test asks. Installing them costs
// nothing per message, so the page always installs them.
import * as THREE from 'three';

function toArray(vector) {
  return [vector.x, vector.y, vector.z];
}

/** A point of the three.js scene in the robot palm frame R (the URDF root link). */
function inPalm(hand, object, local = new THREE.Vector3()) {
  hand.scene.updateMatrixWorld(true);
  return hand.robot.worldToLocal(object.localToWorld(local.clone()));
}

/** Installs the hand view's probes on `debug`. */
export function installTestProbes(debug, hand) {
  Object.defineProperties(debug, {
    ready: { get: () => hand.robot !== null, enumerable: true },
    jointStateCount: { get: () => hand.appliedCount, enumerable: true },
    lastJointState: { get: () => debug.lastRaw['/hand/joint_states'], enumerable: true },
    fingerState: { get: () => ({ ...hand.fingerState }), enumerable: true },
    robot: {
      get: () => (hand.robot
        ? { name: hand.robot.robotName, joints: Object.keys(hand.robot.joints), links: Object.keys(hand.robot.links) }
        : null),
      enumerable: true,
    },
    /** The value of every joint the last joint state named, as the robot holds it now. */
    applied: {
      get: () => {
        const out = {};
        const msg = hand.lastJointState;
        if (!hand.robot || !msg) return out;
        for (const name of msg.name) {
          const joint = hand.robot.joints[name];
          if (joint && joint.jointValue.length) out[name] = joint.jointValue[0];
        }
        return out;
      },
      enumerable: true,
    },
  });

  /** Renders now and measures the drawn pixels: {width, height, drawn (fraction), greyVariance}. */
  debug.canvasCoverage = () => {
    hand.renderer.render(hand.scene, hand.camera);
    const gl = hand.renderer.getContext();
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
  };

  /** Per URDF link, the meshes its visuals loaded: {link: {meshes, vertices}}. */
  debug.meshStats = () => {
    const out = {};
    if (!hand.robot) return out;
    for (const [name, link] of Object.entries(hand.robot.links)) {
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
  };

  /** The target markers: {name: {visible, parentIsRobot, position (frame R), colour, state}}. */
  debug.targetMarkers = () => {
    const out = {};
    for (const [name, marker] of Object.entries(hand.targets)) {
      out[name] = {
        visible: marker.visible,
        parentIsRobot: marker.parent === hand.robot,
        position: marker.position.toArray(),
        colour: marker.material.color.getHex(),
        state: hand.fingerState[name] || null,
      };
    }
    return out;
  };

  /**
   * What the view draws, measured on the three.js objects, in the robot palm frame (m):
   * {button: {visible, top_center_m, push_axis, radius_m} | null, tips: {finger: [x,y,z]},
   * joints: {name: value}}. top_center_m is the button object's origin (the top face
   * centre at rest), push_axis its local -z, radius_m the cap's drawn radius.
   */
  debug.drawnScene = () => {
    if (!hand.robot) return null;
    const button = hand.button;
    const origin = inPalm(hand, button);
    const below = inPalm(hand, button, new THREE.Vector3(0, 0, -1));
    const capCentre = inPalm(hand, hand.buttonCap);
    const capRim = inPalm(hand, hand.buttonCap, new THREE.Vector3(1, 0, 0));
    const tips = {};
    for (const finger of hand.fingers) {
      const point = hand.tipPoint(finger.name);
      if (point) tips[finger.name] = toArray(hand.robot.worldToLocal(point));
    }
    const joints = {};
    for (const [name, joint] of Object.entries(hand.robot.joints)) {
      if (joint.jointValue.length) joints[name] = joint.jointValue[0];
    }
    return {
      button: hand.geometry ? {
        visible: button.visible,
        top_center_m: toArray(origin),
        push_axis: toArray(below.sub(origin).normalize()),
        radius_m: capRim.distanceTo(capCentre),
      } : null,
      tips,
      joints,
    };
  };
}
