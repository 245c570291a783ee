// What the web tests share: spir_robot and spir_station started as a user
// would start them (loopback DDS, a domain of their own, the station serving
// on a free port), the station's URL read from what it prints, and small
// statistics. Written from the programs' documented command lines only.
import { spawn } from "node:child_process";
import { mkdirSync, readFileSync, rmSync } from "node:fs";
import { join } from "node:path";

export function args(argv = process.argv.slice(2)) {
  const out = {};
  for (let i = 0; i < argv.length; i += 2) out[argv[i].replace(/^--/, "")] = argv[i + 1];
  return out;
}

export const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

export function fail(message) {
  console.error("FAILED: " + message);
  process.exit(1);
}

export function check(condition, message) {
  if (!condition) fail(message);
  console.log("ok: " + message);
}

export function percentile(values, p) {
  if (values.length === 0) return NaN;
  const sorted = [...values].sort((a, b) => a - b);
  return sorted[Math.max(0, Math.ceil(p * sorted.length) - 1)];
}

// A domain no other test process uses at the same time.
export const domain = String(10 + (process.pid % 200));

export function scratch(name) {
  const dir = join(process.env.TMPDIR || "/tmp", "spir_web_" + name + "_" + process.pid);
  rmSync(dir, { recursive: true, force: true });
  mkdirSync(dir, { recursive: true });
  return dir;
}

function start(program, argv, env, log) {
  const child = spawn(program, argv, { env: { ...process.env, ...env }, stdio: ["ignore", "pipe", "pipe"] });
  child.output = "";
  const keep = (chunk) => {
    child.output += chunk.toString();
    if (log) process.stderr.write(chunk);
  };
  child.stdout.on("data", keep);
  child.stderr.on("data", keep);
  child.exited = new Promise((resolve) => child.on("exit", (code, signal) => resolve({ code, signal })));
  return child;
}

// spir_robot on the test's domain for `duration` s.
export function startRobot(opts, dir, duration) {
  return start(opts.robot, ["--domain", domain, "--duration", String(duration), "--out", join(dir, "robot")],
               { CYCLONEDDS_URI: "file://" + opts.dds }, false);
}

// spir_station serving on a free port; resolves with the process and its URL.
export async function startStation(opts, dir, duration, extra = [], env = {}) {
  // Defaults, each replaced by the same option in `extra`.
  const settings = new Map([["--serve", "0"], ["--size", "320x240"], ["--fps", "15"], ["--condition", "C"],
                            ["--domain", domain], ["--duration", String(duration)], ["--out", join(dir, "station")]]);
  const flags = [];
  for (let i = 0; i < extra.length; ++i) {
    if (extra[i].startsWith("--") && i + 1 < extra.length && !extra[i + 1].startsWith("--")) {
      settings.set(extra[i], extra[++i]);
    } else {
      flags.push(extra[i]);
    }
  }
  const argv = ["--offscreen", ...flags];
  for (const [k, v] of settings) argv.push(k, v);
  const station = start(opts.station, argv, { CYCLONEDDS_URI: "file://" + opts.dds, ...env }, false);
  for (let i = 0; i < 200; ++i) {
    const m = /serving (\S+)/.exec(station.output);
    if (m) return { station, url: m[1] };
    if (station.exitCode !== null) break;
    await sleep(50);
  }
  fail("spir_station did not say where it serves:\n" + station.output);
}

export function wsUrl(httpUrl) {
  return httpUrl.replace(/^http/, "ws");
}

export async function summaryOf(station, dir) {
  const { code } = await station.exited;
  if (code !== 0) fail("spir_station exited " + code + ":\n" + station.output);
  return JSON.parse(readFileSync(join(dir, "station", "summary.json"), "utf8"));
}

// Resident memory of a process, in KiB.
export function residentKiB(pid) {
  const status = readFileSync("/proc/" + pid + "/status", "utf8");
  return Number(/VmRSS:\s+(\d+)/.exec(status)[1]);
}

// Width and height from a JPEG's start-of-frame marker (0 when absent).
export function jpegSize(bytes) {
  if (bytes[0] !== 0xff || bytes[1] !== 0xd8) return { width: 0, height: 0 };
  let at = 2;
  while (at + 9 < bytes.length) {
    if (bytes[at] !== 0xff) return { width: 0, height: 0 };
    const marker = bytes[at + 1];
    const length = (bytes[at + 2] << 8) | bytes[at + 3];
    if (marker >= 0xc0 && marker <= 0xc3) {
      return { height: (bytes[at + 5] << 8) | bytes[at + 6], width: (bytes[at + 7] << 8) | bytes[at + 8] };
    }
    at += 2 + length;
  }
  return { width: 0, height: 0 };
}
