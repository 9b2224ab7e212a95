// The workbench page. The episode runs in the browser: the wasm Player (tr2-core
// compiled to wasm32) steps the physics, the matcher and the policy in a Web Worker
// (worker.js); this file draws the frames it sends, turns mouse input into sketches
// and interventions, and talks JSON to the server for tasks, checkpoints and jobs.

import init, { dream } from "/pkg/tr2_web.js";
import uPlot from "./vendor/uplot/uPlot.esm.js";
import { StackView } from "./stack3d.js";
import { DrawerView } from "./drawer3d.js";

const $ = (id) => document.getElementById(id);
const world = $("world");
const ctx = world.getContext("2d");

const AUTO_REPLAN = { on_final: true, lost_for: 15, timeout: null, max_plans: 16 };
const NO_REPLAN = { on_final: false, lost_for: null, timeout: null, max_plans: 16 };
// 1× is real time: the worker plays 1/dt steps a second, dt being the task's control period
// (Box Pusher 0.01 s, Couch and Block Stacking 0.05 s).
const stepsPerSecond = () => (st.dt ? 1 / st.dt : null);
let view3d = null; // created on the first Block Stacking episode (WebGL)
let drawerView = null; // created on the first Open Drawer episode

// The worker that owns the episode; `call` sends it one request and resolves with its reply.
const sim = {
  worker: new Worker("/worker.js", { type: "module" }),
  next: 0,
  waiting: new Map(),
  call(op, args) {
    const id = ++this.next;
    return new Promise((resolve, reject) => {
      this.waiting.set(id, { resolve, reject });
      this.worker.postMessage({ id, op, args });
    });
  },
};
sim.worker.onmessage = ({ data }) => {
  if (data.type === "frames") { received(data); return; }
  if (data.type === "error") {
    if (data.episode === st.episode) { showError(data.error); setPlaying(false, false); }
    return;
  }
  const w = sim.waiting.get(data.id);
  sim.waiting.delete(data.id);
  if (data.error !== undefined) w.reject(new Error(data.error)); else w.resolve(data.result);
};
sim.worker.onerror = (e) => showError(`player worker: ${e.message || e}`);

const st = {
  ready: false,
  live: false, // whether the worker holds the episode shown (false while a new one opens)
  episode: 0, // id of the episode last asked for; frames of older ones are dropped
  dt: null,
  digest: null,
  checkpoints: new Map(), // name → bytes
  frames: [], // recorded {frame, attention}
  view: null, // index into frames while scrubbing or replaying; null = live
  playing: false,
  replay: null, // a loaded episode file
  sketchMode: false,
  strokes: [],
  preview: null,
  planSource: "heuristic",
  drag: null,
  stepMs: [],
  prefillMs: [],
  frameMs: [],
  renderMs: [], // time render() takes on the page's thread, per drawn frame while playing
  lastRaf: null,
  acc: 0,
  jobs: [],
  selectedJob: null,
  charts: [],
  chartData: null,
  liveRollout: null,
  layoutMode: false,
  layout: [], // goal centres clicked on the table
  knock: null,
};

function showError(msg) { $("error").textContent = msg || ""; }
function pill(text, kind) { const p = $("wasm-status"); p.textContent = text; p.className = `pill ${kind || ""}`; }

async function api(path, opts = {}) {
  const res = await fetch(`/api/${path}`, opts.body === undefined ? { method: opts.method || "GET" } : {
    method: opts.method || "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(opts.body),
  });
  const data = await res.json();
  if (!res.ok) throw new Error(data.error || `HTTP ${res.status}`);
  return data;
}

function percentile(xs, p) {
  if (xs.length === 0) return null;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(p * s.length))];
}
const fmtMs = (xs) => xs.length ? `${percentile(xs, 0.5).toFixed(2)} / ${percentile(xs, 0.95).toFixed(2)} ms` : "–";

// ---------- the episode ----------

function current() {
  if (st.frames.length === 0) return null;
  return st.frames[st.view ?? st.frames.length - 1];
}

async function checkpointBytes(name) {
  if (!st.checkpoints.has(name)) {
    const res = await fetch(`/api/checkpoints/${name}`);
    if (!res.ok) throw new Error((await res.json()).error || `HTTP ${res.status}`);
    st.checkpoints.set(name, new Uint8Array(await res.arrayBuffer()));
  }
  return st.checkpoints.get(name);
}

function sketchPoints() { return st.strokes.flat(); }

async function newEpisode() {
  if (!st.ready) return;
  showError("");
  const id = ++st.episode;
  st.live = false; st.playing = false; st.view = null; st.replay = null;
  st.stepMs = []; st.prefillMs = []; st.frameMs = []; st.renderMs = []; st.playedMs = 0;
  $("play").textContent = "Play";
  try {
    const controller = $("controller").value;
    const checkpoint = controller === "oracle" ? null : await checkpointBytes(controller);
    const r = await sim.call("open", {
      episode: id, task: $("task").value, seed: Math.max(0, Number($("seed").value) | 0), checkpoint,
      auto: $("auto-replan").checked ? AUTO_REPLAN : NO_REPLAN, sketch: sketchPoints(),
    });
    // A newer episode was asked for while this one opened.
    if (id !== st.episode) return;
    st.staticScene = r.scene; st.dt = r.dt; st.digest = r.digest; st.planSource = r.planSource;
    st.frames = [{ frame: full(r.frame), attention: null }];
    st.live = true;
    pill(controller === "oracle" ? "player: oracle" : `player: ${controller}`, "ok");
  } catch (e) {
    if (id === st.episode) showError(String(e.message || e));
  }
  render();
}

// A batch of frames from the worker: recorded, and drawn at the next animation frame.
function received(b) {
  if (b.episode !== st.episode || !st.live) return;
  for (const r of b.records) st.frames.push({ frame: full(r.frame), attention: r.attention });
  st.stepMs.push(...b.stepMs); st.prefillMs.push(...b.prefillMs);
  st.digest = b.digest;
  if (!b.playing && st.playing && !st.replay) setPlaying(false, false);
  st.dirty = true;
}

// Sends a request about the episode shown (re-plan, intervention) and puts the frame it returns
// in place of the last one, unless another episode has been opened meanwhile.
function amend(op, args) {
  const id = st.episode;
  return sim.call(op, args).then((r) => { if (id === st.episode && st.live) replaceLast(r); });
}
function replaceLast(r) {
  st.digest = r.digest;
  st.frames[st.frames.length - 1] = { frame: full(r.frame), attention: current()?.attention ?? null };
  st.view = null;
  render();
}

// Frames carry only the moving parts of the scene, and no plan when it is the last frame's: the
// static parts (maze walls) come once per episode, a plan once per change.
function full(frame) {
  frame.scene = { ...st.staticScene, ...frame.scene };
  if (frame.plan === undefined) {
    const last = st.frames[st.frames.length - 1]?.frame;
    frame.plan = last.plan;
    frame.tokens = last.tokens;
  }
  return frame;
}

async function stepOnce() {
  if (!st.live) return;
  try { received(await sim.call("step")); } catch (e) { showError(String(e.message || e)); }
  render();
}

function tick(now) {
  if (st.lastRaf !== null && st.playing) { st.frameMs.push(now - st.lastRaf); st.playedMs += now - st.lastRaf; }
  st.lastRaf = now;
  if (st.playing && st.replay) {
    st.acc += Number($("speed").value) * (stepsPerSecond() ?? 20) / 60;
    while (st.acc >= 1) { st.acc -= 1; st.view = Math.min((st.view ?? 0) + 1, st.frames.length - 1); }
    if (st.view === st.frames.length - 1) setPlaying(false);
    st.dirty = true;
  }
  if (st.dirty) {
    st.dirty = false;
    const t0 = performance.now();
    render();
    if (st.playing) st.renderMs.push(performance.now() - t0);
  }
  requestAnimationFrame(tick);
}

// Starts or stops playing; a live episode is played by the worker (`tell` false: it stopped itself).
function setPlaying(on, tell = true) {
  st.playing = on;
  st.acc = 0;
  if (on && !st.replay) st.view = null;
  $("play").textContent = on ? "Pause" : "Play";
  if (tell && !st.replay && st.live) {
    sim.call(on ? "play" : "pause", { speed: Number($("speed").value) }).catch((e) => { showError(String(e.message || e)); setPlaying(false, false); });
  }
}
$("speed").onchange = () => { if (st.playing && !st.replay) sim.call("speed", { speed: Number($("speed").value) }); };

// ---------- drawing ----------

function scene() { return current()?.frame.scene; }

// The square of the world a canvas shows: Box Pusher's whole table, or the maze's bounding box.
function viewOf(s) {
  if (!s) return { cx: 0, cy: 0, half: 1 };
  if (s.kind !== "couch") return { cx: 0, cy: 0, half: s.view_half ?? s.world_half };
  let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
  for (const [a, b, c, d] of s.walls) { x0 = Math.min(x0, a); y0 = Math.min(y0, b); x1 = Math.max(x1, c); y1 = Math.max(y1, d); }
  return { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, half: Math.max(x1 - x0, y1 - y0) / 2 + 2 * s.unit };
}
function view(c = world) { return c === world ? viewOf(scene()) : viewOf(st.liveRollout?.scene); }
function toPx([x, y], c = world) {
  const v = view(c);
  return [(x - v.cx + v.half) / (2 * v.half) * c.width, (v.half - (y - v.cy)) / (2 * v.half) * c.height];
}
function toWorld(px, py) {
  const v = view();
  return [px / world.width * 2 * v.half - v.half + v.cx, v.half - py / world.height * 2 * v.half + v.cy];
}
function scale(len, c = world) { return len / (2 * view(c).half) * c.width; }

function square(g, c, xy, size, fill, angle = 0) {
  const [px, py] = toPx(xy, c); const s = scale(size, c);
  g.save(); g.translate(px, py); g.rotate(-angle); // the canvas y axis points down
  g.fillStyle = fill; g.fillRect(-s / 2, -s / 2, s, s);
  g.restore();
}

function polyline(g, c, points, color, width, dash = []) {
  if (!points || points.length === 0) return;
  g.save(); g.strokeStyle = color; g.lineWidth = width; g.setLineDash(dash); g.beginPath();
  points.forEach((p, i) => { const [x, y] = toPx(p, c); i ? g.lineTo(x, y) : g.moveTo(x, y); });
  g.stroke(); g.restore();
}

function drawScene(g, c, s) {
  g.clearRect(0, 0, c.width, c.height);
  if (s.kind === "couch") {
    g.fillStyle = "#3c4458";
    for (const [x0, y0, x1, y1] of s.walls) {
      const [a, b] = toPx([x0, y1], c); const [e, f] = toPx([x1, y0], c);
      g.fillRect(a, b, e - a + 0.5, f - b + 0.5);
    }
    g.fillStyle = "rgba(47, 111, 223, 0.08)";
    for (const ch of s.chambers) {
      const [x, y] = toPx(ch, c); const w = scale(3 * s.unit, c);
      g.fillRect(x - w / 2, y - w / 2, w, w);
    }
  } else {
    g.strokeStyle = "#9aa3b5"; g.lineWidth = 4; g.strokeRect(2, 2, c.width - 4, c.height - 4);
  }
  if (s.kind === "xmagical") {
    // SweepToTop's goal band: everything above its lower edge.
    const [, y] = toPx([0, s.goal_bottom], c);
    g.fillStyle = "rgba(31, 157, 85, 0.15)"; g.fillRect(0, 0, c.width, y);
    g.strokeStyle = "#1f9d55"; g.lineWidth = 1.5; g.beginPath(); g.moveTo(0, y); g.lineTo(c.width, y); g.stroke();
    return;
  }
  g.fillStyle = "rgba(31, 157, 85, 0.18)";
  const [gx, gy] = toPx(s.goal, c);
  g.beginPath(); g.arc(gx, gy, scale(s.success_radius, c), 0, 2 * Math.PI); g.fill();
  g.strokeStyle = "#1f9d55"; g.lineWidth = 1.5; g.stroke();
  for (const o of s.obstacles || []) square(g, c, o, 2 * s.half_size, "#c0392b");
}

function drawBodies(g, c, s) {
  if (s.kind === "couch") {
    const k = s.couch; const t = k.thickness;
    const [x, y] = toPx(k.centre, c);
    g.save(); g.translate(x, y); g.rotate(-k.heading);
    const px = (v) => scale(v, c);
    g.fillStyle = "#2f6fdf";
    // Local x points along the legs, local y along the bar; the canvas y axis points down.
    g.fillRect(px(-t), px(-k.bar * t), px(2 * t), px(2 * k.bar * t));
    for (const side of [-1, 1]) g.fillRect(px(t), px(side * t * (k.bar - 1) - t), px(2 * t), px(2 * t));
    g.restore();
    return;
  }
  if (s.kind === "xmagical") {
    for (const d of s.debris) square(g, c, d.at, 2 * s.debris_half, d.in_goal ? "#27ae60" : "#c0392b", d.angle);
    const [x, y] = toPx(s.agent, c);
    g.fillStyle = "#2f6fdf";
    if (s.stick) {
      // The stick lies across the heading; heading 0 faces +y.
      const [w, h] = s.stick.map((v) => scale(v, c));
      g.save(); g.translate(x, y); g.rotate(-s.heading); g.fillRect(-w / 2, -h / 2, w, h); g.restore();
    } else {
      g.beginPath(); g.arc(x, y, scale(s.robot_radius, c), 0, 2 * Math.PI); g.fill();
      g.fillStyle = "#1d4fae";
      for (const poly of s.fingers) {
        g.beginPath();
        poly.forEach((p, i) => { const [px, py] = toPx(p, c); i ? g.lineTo(px, py) : g.moveTo(px, py); });
        g.closePath(); g.fill();
      }
    }
    return;
  }
  const size = 2 * s.half_size;
  square(g, c, s.box, size, "#27ae60", s.box_angle || 0);
  square(g, c, s.agent, 2 * (s.agent_half ?? s.half_size), "#2f6fdf");
}

// Where each plan state puts the thing the plan moves: the box (Box Pusher) or the agent.
function objectOf(p) { return p.length >= 4 ? [p[2], p[3]] : [p[0], p[1]]; }

function attentionVector(att) {
  if (!att) return null;
  const layers = att.weights;
  const li = Math.min(Number($("att-layer").value || layers.length - 1), layers.length - 1);
  const heads = layers[li];
  const head = $("att-head").value;
  const n = att.plan_tokens;
  const v = new Array(n).fill(0);
  const use = head === "mean" ? heads : [heads[Math.min(Number(head), heads.length - 1)]];
  for (const h of use) for (let i = 0; i < n; i++) v[i] += h[i] / use.length;
  // Scaled to 0…1 per step, as the paper's figure.
  const lo = Math.min(...v), hi = Math.max(...v);
  return v.map((x) => (hi > lo ? (x - lo) / (hi - lo) : 0));
}

function heat(t) { return `rgb(${Math.round(255 * t)}, ${Math.round(80 + 100 * (1 - t))}, ${Math.round(255 * (1 - t))})`; }

function render() {
  const cur = current();
  ctx.clearRect(0, 0, world.width, world.height);
  if (!cur) return;
  const f = cur.frame;
  const is3d = f.scene.kind === "stack";
  const isDrawer = f.scene.kind === "drawer";
  world.classList.toggle("hidden", is3d || isDrawer);
  $("world3d").classList.toggle("hidden", !is3d);
  $("drawer3d").classList.toggle("hidden", !isDrawer);
  $("stack-tools").classList.toggle("hidden", !is3d);
  $("traj-export").classList.toggle("hidden", !is3d);
  // Stacking plans come from goal layouts, not 2-D sketches.
  for (const el of document.querySelectorAll(".sketch-only")) el.classList.toggle("hidden", is3d || isDrawer);
  if (is3d) {
    render3d(cur);
    return;
  }
  if (isDrawer) {
    if (!drawerView) drawerView = new DrawerView($("drawer3d"));
    if (drawerView.staticOf !== st.staticScene) { drawerView.setStatic(st.staticScene); drawerView.staticOf = st.staticScene; }
    const att = attentionOf(cur);
    drawerView.update(f, att, heat);
    renderStats(cur);
    renderAttention(att);
    renderTimeline();
    return;
  }
  drawScene(ctx, world, f.scene);
  const agentPath = f.plan.map((p) => [p[0], p[1]]);
  polyline(ctx, world, agentPath, "rgba(47, 111, 223, 0.55)", 2);
  if (f.plan[0]?.length === 8) {
    // SweepToTop: one path per debris.
    for (const k of [2, 4, 6]) polyline(ctx, world, f.plan.map((p) => [p[k], p[k + 1]]), "rgba(230, 126, 34, 0.8)", 2);
  } else if (f.plan[0]?.length >= 4) polyline(ctx, world, f.plan.map(objectOf), "rgba(230, 126, 34, 0.8)", 2);
  const m = f.plan[f.farthest];
  if (m) {
    const rings = m.length >= 4 ? [[[m[0], m[1]], "#2f6fdf"], [objectOf(m), "#e67e22"]] : [[objectOf(m), "#e67e22"]];
    for (const [xy, color] of rings) {
      const [x, y] = toPx(xy); ctx.strokeStyle = color; ctx.lineWidth = 2.5;
      ctx.beginPath(); ctx.arc(x, y, 9, 0, 2 * Math.PI); ctx.stroke();
    }
  }
  const att = attentionOf(cur);
  f.tokens.forEach((t, i) => {
    const [x, y] = toPx(objectOf(t));
    ctx.fillStyle = att ? heat(att[i] ?? 0) : "rgba(230, 126, 34, 0.9)";
    ctx.beginPath(); ctx.arc(x, y, att ? 3 + 5 * (att[i] ?? 0) : 3, 0, 2 * Math.PI); ctx.fill();
  });
  for (const s of st.strokes) polyline(ctx, world, s, "#8e44ad", 3);
  if (st.preview) polyline(ctx, world, st.preview.map(objectOf), "#8e44ad", 2, [6, 5]);
  drawBodies(ctx, world, f.scene);
  if (f.success) {
    ctx.fillStyle = "#1f9d55"; ctx.font = "bold 18px system-ui"; ctx.fillText("success", 12, 26);
  }
  renderStats(cur);
  renderAttention(att);
  renderTimeline();
}

function render3d(cur) {
  const f = cur.frame;
  if (!view3d) view3d = new StackView($("world3d"));
  if (view3d.staticOf !== st.staticScene) { view3d.setStatic(st.staticScene); view3d.staticOf = st.staticScene; }
  const att = attentionOf(cur);
  const shown = st.layoutMode ? { ...f, scene: { ...f.scene }, plan: [], tokens: [] } : f;
  view3d.update(shown, att, heat);
  if (st.layoutMode || view3d.layoutMeshes?.length) view3d.showLayout(st.layoutMode ? st.layout : [], st.staticScene.half);
  renderStats(cur);
  renderAttention(att);
  renderTimeline();
}

function renderStats(cur) {
  const f = cur.frame;
  const term = (name) => (f.terms.find(([n]) => n === name)?.[1] ?? 0).toFixed(3);
  $("s-step").textContent = st.view !== null ? `${f.step} (frame ${st.view + 1}/${st.frames.length})` : f.step;
  $("s-success").textContent = f.success ? "yes" : "no";
  $("s-success").style.color = f.success ? "var(--ok)" : "";
  $("s-plans").textContent = f.plans;
  $("s-match").textContent = `${f.farthest} / ${f.plan.length - 1}`;
  $("s-reward").textContent = f.reward.toFixed(3);
  $("s-progress").textContent = term("progress");
  $("s-end").textContent = term("end_bonus");
  $("s-task").textContent = term("task");
  $("s-step-ms").textContent = fmtMs(st.stepMs);
  $("s-frame-ms").textContent = fmtMs(st.frameMs);
  $("s-digest").textContent = st.live && st.digest ? st.digest.slice(0, 16) + "…" : "–";
}

function renderAttention(att) {
  const c = $("attention"); const g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  $("att-note").style.display = att ? "none" : "";
  if (!att) return;
  const w = c.width / att.length;
  att.forEach((t, i) => { g.fillStyle = heat(t); g.fillRect(i * w, 0, Math.ceil(w), c.height - 14); });
  g.fillStyle = "#6b7385"; g.font = "10px system-ui";
  g.fillText("plan token 0", 2, c.height - 3);
  g.fillText(`${att.length - 1}`, c.width - 14, c.height - 3);
}

// Each recorded frame's attention vector for the layer and head shown, computed once.
const attCache = new WeakMap();
function attentionOf(rec) {
  if (!rec.attention) return null;
  const key = `${$("att-layer").value}/${$("att-head").value}`;
  let c = attCache.get(rec);
  if (c?.key !== key) { c = { key, v: attentionVector(rec.attention) }; attCache.set(rec, c); }
  return c.v;
}

// heat() as bytes, 256 steps.
const HEAT = Array.from({ length: 256 }, (_, i) => {
  const t = i / 255;
  return [Math.round(255 * t), Math.round(80 + 100 * (1 - t)), Math.round(255 * (1 - t))];
});

// The timeline: one column per frame (frames binned when there are more than pixels), the
// attention over plan tokens top to bottom, or the matched plan index for the oracle. Drawn
// as one image, so that a long episode costs the same as a short one.
function renderTimeline() {
  const c = $("timeline"); const g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const n = st.frames.length;
  if (n === 0) return;
  const cols = Math.min(n, c.width), h = c.height;
  const img = new ImageData(cols, h);
  const px = img.data;
  for (let col = 0; col < cols; col++) {
    const rec = st.frames[Math.min(n - 1, Math.floor(((col + 0.5) * n) / cols))];
    const att = attentionOf(rec);
    const put = (y, [r, gr, b]) => { const i = 4 * (y * cols + col); px[i] = r; px[i + 1] = gr; px[i + 2] = b; px[i + 3] = 255; };
    if (att) {
      for (let y = 0; y < h; y++) put(y, HEAT[Math.round(255 * (att[Math.floor((y * att.length) / h)] ?? 0))]);
    } else {
      const f = rec.frame;
      const y = Math.round(h * (1 - f.farthest / Math.max(1, f.plan.length - 1)));
      for (let k = y - 1; k <= y + 1; k++) if (k >= 0 && k < h) put(k, [0x2f, 0x6f, 0xdf]);
    }
  }
  st.timelineCanvas ??= document.createElement("canvas");
  const off = st.timelineCanvas;
  off.width = cols; off.height = h;
  off.getContext("2d").putImageData(img, 0, 0);
  g.imageSmoothingEnabled = false;
  g.drawImage(off, 0, 0, cols, h, 0, 0, c.width, h);
  const at = st.view ?? n - 1;
  g.fillStyle = "#1d2330"; g.fillRect(Math.min((at * c.width) / n, c.width - 2), 0, 2, h);
}

// ---------- mouse: sketching, dragging, scrubbing ----------

function eventXY(e) {
  const r = world.getBoundingClientRect();
  return toWorld((e.clientX - r.left) * world.width / r.width, (e.clientY - r.top) * world.height / r.height);
}

function updatePreview() {
  const pts = sketchPoints();
  st.preview = null;
  if (pts.length >= 2) {
    try { st.preview = JSON.parse(dream($("task").value, BigInt(Number($("seed").value) | 0), JSON.stringify(pts))); showError(""); }
    catch (e) { showError(`sketch refused: ${e.message || e}`); }
  }
  $("sketch-undo").disabled = st.strokes.length === 0;
  $("sketch-clear").disabled = st.strokes.length === 0;
}

world.addEventListener("mousedown", (e) => {
  if (!st.ready) return;
  const xy = eventXY(e);
  if (st.sketchMode) {
    st.strokes.push([xy]);
    st.drawing = true;
    return;
  }
  const s = scene();
  if (!s || !st.live || st.replay) return;
  if (s.kind === "couch") {
    const grab = s.couch.bar * s.couch.thickness;
    st.drag = Math.hypot(s.couch.centre[0] - xy[0], s.couch.centre[1] - xy[1]) < grab ? "couch" : null;
    return;
  }
  if (s.kind === "xmagical") {
    // A debris dragged mid-episode: the player's auto re-plan makes a plan from where it lands.
    const i = s.debris.findIndex((d) => Math.hypot(d.at[0] - xy[0], d.at[1] - xy[1]) < 1.5 * s.debris_half);
    st.drag = i >= 0 ? `debris${i}` : null;
    return;
  }
  const near = (p) => Math.hypot(p[0] - xy[0], p[1] - xy[1]) < 2 * s.half_size;
  st.drag = near(s.box) ? "box" : near(s.agent) ? "agent" : null;
});

window.addEventListener("mousemove", (e) => {
  if (st.sketchMode && st.drawing) {
    const stroke = st.strokes[st.strokes.length - 1];
    const xy = eventXY(e); const last = stroke[stroke.length - 1];
    if (Math.hypot(xy[0] - last[0], xy[1] - last[1]) > 0.01 * view().half) { stroke.push(xy); updatePreview(); render(); }
  } else if (st.drag) {
    amend("intervene", { iv: { kind: "place", body: st.drag, xy: eventXY(e) } })
      .catch((err) => { showError(String(err.message || err)); st.drag = null; });
  }
});

window.addEventListener("mouseup", async () => {
  if (st.sketchMode && st.drawing) {
    st.drawing = false;
    updatePreview();
    await newEpisode();
  }
  st.drag = null;
});

// Block Stacking: drag a block and drop it on the table to move it there (off the tower, say),
// click the table to place custom goals; any other drag orbits the camera.
$("world3d").addEventListener("pointerdown", (e) => {
  if (!view3d || !st.ready) return;
  if (st.layoutMode) {
    // A click on a placed goal stacks the new goal on top of that column; elsewhere it sits on the table.
    const h = st.staticScene.half;
    const hit = view3d.pickLayout(e);
    const p = hit !== null ? st.layout[hit] : view3d.tablePoint(e);
    if (!p) return;
    const column = hit === null ? [] : st.layout.filter((g) => Math.hypot(g[0] - p[0], g[1] - p[1]) < 1e-6);
    const top = column.reduce((z, g) => Math.max(z, g[2]), -h);
    st.layout.push([p[0], p[1], top + 2 * h]);
    $("layout-build").disabled = false; $("layout-clear").disabled = false;
    render();
    return;
  }
  const block = view3d.pickBlock(e);
  if (block === null || !st.live || st.replay) return;
  view3d.controls.enabled = false;
  st.knock = { block };
});
window.addEventListener("pointerup", (e) => {
  if (!st.knock) return;
  const { block } = st.knock;
  st.knock = null;
  view3d.controls.enabled = true;
  const to = view3d.tablePoint(e);
  if (!to) return;
  // The block lands where it is dropped; the core refuses a drop into another block.
  amend("intervene", { iv: { kind: "place", body: `block${block}`, xy: [to[0], to[1]] } })
    .catch((err) => showError(String(err.message || err)));
});
// Open Drawer: drag a drawer along its rail (x) to shut or open it; any other drag orbits.
$("drawer3d").addEventListener("pointerdown", (e) => {
  if (!drawerView || !st.live || st.replay) return;
  const hit = drawerView.pickDrawer(e);
  if (!hit) return;
  drawerView.controls.enabled = false;
  st.slide = { drawer: hit.drawer, grab: hit.at, open: scene().open[hit.drawer], busy: false };
});
window.addEventListener("pointermove", (e) => {
  const sl = st.slide;
  if (!sl || sl.busy) return;
  const p = drawerView.planePoint(e, sl.grab[2]);
  if (!p) return;
  // The drawer's front goes where the grabbed point is dragged along x (0 is shut).
  sl.busy = true;
  amend("intervene", { iv: { kind: "place", body: `drawer${sl.drawer}`, xy: [-sl.open + (p[0] - sl.grab[0]), 0] } })
    .catch((err) => showError(String(err.message || err)))
    .finally(() => { sl.busy = false; });
});
window.addEventListener("pointerup", () => {
  if (!st.slide) return;
  st.slide = null;
  drawerView.controls.enabled = true;
});
$("layout-toggle").onclick = () => {
  st.layoutMode = !st.layoutMode;
  $("layout-toggle").classList.toggle("on", st.layoutMode);
  $("layout-note").textContent = st.layoutMode
    ? "Click the table to place goals (a click on a goal stacks on it), then Build it."
    : "Drag a block off the tower and drop it anywhere on the table; the policy re-plans from there and rebuilds. Drag elsewhere to orbit the camera.";
  render();
};
$("layout-clear").onclick = () => { st.layout = []; $("layout-build").disabled = true; $("layout-clear").disabled = true; render(); };
$("layout-build").onclick = async () => {
  if (st.layout.length === 0) return;
  const id = `stack-custom:${JSON.stringify(st.layout.map((g) => g.map((v) => Math.round(v * 1000) / 1000)))}`;
  let opt = [...$("task").options].find((o) => o.value.startsWith("stack-custom:"));
  if (!opt) { opt = document.createElement("option"); $("task").appendChild(opt); }
  opt.value = id; opt.textContent = `stack-custom (${st.layout.length} blocks)`;
  $("task").value = id;
  st.layoutMode = false; $("layout-toggle").classList.remove("on");
  await loadCheckpointList().catch((e) => showError(String(e.message || e)));
  await newEpisode();
};

// The executable trajectory: hand position and gripper width per control step (paper App. A),
// the form a real arm could replay.
function executable() {
  return st.frames.map((r) => ({
    step: r.frame.step, hand: r.frame.scene.hand, gripper_width: r.frame.scene.openings[0] + r.frame.scene.openings[1],
  }));
}
function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}
$("export-csv").onclick = () => {
  const rows = executable().map((r) => [r.step, ...r.hand, r.gripper_width].map((v) => +v.toFixed(5)).join(","));
  download(`${$("task").value.split(":")[0]}-seed${$("seed").value}-trajectory.csv`, ["step,hand_x,hand_y,hand_z,gripper_width", ...rows].join("\n") + "\n", "text/csv");
};
$("export-traj-json").onclick = () => {
  const doc = { format: "tr2-executable-trajectory", version: 1, task: $("task").value, seed: Number($("seed").value), dt: 0.05, steps: executable() };
  download(`${$("task").value.split(":")[0]}-seed${$("seed").value}-trajectory.json`, JSON.stringify(doc), "application/json");
};

function scrub(e) {
  const c = $("timeline"); const r = c.getBoundingClientRect();
  const i = Math.floor((e.clientX - r.left) / r.width * st.frames.length);
  setPlaying(false);
  st.view = Math.max(0, Math.min(st.frames.length - 1, i));
  render();
}
$("timeline").addEventListener("mousedown", (e) => { st.scrubbing = true; scrub(e); });
window.addEventListener("mousemove", (e) => { if (st.scrubbing) scrub(e); });
window.addEventListener("mouseup", () => { st.scrubbing = false; });

// ---------- buttons ----------

$("sketch-toggle").onclick = () => {
  st.sketchMode = !st.sketchMode;
  $("sketch-toggle").classList.toggle("on", st.sketchMode);
  world.style.cursor = st.sketchMode ? "crosshair" : "grab";
};
$("sketch-undo").onclick = () => { st.strokes.pop(); updatePreview(); newEpisode(); };
$("sketch-clear").onclick = () => { st.strokes = []; updatePreview(); newEpisode(); };
$("heuristic").onclick = () => { st.strokes = []; updatePreview(); newEpisode(); };
$("play").onclick = () => {
  if (st.replay) { if (st.view === st.frames.length - 1) st.view = 0; setPlaying(!st.playing); return; }
  st.view = null; // back to the live end after scrubbing
  if (!st.live || current()?.frame.done) return;
  setPlaying(!st.playing);
};
$("step").onclick = () => { setPlaying(false); if (st.replay) { st.view = Math.min((st.view ?? 0) + 1, st.frames.length - 1); render(); } else { st.view = null; stepOnce(); } };
$("reset").onclick = () => newEpisode();
$("replan").onclick = () => {
  if (!st.live || st.replay) return;
  amend("replan").catch((e) => showError(String(e.message || e)));
};
$("auto-replan").onchange = () => {
  if (st.live) sim.call("auto", { auto: $("auto-replan").checked ? AUTO_REPLAN : NO_REPLAN }).catch((e) => showError(String(e.message || e)));
};
for (const id of ["task", "seed", "controller"]) {
  $(id).onchange = async () => {
    if (id !== "controller") { st.strokes = []; updatePreview(); }
    // Each task family has its own checkpoints.
    if (id === "task") { syncEmbodiment(); await loadCheckpointList().catch((e) => showError(String(e.message || e))); }
    newEpisode();
  };
}

// X-Magical's embodiment switch: one plan, four bodies. The seed and the sketch stay; the
// episode restarts with the other body (its own policies, or the oracle).
function syncEmbodiment() {
  const m = /^xmagical-(\w+)$/.exec($("task").value);
  $("embodiment-row").hidden = !m;
  if (m) $("embodiment").value = m[1];
}
$("embodiment").onchange = async () => {
  $("task").value = `xmagical-${$("embodiment").value}`;
  await loadCheckpointList().catch((e) => showError(String(e.message || e)));
  updatePreview();
  newEpisode();
};
for (const id of ["att-layer", "att-head"]) $(id).onchange = render;

$("export").onclick = async () => {
  if (!st.live || st.frames.length === 0) return;
  const episode = {
    format: "tr2-episode", version: 1, task: $("task").value, seed: Number($("seed").value),
    controller: $("controller").value, sketch: sketchPoints(), plan: st.frames[0].frame.plan,
    actions: await sim.call("actions"), digest: st.digest, frames: st.frames,
  };
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([JSON.stringify(episode)], { type: "application/json" }));
  a.download = `${episode.task}-seed${episode.seed}.json`;
  a.click();
  URL.revokeObjectURL(a.href);
};

function loadEpisode(text) {
  const ep = JSON.parse(text);
  if (ep.format !== "tr2-episode" || !Array.isArray(ep.frames) || ep.frames.length === 0
    || !ep.frames.every((r) => r && r.frame && Array.isArray(r.frame.plan))) {
    throw new Error("not a tr2 episode file");
  }
  setPlaying(false);
  st.episode += 1; st.live = false; // the worker's episode is no longer the one shown
  st.replay = ep; st.frames = ep.frames; st.view = 0;
  pill(`replay: ${ep.task} seed ${ep.seed} (${ep.frames.length} frames)`, "ok");
  render();
}
$("load").onchange = async (e) => {
  const file = e.target.files[0];
  if (!file) return;
  try { loadEpisode(await file.text()); } catch (err) { showError(`load: ${err.message || err}`); }
  e.target.value = "";
};

// ---------- training tab ----------

for (const b of document.querySelectorAll(".tab")) {
  b.onclick = () => {
    for (const t of document.querySelectorAll(".tab")) t.classList.toggle("active", t === b);
    for (const v of document.querySelectorAll(".view")) v.classList.toggle("hidden", v.id !== b.dataset.tab);
    if (b.dataset.tab === "training") refreshJobs();
  };
}

const CHARTS = [["return_mean", "mean return"], ["success_rate", "success rate"], ["approx_kl", "approx KL"], ["sps", "env steps / s"]];

function buildCharts(metrics) {
  for (const c of st.charts) c.destroy();
  st.charts = [];
  $("charts").innerHTML = "";
  st.chartData = [metrics.map((m) => m.epoch), ...CHARTS.map(([k]) => metrics.map((m) => m[k]))];
  CHARTS.forEach(([key, label], i) => {
    const el = document.createElement("div");
    el.dataset.key = key;
    $("charts").appendChild(el);
    const opts = {
      title: label, width: 330, height: 190,
      scales: { x: { time: false } },
      series: [{ label: "epoch" }, { label, stroke: ["#2f6fdf", "#1f9d55", "#c0392b", "#8e44ad"][i], width: 2, points: { show: true, size: 4 } }],
    };
    st.charts.push(new uPlot(opts, [st.chartData[0], st.chartData[i + 1]], el));
  });
}

function addMetrics(m) {
  if (!st.chartData) return;
  st.chartData[0].push(m.epoch);
  CHARTS.forEach(([k], i) => st.chartData[i + 1].push(m[k]));
  st.charts.forEach((c, i) => c.setData([st.chartData[0], st.chartData[i + 1]]));
}

async function selectJob(id) {
  st.selectedJob = id;
  $("chart-title").textContent = `job ${id}`;
  try { buildCharts(await api(`jobs/${id}/metrics`)); } catch (e) { $("job-error").textContent = e.message; }
  renderJobs();
}

function renderJobs() {
  const body = $("jobs").querySelector("tbody");
  body.innerHTML = "";
  for (const j of [...st.jobs].reverse()) {
    const tr = document.createElement("tr");
    tr.className = j.id === st.selectedJob ? "selected" : "";
    const name = j.spec.kind === "train" ? j.spec.preset : `eval ${j.spec.task}`;
    tr.innerHTML = `<td title="${j.id}">${name}</td><td class="status-${j.status}">${j.status}</td><td>${j.epoch}</td><td></td>`;
    tr.onclick = () => selectJob(j.id);
    const actions = tr.lastChild;
    if (j.status === "running") {
      const stop = document.createElement("button"); stop.textContent = "Stop";
      stop.onclick = async (e) => { e.stopPropagation(); try { await api(`jobs/${j.id}`, { method: "DELETE" }); } catch (err) { $("job-error").textContent = err.message; } };
      actions.appendChild(stop);
    }
    // A stopped, interrupted or failed run goes on from its last committed epoch.
    if (j.spec.kind === "train" && j.epoch > 0 && ["cancelled", "interrupted", "failed"].includes(j.status)) {
      const resume = document.createElement("button"); resume.textContent = "Resume";
      resume.onclick = async (e) => {
        e.stopPropagation();
        try { await api(`jobs/${j.id}/resume`, { method: "POST" }); await refreshJobs(); } catch (err) { $("job-error").textContent = err.message; }
      };
      actions.appendChild(resume);
    }
    if (j.spec.kind === "train" && j.epoch > 0) {
      const open = document.createElement("button"); open.textContent = "Open in player";
      open.onclick = async (e) => { e.stopPropagation(); await openInPlayer(`runs/${j.id}/latest.safetensors`); };
      actions.appendChild(open);
    }
    body.appendChild(tr);
  }
}

async function refreshJobs() {
  try { st.jobs = await api("jobs"); renderJobs(); } catch (e) { $("job-error").textContent = e.message; }
}

async function openInPlayer(name) {
  await loadCheckpointList();
  $("controller").value = name;
  $("tab-player").click();
  await newEpisode();
}

$("job-start").onclick = async () => {
  $("job-error").textContent = "";
  const overrides = [
    `ppo.epochs=${$("f-epochs").value}`, `ppo.n_envs=${$("f-envs").value}`,
    `ppo.steps_per_epoch=${$("f-steps").value}`, `ppo.minibatch=${$("f-minibatch").value}`, `ppo.lr=${$("f-lr").value}`,
  ];
  try {
    const job = await api("jobs", { body: { kind: "train", preset: $("preset").value, overrides, seed: Number($("f-seed").value) } });
    await refreshJobs();
    await selectJob(job.id);
  } catch (e) { $("job-error").textContent = e.message; }
};

function drawLive() {
  const c = $("live"); const g = c.getContext("2d");
  const ev = st.liveRollout;
  if (!ev) return;
  if (ev.scene.kind === "stack" || ev.scene.kind === "drawer") {
    g.clearRect(0, 0, c.width, c.height);
    g.fillStyle = "#1d2330"; g.font = "12px system-ui";
    g.fillText(`epoch ${ev.epoch} · ${ev.success ? "success" : "no success"} — open it in the player (3-D)`, 8, c.height - 8);
    return;
  }
  const i = Math.min(ev.t, ev.states.length - 1);
  const s = { ...ev.scene, agent: ev.states[i].slice(0, 2), box: ev.states[i].slice(2, 4) };
  drawScene(g, c, s);
  polyline(g, c, ev.plan.map(objectOf), "rgba(230, 126, 34, 0.8)", 1.5);
  if (s.kind === "couch") {
    const [x, y] = toPx(s.agent, c); g.fillStyle = "#2f6fdf"; g.beginPath(); g.arc(x, y, 4, 0, 2 * Math.PI); g.fill();
  } else {
    drawBodies(g, c, s);
  }
  g.fillStyle = "#1d2330"; g.font = "12px system-ui";
  g.fillText(`epoch ${ev.epoch} · step ${i} · ${ev.success ? "success" : "no success"}`, 8, c.height - 8);
  if (ev.t < ev.states.length - 1) { ev.t += 2; requestAnimationFrame(drawLive); }
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/api/ws`);
  ws.onopen = () => ws.send(JSON.stringify({ subscribe: "*" }));
  ws.onmessage = (msg) => {
    const ev = JSON.parse(msg.data);
    if (ev.type === "status") {
      const i = st.jobs.findIndex((j) => j.id === ev.job);
      if (i >= 0) st.jobs[i] = ev.info; else st.jobs.push(ev.info);
      renderJobs();
      if (ev.info.status !== "running") loadCheckpointList();
    } else if (ev.type === "metrics") {
      const j = st.jobs.find((j) => j.id === ev.job);
      if (j) { j.epoch = ev.metrics.epoch; renderJobs(); }
      if (ev.job === st.selectedJob) addMetrics(ev.metrics);
    } else if (ev.type === "rollout" && ev.job === st.selectedJob) {
      st.liveRollout = { ...ev, t: 0 };
      $("live-note").textContent = `job ${ev.job}`;
      drawLive();
    }
  };
  ws.onclose = () => setTimeout(connect, 2000);
}

// ---------- start-up ----------

async function loadCheckpointList() {
  const sel = $("controller");
  const keep = sel.value;
  const rows = await api("checkpoints");
  sel.innerHTML = '<option value="oracle">oracle (scripted)</option>';
  // A policy trained on one task of a family runs on all of them (a stack-train policy builds towers);
  // the server names each task's and checkpoint's family.
  const task = $("task").value;
  const family = taskFamilies.find((f) => task.startsWith(f)) ?? task;
  for (const c of rows.filter((r) => !r.error && r.family === family)) {
    const o = document.createElement("option");
    o.value = c.name;
    const measured = (c.results || []).find((r) => r.task === task && !r.pool);
    const rate = measured ? ` — ${(100 * measured.success_rate).toFixed(1)}% on ${task} (${measured.episodes} ep.)` : "";
    o.textContent = c.label ? `${c.default ? "★ " : ""}${c.label}${rate}` : `${c.name} (${c.model})`;
    o.title = c.name;
    sel.appendChild(o);
  }
  if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
}

// Task families the server knows (box-pusher, couch, …; a task of no family is its own).
let taskFamilies = [];

async function start() {
  try {
    const tasks = await api("tasks");
    taskFamilies = [...new Set(tasks.map((t) => t.family))];
    for (const t of tasks) {
      const o = document.createElement("option"); o.value = t.id; o.textContent = t.id; $("task").appendChild(o);
    }
    for (const p of await api("presets")) {
      const o = document.createElement("option"); o.value = p; o.textContent = p; $("preset").appendChild(o);
    }
    const params = new URLSearchParams(location.search);
    const wanted = params.get("task");
    if (wanted) {
      // Any id the registry builds may be asked for (stack-tower-9, a custom layout), not only the listed ones.
      if (![...$("task").options].some((o) => o.value === wanted)) {
        const o = document.createElement("option"); o.value = wanted; o.textContent = wanted.split(":")[0]; $("task").appendChild(o);
      }
      $("task").value = wanted;
    }
    if (params.get("seed")) $("seed").value = params.get("seed");
    syncEmbodiment();
    await loadCheckpointList();
    if (params.get("controller")) $("controller").value = params.get("controller");
    for (let l = 0; l < 4; l++) {
      const o = document.createElement("option"); o.value = l; o.textContent = l; $("att-layer").appendChild(o);
    }
    $("att-layer").value = 3;
    for (let h = 0; h < 2; h++) {
      const o = document.createElement("option"); o.value = h; o.textContent = h; $("att-head").appendChild(o);
    }
    await init();
    st.ready = true;
    await newEpisode();
    connect();
    refreshJobs();
  } catch (e) {
    pill("player failed to load", "bad");
    showError(String(e.message || e));
  }
  requestAnimationFrame(tick);
}

// What the end-to-end tests read; nothing in the page depends on it.
window.tr2 = {
  state: () => {
    const cur = current()?.frame;
    const att = $("attention").getContext("2d").getImageData(0, 0, $("attention").width, $("attention").height).data;
    let inked = 0;
    for (let i = 3; i < att.length; i += 4) if (att[i] > 0) inked++;
    return {
      // While a new episode opens there is none: `frames` is 0 until the worker has it.
      ready: st.ready, live: st.live, frames: st.live || st.replay ? st.frames.length : 0, step: cur?.step ?? 0, success: !!cur?.success, done: !!cur?.done,
      plans: cur?.plans ?? 0, planPoints: cur?.plan.length ?? 0, planSource: st.planSource, playing: st.playing,
      attentionInk: inked, stepMs: st.stepMs, prefillMs: st.prefillMs, frameMs: st.frameMs, renderMs: st.renderMs, digest: st.live ? st.digest : null, stepsPerSecond: stepsPerSecond(), playedMs: st.playedMs,
      chartPoints: st.chartData ? st.chartData[0].length : 0, selectedJob: st.selectedJob,
      box: cur?.scene.box, agent: cur?.scene.agent, goal: cur?.scene.goal, debris: cur?.scene.debris, error: $("error").textContent,
      task: $("task").value, blocks: cur?.scene.blocks, current: cur?.scene.current, hand: cur?.scene.hand,
      goals: st.staticScene?.goals, layout: st.layout, open: cur?.scene.open, target: cur?.scene.target, aabb: cur?.scene.aabb, executable: cur?.scene.kind === "stack" ? executable().length : 0,
      sketch: sketchPoints(),
    };
  },
  // The actions the player took this episode, for comparing with a native rollout.
  actions: () => (st.live ? sim.call("actions") : []),
  // Canvas pixels of a world point in the 3-D view (Block Stacking).
  toPixels: (xyz) => (scene()?.kind === "drawer" ? drawerView : view3d)?.toPixels(xyz) ?? null,
  loadEpisode,
};

start();
