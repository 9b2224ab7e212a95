// Block Stacking in headless Chromium (WebGL through SwiftShader), driven by tests/browser.rs.
// Env: TR2_URL, CHROMIUM, SHOTS. Loads a tower, plays it with the oracle, drags the placed block
// off and drops it behind the build, and checks that the plan count grows and the tower is finished; then
// places a custom layout by clicking the table and builds it.
// Prints one JSON line `RESULT {...}`; exits non-zero on the first failed check.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
const { browser, page, problems, state, waitFor } =
  await openPage(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"], 120000);
const result = {};
const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

async function pagePoint(xyz) {
  const box = await page.locator("#world3d").boundingBox();
  const [px, py] = await page.evaluate((p) => window.tr2.toPixels(p), xyz);
  return [box.x + px * box.width / 600, box.y + py * box.height / 600];
}

// 1. A tower of 3 loads in the 3-D view.
await page.goto(`${env.TR2_URL}/?task=stack-tower-3&seed=2`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
assert.ok(await page.locator("#world3d").isVisible(), "the 3-D canvas is shown");
assert.ok(!(await page.locator("#world").isVisible()), "the 2-D canvas is hidden");
let s = await state();
assert.equal(s.goals.length, 3);
assert.equal(s.blocks.length, 1, "one block on the table at first");
// The WebGL canvas really drew something (not a blank clear colour).
const inked = await page.evaluate(() => {
  const c = document.getElementById("world3d");
  const g = document.createElement("canvas"); g.width = c.width; g.height = c.height;
  const x = g.getContext("2d"); x.drawImage(c, 0, 0);
  const d = x.getImageData(0, 0, g.width, g.height).data;
  const colours = new Set();
  for (let i = 0; i < d.length; i += 4 * 97) colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
  return colours.size;
});
assert.ok(inked > 8, `the 3-D view drew a scene (${inked} colours sampled)`);
await page.screenshot({ path: `${env.SHOTS}/12-stack-loaded.png` });

// 2. Play with the oracle (auto re-plan on) until the second block appears: the first is placed.
// The worker plays on until the pause reaches it; at 2× that is a step or two, where at 8× the
// oracle could already be carrying the second block over the tower.
await page.selectOption("#speed", "2");
await page.click("#play");
await waitFor(() => (window.tr2.state().blocks?.length ?? 0) >= 2);
await page.click("#play"); // pause
s = await state();
assert.ok(dist(s.blocks[0].at, s.goals[0]) < 0.025, "block 0 was placed on its goal");
const plansBefore = s.plans;
await page.selectOption("#speed", "8");
await page.screenshot({ path: `${env.SHOTS}/13-stack-first-placed.png` });

// 3. Drag block 0 off the tower and drop it behind the build, where no plan went: it lands there,
// and the policy re-plans from there and rebuilds.
const [x0, y0] = await pagePoint(s.blocks[0].at);
const drop = [s.goals[0][0], s.goals[0][1] + 0.15, 0];
const [x1, y1] = await pagePoint(drop);
await page.mouse.move(x0, y0);
await page.mouse.down();
await page.mouse.move(x1, y1, { steps: 5 });
await page.mouse.up();
// The drop is an intervention the worker applies; its frame arrives a moment later.
await waitFor((d) => {
  const b = window.tr2.state().blocks?.[0]?.at;
  return b && Math.hypot(b[0] - d[0], b[1] - d[1]) < 0.01;
}, drop, 10000).catch(() => {});
s = await state();
assert.ok(Math.hypot(s.blocks[0].at[0] - drop[0], s.blocks[0].at[1] - drop[1]) < 0.01,
  `block 0 lands where it was dropped: ${JSON.stringify(s.blocks[0].at)} vs ${JSON.stringify(drop)}`);
result.dropped_at = s.blocks[0].at;
await page.click("#play");
await waitFor((b) => {
  const st = window.tr2.state();
  return st.blocks && Math.hypot(...st.blocks[0].at.map((v, i) => v - st.goals[0][i])) > 0.03;
}, undefined, 20000);
await page.screenshot({ path: `${env.SHOTS}/14-stack-knocked.png` });
await waitFor(() => window.tr2.state().done, undefined, 240000);
s = await state();
result.plans_before_knock = plansBefore;
result.plans_after = s.plans;
result.steps = s.step;
assert.ok(s.plans > plansBefore, `the knock made a new plan (${plansBefore} → ${s.plans})`);
assert.ok(s.success, `the tower is finished after the knock: ${JSON.stringify({ step: s.step, plans: s.plans })}`);
assert.ok(s.executable > 1, "the executable trajectory has a row per step");
await page.screenshot({ path: `${env.SHOTS}/15-stack-rebuilt.png` });

// 4. The executable trajectory downloads as CSV with one row per recorded frame.
const [download] = await Promise.all([page.waitForEvent("download"), page.click("#export-csv")]);
const csv = await (await download.createReadStream()).toArray();
const lines = Buffer.concat(csv).toString().trim().split("\n");
assert.equal(lines[0], "step,hand_x,hand_y,hand_z,gripper_width");
assert.equal(lines.length - 1, s.frames, "one CSV row per frame");
result.csv_rows = lines.length - 1;

// 5. A custom layout: two goals side by side and one stacked across them, clicked on the table.
await page.click("#layout-toggle");
for (const p of [[0.07, -0.025, 0.0], [0.07, 0.025, 0.0]]) {
  const [px, py] = await pagePoint(p);
  await page.mouse.click(px, py);
}
s = await state();
assert.equal(s.layout.length, 2, `two goals placed: ${JSON.stringify(s.layout)}`);
assert.ok(s.layout.every((g) => Math.abs(g[2] - 0.02) < 1e-6), "goals on the table sit one half-block high");
const [px, py] = await pagePoint([0.07, -0.025, 0.02]);
await page.mouse.click(px, py);
s = await state();
assert.equal(s.layout.length, 3);
assert.ok(Math.abs(s.layout[2][2] - 0.06) < 1e-6, `a click on a goal stacks on it: ${JSON.stringify(s.layout)}`);
await page.screenshot({ path: `${env.SHOTS}/16-stack-custom-layout.png` });
await page.click("#layout-build");
await waitFor(() => window.tr2.state().task.startsWith("stack-custom:") && window.tr2.state().frames === 1);
await page.click("#play");
await waitFor(() => window.tr2.state().done, undefined, 240000);
s = await state();
result.custom_success = s.success;
result.custom_steps = s.step;
await page.screenshot({ path: `${env.SHOTS}/17-stack-custom-built.png` });

assert.deepEqual(problems, [], "no console errors or failed requests");
console.log(`RESULT ${JSON.stringify(result)}`);
await browser.close();
