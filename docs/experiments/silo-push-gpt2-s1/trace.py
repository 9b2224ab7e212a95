"""The traces of RESULTS.md: four episodes (seeds 1000-1003) of a checkpoint, or of the oracle,
through the Python player, printing every fourth step's agent and box, the matcher's farthest
and closest plan index, and the reward. `python trace.py <checkpoint>|oracle`."""
import json, sys
from tr2 import _tr2
ck = sys.argv[1] if sys.argv[1] != "oracle" else None
for seed in [1000, 1001, 1002, 1003]:
    p = _tr2.Player("silo-obstacle-push", seed, ck, False)
    out = []
    ret = 0
    for t in range(50):
        fr = json.loads(p.step(1)); fr = fr[-1] if isinstance(fr, list) else fr
        ret += fr["reward"]
        s = fr["scene"]
        if t % 4 == 0 or fr["done"]:
            out.append(f"t{fr['step']} a({s['agent'][0]:.2f},{s['agent'][1]:.2f}) b({s['box'][0]:.2f},{s['box'][1]:.2f}) f{fr['farthest']} c{fr['closest']} r{fr['reward']:.2f}")
        if fr["done"]: break
    print(seed, "goal", [round(x,2) for x in s["goal"]], "plan len", len(fr["plan"]), "ret", round(ret,1), "success", fr["success"])
    print("  " + " | ".join(out))
