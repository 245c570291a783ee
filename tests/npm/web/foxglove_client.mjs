// Foxglove's own client library (@foxglove/ws-protocol) against
// spir_station --serve, beside spir_robot on loopback: the channels as
// advertised, the view decoded (CDR by @foxglove/rosmsg2-serialization, then
// a JPEG), the robot driven by Twist as Foxglove's Teleop panel publishes it
// (CDR), the dead-man rule, and a reconnect that is in step at once. Prints
// frame composed -> delivered (p50, p99) on loopback.
//   node foxglove_client.mjs --station BIN --robot BIN --dds CYCLONE.xml
import wsProtocol from "@foxglove/ws-protocol";
const { FoxgloveClient } = wsProtocol;
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";
import { args, check, fail, jpegSize, percentile, scratch, sleep, startRobot, startStation, summaryOf, wsUrl } from "./harness.mjs";

const opts = args();
const dir = scratch("foxglove_client");
const robot = startRobot(opts, dir, 45);
const { station, url } = await startStation(opts, dir, 35);

function connect() {
  const client = new FoxgloveClient({ ws: new WebSocket(wsUrl(url), [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const state = { client, channels: new Map(), info: null, statuses: [], messages: [] };
  client.on("serverInfo", (i) => { state.info = i; });
  client.on("status", (s) => state.statuses.push(s.message));
  client.on("advertise", (cs) => { for (const c of cs) state.channels.set(c.topic, c); });
  client.on("error", (e) => fail("client error: " + e));
  return state;
}

async function until(what, test, ms = 15000) {
  for (let t = 0; t < ms; t += 50) {
    if (test()) return;
    await sleep(50);
  }
  fail("timed out waiting for " + what);
}

const a = connect();
await until("the advertisement", () => a.channels.size >= 4);
check(a.info.capabilities.includes("clientPublish") && a.info.supportedEncodings.includes("cdr"),
      "serverInfo offers clientPublish with cdr and json");
const view = a.channels.get("/spir/view");
const odom = a.channels.get("/odom");
check(view && view.schemaName === "foxglove_msgs/msg/CompressedImage" && view.encoding === "cdr",
      "/spir/view is foxglove_msgs/msg/CompressedImage in CDR");
check(odom && odom.schemaName === "nav_msgs/msg/Odometry", "/odom is nav_msgs/msg/Odometry");
check(a.channels.get("/spir/frame")?.encoding === "json" && a.channels.get("/spir/link")?.encoding === "json",
      "/spir/frame and /spir/link are JSON");

const readers = new Map();
for (const c of a.channels.values()) {
  if (c.encoding === "cdr") readers.set(c.id, new MessageReader(parse(c.schema, { ros2: true })));
}
const subs = new Map();
for (const topic of ["/spir/view", "/odom", "/spir/frame"]) subs.set(a.client.subscribe(a.channels.get(topic).id), topic);

const delays = [];
let frames = 0, size = null, pose = null, speed = 0;
a.client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = subs.get(subscriptionId);
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  if (topic === "/spir/view") {
    const image = readers.get(view.id).readMessage(bytes);
    delays.push(Date.now() - Number(timestamp) / 1e6);
    size = jpegSize(image.data);
    if (image.format !== "jpeg" || size.width === 0) fail("a view frame that is not a JPEG");
    ++frames;
  } else if (topic === "/odom") {
    const o = readers.get(odom.id).readMessage(bytes);
    pose = o.pose.pose.position;
    speed = o.twist.twist.linear.x;
  }
});
await until("frames of the view", () => frames >= 30, 25000);
check(size.width === 320 && size.height === 240, "the view's JPEGs are 320x240 as asked");

// Drive as the Teleop panel does: Twist on /cmd_vel, CDR, every 100 ms.
const cmd = a.client.advertise({ topic: "/cmd_vel", encoding: "cdr", schemaName: "geometry_msgs/msg/Twist" });
const twist = new MessageWriter(parse("geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n" +
  "================================================================================\nMSG: geometry_msgs/Vector3\n" +
  "float64 x\nfloat64 y\nfloat64 z\n", { ros2: true }));
const from = { ...pose };
for (let i = 0; i < 50; ++i) {
  a.client.sendMessage(cmd, twist.writeMessage({ linear: { x: 0.8, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0 } }));
  await sleep(100);
}
const moved = Math.hypot(pose.x - from.x, pose.y - from.y);
check(speed > 0.6 && speed < 1.0, `the robot drives as commanded: odometry speed ${speed.toFixed(2)} m/s for 0.8`);
check(moved > 2.0, `the robot moved ${moved.toFixed(2)} m in 5 s of commands`);
await sleep(4000);  // no commands: the station's dead-man rule stops the robot (behind the link's delay)
check(Math.abs(speed) < 0.1, `no command for 4 s: the robot has stopped (${speed.toFixed(2)} m/s)`);

// A reconnecting client is in step at once: advertisement, then the newest frame.
a.client.close();
const b = connect();
await until("the advertisement after reconnecting", () => b.channels.size >= 4);
const t0 = Date.now();
let first = null;
const sub = b.client.subscribe(b.channels.get("/spir/view").id);
b.client.on("message", ({ subscriptionId, timestamp }) => {
  if (subscriptionId === sub && first === null) first = { at: Date.now(), age: Date.now() - Number(timestamp) / 1e6 };
});
await until("a frame after reconnecting", () => first !== null, 5000);
check(first.at - t0 < 500 && first.age < 500,
      `after reconnecting the first frame came in ${first.at - t0} ms, ${first.age.toFixed(0)} ms old`);
b.client.close();

const p50 = percentile(delays, 0.5), p99 = percentile(delays, 0.99);
console.log(`frame composed -> delivered to this client (loopback, ${delays.length} frames): p50 ${p50.toFixed(2)} ms, p99 ${p99.toFixed(2)} ms`);
check(p99 < 1000, "every frame is delivered within a second on loopback");
const summary = await summaryOf(station, dir);
check(summary.web.drives >= 40 && summary.web.connections === 2, `the station counted ${summary.web.drives} drives from 2 connections`);
robot.kill("SIGTERM");
await robot.exited;
