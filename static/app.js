// The workbench page: pick a task and seed, view its heuristic plan, or sketch one.
// All state lives on the server (tr2 serve); this file only draws and sends JSON.

const $ = (id) => document.getElementById(id);
const canvas = $("world");
const ctx = canvas.getContext("2d");
let tasks = [];
let current = null; // the last plan response
let sketching = false;
let sketch = [];

function showError(msg) { $("error").textContent = msg || ""; }
function showStatus(msg) { $("status").textContent = msg || ""; }

async function api(path, body) {
  const res = await fetch(`/api/${path}`, body === undefined ? {} : {
    method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body),
  });
  const data = await res.json();
  if (!res.ok) throw new Error(data.error || `HTTP ${res.status}`);
  return data;
}

function half() { return current?.scene?.world_half ?? 1.0; }
function toPx([x, y]) { const h = half(); return [(x + h) / (2 * h) * canvas.width, (h - y) / (2 * h) * canvas.height]; }
function toWorld(px, py) { const h = half(); return [px / canvas.width * 2 * h - h, h - py / canvas.height * 2 * h]; }

function square([x, y], size, fill) {
  const [px, py] = toPx([x, y]);
  const s = size / (2 * half()) * canvas.width;
  ctx.fillStyle = fill;
  ctx.fillRect(px - s / 2, py - s / 2, s, s);
}

function path(points, color, width) {
  if (points.length === 0) return;
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
  points.forEach((p, i) => { const [px, py] = toPx(p); i ? ctx.lineTo(px, py) : ctx.moveTo(px, py); });
  ctx.stroke();
}

function draw() {
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (!current) return;
  const s = current.scene;
  const size = 2 * s.half_size;
  ctx.fillStyle = "rgba(40, 160, 60, 0.25)";
  const [gx, gy] = toPx(s.goal);
  ctx.beginPath(); ctx.arc(gx, gy, s.success_radius / (2 * half()) * canvas.width, 0, 2 * Math.PI); ctx.fill();
  for (const o of s.obstacles) square(o, size, "#c0392b");
  const states = current.states;
  path(states.map((st) => [st[2], st[3]]), "#2e8b57", 3);   // the box's path
  path(states.map((st) => [st[0], st[1]]), "#2c6fbb", 1.5); // the agent's path
  for (const t of current.tokens) { const [px, py] = toPx([t[0], t[1]]); ctx.fillStyle = "#2c6fbb"; ctx.fillRect(px - 2, py - 2, 4, 4); }
  square(s.box, size, "#27ae60");
  square(s.agent, size, "#34495e");
  if (sketch.length) path([s.agent, ...sketch], "#e67e22", 2);
}

// Plays a server-side rollout back on the canvas, one frame per animation tick.
async function runRollout() {
  showError("");
  const body = { task: $("task").value, seed: Number($("seed").value), controller: $("controller").value };
  if (sketch.length) body.sketch = sketch;
  let frames;
  try {
    frames = (await api("rollout", body)).frames;
  } catch (e) {
    showError(e.message);
    return;
  }
  let i = 0;
  const tick = () => {
    const f = frames[i];
    current = { ...current, scene: f.scene, states: f.plan, tokens: current?.tokens ?? [] };
    draw();
    const terms = f.terms.map(([k, v]) => `${k} ${v.toFixed(2)}`).join(", ");
    $("episode").textContent = `step ${f.step} · matched ${f.farthest}/${f.plan.length - 1} · ${terms}${f.success ? " · success" : ""}`;
    i += 1;
    if (i < frames.length) requestAnimationFrame(tick);
  };
  tick();
}

async function loadPlan(withSketch) {
  showError("");
  try {
    const body = { task: $("task").value, seed: Number($("seed").value) };
    if (withSketch) body.sketch = sketch;
    current = await api("plan", body);
    showStatus(`${current.source} plan: ${current.states.length} states, ${current.tokens.length} tokens (ε = ${current.epsilon.toFixed(3)})`);
  } catch (e) {
    showError(e.message);
  }
  draw();
}

canvas.addEventListener("click", (ev) => {
  if (!sketching) return;
  const r = canvas.getBoundingClientRect();
  sketch.push(toWorld(ev.clientX - r.left, ev.clientY - r.top));
  draw();
});

$("heuristic").onclick = () => { sketch = []; loadPlan(false); };
$("sketch-toggle").onclick = () => {
  sketching = !sketching;
  $("sketch-toggle").textContent = sketching ? "Stop sketching" : "Sketch";
  $("sketch-send").disabled = !sketching; $("sketch-clear").disabled = !sketching;
};
$("sketch-send").onclick = () => loadPlan(true);
$("run").onclick = () => runRollout();
$("sketch-clear").onclick = () => { sketch = []; draw(); };
$("task").onchange = () => loadPlan(false);
$("seed").onchange = () => loadPlan(false);

async function init() {
  try {
    tasks = await api("tasks");
    for (const t of tasks) $("task").add(new Option(`${t.id}`, t.id));
    const cks = await api("checkpoints");
    $("checkpoints").innerHTML = cks.length ? "" : "<li>none shipped yet</li>";
    for (const c of cks) {
      const li = document.createElement("li");
      li.textContent = c.error ? `${c.name}: ${c.error}` : `${c.name} (${c.model}, ${c.task})`;
      $("checkpoints").append(li);
      if (!c.error) $("controller").add(new Option(`policy: ${c.name}`, c.name));
    }
    const params = new URLSearchParams(location.search);
    if (params.has("task")) $("task").value = params.get("task");
    if (params.has("seed")) $("seed").value = params.get("seed");
    await loadPlan(false);
    // `?run` plays a rollout right away (handy for links and screenshots).
    if (params.has("run")) await runRollout();
  } catch (e) {
    showError(`cannot reach the server: ${e.message}`);
  }
}
init();
