// Shared set-up of the e2e scripts: launch headless Chromium, open a page, and collect console
// errors, page errors and failed requests so that each script can assert there were none.

import { chromium } from "playwright-core";

// Launches Chromium with `args` (plus the quiet defaults) and opens a 1320×900 page.
// `waitTimeout` is the default timeout of `waitFor`.
export async function openPage(args, waitTimeout) {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    args: ["--no-sandbox", ...args, "--disable-background-networking", "--disable-component-update",
      "--disable-sync", "--no-first-run", "--disable-quic"],
  });
  const page = await browser.newPage({ viewport: { width: 1320, height: 900 } });
  const problems = [];
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`pageerror: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url()}`));
  const state = () => page.evaluate(() => window.tr2.state());
  const waitFor = (fn, arg, timeout = waitTimeout) => page.waitForFunction(fn, arg, { timeout, polling: 50 });
  // Plays the loaded episode from its start at 8× without re-planning, as the native rollouts
  // it is compared with do, and returns the state at its end.
  const playFromStart = async (timeout = 120000) => {
    await page.uncheck("#auto-replan");
    await page.click("#reset");
    await waitFor(() => window.tr2.state().frames === 1);
    await page.selectOption("#speed", "8");
    await page.click("#play");
    await waitFor(() => window.tr2.state().done, undefined, timeout);
    return state();
  };
  // Drags the mouse from one page point to another in `steps` moves, as a person's drag.
  const drag = async ([x0, y0], [x1, y1], steps = 15) => {
    await page.mouse.move(x0, y0);
    await page.mouse.down();
    for (let i = 1; i <= steps; i++) await page.mouse.move(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps);
    await page.mouse.up();
  };
  return { browser, page, problems, state, waitFor, playFromStart, drag };
}
