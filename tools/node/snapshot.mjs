// Load the scene-ir viewer in headless Chromium and read its frame back in float.
// Usage: node snapshot.mjs URL OUT.json CHROMIUM [FRAMES] [EXTRA_ARGS_JSON]
// Writes {snapshot, frame_ms, console, info, error, message, probe}; exits 0 when the page was reached.
import { writeFile } from "node:fs/promises";
import { chromium } from "playwright-core";

const [url, out, executablePath, framesArg = "20", extraArg = "[]"] = process.argv.slice(2);
const frames = Number(framesArg);
// WebGL2 through ANGLE on SwiftShader (software), the set-up measured in shared/RENDERER_NOTES.md.
const args = ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
  ...JSON.parse(extraArg)];
const browser = await chromium.launch({ executablePath, headless: true, args });
const report = { console: [], frame_ms: [], info: null, error: null, snapshot: null };
const events = []; // console messages, page errors and failed requests
const notes = []; // network oddities that did not affect the page
try {
  const page = await browser.newPage();
  page.on("console", (m) => events.push({ type: m.type(), text: m.text() }));
  page.on("pageerror", (e) => events.push({ type: "pageerror", text: String(e) }));
  // Under heavy CPU load Chromium now and then reports net::ERR_ABORTED for the glb after the server sent
  // it whole (200, full Content-Length) and the page used it; such a request is noted, not counted as an
  // error. A request without a complete 200 response is an error.
  page.on("requestfailed", async (r) => {
    const text = `${r.url()} ${r.failure()?.errorText ?? ""}`;
    const resp = await r.response().catch(() => null);
    const sizes = resp ? await r.sizes().catch(() => null) : null;
    const whole = resp && resp.status() === 200 && sizes && String(sizes.responseBodySize) === resp.headers()["content-length"];
    (whole ? notes : events).push({ type: "requestfailed", text: whole ? `${text} after a complete 200 response` : text });
  });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.sceneIR && (window.sceneIR.ready || window.sceneIR.error), null,
    { timeout: 90000 });
  report.error = await page.evaluate(() => window.sceneIR.error);
  report.message = await page.evaluate(() => document.getElementById("message").textContent);
  if (!report.error) {
    report.info = await page.evaluate(() => window.sceneIR.info);
    report.frame_ms = await page.evaluate((n) => window.sceneIR.frameTimes(n), frames);
    report.moving_frame_ms = await page.evaluate((n) => window.sceneIR.frameTimes(n, 1), frames);
    report.snapshot = await page.evaluate(() => window.sceneIR.snapshot());
    // The read-out and the flip key as a user meets them: hover the centre pixel, press F, press F.
    const box = await page.locator("canvas").boundingBox();
    const [x, y] = [Math.floor(box.width / 2), Math.floor(box.height / 2)];
    await page.mouse.move(box.x + x + 0.5, box.y + y + 0.5);
    const probe = { pixel: [x, y], hud: await page.textContent("#hud") };
    // A stereo rig's display modes: the read-out at the centre of the canvas in each (sizes change with the
    // mode), then back to the page's own mode.
    if (report.info.modes?.length > 1) {
      probe.modes = {};
      for (const m of report.info.modes) {
        await page.evaluate((mode) => window.sceneIR.setMode(mode), m);
        const b = await page.locator("canvas").boundingBox();
        const [cx, cy] = [Math.floor(b.width / 2), Math.floor(b.height / 2)];
        await page.mouse.move(b.x + cx + 0.5, b.y + cy + 0.5);
        probe.modes[m] = { pixel: [cx, cy], size: [b.width, b.height], hud: await page.textContent("#hud") };
      }
      await page.evaluate((mode) => window.sceneIR.setMode(mode), report.info.mode);
      await page.mouse.move(box.x + x + 0.5, box.y + y + 0.5);
    }
    await page.keyboard.press("f");
    probe.mode_after_f = await page.textContent("#mode");
    await page.keyboard.press("f");
    probe.mode_after_ff = await page.textContent("#mode");
    // Orbit by dragging, then R: the frame must leave the snapshot and come back to it exactly.
    await page.mouse.down();
    await page.mouse.move(box.x + x + 40.5, box.y + y + 10.5, { steps: 5 });
    await page.mouse.up();
    probe.after_drag = await page.evaluate(() => window.sceneIR.sinceSnapshot());
    await page.keyboard.press("r");
    probe.after_reset = await page.evaluate(() => window.sceneIR.sinceSnapshot());
    report.probe = probe;
  }
} finally {
  report.console = events.slice(); // what happened while the page was in use, not while closing it
  report.network_notes = notes.slice();
  await browser.close();
}
await writeFile(out, JSON.stringify(report));
