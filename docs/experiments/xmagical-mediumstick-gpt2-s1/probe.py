"""The scripted probe of RESULTS.md: on medium-stick seed 5003, push the plan's first debris
(x = 0.16) straight up for 25 steps, then back straight down; prints the reward every third step
and the episode's return. Run with the Python package installed: `python probe.py`."""
import numpy as np, tr2, math
env = tr2.make_vec("xmagical-mediumstick", 1)
obs, _ = env.reset(seed=5003)
print({k: np.shape(v) for k, v in obs.items()})
def state(o):
    f = o["frames"][0][-1]
    return f[:2], math.atan2(f[9], f[8]), f[2:8]
def drive(pos, hd, tgt, rev=False):
    d = tgt - pos; dist = np.hypot(*d)
    err = math.atan2(-d[0], d[1]) - hd
    err = (err + math.pi) % (2*math.pi) - math.pi
    s = 1.0
    if rev and abs(err) > math.pi/2:
        err = (err + 2*math.pi) % (2*math.pi) - math.pi; s = -1
    sp = s*min(0.8, 6*dist)*math.cos(err) if abs(err) < 0.9 else 0
    return [sp, max(-1, min(1, err/10))]
total = 0
for t in range(100):
    pos, hd, deb = state(obs)
    if t < 25: a = drive(pos, hd, np.array([0.16, 1.6]))
    else: a = drive(pos, hd, np.array([0.16, -0.5]), rev=True)
    obs, r, term, trunc, info = env.step(np.array([a], dtype=np.float32))
    total += r[0]
    if t % 3 == 0: print(t, np.round(pos,2), round(hd,2), np.round(deb,2), np.round(a,2), round(float(r[0]),3))
print("total", total)
