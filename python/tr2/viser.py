"""`python -m tr2.viser --task stack-tower-4 [--checkpoint PATH] [--port 8081]`: a viser scene of a
tr2 episode, played in-process through the bindings.

The bodies are sent once as meshes and then moved every frame; the plan's paths are splines and its
tokens points coloured by the policy's attention; play, pause, step, re-plan and a time slider sit in
the GUI. Dragging a block's (or the box's) gizmo and letting go drops it there: an intervention that
the player answers by re-planning. Without --checkpoint the registry's default policy for the task
is used (static/models/index.json).
"""

from __future__ import annotations

import argparse
import json
import math
import threading
import time
from pathlib import Path

import numpy as np
import viser

from . import _tr2

#: Where the shipped models live in a checkout (an installed wheel passes --checkpoint or --models).
MODELS = Path(__file__).resolve().parents[2] / "static" / "models"


def family(task: str) -> str:
    """The registry's task family of a task id (as `server/src/registry.rs` names them); other ids are their own."""
    return next((f for f in ("box-pusher", "couch", "stack", "drawer") if task.startswith(f)), task)


def default_checkpoint(task: str, models: Path = MODELS) -> str | None:
    """The registry's default checkpoint for `task`'s family, or None (then the oracle plays)."""
    index = models / "index.json"
    if not index.exists():
        return None
    entry = json.loads(index.read_text()).get("default", {}).get(family(task))
    if entry is None:
        return None
    path = entry if isinstance(entry, str) else entry.get("path")
    return str(models / path) if path else None


def _yaw(heading: float) -> tuple[float, float, float, float]:
    return (math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2))


class Viewer:
    """One episode in a viser scene."""

    def __init__(self, server: viser.ViserServer, task: str, seed: int, checkpoint: str | None):
        self.server, self.task = server, task
        self.player = _tr2.Player(task, seed, checkpoint)
        self.static = json.loads(self.player.scene())
        self.kind = self.static["kind"]
        self.frames = [json.loads(self.player.frame())]
        self.lock = threading.Lock()
        self.playing = False
        self.handles: dict[str, object] = {}
        self._build_static()
        self._build_gui()
        self.show(self.frames[-1])

    # The scene: static parts once, moving bodies as handles whose poses change.
    def _build_static(self):
        sc, s = self.server.scene, self.static
        if self.kind == "stack":
            t, h = s["table_half"], s["half"]
            sc.add_box("/table", color=(200, 190, 170), dimensions=(2 * t, 2 * t, 0.02), position=(0, 0, -0.01))
            for i, g in enumerate(s["goals"]):
                sc.add_box(f"/goals/{i}", color=(80, 200, 120), dimensions=(2 * h,) * 3, position=g, opacity=0.25)
            self.handles["hand"] = sc.add_box("/hand", color=(60, 60, 60), dimensions=(0.03, 0.06, 0.02))
            for side in ("left", "right"):
                fh = s["finger_half"]
                self.handles[side] = sc.add_box(f"/finger_{side}", color=(90, 90, 90), dimensions=tuple(2 * v for v in fh))
            for i in range(len(s["goals"])):
                self._add_block(i)
        elif self.kind == "xmagical":
            a, d = s["arena_half"], s["debris_half"]
            sc.add_box("/floor", color=(235, 235, 235), dimensions=(2 * a, 2 * a, 0.01), position=(0, 0, -0.005))
            band = a - s["goal_bottom"]
            sc.add_box("/goal", color=(80, 200, 120), dimensions=(2 * a, band, 0.01), position=(0, a - band / 2, 0.0), opacity=0.4)
            for i, b in enumerate(s["debris"]):
                self.handles[f"debris{i}"] = sc.add_box(f"/debris/{i}", color=(220, 80, 80), dimensions=(2 * d, 2 * d, 2 * d))
                self._add_gizmo(f"debris{i}", (*b["at"], d))
            if s["stick"]:
                w, depth = s["stick"]
                self.handles["robot"] = sc.add_box("/robot", color=(60, 110, 220), dimensions=(w, depth, 0.1))
            else:
                r = s["robot_radius"]
                self.handles["robot"] = sc.add_icosphere("/robot", radius=r, color=(60, 110, 220))
        elif self.kind == "box-pusher":
            w, h = s["world_half"], s["half_size"]
            sc.add_box("/floor", color=(235, 235, 235), dimensions=(2 * w, 2 * w, 0.01), position=(0, 0, -0.005))
            sc.add_icosphere("/goal", radius=s["success_radius"], color=(80, 200, 120), position=(*s["goal"], 0.0), opacity=0.4)
            for i, o in enumerate(s["obstacles"]):
                sc.add_box(f"/obstacles/{i}", color=(120, 120, 120), dimensions=(2 * h, 2 * h, 2 * h), position=(*o, h))
            self.handles["agent"] = sc.add_box("/agent", color=(60, 110, 220), dimensions=(2 * h,) * 3)
            self.handles["box"] = sc.add_box("/box", color=(230, 150, 40), dimensions=(2 * h,) * 3)
            self._add_gizmo("box", (*s["box"], h))
        elif self.kind == "drawer":
            c = s["carcass"]
            sc.add_box("/floor", color=(235, 235, 235), dimensions=(3.0, 3.0, 0.01), position=(-0.4, 0, -0.005))
            sc.add_box("/carcass", color=(176, 141, 103), dimensions=(c["depth"], c["width"], c["height"]),
                       position=(c["depth"] / 2, 0, c["height"] / 2))
            for i, d in enumerate(s["drawers"]):
                # A drawer is a frame at its origin (moved by its opening) holding its panel and handle.
                self.handles[f"drawer{i}"] = sc.add_frame(f"/drawers/{i}", show_axes=False, position=d["origin"])
                for k, (centre, half) in enumerate(d["boxes"]):
                    colour = (216, 195, 165) if k == 0 else (89, 98, 122)
                    sc.add_box(f"/drawers/{i}/box{k}", color=colour, dimensions=tuple(2 * v for v in half), position=centre)
                self._add_gizmo(f"drawer{i}", d["origin"], axes=(True, False, False))
            for side in ("top", "bottom"):
                self.handles[side] = sc.add_box(f"/pad_{side}", color=(60, 68, 88), dimensions=tuple(2 * v for v in s["pad_half"]))
        else:  # couch
            u = s["unit"]
            for i, (x0, y0, x1, y1) in enumerate(s["walls"]):
                sc.add_box(f"/walls/{i}", color=(110, 110, 110), dimensions=(x1 - x0, y1 - y0, u),
                           position=((x0 + x1) / 2, (y0 + y1) / 2, u / 2))
            sc.add_icosphere("/goal", radius=s["success_radius"], color=(80, 200, 120), position=(*s["goal"], 0.0), opacity=0.4)
            k = s["couch"]
            t, bar = k["thickness"], k["bar"]
            self.handles["couch"] = sc.add_frame("/couch", show_axes=False)
            sc.add_box("/couch/bar", color=(200, 90, 60), dimensions=(2 * t, 2 * bar * t, t))
            for side in (-1, 1):
                sc.add_box(f"/couch/arm{side}", color=(200, 90, 60), dimensions=(2 * t, 2 * t, t),
                           position=(2 * t, side * t * (bar - 1), 0))

    def _add_block(self, i: int):
        h = self.static["half"]
        self.handles[f"block{i}"] = self.server.scene.add_box(f"/blocks/{i}", color=(220, 80, 80), dimensions=(2 * h,) * 3)

    def _add_gizmo(self, body: str, position, axes=(True, True, False)):
        # A drawer's gizmo slides along x alone: `place` reads its x as the drawer front's.
        g = self.server.scene.add_transform_controls(f"/drag/{body}", scale=0.12, disable_rotations=True,
                                                     active_axes=axes, position=position)

        @g.on_update
        def _(event):
            if event.phase != "end":
                return
            x, y = float(g.position[0]), float(g.position[1])
            with self.lock:
                try:
                    frame = json.loads(self.player.intervene(json.dumps({"kind": "place", "body": body, "xy": [x, y]})))
                    self.frames.append(frame)
                    self.status.content = f"dropped {body} at ({x:.2f}, {y:.2f}); the player re-plans from there"
                except ValueError as e:
                    self.status.content = f"refused: {e}"
            self.show(self.frames[-1])

        self.handles[f"gizmo:{body}"] = g

    def _build_gui(self):
        gui = self.server.gui
        self.status = gui.add_markdown(f"**{self.task}**")
        play, step, replan, restart = (gui.add_button(n) for n in ("Play / pause", "Step", "Re-plan", "Restart"))
        self.slider = gui.add_slider("frame", min=0, max=1, step=1, initial_value=0)

        @play.on_click
        def _(_):
            self.playing = not self.playing

        @step.on_click
        def _(_):
            self.advance(1)

        @replan.on_click
        def _(_):
            with self.lock:
                self.frames.append(json.loads(self.player.replan()))
            self.show(self.frames[-1])

        @restart.on_click
        def _(_):
            with self.lock:
                self.frames = [json.loads(self.player.restart())]
            self.show(self.frames[-1])

        @self.slider.on_update
        def _(_):
            i = int(self.slider.value)
            if not self.playing and 0 <= i < len(self.frames):
                self.show(self.frames[i], move_slider=False)

    # Frames.
    def advance(self, n: int = 1) -> bool:
        """Steps the episode; returns False once it is over."""
        with self.lock:
            frames = json.loads(self.player.step(n))
            self.frames.extend(frames)
        if frames:
            self.show(frames[-1])
        return bool(frames) and not frames[-1]["done"]

    def show(self, f: dict, move_slider: bool = True):
        sc = f["scene"]
        if self.kind == "stack":
            hand = sc["hand"]
            self.handles["hand"].position = (hand[0], hand[1], hand[2] + 0.02)
            drop, fh = self.static["finger_drop"], self.static["finger_half"]
            # The fingers close along x: opening 0 is the +x finger's, opening 1 the −x one's.
            for side, sign, o in (("left", -1, sc["openings"][1]), ("right", 1, sc["openings"][0])):
                self.handles[side].position = (hand[0] + sign * (o + fh[0]), hand[1], hand[2] - drop + fh[2])
            for i, b in enumerate(sc["blocks"]):
                if f"block{i}" not in self.handles:
                    self._add_block(i)
                self.handles[f"block{i}"].position = b["at"]
                self.handles[f"block{i}"].wxyz = b["rotation"]
                if f"gizmo:block{i}" not in self.handles:
                    self._add_gizmo(f"block{i}", b["at"])
            path_hand = [p[0:3] for p in f["plan"]]
            path_obj = [p[3:6] for p in f["plan"]]
            tokens = np.array([t[0:3] for t in f["tokens"]], np.float32)
        elif self.kind == "xmagical":
            d = self.static["debris_half"]
            self.handles["robot"].position = (*sc["agent"], 0.05)
            self.handles["robot"].wxyz = _yaw(sc["heading"])
            for i, b in enumerate(sc["debris"]):
                self.handles[f"debris{i}"].position = (*b["at"], d)
                self.handles[f"debris{i}"].wxyz = _yaw(b["angle"])
            path_hand = [(p[0], p[1], 0.01) for p in f["plan"]]
            # The plan moves one debris at a time: draw the path of the first one.
            path_obj = [(p[2], p[3], 0.01) for p in f["plan"]]
            tokens = np.array([(t[0], t[1], 0.02) for t in f["tokens"]], np.float32)
        elif self.kind == "box-pusher":
            h = self.static["half_size"]
            self.handles["agent"].position = (*sc["agent"], h)
            self.handles["box"].position = (*sc["box"], h)
            path_hand = [(p[0], p[1], 0.01) for p in f["plan"]]
            path_obj = [(p[2], p[3], 0.01) for p in f["plan"]]
            tokens = np.array([(t[2], t[3], 0.02) for t in f["tokens"]], np.float32)
        elif self.kind == "drawer":
            for i, d in enumerate(self.static["drawers"]):
                o = d["origin"]
                self.handles[f"drawer{i}"].position = (o[0] - sc["open"][i], o[1], o[2])
            hand, ph = sc["hand"], self.static["pad_half"]
            self.handles["top"].position = (hand[0], hand[1], hand[2] + sc["openings"][0] + ph[2])
            self.handles["bottom"].position = (hand[0], hand[1], hand[2] - sc["openings"][1] - ph[2])
            path_hand = [p[0:3] for p in f["plan"]]
            path_obj = [((p[3] + p[6]) / 2, (p[4] + p[7]) / 2, (p[5] + p[8]) / 2) for p in f["plan"]]
            tokens = np.array([t[0:3] for t in f["tokens"]], np.float32)
        else:
            k = sc["couch"]
            self.handles["couch"].position = (*k["centre"], k["thickness"] / 2)
            self.handles["couch"].wxyz = _yaw(k["heading"])
            path_hand, path_obj = [(p[0], p[1], 0.005) for p in f["plan"]], None
            tokens = np.array([(t[0], t[1], 0.01) for t in f["tokens"]], np.float32)
        if len(path_hand) >= 2:
            self.server.scene.add_spline_catmull_rom("/plan/hand", points=np.array(path_hand, np.float32), color=(60, 110, 220), thickness=0.004)
        if path_obj is not None and len(path_obj) >= 2:
            self.server.scene.add_spline_catmull_rom("/plan/object", points=np.array(path_obj, np.float32), color=(230, 150, 40), thickness=0.004)
        if len(tokens):
            self.server.scene.add_point_cloud("/plan/tokens", points=tokens, colors=self._token_colours(len(tokens)), point_size=0.015)
        self.status.content = (f"**{self.task}** step {f['step']} · plan {f['plans']} · "
                               f"{'solved' if f['success'] else ('over' if f['done'] else 'running')}")
        if move_slider:
            self.slider.max = max(1, len(self.frames) - 1)
            self.slider.value = len(self.frames) - 1

    def _token_colours(self, n: int) -> np.ndarray:
        """Plan tokens coloured by the policy's last-layer attention (grey for the oracle)."""
        att = self.player.attention()
        colours = np.full((n, 3), 160, np.uint8)
        if att:
            a = json.loads(att)
            w = np.asarray(a["weights"][-1], np.float32).mean(axis=0)[: a["plan_tokens"]][:n]
            if w.size:
                w = w / max(float(w.max()), 1e-9)
                colours[: w.size] = np.stack([255 * w, 60 + 0 * w, 255 * (1 - w)], axis=1).astype(np.uint8)
        return colours


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="stack-tower-4")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint", help="a policy checkpoint (default: the registry's for the task)")
    p.add_argument("--models", type=Path, default=MODELS, help="the folder of static/models/index.json")
    p.add_argument("--oracle", action="store_true", help="play the scripted oracle instead of a policy")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8081)
    p.add_argument("--fps", type=float, default=20.0)
    p.add_argument("--autoplay", action="store_true", help="start playing at once")
    args = p.parse_args(argv)
    checkpoint = None if args.oracle else (args.checkpoint or default_checkpoint(args.task, args.models))
    server = viser.ViserServer(host=args.host, port=args.port)
    viewer = Viewer(server, args.task, args.seed, checkpoint)
    viewer.playing = args.autoplay
    print(f"tr2 viser: {args.task} seed {args.seed} with {checkpoint or 'the oracle'} on http://{args.host}:{args.port}", flush=True)
    while True:
        if viewer.playing and not viewer.advance(1):
            viewer.playing = False
        time.sleep(1.0 / args.fps)


if __name__ == "__main__":
    main()
