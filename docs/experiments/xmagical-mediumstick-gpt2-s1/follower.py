"""The plan-order follower of RESULTS.md: for each debris in the order the plan takes them, line up
below it facing up, push it up until it reaches the plan's final height for it, back down to
y = -0.5, and go on; prints each episode's return over the full episode (no stop at success, as
in training), the debris' final and the plan's final positions, and the mean. It asks whether
the trajectory-following reward pays more for following the plan than for what the policy does.
Usage: `python follower.py <task> <first seed> <end seed> <steps> <push speed>`, e.g.
`python follower.py xmagical-mediumstick 1000 1016 100 0.8`."""
import numpy as np, tr2, math, sys
task = sys.argv[1]; seeds = range(int(sys.argv[2]), int(sys.argv[3]))
def wrap(a): return (a + math.pi) % (2*math.pi) - math.pi
def drive(pos, hd, tgt, rev=False, vmax=0.8):
    d = tgt - pos; dist = np.hypot(*d)
    if dist < 0.02: return [0.0, 0.0]
    err = wrap(math.atan2(-d[0], d[1]) - hd); s = 1.0
    if rev and abs(err) > math.pi/2: err = wrap(err + math.pi); s = -1
    sp = s*min(vmax, 6*dist)*math.cos(err) if abs(err) < 0.9 else 0
    return [sp, max(-1, min(1, err/10))]
env = tr2.make_vec(task, 1)
rets, succ = [], 0
for seed in seeds:
    obs, _ = env.reset(seed=seed)
    plan = np.array(obs["plan"][0])[np.array(obs["plan_mask"][0]).astype(bool)]
    # order: index at which each debris first moves; target: its final plan spot
    moves = [int(np.argmax(np.abs(plan[:, 2+2*k:4+2*k] - plan[0, 2+2*k:4+2*k]).sum(1) > 1e-4)) for k in range(3)]
    order = np.argsort(moves); final = plan[-1, 2:8].reshape(3, 2)
    total, k_i, phase, t_end = 0.0, 0, 0, None
    for t in range(int(sys.argv[4])):
        f = obs["frames"][0][-1]; pos = np.array(f[:2]); hd = math.atan2(f[9], f[8]); deb = np.array(f[2:8]).reshape(3, 2)
        a = [0.0, 0.0]
        if k_i < 3:
            k = order[k_i]; xk, yk = deb[k]
            if phase == 0:   # stage below the debris row
                tgt = np.array([xk, min(deb[:, 1].min(), yk) - 0.5])
                a = drive(pos, hd, tgt, rev=True)
                if np.hypot(*(tgt - pos)) < 0.04: phase = 1
            if phase == 1:   # face up
                err = wrap(0 - hd); a = [0.0, max(-1, min(1, err/10))]
                if abs(err) < 0.05: phase = 2
            if phase == 2:   # push until at the plan's spot
                a = drive(pos, hd, np.array([xk, 1.6]), vmax=float(sys.argv[5]))
                if yk >= final[k, 1] - 0.005: phase = 3
            if phase == 3:   # back down
                a = drive(pos, hd, np.array([pos[0], -0.5]), rev=True)
                if pos[1] < -0.45: phase, k_i = 0, k_i + 1
        if env.layout["act_dim"] == 3: a = a + [0.0]
        obs, r, term, trunc, info = env.step(np.array([a], dtype=np.float32))
        total += float(r[0])
        if term[0] or trunc[0]: break
    rets.append(total); succ += int(bool(info["success"][0]) if "success" in info else 0)
    print(seed, round(total, 1), np.round(deb, 2).tolist(), np.round(final, 2).tolist())
print(task, "mean return", np.mean(rets), "success", succ, "/", len(rets))
