"""An independent numpy forward of TR²-GPT2 as the reference defines it (spec/reference.md §4.1: one
Linear encoder per token kind, plan timestep embeddings, a LayerNorm over every token, HF GPT-2's
pre-LN blocks with a causal and padding mask and no positional embeddings, ln_f, the last token
into a ReLU MLP with a tanh output), on a tr2 checkpoint's weights.

usage: python ref_forward.py CHECKPOINT TRACE [FIXTURE_OUT]

Compares its action means with those a `tr2 rollout --trace` of the checkpoint recorded, and
writes cases (some with the older frame masked, as on an episode's first step) with the means it
computes for `core/src/model/tests.rs` to check the Rust forward against.
"""
import json, struct, sys, math
import numpy as np

ck, trace = sys.argv[1], sys.argv[2]
raw = open(ck, 'rb').read()
n = struct.unpack('<Q', raw[:8])[0]
hdr = json.loads(raw[8:8 + n]); hdr.pop('__metadata__', None)
W = {}
for k, v in hdr.items():
    a, b = v['data_offsets']
    W[k] = np.frombuffer(raw[8 + n + a: 8 + n + b], dtype='<f4').reshape(v['shape']).astype(np.float64)

def ln(x, p):
    m = x.mean(-1, keepdims=True); var = ((x - m) ** 2).mean(-1, keepdims=True)
    return (x - m) / np.sqrt(var + 1e-5) * W[p + '.gamma'] + W[p + '.beta']
lin = lambda x, p: x @ W[p + '.weight'] + W[p + '.bias']
erf = np.vectorize(math.erf)
gelu = lambda x: 0.5 * x * (1 + erf(x / math.sqrt(2)))

def forward(plan, frames, frame_valid, heads=2, layers=4):
    P = 'actor.gpt2.'
    L = len(plan)
    t_plan = ln(lin(np.array(plan), P + 'embed.plan_enc') + W[P + 'embed.timestep.weight'][:L], P + 'embed.ln_embed')
    t_stu = ln(lin(np.array(frames), P + 'embed.student_enc'), P + 'embed.ln_embed')
    x = np.concatenate([t_plan, t_stu])
    T, E = x.shape; hd = E // heads
    valid = np.array([True] * L + list(frame_valid))
    mask = np.tril(np.ones((T, T), bool)) & valid[None, :]
    for i in range(layers):
        B = P + f'blocks.{i}.'
        h = ln(x, B + 'ln1')
        qkv = lin(h, B + 'qkv')
        q, k, v = qkv[:, :E], qkv[:, E:2 * E], qkv[:, 2 * E:]
        out = np.zeros_like(x)
        for hh in range(heads):
            s = slice(hh * hd, (hh + 1) * hd)
            sc = q[:, s] @ k[:, s].T / math.sqrt(hd)
            sc = np.where(mask, sc, -1e4)
            w = np.exp(sc - sc.max(-1, keepdims=True)); w /= w.sum(-1, keepdims=True)
            out[:, s] = w @ v[:, s]
        x = x + lin(out, B + 'proj')
        x = x + lin(gelu(lin(ln(x, B + 'ln2'), B + 'fc')), B + 'fc_out')
    z = ln(x[-1], P + 'ln_f')
    z = np.maximum(lin(z, 'actor_head.l1'), 0)
    z = np.maximum(lin(z, 'actor_head.l2'), 0)
    return np.tanh(lin(z, 'actor_head.out'))

lines = [json.loads(l) for l in open(trace)]
plan, steps = lines[0]['tokens'], lines[1:]
worst = 0.0
for t in range(1, min(len(steps) - 1, 60)):
    frames = [steps[t - 1]['obs'], steps[t]['obs']]
    mu = forward(plan, frames, [True, True])
    got = np.array(steps[t + 1]['action'])
    worst = max(worst, float(np.abs(mu - got).max()))
print(json.dumps({"steps_compared": min(len(steps) - 1, 60) - 1, "max_abs_diff": worst}))
if len(sys.argv) > 3:
    cases = []
    for t in (1, 5, 20, 40):
        frames = [steps[t - 1]['obs'], steps[t]['obs']]
        for valid in ([True, True], [False, True]):
            cases.append({"frames": frames, "valid": valid, "mean": forward(plan, frames, valid).tolist()})
    json.dump({"checkpoint": "static/models/box-pusher-gpt2-scratch/best_return.safetensors", "plan": plan,
               "cases": cases}, open(sys.argv[3], 'w'), indent=1)
