// The player benchmark: each task's default policy plays at 1× for SECONDS seconds of wall time in
// headless Chromium, and the page's own timings are read back. Driven by tests/benches/player.rs.
// Env: TR2_URL, CHROMIUM, SECONDS, RUNS (JSON [[task, seed, checkpoint], …]).
// Prints one JSON line `RESULT {...}`: per task, policy step and frame time p50/p95 (ms), steps
// reached, and the fraction of real time that was simulated (1.0 = the player kept up).

import { openPage } from "./harness.mjs";

const env = process.env;
const seconds = Number(env.SECONDS || 20);
const { browser, page, problems, state, waitFor } = await openPage(["--disable-gpu"], 60000);

function quantile(xs, q) {
  if (!xs || xs.length === 0) return null;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}

const result = { seconds, tasks: {} };
for (const [task, seed, checkpoint] of JSON.parse(env.RUNS)) {
  await page.goto(`${env.TR2_URL}/?task=${encodeURIComponent(task)}&seed=${seed}&controller=${encodeURIComponent(checkpoint)}`);
  await waitFor(() => window.tr2 && window.tr2.state().ready && window.tr2.state().frames === 1);
  // No re-planning: it would change an episode's cost midway.
  await page.uncheck("#auto-replan");
  await page.selectOption("#speed", "1");
  // Episodes end (Box Pusher's 200 steps take 2 s at 1×): each is played to its end or to the
  // deadline, then the next starts, and all their timings are pooled.
  const stepMs = [], frameMs = [];
  let steps = 0, playedS = 0, episodes = 0, rate = null;
  const deadline = Date.now() + seconds * 1000;
  while (Date.now() < deadline) {
    await page.click("#reset");
    await waitFor(() => window.tr2.state().frames === 1 && !window.tr2.state().playing);
    await page.click("#play");
    await waitFor((end) => window.tr2.state().done || Date.now() >= end, deadline, seconds * 1000 + 60000);
    const s = await state();
    if (s.playing) await page.click("#play");
    // The page's own clock of time spent playing (it stops at the episode's last step).
    steps += s.step; episodes += 1; rate = s.stepsPerSecond; playedS += s.playedMs / 1000;
    stepMs.push(...s.stepMs); frameMs.push(...s.frameMs);
  }
  result.tasks[task] = {
    checkpoint, seed, episodes, steps, steps_per_second_1x: rate,
    realtime_fraction: Math.min(1, steps / rate / playedS),
    step_ms_p50: quantile(stepMs, 0.5), step_ms_p95: quantile(stepMs, 0.95),
    frame_ms_p50: quantile(frameMs, 0.5), frame_ms_p95: quantile(frameMs, 0.95),
    frames: frameMs.length,
  };
}
await browser.close();
if (problems.length) {
  console.error(problems.join("\n"));
  process.exit(1);
}
console.log(`RESULT ${JSON.stringify(result)}`);
