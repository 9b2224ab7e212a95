"""How Box Pusher policies fail, from `tr2 rollout --trace` (deterministic, on the pool's layouts).

usage: python3 loops.py TR2_BINARY CHECKPOINT [EPISODES]   (seeds 1,000,000 onwards)

For each failed episode: `loop` if the agent's last 40 positions repeat themselves with some
period of 8–80 steps to within 3 cm, `still` if it moved under 3 cm in the last 50 steps, else
`other`. And the box's first move (> 5 cm) against the plan's first box move: `right` if their
directions are within cos 0.7, `wrong` otherwise, `never` if the box did not move.
"""
import json, math, subprocess, sys, tempfile, os

tr2, ck = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 64
ends = dict(success=0, loop=0, still=0, other=0)
first = dict(right=0, wrong=0, never=0)
with tempfile.TemporaryDirectory() as tmp:
    for seed in range(1_000_000, 1_000_000 + n):
        path = os.path.join(tmp, f"{seed}.jsonl")
        subprocess.run([tr2, "rollout", "--task", "box-pusher", "--checkpoint", ck, "--seed", str(seed),
                        "--pool", "--trace", path], check=True, capture_output=True)
        lines = [json.loads(l) for l in open(path)]
        plan, steps = lines[0]["plan"], lines[1:]
        b0 = plan[0][2:]
        plan_move = next(((p[2] - b0[0], p[3] - b0[1]) for p in plan if math.dist(p[2:], b0) > 0.05), None)
        box_move = next(((s["obs"][2] - b0[0], s["obs"][3] - b0[1]) for s in steps
                         if math.dist(s["obs"][2:], b0) > 0.05), None)
        if box_move is None:
            first["never"] += 1
        elif plan_move and (box_move[0] * plan_move[0] + box_move[1] * plan_move[1]) \
                / math.hypot(*box_move) / math.hypot(*plan_move) > 0.7:
            first["right"] += 1
        else:
            first["wrong"] += 1
        if steps[-1]["success"]:
            ends["success"] += 1
            continue
        pos = [s["obs"][:2] for s in steps]
        if max(math.dist(pos[-1], p) for p in pos[-50:]) < 0.03:
            ends["still"] += 1
            continue
        gap = lambda P: max(math.dist(pos[-1 - i], pos[-1 - i - P]) for i in range(40))
        ends["loop" if min(gap(P) for P in range(8, 80)) < 0.03 else "other"] += 1
print(json.dumps({"checkpoint": ck, "episodes": n, "ends": ends, "first_box_move": first}))
