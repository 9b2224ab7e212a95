// What the 3-D views (Block Stacking, Open Drawer) share: a three.js renderer under an orbit
// camera, picking by ray, and the plan drawn as the hand's path (blue), the object's path
// (orange) and one dot per plan token coloured by attention. The world is z-up, metres.

import * as THREE from "./vendor/three/three.module.js";
import { OrbitControls } from "./vendor/three/OrbitControls.js";

export const BLUE = 0x2f6fdf, ORANGE = 0xe67e22, GREEN = 0x1f9d55, RED = 0xc0392b, GREY = 0x59627a;

export class View3d {
  // `eye` and `target` place the camera; `objectOf(state)` is where a plan state puts the object.
  constructor(canvas, eye, target, objectOf) {
    this.canvas = canvas;
    this.objectOf = objectOf;
    // No MSAA: under SwiftShader (no GPU) antialiasing alone held the view at 30 fps.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setSize(canvas.width, canvas.height, false);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f6fa);
    this.camera = new THREE.PerspectiveCamera(40, canvas.width / canvas.height, 0.01, 20);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(...eye);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(...target);
    this.controls.update();
    this.controls.addEventListener("change", () => this.draw());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(0.4, -0.6, 1.2);
    this.scene.add(sun);
    this.raycaster = new THREE.Raycaster();
    this.fixed = new THREE.Group();
    this.dynamic = new THREE.Group();
    this.scene.add(this.fixed, this.dynamic);
  }

  // The plan's group, made anew with each episode's moving meshes (call from their builder).
  resetPlan() {
    this.planGroup = new THREE.Group();
    this.planKey = null;
    this.planOf = null;
    this.tokensOf = null;
    this.dots = [];
    this.dot = new THREE.SphereGeometry(1, 10, 8);
    this.ring = new THREE.Mesh(new THREE.TorusGeometry(0.02, 0.003, 6, 24), new THREE.MeshBasicMaterial({ color: BLUE }));
    this.dynamic.add(this.planGroup, this.ring);
  }

  // The plan of frame `f`: rebuilt only when it changes, its dots recoloured by `att` (per-token
  // 0…1 or null) through `heat`, and a ring on the matched state's hand.
  updatePlan(f, att, heat) {
    // Live frames share their plan's arrays until it changes; a loaded episode's frames each
    // have their own copy, compared by value.
    if (f.plan !== this.planOf || f.tokens !== this.tokensOf) {
      const key = JSON.stringify([f.plan, f.tokens]);
      if (key !== this.planKey) this.buildPlan(f);
      this.planKey = key;
      this.planOf = f.plan;
      this.tokensOf = f.tokens;
    }
    this.dots.forEach((m, i) => {
      const a = att ? att[i] ?? 0 : null;
      m.material.color.set(a === null ? ORANGE : new THREE.Color(heat(a)));
      m.scale.setScalar(a === null ? 0.005 : 0.004 + 0.008 * a);
    });
    const matched = f.plan[f.farthest];
    this.ring.visible = matched !== undefined;
    if (matched) this.ring.position.set(matched[0], matched[1], matched[2]);
  }

  buildPlan(f) {
    // The dots share one sphere geometry, kept across plans.
    disposeAll(this.planGroup, this.dot);
    const line = (pts, color) => {
      if (pts.length < 2) return;
      const g = new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(...p)));
      this.planGroup.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color })));
    };
    line(f.plan.map((p) => p.slice(0, 3)), BLUE);
    line(f.plan.map(this.objectOf), ORANGE);
    this.dots = f.tokens.map((t) => {
      const m = new THREE.Mesh(this.dot, new THREE.MeshBasicMaterial());
      m.position.set(t[0], t[1], t[2]);
      this.planGroup.add(m);
      return m;
    });
  }

  draw() { this.renderer.render(this.scene, this.camera); }

  ray(e) {
    const r = this.canvas.getBoundingClientRect();
    const p = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(p, this.camera);
    return this.raycaster;
  }

  // Where the mouse ray meets the horizontal plane at height `z`, or null.
  planePoint(e, z = 0) {
    const p = new THREE.Vector3();
    return this.ray(e).ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 0, 1), -z), p) ? [p.x, p.y, p.z] : null;
  }

  // Projects a world point to canvas pixels (tests click through this).
  toPixels(xyz) {
    const v = new THREE.Vector3(...xyz).project(this.camera);
    return [(v.x + 1) / 2 * this.canvas.width, (1 - v.y) / 2 * this.canvas.height];
  }
}

// Frees the GPU buffers of everything under `group` except the geometry `keep`, and empties it
// (disposing a shared geometry twice is harmless in three.js).
export function disposeAll(group, keep = null) {
  group.traverse((o) => {
    if (o.geometry !== keep) o.geometry?.dispose();
    o.material?.dispose();
  });
  group.clear();
}
