// The episode's engine, off the page's thread: the wasm Player (physics, matcher, policy) runs
// here and steps in real time × speed; the page only draws the frames it is sent. A step slower
// than its share of real time slows the simulation, never the page.
//
// Requests are `{id, op, args}` and get `{id, result}` or `{id, error}`, in order. While playing,
// the worker also posts `{type: "frames", ...}` batches (see `batch`), and `{type: "error"}` if a
// step fails.

import init, { Player } from "/pkg/tr2_web.js";

// At most this long stepping per wake-up: a policy that falls behind drops the backlog instead
// of catching up in a burst, so the page keeps getting frames at an even pace.
const BUDGET_MS = 12;

const ready = init();
let player = null;
let episode = 0; // the page's id of the episode being played
let clock = null; // {t0, stepped, rate} while playing
let sent = null; // the plan and tokens the page has (frames repeating them leave them out)
let plans = 0; // the plan count of the last frame posted
let prefill = true; // whether the next step is the first on a new plan (it fills the prefix cache)

function same(a, b) {
  if (a === b) return true;
  if (!a || !b || a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) {
    const x = a[i], y = b[i];
    if (x.length !== y.length) return false;
    for (let j = 0; j < x.length; j++) if (x[j] !== y[j]) return false;
  }
  return true;
}

// A frame as posted: its plan and tokens only when they differ from what the page has.
function slim(frame) {
  if (sent && same(frame.plan, sent.plan) && same(frame.tokens, sent.tokens)) {
    delete frame.plan;
    delete frame.tokens;
  } else {
    sent = { plan: frame.plan, tokens: frame.tokens };
  }
  if (frame.plans !== plans) prefill = true;
  plans = frame.plans;
  return frame;
}

// One step into `out`; returns whether the episode is over.
function stepOne(out) {
  const t0 = performance.now();
  const frames = JSON.parse(player.step(1));
  const ms = performance.now() - t0;
  if (frames.length === 0) return true;
  // The first step on a plan also fills the prefix cache; it is reported apart.
  (prefill ? out.prefillMs : out.stepMs).push(ms);
  prefill = false;
  const frame = frames[0];
  out.records.push({ frame: slim(frame), attention: JSON.parse(player.attention()) });
  return frame.done;
}

function batch() {
  return { type: "frames", episode, records: [], stepMs: [], prefillMs: [], playing: false, digest: null };
}

function finish(out) {
  out.digest = player.digest();
  out.playing = clock !== null;
  return out;
}

function loop() {
  if (!clock || !player) return;
  try {
    tick();
  } catch (e) {
    // A step that fails (the core refused something) ends the playing, not the worker.
    clock = null;
    postMessage({ type: "error", episode, error: String(e?.message || e) });
  }
}

function tick() {
  const start = performance.now();
  const due = Math.floor(((start - clock.t0) * clock.rate) / 1000) - clock.stepped;
  const out = batch();
  let over = false;
  for (let n = 0; n < due && !over && performance.now() - start < BUDGET_MS; n++) {
    over = stepOne(out);
    clock.stepped += 1;
  }
  if (over) clock = null;
  else if (Math.floor(((performance.now() - clock.t0) * clock.rate) / 1000) > clock.stepped + 1) {
    // Behind real time: the simulation slows down from here rather than rushing.
    clock.t0 = performance.now() - (clock.stepped * 1000) / clock.rate;
  }
  if (out.records.length > 0 || !clock) postMessage(finish(out));
  if (clock) {
    const next = clock.t0 + ((clock.stepped + 1) * 1000) / clock.rate;
    setTimeout(loop, Math.max(0, next - performance.now()));
  }
}

function need() {
  if (!player) throw new Error("no episode is loaded");
  return player;
}

const ops = {
  // A new episode: the player of `task` from `seed`, the oracle or a checkpoint's policy, and the
  // heuristic plan or the plan dreamed from `sketch`.
  open({ episode: id, task, seed, checkpoint, auto, sketch }) {
    clock = null;
    const old = player;
    player = null;
    old?.free();
    const p = new Player(task, BigInt(seed));
    try {
      if (checkpoint) p.load_checkpoint(checkpoint);
      p.set_auto_replan(JSON.stringify(auto));
      let frame = JSON.parse(p.frame());
      let planSource = "heuristic";
      if (sketch.length >= 2) {
        frame = JSON.parse(p.set_sketch(JSON.stringify(sketch)));
        planSource = "sketch";
      }
      player = p;
      episode = id;
      sent = null;
      prefill = true;
      return { scene: JSON.parse(p.scene()), frame: slim(frame), dt: p.dt(), digest: p.digest(), planSource };
    } catch (e) {
      p.free();
      throw e;
    }
  },
  // Plays at `speed` × real time until paused or the episode ends.
  play({ speed }) {
    need();
    clock = { t0: performance.now(), stepped: 0, rate: speed / player.dt() };
    loop();
  },
  speed({ speed }) {
    if (clock) clock = { t0: performance.now(), stepped: 0, rate: speed / player.dt() };
  },
  pause() {
    clock = null;
  },
  step() {
    need();
    clock = null;
    const out = batch();
    stepOne(out);
    return finish(out);
  },
  replan() {
    return { frame: slim(JSON.parse(need().replan())), digest: player.digest() };
  },
  intervene({ iv }) {
    return { frame: slim(JSON.parse(need().intervene(JSON.stringify(iv)))), digest: player.digest() };
  },
  auto({ auto }) {
    need().set_auto_replan(JSON.stringify(auto));
  },
  actions() {
    return JSON.parse(need().actions());
  },
};

onmessage = async ({ data: { id, op, args } }) => {
  try {
    await ready;
    postMessage({ id, result: ops[op](args || {}) });
  } catch (e) {
    postMessage({ id, error: String(e?.message || e) });
  }
};
