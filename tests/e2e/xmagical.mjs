// X-Magical SweepToTop in headless Chromium, driven by tests/browser.rs.
// Env: TR2_URL, CHROMIUM, SHOTS, SEED, SHORT_DIGEST and GRIPPER_DIGEST (the native digests of the
// oracle's episodes with the short stick and the gripper). Plays the short stick's oracle and
// checks its digest; switches the body to the gripper with the embodiment switch (same seed) and
// checks that digest; then drags a debris mid-episode and checks that the player re-plans.
// Prints one JSON line `RESULT {...}`; exits non-zero on the first failed check.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
const { browser, page, problems, state, waitFor, playFromStart, drag } = await openPage(["--disable-gpu"], 60000);
const result = {};

async function worldPoint(x, y) {
  const box = await page.locator("#world").boundingBox();
  const h = 1.1; // the arena's half-width
  return [box.x + (x + h) / (2 * h) * box.width, box.y + (h - y) / (2 * h) * box.height];
}

// 1. The short stick's oracle episode equals the native one.
await page.goto(`${env.TR2_URL}/?task=xmagical-shortstick&seed=${env.SEED}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
assert.ok(await page.locator("#embodiment-row").isVisible(), "the embodiment switch is shown");
let s = await playFromStart();
assert.equal(s.digest, env.SHORT_DIGEST, "short stick: browser and native digests");
result.short = { success: s.success, steps: s.step, digest: s.digest };
await page.screenshot({ path: `${env.SHOTS}/18-xmagical-shortstick.png` });

// 2. The switch: the same seed with the gripper.
await page.selectOption("#embodiment", "gripper");
await waitFor(() => window.tr2.state().task === "xmagical-gripper" && window.tr2.state().frames === 1);
s = await playFromStart();
assert.equal(s.digest, env.GRIPPER_DIGEST, "gripper: browser and native digests");
result.gripper = { success: s.success, steps: s.step, digest: s.digest };
await page.screenshot({ path: `${env.SHOTS}/19-xmagical-gripper.png` });

// 3. A debris dragged mid-episode: the player re-plans.
await page.selectOption("#embodiment", "mediumstick");
await waitFor(() => window.tr2.state().task === "xmagical-mediumstick" && window.tr2.state().frames === 1);
await page.check("#auto-replan");
await page.click("#reset");
await waitFor(() => window.tr2.state().frames === 1);
await page.selectOption("#speed", "0.25");
await page.click("#play");
await waitFor(() => window.tr2.state().step >= 3);
await page.click("#play"); // pause
s = await state();
const d = s.debris.find((x) => !x.in_goal);
const [dx, dy] = await worldPoint(d.at[0], d.at[1]);
const [ax, ay] = await worldPoint(-d.at[0] * 0.5, -0.9);
await drag([dx, dy], [ax, ay]);
await page.selectOption("#speed", "4");
await page.click("#play");
await waitFor(() => window.tr2.state().plans >= 2 || window.tr2.state().done, undefined, 120000);
s = await state();
result.plans_after_drag = s.plans;
assert.ok(s.plans >= 2, `the player re-planned after the drag: ${JSON.stringify({ plans: s.plans, step: s.step })}`);

assert.deepEqual(problems, [], "no page errors");
console.log("RESULT " + JSON.stringify(result));
await browser.close();
