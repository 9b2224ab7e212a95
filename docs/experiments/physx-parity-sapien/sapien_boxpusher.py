"""Box Pusher physics probe in real SAPIEN 2 / PhysX 4 (written from tr2's spec/reference.md §2.1 numbers).

Physics only: no renderer. Usage: python sapien_boxpusher.py [--contact-offset X] [--json out.json]
"""
import argparse, json, sys
import numpy as np
import sapien as _sapien_pkg
import sapien.core as sapien

HALF = 0.05
FORCE_PER_A = 4 * 10000 * 0.5   # N per unit action
Q0 = [1.0, 0.0, 0.0, 0.0]       # fixed orientation restored after every step


class Scene:
    def __init__(self, contact_offset=None, solver_iterations=None):
        self.engine = sapien.Engine()
        cfg = sapien.SceneConfig()
        if contact_offset is not None:
            cfg.contact_offset = contact_offset
        if solver_iterations is not None:
            cfg.solver_iterations = solver_iterations
        self.scene = self.engine.create_scene(cfg)
        self.scene.set_timestep(0.01)
        ground_mat = self.scene.create_physical_material(1.0, 1.0, 0.05)
        self.scene.add_ground(0.0, render=False, material=ground_mat)
        self.obj_mat = self.scene.create_physical_material(0.0, 0.0, 0.0)
        self.actors = []

    def cube(self, xy, density, name):
        b = self.scene.create_actor_builder()
        b.add_box_collision(half_size=[HALF] * 3, material=self.obj_mat, density=density)
        a = b.build(name=name)
        a.set_damping(30.0, 3000.0)
        a.set_pose(sapien.Pose([xy[0], xy[1], HALF], Q0))
        self.actors.append(a)
        return a

    def step(self, agent=None, action=(0.0, 0.0)):
        if agent is not None:
            a = np.clip(np.asarray(action, dtype=np.float64), -1, 1)
            f = np.array([a[0], a[1], 0.0]) * FORCE_PER_A
            agent.add_force_at_point(f.astype(np.float32), agent.pose.p.astype(np.float32))
        self.scene.step()
        for act in self.actors:
            act.set_pose(sapien.Pose(act.pose.p, Q0))


def settle(sc, n=0):
    for _ in range(n):
        sc.step()


def force_persistence():
    """Apply a force once, then step twice more with none: does the velocity keep growing?"""
    sc = Scene()
    ag = sc.cube((0, 0), 1e5, "agent")
    out = []
    sc.step(ag, (1.0, 0.0))
    out.append(float(ag.velocity[0]))
    for _ in range(2):
        sc.step()
        out.append(float(ag.velocity[0]))
    return out


def agent_alone(a, steps=40, **kw):
    sc = Scene(**kw)
    ag = sc.cube((0, 0), 1e5, "agent")
    xs = [0.0]
    for _ in range(steps):
        sc.step(ag, (a, 0.0))
        xs.append(float(ag.pose.p[0]))
    dx = np.diff(xs)
    return {"first_dx_cm": [round(v * 100, 3) for v in dx[:6]], "steady_dx_cm": round(dx[-1] * 100, 3),
            "z": float(ag.pose.p[2])}


def box_slide(v0, steps=200, **kw):
    sc = Scene(**kw)
    bx = sc.cube((0, 0), 1000, "box")
    bx.set_velocity([v0, 0, 0])
    xs = [0.0]
    for _ in range(steps):
        sc.step()
        xs.append(float(bx.pose.p[0]))
    dx = np.diff(xs)
    moving = int(np.sum(np.abs(dx) > 1e-6))
    return {"slide_cm": round(xs[-1] * 100, 3), "steps_moving": moving,
            "first_dx_cm": [round(v * 100, 3) for v in dx[:6]]}


def push(a, gap=0.0, y_off=0.0, push_steps=60, coast_steps=100, action_y=0.0, **kw):
    """Agent behind the box (centre distance 0.1 + gap in x, y offset y_off), constant push, then a = 0."""
    sc = Scene(**kw)
    bx = sc.cube((0, 0), 1000, "box")
    ag = sc.cube((-(2 * HALF + gap), y_off), 1e5, "agent")
    rows = []
    for t in range(push_steps + coast_steps):
        act = (a, action_y) if t < push_steps else (0.0, 0.0)
        sc.step(ag, act)
        rows.append([t + 1, *map(float, ag.pose.p[:2]), *map(float, bx.pose.p[:2]),
                     float(ag.velocity[0]), float(bx.velocity[0]), float(bx.velocity[1])])
    r = np.array(rows)
    gapx = r[:, 3] - r[:, 1] - 2 * HALF   # face gap, box ahead of agent
    p = r[:push_steps]
    box_dx = np.diff(np.r_[0.0, r[:, 3]])
    ag_dx = np.diff(np.r_[-(2 * HALF + gap), r[:, 1]])
    return {
        "a": a, "gap0": gap, "y_off": y_off, "action_y": action_y,
        "steady_box_dx_cm": round(box_dx[push_steps - 1] * 100, 3),
        "steady_agent_dx_cm": round(ag_dx[push_steps - 1] * 100, 3),
        "box_dx_first10_cm": [round(v * 100, 3) for v in box_dx[:10]],
        "agent_dx_first10_cm": [round(v * 100, 3) for v in ag_dx[:10]],
        "face_gap_first10_mm": [round(v * 1000, 2) for v in gapx[:10]],
        "face_gap_mean_mm_steps_20_60": round(float(np.mean(gapx[19:push_steps])) * 1000, 3),
        "face_gap_max_mm_push": round(float(np.max(gapx[:push_steps])) * 1000, 3),
        "face_gap_min_mm_push": round(float(np.min(gapx[:push_steps])) * 1000, 3),
        "box_x_at_stop": round(float(p[-1, 3]), 4), "agent_x_at_stop": round(float(p[-1, 1]), 4),
        "box_y_at_stop": round(float(p[-1, 4]), 5), "agent_y_at_stop": round(float(p[-1, 2]), 5),
        "box_slide_after_stop_cm": round((r[-1, 3] - p[-1, 3]) * 100, 3),
        "agent_slide_after_stop_cm": round((r[-1, 1] - p[-1, 1]) * 100, 3),
        "final_face_gap_mm": round(float(gapx[-1]) * 1000, 2),
        "box_y_final": round(float(r[-1, 4]), 5),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--contact-offset", type=float, default=None)
    ap.add_argument("--solver-iterations", type=int, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    kw = {"contact_offset": args.contact_offset, "solver_iterations": args.solver_iterations}
    c = sapien.SceneConfig()
    res = {"sapien": _sapien_pkg.__version__,
           "scene_config": {"contact_offset": args.contact_offset or c.contact_offset,
                            "solver_iterations": args.solver_iterations or c.solver_iterations,
                            "bounce_threshold": c.bounce_threshold, "sleep_threshold": c.sleep_threshold,
                            "enable_pcm": c.enable_pcm, "enable_tgs": c.enable_tgs}}
    res["force_persistence_vx_after_1_2_3_steps"] = force_persistence()
    res["agent_alone"] = {a: agent_alone(a, **kw) for a in (1.0, 0.5, 0.2)}
    res["box_slide"] = {v: box_slide(v, **kw) for v in (1.0, 3.0, 4.5)}
    res["push"] = [push(a, gap=g, **kw) for a in (1.0, 0.5, 0.2) for g in (0.0, 0.001)]
    res["push_run_up"] = [push(a, gap=0.2, **kw) for a in (1.0, 0.5)]
    res["push_offcentre"] = [push(1.0, gap=0.001, y_off=0.05, **kw), push(0.5, gap=0.001, y_off=0.05, **kw),
                             push(1.0, gap=0.001, y_off=0.09, **kw)]
    res["push_diagonal"] = [push(1.0, gap=0.001, action_y=1.0, **kw), push(1.0, gap=0.001, y_off=-0.05, action_y=0.5, **kw)]
    js = json.dumps(res, indent=1)
    if args.json:
        open(args.json, "w").write(js)
    print(js)


if __name__ == "__main__":
    main()
