// Headless Chromium against a running `tr2 serve`, driven by tests/browser.rs.
// Env: TR2_URL, CHROMIUM, SHOTS (screenshot folder), ORACLE_SEED + ORACLE_DIGEST (native digest of
// the oracle episode), POLICY (checkpoint name), POLICY_SEED + POLICY_DIGEST (a seed it solves natively).
// Prints one JSON line `RESULT {...}` with the measurements; exits non-zero on the first failed check.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
const { browser, page, problems, state, waitFor, drag } = await openPage(["--disable-gpu"], 60000);
const result = {};

async function worldPoint(x, y) {
  const box = await page.locator("#world").boundingBox();
  const h = 1.0; // world_half of Box Pusher
  return [box.x + (x + h) / (2 * h) * box.width, box.y + (h - y) / (2 * h) * box.height];
}

async function playToEnd() {
  await page.click("#play");
  await waitFor(() => window.tr2.state().done, undefined, 120000);
  return state();
}

// 1. The page loads with no console errors and the wasm player starts.
await page.goto(`${env.TR2_URL}/?task=box-pusher&seed=${env.ORACLE_SEED}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.screenshot({ path: `${env.SHOTS}/01-loaded.png` });

// 2. The oracle plays the heuristic plan to success, and its digest equals the native one
// (`tr2 rollout` does not re-plan, so neither does the player here).
await page.uncheck("#auto-replan");
await page.selectOption("#speed", "8");
let s = await playToEnd();
assert.ok(s.success, `oracle episode should succeed: ${JSON.stringify(s)}`);
result.oracle_digest_browser = s.digest;
result.oracle_digest_native = env.ORACLE_DIGEST;
assert.equal(s.digest, env.ORACLE_DIGEST, "browser and native digests of the oracle episode");
await page.screenshot({ path: `${env.SHOTS}/02-oracle-success.png` });

// 3. A sketch drawn with synthetic mouse events becomes the plan (live preview while drawing).
await page.click("#reset");
await waitFor(() => window.tr2.state().frames === 1);
await page.click("#sketch-toggle");
const before = await state();
const [sx, sy] = await worldPoint(before.agent[0], before.agent[1]);
const [bx, by] = await worldPoint(before.box[0], before.box[1]);
const [gx, gy] = await worldPoint(before.goal[0], before.goal[1]);
await page.mouse.move(sx, sy);
await page.mouse.down();
for (const [tx, ty] of [[bx, by], [gx, gy]]) {
  for (let i = 1; i <= 20; i++) await page.mouse.move(sx + (tx - sx) * i / 20, sy + (ty - sy) * i / 20);
}
await page.mouse.up();
await waitFor(() => window.tr2.state().planSource === "sketch");
s = await state();
assert.ok(s.planPoints >= 2 && s.frames === 1 && s.plans === 1, `sketched plan: ${JSON.stringify(s)}`);
result.sketch_plan_points = s.planPoints;
await page.screenshot({ path: `${env.SHOTS}/03-sketch.png` });
await page.click("#sketch-toggle");
await page.click("#heuristic");
await waitFor(() => window.tr2.state().planSource === "heuristic");

// 4. Dragging the box mid-episode makes the player re-plan (the plan count grows).
await page.check("#auto-replan");
await page.selectOption("#speed", "0.25");
await page.click("#play");
await waitFor(() => window.tr2.state().step >= 10);
await page.click("#play"); // pause
s = await state();
const [dx, dy] = await worldPoint(s.box[0], s.box[1]);
const away = [-s.goal[0] * 0.8, -s.goal[1] * 0.8];
const [ax, ay] = await worldPoint(away[0], away[1]);
await drag([dx, dy], [ax, ay]);
await page.selectOption("#speed", "4");
await page.click("#play");
await waitFor(() => window.tr2.state().plans >= 2 || window.tr2.state().done, undefined, 120000);
s = await state();
assert.ok(s.plans >= 2, `the drag should trigger a re-plan: ${JSON.stringify({ plans: s.plans, step: s.step })}`);
result.plans_after_drag = s.plans;
await page.screenshot({ path: `${env.SHOTS}/04-after-drag.png` });
if (!s.done) await waitFor(() => window.tr2.state().done, undefined, 120000);

// 5. The shipped checkpoint drives the player; attention is drawn; its digest equals the native one.
await page.goto(`${env.TR2_URL}/?task=box-pusher&seed=${env.POLICY_SEED}&controller=${encodeURIComponent(env.POLICY)}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.uncheck("#auto-replan");
await page.click("#reset");
await waitFor(() => window.tr2.state().frames === 1);
await page.selectOption("#speed", "1");
s = await playToEnd();
result.policy_success = s.success;
result.policy_steps = s.step;
result.policy_digest_browser = s.digest;
result.policy_digest_native = env.POLICY_DIGEST;
assert.ok(s.attentionInk > 100, `attention canvas should not be blank (${s.attentionInk} inked pixels)`);
result.attention_inked_pixels = s.attentionInk;
await page.screenshot({ path: `${env.SHOTS}/05-policy.png` });
// Scrubbing the timeline replays a recorded frame.
const tl = await page.locator("#timeline").boundingBox();
await page.mouse.click(tl.x + tl.width * 0.3, tl.y + tl.height / 2);
const scrubbed = await state();
assert.ok(scrubbed.step < s.step, "scrubbing shows an earlier frame");
await page.screenshot({ path: `${env.SHOTS}/06-scrubbed.png` });
assert.ok(s.success, `the checkpoint solves seed ${env.POLICY_SEED} natively, so it must in the browser too`);
result.policy_digest_equal = s.digest === env.POLICY_DIGEST;
// Export the episode, load the file back, and replay it to its last frame.
const [download] = await Promise.all([page.waitForEvent("download"), page.click("#export")]);
const file = await download.path();
await page.setInputFiles("#load", file);
await waitFor(() => window.tr2.state().frames > 1 && window.tr2.state().step === 0);
const loaded = await state();
assert.equal(loaded.frames, s.frames, "the loaded episode has every recorded frame");
await page.click("#play");
await waitFor((n) => window.tr2.state().step === n, s.step);
result.replayed_frames = loaded.frames;

// 5b. A sketch a person would draw, diagonal to the box and then a curve to the goal, drawn with
// synthetic mouse events and played by the shipped policy; tests/browser.rs chose a seed where the
// native rollout of the same sketch succeeds, and replays the sketch the page recorded.
await page.goto(`${env.TR2_URL}/?task=box-pusher&seed=${env.SKETCH_SEED}&controller=${encodeURIComponent(env.POLICY)}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.uncheck("#auto-replan");
await page.click("#sketch-toggle");
const path = JSON.parse(env.SKETCH_PATH);
const [px0, py0] = await worldPoint(path[0][0], path[0][1]);
await page.mouse.move(px0, py0);
await page.mouse.down();
for (const [wx, wy] of path.slice(1)) {
  const [px, py] = await worldPoint(wx, wy);
  await page.mouse.move(px, py);
}
await page.mouse.up();
await waitFor(() => window.tr2.state().planSource === "sketch");
await page.click("#sketch-toggle");
await page.selectOption("#speed", "8");
s = await playToEnd();
result.sketch_policy_success = s.success;
result.sketch_policy_steps = s.step;
result.sketch_policy_digest = s.digest;
result.sketch_recorded = s.sketch;
await page.screenshot({ path: `${env.SHOTS}/06b-sketch-policy.png` });
assert.ok(s.success, `the policy follows the diagonal-then-curved sketch on seed ${env.SKETCH_SEED}, as natively`);

// 6. Benchmark (printed, not asserted): a full-length policy episode at 1× for step and frame times.
await page.goto(`${env.TR2_URL}/?task=box-pusher&seed=${env.BENCH_SEED}&controller=${encodeURIComponent(env.POLICY)}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.uncheck("#auto-replan");
await page.click("#reset");
await waitFor(() => window.tr2.state().frames === 1);
s = await playToEnd();
result.bench_steps = s.step;
result.policy_step_ms_p50 = quantile(s.stepMs, 0.5);
result.policy_step_ms_p95 = quantile(s.stepMs, 0.95);
result.prefill_step_ms = s.prefillMs;
result.frame_ms_p50 = quantile(s.frameMs, 0.5);
result.frame_ms_p95 = quantile(s.frameMs, 0.95);
result.fps_p50 = result.frame_ms_p50 ? 1000 / result.frame_ms_p50 : null;

// 7. Couch Moving: the maze is drawn, the oracle solves it, and a sketch into a wall is refused visibly.
await page.goto(`${env.TR2_URL}/?task=couch-short-3&seed=1`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.selectOption("#speed", "2");
await page.click("#play");
await waitFor(() => window.tr2.state().step >= 40);
await page.screenshot({ path: `${env.SHOTS}/08-couch-playing.png` });
await waitFor(() => window.tr2.state().done, undefined, 120000);
s = await state();
assert.ok(s.success, `the couch oracle solves seed 1: ${JSON.stringify({ step: s.step })}`);
result.couch_oracle_steps = s.step;
await page.screenshot({ path: `${env.SHOTS}/09-couch-success.png` });
await page.click("#sketch-toggle");
const wb = await page.locator("#world").boundingBox();
await page.mouse.move(wb.x + 3, wb.y + 3);
await page.mouse.down();
await page.mouse.move(wb.x + 40, wb.y + 40, { steps: 5 });
await page.mouse.up();
await waitFor(() => window.tr2.state().error.includes("wall") || window.tr2.state().error.includes("outside"));
result.couch_wall_sketch_error = (await state()).error;
await page.screenshot({ path: `${env.SHOTS}/10-couch-wall-sketch.png` });
await page.click("#sketch-clear");
await page.click("#sketch-toggle");
// The shipped Couch checkpoint drives the couch in the browser, with attention over the maze plan
// (seed 10: a maze it solves in `tr2 eval`, so that the heatmap shows a policy that gets through).
await page.goto(`${env.TR2_URL}/?task=couch-short-3&seed=10&controller=${encodeURIComponent(env.COUCH_POLICY)}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.selectOption("#speed", "1");
await page.click("#play");
await waitFor(() => window.tr2.state().step >= 60 || window.tr2.state().done, undefined, 120000);
await page.click("#play");
s = await state();
assert.ok(s.attentionInk > 100, `couch attention canvas should not be blank (${s.attentionInk})`);
result.couch_policy_step_ms_p50 = quantile(s.stepMs, 0.5);
result.couch_policy_step_ms_p95 = quantile(s.stepMs, 0.95);
await page.screenshot({ path: `${env.SHOTS}/11-couch-policy-attention.png` });

// 8. A tiny training job started from the UI gets chart points.
await page.click("#tab-training");
await page.fill("#f-epochs", "3");
await page.fill("#f-envs", "2");
await page.fill("#f-steps", "400");
await page.fill("#f-minibatch", "200");
await page.selectOption("#preset", "box-pusher-gpt2");
await page.click("#job-start");
await waitFor(() => window.tr2.state().chartPoints >= 2, undefined, 240000);
s = await state();
result.chart_points = s.chartPoints;
result.training_job = s.selectedJob;
await page.waitForTimeout(500);
await page.screenshot({ path: `${env.SHOTS}/07-training.png` });

assert.deepEqual(problems, [], "no console errors or failed requests");
console.log(`RESULT ${JSON.stringify(result)}`);
await browser.close();

function quantile(xs, p) {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(p * s.length))] : null;
}
