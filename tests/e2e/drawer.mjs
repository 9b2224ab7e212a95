// Open Drawer in headless Chromium (WebGL through SwiftShader), driven by tests/browser.rs.
// Env: TR2_URL, CHROMIUM, SHOTS, SEED, ORACLE_DIGEST (the native digest of the oracle's episode),
// POLICY (the shipped drawer checkpoint). Plays the oracle to success and checks its digest; then,
// with the shipped policy, pauses with the drawer half open, drags it shut with the mouse, and
// checks that the policy opens it again.
// Prints one JSON line `RESULT {...}`; exits non-zero on the first failed check.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
const { browser, page, problems, state, waitFor, playFromStart } =
  await openPage(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"], 120000);
const result = {};

async function pagePoint(xyz) {
  const box = await page.locator("#drawer3d").boundingBox();
  const [px, py] = await page.evaluate((p) => window.tr2.toPixels(p), xyz);
  return [box.x + px * box.width / 600, box.y + py * box.height / 600];
}

// 1. The cabinet loads in its 3-D view, and the oracle's episode equals the native one
// (`tr2 rollout` does not re-plan, so neither does the player here).
await page.goto(`${env.TR2_URL}/?task=drawer-train&seed=${env.SEED}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
assert.ok(await page.locator("#drawer3d").isVisible(), "the drawer view is shown");
assert.ok(!(await page.locator("#world").isVisible()), "the 2-D canvas is hidden");
let s = await playFromStart();
assert.ok(s.success, `the oracle opens the drawer: ${JSON.stringify({ step: s.step })}`);
assert.equal(s.digest, env.ORACLE_DIGEST, "browser and native digests of the oracle episode");
result.oracle_steps = s.step;
result.oracle_digest = s.digest;
await page.screenshot({ path: `${env.SHOTS}/17-drawer-open.png` });

// 2. Half open, a person drags the drawer shut by its front; the shipped policy opens it again.
await page.goto(`${env.TR2_URL}/?task=drawer-train&seed=${env.SEED}&controller=${encodeURIComponent(env.POLICY)}`);
await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
await page.check("#auto-replan");
await page.click("#reset");
await waitFor(() => window.tr2.state().frames === 1);
await page.selectOption("#speed", "1");
await page.click("#play");
await waitFor(() => (window.tr2.state().open?.[window.tr2.state().target] ?? 0) > 0.12);
await page.click("#play"); // pause
await waitFor(() => !window.tr2.state().playing);
s = await state();
const t = s.target;
const opened = s.open[t];
// Grab the drawer's front panel beside the handle and drag it back by its opening.
const [ax, ay, az] = s.aabb.slice(3, 6);
const grab = [ax - 0.002, s.aabb[1] - 0.03, (s.aabb[2] + az) / 2];
const [x0, y0] = await pagePoint(grab);
const [x1, y1] = await pagePoint([grab[0] + opened, grab[1], grab[2]]);
await page.mouse.move(x0, y0);
await page.mouse.down();
await page.mouse.move(x1, y1, { steps: 8 });
await page.mouse.up();
await waitFor((i) => window.tr2.state().open[i] < 0.03, t, 10000);
result.opened_before_shut = opened;
result.after_shut = (await state()).open[t];
await page.screenshot({ path: `${env.SHOTS}/18-drawer-shut.png` });
await page.click("#play");
await waitFor(() => window.tr2.state().done, undefined, 120000);
s = await state();
assert.ok(s.success, `the drawer is opened again after being shut: ${JSON.stringify({ step: s.step, open: s.open })}`);
result.reopened_steps = s.step;
result.plans = s.plans;
await page.screenshot({ path: `${env.SHOTS}/19-drawer-reopened.png` });

assert.deepEqual(problems, [], "no console errors, page errors or failed requests");
await browser.close();
console.log("RESULT " + JSON.stringify(result));
