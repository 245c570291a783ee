// A slow client against spir_station --serve beside spir_robot: it reads one
// frame a second for 60 s (the ws package's pause/resume: what it does not
// read waits in the kernel's buffers, as on a poor link). It must get only
// newest frames -- their age when read stays where it was instead of growing
// by a second each second, as a queue's would -- while a fast client beside it
// gets the full rate, and the station's resident memory stays flat.
// Prints the memory figures and the ages.
//   node slow_client.mjs --station BIN --robot BIN --dds CYCLONE.xml [--seconds 60]
import WebSocket from "ws";
import { args, check, fail, percentile, residentKiB, scratch, sleep, startRobot, startStation, summaryOf, wsUrl } from "./harness.mjs";

const opts = args();
const seconds = Number(opts.seconds || 60);
const dir = scratch("slow_client");
const robot = startRobot(opts, dir, seconds + 30);
// A larger view than the other tests: 640x480 at quality 90, about 60 KB a frame;
// the record store capped at 2 MiB so that what grows would be the server's.
const { station, url } = await startStation(opts, dir, seconds + 15,
  ["--size", "640x480", "--serve-quality", "90", "--store-mb", "2"]);

// A raw Foxglove client on the ws package: subscribe to the view only.
function open(onFrame) {
  const ws = new WebSocket(wsUrl(url), ["foxglove.websocket.v1"]);
  ws.on("message", (data, binary) => {
    if (!binary) {
      const m = JSON.parse(data.toString());
      if (m.op === "advertise") {
        const view = m.channels.find((c) => c.topic === "/spir/view");
        ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: view.id }] }));
      }
      return;
    }
    const d = new DataView(data.buffer, data.byteOffset, data.byteLength);
    onFrame(Number(d.getBigUint64(5, true)) / 1e6, data.byteLength);
  });
  ws.on("error", (e) => fail("client error: " + e));
  return ws;
}

let fast = 0;
const fastWs = open(() => { ++fast; });
const slowAges = [];
let got = false;
const slow = open((stampMs) => {
  slowAges.push({ t: Date.now(), age: Date.now() - stampMs });
  got = true;
  slow.pause();  // one frame, then nothing read for a second
});

await sleep(5000);  // warm-up: the robot described, frames flowing
const memory = [];
const start = Date.now();
while (Date.now() - start < seconds * 1000) {
  got = false;
  slow.resume();
  await sleep(1000);
  if (!got) slow.pause();
  memory.push({ t: (Date.now() - start) / 1000, kib: residentKiB(station.pid) });
}
const fastRate = fast;
fastWs.close();
slow.terminate();

const first = memory[Math.floor(memory.length / 6)].kib;  // after 10 s of the slow client
const last = Math.max(...memory.slice(-Math.floor(memory.length / 3)).map((m) => m.kib));
const ages = slowAges.filter((a) => a.t - start > 10000).map((a) => a.age);
const lateAges = slowAges.filter((a) => a.t - start > seconds * 1000 * 0.75).map((a) => a.age);
console.log(`station resident memory: ${(first / 1024).toFixed(1)} MiB after 10 s, at most ` +
            `${(last / 1024).toFixed(1)} MiB in the last third (${memory.length} samples over ${seconds} s)`);
console.log(`slow client: ${slowAges.length} frames read; age when read p50 ${percentile(ages, 0.5).toFixed(0)} ms, ` +
            `max ${Math.max(...ages).toFixed(0)} ms; fast client beside it: ${fastRate} frames`);
check(last - first < 8 * 1024, "the station's resident memory stays flat (under 8 MiB of growth)");
// What the client has not read waits in its own kernel buffer and in ws's, a
// few frames deep; the server writes a frame only when the client has taken
// the one before. So the age at reading is those few frames' worth and stays
// there: a queue on the server would add a second of age every second.
const late = slowAges.filter((x) => x.t - start > 15000);
const n = late.length;
const mt = late.reduce((sum, x) => sum + x.t, 0) / n, ma = late.reduce((sum, x) => sum + x.age, 0) / n;
const slope = late.reduce((sum, x) => sum + (x.t - mt) * (x.age - ma), 0) /
              late.reduce((sum, x) => sum + (x.t - mt) ** 2, 0);
console.log(`slow client's age when read, from 15 s on: slope ${slope.toFixed(3)} s per s over ${n} reads, ` +
            `max ${Math.max(...lateAges).toFixed(0)} ms in the last quarter`);
// The level of the age is the depth of the client's own buffers, which
// autotuning sets while it is read fast at the start (4 to 12 s here); the
// server's part is that it does not grow.
check(Math.max(...lateAges) < 30000, "in the last quarter every frame the slow client reads is under 30 s old");
check(slope < 0.2, "the age at reading does not grow over the run (a queue's would grow about 1 s per s)");
// Fewer: the slow client is handed about what it reads (one or two frames a
// second, as its buffers free room), a small share of what the fast client
// gets; the rest were replaced by newer ones while they waited. Not older:
// the age slope above.
const steady = slowAges.filter((a) => a.t - start > 10000);
check(steady.length < 0.25 * fastRate,
      `fewer: ${steady.length} frames read by the slow client after its first 10 s, ${fastRate} by the fast one in all`);
check(fastRate > 10 * seconds, `a fast client beside it gets the full rate (${fastRate} frames)`);
const s = await summaryOf(station, dir);
check(s.web.messages_replaced > 0, `the server replaced ${s.web.messages_replaced} waiting frames with newer ones`);
robot.kill("SIGTERM");
await robot.exited;
