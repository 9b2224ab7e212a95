// Oracle episodes in headless Chromium (WebGL through SwiftShader for the 3-D views), driven by
// tests/browser.rs. Env: TR2_URL, CHROMIUM, SHOTS, CASES (a JSON list of {task, seed, digest}:
// the native digest of each task's oracle episode). Plays each without re-planning (as `tr2
// rollout` does) and checks that the browser's digest equals the native one.
// Prints one JSON line `RESULT [...]`; exits non-zero on the first failed check.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
const { browser, page, problems, state, waitFor } =
  await openPage(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"], 120000);
const result = [];

for (const c of JSON.parse(env.CASES)) {
  await page.goto(`${env.TR2_URL}/?task=${encodeURIComponent(c.task)}&seed=${c.seed}`);
  await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
  await page.uncheck("#auto-replan");
  await page.click("#reset");
  await waitFor(() => window.tr2.state().frames === 1);
  await page.selectOption("#speed", "8");
  await page.click("#play");
  await waitFor(() => window.tr2.state().done, undefined, 120000);
  const s = await state();
  assert.equal(s.digest, c.digest, `${c.task} seed ${c.seed}: browser and native digests`);
  result.push({ task: c.task, success: s.success, steps: s.step, digest: s.digest });
  await page.screenshot({ path: `${env.SHOTS}/20-${c.task}.png` });
}

assert.deepEqual(problems, [], "no page errors");
console.log("RESULT " + JSON.stringify(result));
await browser.close();
