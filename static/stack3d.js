// The 3-D view of Block Stacking: table, blocks, gripper, goal markers and the
// plan (hand path and block path, plan tokens coloured by attention), drawn
// with three.js under an orbit camera. The world is z-up, metres.

import * as THREE from "./vendor/three/three.module.js";
import { View3d, disposeAll, GREEN, GREY, RED } from "./view3d.js";

export class StackView extends View3d {
  constructor(canvas) {
    super(canvas, [-0.75, -0.6, 0.55], [0.0, 0.0, 0.1], (p) => p.slice(3, 6));
    this.layout = new THREE.Group();
    this.scene.add(this.layout);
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
    for (const w of s.walls || []) {
      // SILO's Pick & Place walls, half see-through so that the gripper stays visible behind them.
      const wall = new THREE.Mesh(
        new THREE.BoxGeometry(2 * w.half[0], 2 * w.half[1], 2 * w.half[2]),
        new THREE.MeshLambertMaterial({ color: 0xc06666, transparent: true, opacity: 0.55 }),
      );
      wall.position.set(...w.centre);
      this.fixed.add(wall);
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
    this.dynamic.add(this.palm, this.stem, ...this.fingers);
    this.resetPlan();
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
    this.updatePlan(f, att, heat);
    this.draw();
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

  // The block under the mouse, or null.
  pickBlock(e) {
    const hit = this.ray(e).intersectObjects(this.blocks.filter((m) => m.visible))[0];
    return hit ? hit.object.userData.block : null;
  }

  // Where the mouse ray meets the table plane z = 0, or null.
  tablePoint(e) {
    const p = this.planePoint(e, 0);
    return p ? [p[0], p[1]] : null;
  }
}
