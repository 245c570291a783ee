// The station's own page in headless Chromium (Debian's, driven by
// puppeteer-core), beside spir_robot on loopback: the view is shown and not
// blank, it changes as the robot moves; the robot is driven by simulated keys
// and by a simulated gamepad (the Gamepad API's navigator.getGamepads,
// replaced before the page loads); the dead-man rule stops it when the page
// loses the focus and when the gamepad goes quiet. Writes a screenshot.
// Exit 77 (skipped, saying so) when Chromium is not installed.
//   node page_in_chromium.mjs --station BIN --robot BIN --dds CYCLONE.xml [--screenshot FILE]
import puppeteer from "puppeteer-core";
import { existsSync } from "node:fs";
import { join } from "node:path";
import { args, check, fail, percentile, scratch, sleep, startRobot, startStation, summaryOf } from "./harness.mjs";

const browserPath = ["/usr/bin/chromium", "/usr/bin/chromium-browser"].find((p) => existsSync(p));
if (!browserPath) {
  console.log("SKIPPED: chromium is not installed (apt-get install chromium; scripts/install-deps does)");
  process.exit(77);
}
const opts = args();
const dir = scratch("page");
const robot = startRobot(opts, dir, 90);
const { station, url } = await startStation(opts, dir, 60, ["--size", "640x480"]);

const browser = await puppeteer.launch({
  executablePath: browserPath,
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--window-size=1280,800"],
});
let exitCode = 0;
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 800 });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  // A gamepad the test moves: standard mapping, triggers and stick.
  await page.evaluateOnNewDocument(() => {
    const pad = { id: "spir test pad", index: 0, connected: true, mapping: "standard", timestamp: 0,
                  axes: [0, 0, 0, 0], buttons: Array.from({ length: 17 }, () => ({ pressed: false, touched: false, value: 0 })) };
    window.__pad = pad;
    window.__padLive = false;  // true: the pad's timestamp moves, as a live device's does
    setInterval(() => { if (window.__padLive) pad.timestamp = performance.now(); }, 16);
    navigator.getGamepads = () => [pad];
  });
  await page.goto(url, { waitUntil: "load" });
  await page.bringToFront();
  const spir = () => page.evaluate(() => ({ frames: window.spir.frames, sent: window.spir.commandsSent,
                                            facts: window.spir.lastFrame, holder: window.spir.holder,
                                            me: window.spir.myClient, latencies: window.spir.latencies.slice() }));
  const until = async (what, test, ms = 20000) => {
    for (let t = 0; t < ms; t += 100) {
      const s = await spir();
      if (test(s)) return s;
      await sleep(100);
    }
    fail("timed out waiting for " + what);
  };
  // The view's pixels as the page shows them: mean and spread, and a small
  // grey thumbnail to compare two moments.
  const pixels = () => page.evaluate(() => {
    const img = document.getElementById("view");
    const c = document.createElement("canvas");
    c.width = 64; c.height = 48;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0, 64, 48);
    const d = g.getImageData(0, 0, 64, 48).data;
    const grey = [];
    for (let i = 0; i < d.length; i += 4) grey.push((d[i] + d[i + 1] + d[i + 2]) / 3);
    const mean = grey.reduce((a, b) => a + b, 0) / grey.length;
    const sd = Math.sqrt(grey.reduce((a, b) => a + (b - mean) ** 2, 0) / grey.length);
    return { mean, sd, grey, width: img.naturalWidth };
  });
  const moved = (a, b) => Math.hypot(b.received_x - a.received_x, b.received_y - a.received_y);

  const shown = await until("a view with a background", (s) => s.frames > 20 && s.facts && s.facts.record_id !== undefined);
  const before = await pixels();
  check(before.width === 640 && before.sd > 10, `the page shows the view, not blank (640 px wide, spread ${before.sd.toFixed(1)})`);

  // Keys: ArrowUp held for 4 s.
  await page.keyboard.down("ArrowUp");
  await sleep(4000);
  const driven = await spir();
  await page.keyboard.up("ArrowUp");
  check(driven.holder !== 0 && driven.holder === driven.me, "the page's first key took the free controls");
  check(moved(shown.facts, driven.facts) > 1.5,
        `ArrowUp held 4 s: the robot moved ${moved(shown.facts, driven.facts).toFixed(2)} m`);
  const after = await pixels();
  const change = after.grey.reduce((a, v, i) => a + Math.abs(v - before.grey[i]), 0) / after.grey.length;
  check(change > 3, `the view changed as the robot moved (mean difference ${change.toFixed(1)} of 255)`);
  await page.screenshot({ path: opts.screenshot || join(dir, "page.png") });

  // Focus lost while a key is held: the page stops sending, the robot stops.
  await page.keyboard.down("ArrowUp");
  await sleep(1000);
  await page.evaluate(() => window.dispatchEvent(new Event("blur")));
  const blurred = await spir();
  await sleep(1500);
  const quiet = await spir();
  check(quiet.sent - blurred.sent <= 1, `after the page lost the focus it sent ${quiet.sent - blurred.sent} commands`);
  await sleep(4000);  // the stop's way over the link, the robot's braking, the state's way back
  const still1 = await spir();
  await sleep(1000);
  const still2 = await spir();
  check(moved(still1.facts, still2.facts) < 0.1, `the robot stopped after the focus was lost (${moved(still1.facts, still2.facts).toFixed(3)} m in 1 s)`);
  await page.keyboard.up("ArrowUp");

  // The gamepad: right trigger and a little steer, live for 3 s.
  await page.evaluate(() => { window.__pad.buttons[7].value = 1; window.__pad.axes[0] = 0.3; window.__padLive = true; });
  const padStart = await spir();
  await sleep(3000);
  const padDriven = await spir();
  check(moved(padStart.facts, padDriven.facts) > 1.0,
        `the gamepad's trigger drove the robot ${moved(padStart.facts, padDriven.facts).toFixed(2)} m in 3 s`);
  // The pad goes quiet (its timestamp stops) with the trigger still down.
  await page.evaluate(() => { window.__padLive = false; });
  await sleep(1000);
  const padQuiet = await spir();
  await sleep(1000);
  const padQuiet2 = await spir();
  check(padQuiet2.sent - padQuiet.sent === 0, "a gamepad quiet for 0.5 s: the page stops sending");
  await sleep(4000);
  const s1 = await spir();
  await sleep(1000);
  const s2 = await spir();
  check(moved(s1.facts, s2.facts) < 0.1, `the robot stopped after the gamepad went quiet (${moved(s1.facts, s2.facts).toFixed(3)} m in 1 s)`);
  // The view's settings from the page: condition D turns prediction on.
  check((await spir()).facts.condition === "C", "the page shows the station's condition, C");
  await page.select("#condition", "D");
  const d = await until("the station drawing D", (s) => s.facts.condition === "D" && s.facts.prediction !== "off", 5000);
  check(true, `condition D chosen in the page: the station draws D with prediction ${d.facts.prediction}`);
  check(errors.length === 0, "no script errors in the page" + (errors.length ? ": " + errors.join("; ") : ""));
  const lat = s2.latencies;
  console.log(`in the page, frame composed -> shown (${lat.length} frames): p50 ${percentile(lat, 0.5).toFixed(1)} ms, p99 ${percentile(lat, 0.99).toFixed(1)} ms`);
} catch (e) {
  console.error(e);
  exitCode = 1;
} finally {
  await browser.close();
}
if (exitCode) process.exit(exitCode);
station.kill("SIGTERM");
const summary = await summaryOf(station, dir);
const k = summary.web.key_to_dds_ms;
console.log(`key or gamepad input in the page -> command written on DDS (${k.count} commands): p50 ${k.p50.toFixed(2)} ms, p99 ${k.p99.toFixed(2)} ms`);
check(k.count > 20, "the station measured the input-to-DDS time of the page's commands");
robot.kill("SIGTERM");
await robot.exited;
