// Shipped policies (or the scripted oracle: policy "oracle") played by the wasm player in headless
// Chromium, driven by tests/browser.rs, which compares each episode with the same one played natively.
// Env: TR2_URL, CHROMIUM, CASES (JSON list of {task, policy, seed}).
// Prints one JSON line `RESULT [{task, seed, success, steps, digest, actions}, …]`.

import assert from "node:assert/strict";
import { openPage } from "./harness.mjs";

const env = process.env;
// SwiftShader gives Block Stacking's 3-D view a WebGL context without a GPU.
const { browser, page, problems, waitFor, playFromStart } =
  await openPage(["--use-angle=swiftshader", "--enable-unsafe-swiftshader"], 120000);
const results = [];
for (const c of JSON.parse(env.CASES)) {
  await page.goto(`${env.TR2_URL}/?task=${c.task}&seed=${c.seed}&controller=${encodeURIComponent(c.policy)}`);
  await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
  const s = await playFromStart(600000);
  assert.equal(s.error, "", `no error on ${c.task}`);
  const actions = await page.evaluate(() => window.tr2.actions());
  results.push({ task: c.task, seed: c.seed, success: s.success, steps: s.step, digest: s.digest, actions });
}
assert.deepEqual(problems, [], "no console errors, page errors or failed requests");
await browser.close();
console.log("RESULT " + JSON.stringify(results));
