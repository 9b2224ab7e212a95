// The 3-D view of Open Drawer: the cabinet and its drawers (the target's handle in red), the
// gripper on its lift, and the plan (hand path, handle path). A drawer can be dragged along its
// rail; the page turns the drag into a `place` intervention.

import * as THREE from "./vendor/three/three.module.js";
import { View3d, disposeAll, GREY, RED } from "./view3d.js";

// Where a plan state puts the object: the centre of the handle's AABB.
const aabbCentre = (p) => [(p[3] + p[6]) / 2, (p[4] + p[7]) / 2, (p[5] + p[8]) / 2];

export class DrawerView extends View3d {
  constructor(canvas) {
    super(canvas, [-1.25, -0.95, 0.85], [0.0, 0.0, 0.22], aabbCentre);
  }

  // The static parts of an episode: floor and carcass; the drawers and the gripper are made here
  // too, once, and only moved each frame.
  setStatic(s) {
    disposeAll(this.fixed);
    disposeAll(this.dynamic);
    const floor = new THREE.Mesh(new THREE.PlaneGeometry(3, 3), new THREE.MeshLambertMaterial({ color: 0xdfe3ea }));
    floor.position.set(-0.4, 0, 0);
    const grid = new THREE.GridHelper(3, 30, 0xb8bfcc, 0xcdd2dc);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(-0.4, 0, 0.0005);
    const c = s.carcass;
    const carcass = new THREE.Mesh(new THREE.BoxGeometry(c.depth, c.width, c.height), new THREE.MeshLambertMaterial({ color: 0xb08d67 }));
    carcass.position.set(c.depth / 2, 0, c.height / 2);
    this.fixed.add(floor, grid, carcass);
    const mesh = (half, color) => new THREE.Mesh(new THREE.BoxGeometry(...half.map((h) => 2 * h)), new THREE.MeshLambertMaterial({ color }));
    this.drawers = s.drawers.map((d, i) => {
      const g = new THREE.Group();
      d.boxes.forEach(([centre, half], k) => {
        const m = mesh(half, k === 0 ? 0xd8c3a5 : 0x59627a);
        m.position.set(...centre);
        m.userData.drawer = i;
        g.add(m);
      });
      g.userData.origin = d.origin;
      this.dynamic.add(g);
      return g;
    });
    this.padHalf = s.pad_half;
    this.pads = [mesh(s.pad_half, 0x3c4458), mesh(s.pad_half, 0x3c4458)];
    this.palm = mesh([0.01, 0.03, 0.05], GREY);
    this.mast = new THREE.Mesh(new THREE.CylinderGeometry(0.012, 0.012, 1), new THREE.MeshLambertMaterial({ color: 0x8b93a7 }));
    this.mast.rotation.x = Math.PI / 2;
    this.dynamic.add(...this.pads, this.palm, this.mast);
    this.resetPlan();
  }

  // One frame: drawers slid out by their openings, the gripper, the plan and its tokens.
  update(f, att, heat) {
    const s = f.scene;
    this.drawers.forEach((g, i) => {
      const [x, y, z] = g.userData.origin;
      g.position.set(x - (s.open[i] ?? 0), y, z);
      g.children.forEach((m, k) => { if (k > 0) m.material.color.set(i === s.target ? RED : 0x59627a); });
    });
    const [hx, hy, hz] = s.hand;
    const ph = this.padHalf;
    [1, -1].forEach((side, i) => this.pads[i].position.set(hx, hy, hz + side * (s.openings[i] + ph[2])));
    const back = hx - ph[0] - 0.01;
    this.palm.position.set(back, hy, hz);
    // The lift: a mast from the floor up past the hand, behind the palm.
    const top = hz + 0.08;
    this.mast.scale.set(1, top, 1);
    this.mast.position.set(back - 0.02, hy, top / 2);
    this.updatePlan(f, att, heat);
    this.draw();
  }

  // The drawer under the mouse, or null.
  pickDrawer(e) {
    const meshes = this.drawers.flatMap((g) => g.children);
    const hit = this.ray(e).intersectObjects(meshes)[0];
    return hit ? { drawer: hit.object.userData.drawer, at: [hit.point.x, hit.point.y, hit.point.z] } : null;
  }
}
