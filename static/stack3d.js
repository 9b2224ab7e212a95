// The 3-D view of Block Stacking: table, blocks, gripper, goal markers and the
// plan (hand path and block path, plan tokens coloured by attention), drawn
// with three.js under an orbit camera. The world is z-up, metres.

import * as THREE from "./vendor/three/three.module.js";
import { OrbitControls } from "./vendor/three/OrbitControls.js";

const BLUE = 0x2f6fdf, ORANGE = 0xe67e22, GREEN = 0x1f9d55, RED = 0xc0392b, GREY = 0x59627a;

export class StackView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setSize(canvas.width, canvas.height, false);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f6fa);
    this.camera = new THREE.PerspectiveCamera(40, canvas.width / canvas.height, 0.01, 20);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-0.75, -0.6, 0.55);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0.0, 0.0, 0.1);
    this.controls.update();
    this.controls.addEventListener("change", () => this.draw());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(0.4, -0.6, 1.2);
    this.scene.add(sun);
    this.raycaster = new THREE.Raycaster();
    this.dynamic = new THREE.Group();
    this.fixed = new THREE.Group();
    this.layout = new THREE.Group();
    this.scene.add(this.fixed, this.dynamic, this.layout);
    this.blocks = [];
  }

  // The static parts of an episode: table and goal markers.
  setStatic(s) {
    disposeAll(this.fixed);
    this.half = s.half;
    const t = s.table_half;
    const table = new THREE.Mesh(new THREE.PlaneGeometry(2 * t, 2 * t), new THREE.MeshLambertMaterial({ color: 0xdfe3ea }));
    this.fixed.add(table);
    const grid = new THREE.GridHelper(2 * t, 24, 0xb8bfcc, 0xcdd2dc);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = 0.0005;
    this.fixed.add(grid);
    this.table = table;
    if (s.plinth) {
      // stack-train-plinth's fixed column under the training tower.
      const h = s.plinth.height;
      const column = new THREE.Mesh(new THREE.BoxGeometry(2 * s.half, 2 * s.half, h), new THREE.MeshLambertMaterial({ color: 0x9aa3b5 }));
      column.position.set(s.plinth.at[0], s.plinth.at[1], h / 2);
      this.fixed.add(column);
    }
    const goalMat = new THREE.MeshBasicMaterial({ color: GREEN, transparent: true, opacity: 0.22, depthWrite: false });
    const edgeMat = new THREE.LineBasicMaterial({ color: GREEN });
    const box = new THREE.BoxGeometry(2 * s.half, 2 * s.half, 2 * s.half);
    for (const g of s.goals) {
      const m = new THREE.Mesh(box, goalMat);
      m.position.set(...g);
      const e = new THREE.LineSegments(new THREE.EdgesGeometry(box), edgeMat);
      e.position.set(...g);
      this.fixed.add(m, e);
    }
    this.fingerHalf = s.finger_half;
    this.drop = s.finger_drop;
    this.buildDynamic();
  }

  // The moving meshes of an episode are made once here; each frame only moves and recolours
  // them, and the plan's lines and tokens are rebuilt only when the plan changes.
  buildDynamic() {
    disposeAll(this.dynamic);
    this.blockBox = new THREE.BoxGeometry(2 * this.half, 2 * this.half, 2 * this.half);
    this.blocks = [];
    const mesh = (geometry, color) => new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ color }));
    this.palm = mesh(new THREE.BoxGeometry(0.11, 0.03, 0.02), GREY);
    this.stem = mesh(new THREE.CylinderGeometry(0.012, 0.012, 0.12), 0x8b93a7);
    this.stem.rotation.x = Math.PI / 2;
    const fh = this.fingerHalf;
    const fingerBox = new THREE.BoxGeometry(2 * fh[0], 2 * fh[1], 2 * fh[2] + (this.drop - fh[2]));
    this.fingers = [mesh(fingerBox, 0x3c4458), mesh(fingerBox, 0x3c4458)];
    this.ring = new THREE.Mesh(new THREE.TorusGeometry(0.02, 0.003, 6, 24), new THREE.MeshBasicMaterial({ color: BLUE }));
    this.planGroup = new THREE.Group();
    this.planKey = null;
    this.planOf = null;
    this.tokensOf = null;
    this.dots = [];
    this.dot = new THREE.SphereGeometry(1, 10, 8);
    this.dynamic.add(this.palm, this.stem, ...this.fingers, this.ring, this.planGroup);
  }

  // One frame: bodies, the plan and its tokens (att: per-token 0…1 or null).
  update(f, att, heat) {
    const s = f.scene;
    while (this.blocks.length < s.blocks.length) {
      const m = new THREE.Mesh(this.blockBox, new THREE.MeshLambertMaterial());
      m.userData.block = this.blocks.length;
      this.blocks.push(m);
      this.dynamic.add(m);
    }
    this.blocks.forEach((m, i) => {
      const b = s.blocks[i];
      m.visible = b !== undefined;
      if (!b) return;
      m.material.color.set(i === s.current ? RED : 0xd9694f);
      m.position.set(...b.at);
      const [w, x, y, z] = b.rotation;
      m.quaternion.set(x, y, z, w);
    });
    const [hx, hy, hz] = s.hand;
    this.palm.position.set(hx, hy, hz);
    this.stem.position.set(hx, hy, hz + 0.07);
    const fh = this.fingerHalf;
    [1, -1].forEach((side, i) => {
      this.fingers[i].position.set(hx + side * (s.openings[i] + fh[0]), hy, hz - this.drop + (this.drop - fh[2]) / 2);
    });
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
    this.draw();
  }

  // The plan's hand path (blue), block path (orange) and one dot per plan token.
  buildPlan(f) {
    // The dots share one sphere geometry, kept across plans.
    disposeAll(this.planGroup, this.dot);
    const line = (pts, color) => {
      if (pts.length < 2) return;
      const g = new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(...p)));
      this.planGroup.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color })));
    };
    line(f.plan.map((p) => p.slice(0, 3)), BLUE);
    line(f.plan.map((p) => p.slice(3, 6)), ORANGE);
    this.dots = f.tokens.map((t) => {
      const m = new THREE.Mesh(this.dot, new THREE.MeshBasicMaterial());
      m.position.set(t[0], t[1], t[2]);
      this.planGroup.add(m);
      return m;
    });
  }

  // Goals a person is placing (custom layout mode), as purple outlines; an empty list hides them.
  showLayout(goals, half) {
    disposeAll(this.layout);
    const box = new THREE.BoxGeometry(2 * half, 2 * half, 2 * half);
    this.layoutMeshes = goals.map((g, i) => {
      const e = new THREE.LineSegments(new THREE.EdgesGeometry(box), new THREE.LineBasicMaterial({ color: 0x8e44ad }));
      const m = new THREE.Mesh(box, new THREE.MeshBasicMaterial({ color: 0x8e44ad, transparent: true, opacity: 0.15 }));
      e.position.set(...g);
      m.position.set(...g);
      m.userData.goal = i;
      this.layout.add(e, m);
      return m;
    });
    this.draw();
  }

  // The placed goal under the mouse (custom layout mode), or null.
  pickLayout(e) {
    const hit = this.ray(e).intersectObjects(this.layoutMeshes || [])[0];
    return hit ? hit.object.userData.goal : null;
  }

  draw() { this.renderer.render(this.scene, this.camera); }

  ray(e) {
    const r = this.canvas.getBoundingClientRect();
    const p = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(p, this.camera);
    return this.raycaster;
  }

  // The block under the mouse, or null.
  pickBlock(e) {
    const hit = this.ray(e).intersectObjects(this.blocks.filter((m) => m.visible))[0];
    return hit ? hit.object.userData.block : null;
  }

  // Where the mouse ray meets the table plane z = 0, or null.
  tablePoint(e) {
    const p = new THREE.Vector3();
    return this.ray(e).ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 0, 1), 0), p) ? [p.x, p.y] : null;
  }

  // Projects a world point to canvas pixels (tests click through this).
  toPixels(xyz) {
    const v = new THREE.Vector3(...xyz).project(this.camera);
    return [(v.x + 1) / 2 * this.canvas.width, (1 - v.y) / 2 * this.canvas.height];
  }
}

// Frees the GPU buffers of everything under `group` except the geometry `keep`, and empties it
// (disposing a shared geometry twice is harmless in three.js).
function disposeAll(group, keep = null) {
  group.traverse((o) => {
    if (o.geometry !== keep) o.geometry?.dispose();
    o.material?.dispose();
  });
  group.clear();
}
