// Who may connect and who may drive, against spir_station --serve with a
// token (no robot needed): the page and the WebSocket refused without the
// token or with a wrong one; one client at a time holds the controls, the
// first drive takes them when free, another client's drives are refused
// until it takes them explicitly, and every client is told who holds them;
// hostile client messages are each answered by a status and cost only their
// sender. Clients: Foxglove's @foxglove/ws-protocol and the ws package.
//   node controls.mjs --station BIN --dds CYCLONE.xml
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import { randomBytes } from "node:crypto";
import { args, check, fail, scratch, sleep, startStation, summaryOf, wsUrl } from "./harness.mjs";

const { FoxgloveClient } = wsProtocol;
const opts = args();
const dir = scratch("controls");
const token = randomBytes(16).toString("hex");
const { station, url } = await startStation(opts, dir, 20, ["--serve-bind", "127.0.0.1"], { SPIR_SERVE_TOKEN: token });
check(url.endsWith("?token=" + token), "the station prints its URL with the token");
const bare = url.replace(/\?.*$/, "");

const page = async (u) => (await fetch(u)).status;
check(await page(bare) === 401, "the page without the token: 401");
check(await page(bare + "?token=" + "0".repeat(32)) === 401, "the page with a wrong token: 401");
check(await page(url) === 200, "the page with the token: 200");

function refusedStatus(u) {
  return new Promise((resolve) => {
    const ws = new WebSocket(u, ["foxglove.websocket.v1"]);
    ws.on("unexpected-response", (_req, res) => resolve(res.statusCode));
    ws.on("open", () => { ws.close(); resolve(101); });
    ws.on("error", () => resolve(-1));
  });
}
check(await refusedStatus(wsUrl(bare)) === 401, "a WebSocket without the token: 401");
check(await refusedStatus(wsUrl(bare) + "?token=" + token.slice(1)) === 401, "a WebSocket with a wrong token: 401");

function connect() {
  const c = { statuses: [], channels: new Map() };
  c.client = new FoxgloveClient({ ws: new WebSocket(wsUrl(url), [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  c.client.on("status", (s) => c.statuses.push(s.message));
  c.client.on("advertise", (cs) => { for (const ch of cs) c.channels.set(ch.topic, ch); });
  c.client.on("error", (e) => fail("client error: " + e));
  return c;
}
async function until(what, test, ms = 10000) {
  for (let t = 0; t < ms; t += 25) {
    if (test()) return;
    await sleep(25);
  }
  fail("timed out waiting for " + what);
}
const json = (o) => new TextEncoder().encode(JSON.stringify(o));
const twist = (x) => json({ linear: { x, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0.1 } });

const a = connect(), b = connect();
await until("both advertised", () => a.channels.size >= 4 && b.channels.size >= 4);
const aCmd = a.client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" });
const bCmd = b.client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" });
const bControl = b.client.advertise({ topic: "/spir/control", encoding: "json", schemaName: "spir/control" });
await sleep(200);

a.client.sendMessage(aCmd, twist(0.5));
await until("A told it holds the controls", () => a.statuses.some((s) => /^you \(client \d+\) hold the controls/.test(s)));
const aId = Number(/client (\d+)/.exec(a.statuses.find((s) => s.startsWith("you")))[1]);
await until("B told who holds them", () => b.statuses.includes(`client ${aId} holds the controls`));
check(true, "the first drive took the free controls, and every client was told");

b.client.sendMessage(bCmd, twist(1.0));
await until("B refused", () => b.statuses.some((s) => s.startsWith(`client ${aId} holds the controls: take them`)));
check(true, "a second client cannot drive while the first holds the controls");

b.client.sendMessage(bControl, json({ take: true }));
await until("B holds", () => b.statuses.some((s) => /^you \(client \d+\) hold the controls/.test(s)));
const bId = Number(/client (\d+)/.exec(b.statuses.find((s) => s.startsWith("you")))[1]);
await until("A told of the take-over", () => a.statuses.includes(`client ${bId} holds the controls`));
const before = a.statuses.length;
a.client.sendMessage(aCmd, twist(0.5));
await until("A refused", () => a.statuses.slice(before).some((s) => s.startsWith(`client ${bId} holds the controls: take them`)));
check(true, "after an explicit take-over the first client's drives are refused");

// Hostile messages from a third client, each answered by a status.
const c = new WebSocket(wsUrl(url), ["foxglove.websocket.v1"]);
const cStatus = [];
let cClosed = false;
c.on("message", (data, binary) => { if (!binary) { const m = JSON.parse(data.toString()); if (m.op === "status") cStatus.push(m.message); } });
c.on("close", () => { cClosed = true; });
await new Promise((resolve) => c.on("open", resolve));
const hostile = [
  "not json",
  JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 99 }] }),
  JSON.stringify({ op: "subscribe", subscriptions: [{ id: -1, channelId: 1 }] }),
  JSON.stringify({ op: "getParameters", parameterNames: [] }),
  JSON.stringify({ op: "advertise", channels: [{ id: 1, topic: "/x", encoding: "protobuf", schemaName: "x" }] }),
  "[".repeat(5000),
  JSON.stringify({ op: "subscribe", subscriptions: Array.from({ length: 300 }, (_, i) => ({ id: i, channelId: 1 })) }),
];
for (const h of hostile) c.send(h);
c.send(Buffer.from([1, 7, 0, 0, 0, 1, 2, 3]));  // data on a channel never advertised
c.send(Buffer.from([9]));                        // an opcode clients do not send
c.send(JSON.stringify({ op: "advertise", channels: [{ id: 5, topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" }] }));
const bad = Buffer.concat([Buffer.from([1, 5, 0, 0, 0]), Buffer.from('{"linear":{"x":1e308},"angular":{"z":"NaN"}}')]);
c.send(bad);
await until("a status for each hostile message", () => cStatus.length >= hostile.length + 3, 5000);
check(!cClosed, `${cStatus.length} hostile messages answered by a status each, the client still connected`);
c.send("x".repeat(200 * 1024));  // beyond the server's message limit: the socket closes
await until("the oversized message's sender dropped", () => cClosed, 5000);
check(true, "a 200 KiB text message closes its sender's socket");

const aStill = a.statuses.length;
b.client.sendMessage(bControl, json({ release: true }));
await until("A told nobody holds them", () => a.statuses.slice(aStill).includes("nobody holds the controls"));
check(true, "releasing the controls is told to all");
a.client.close();
b.client.close();

const s = await summaryOf(station, dir);
check(s.web.refused >= 4, `the station counted ${s.web.refused} refused connections`);
check(s.web.drives_refused >= 2 && s.web.control_changes >= 3,
      `${s.web.drives_refused} drives refused, ${s.web.control_changes} changes of controls`);
// Seven are malformed (the other three parse, and are refused as unknown or unsupported).
check(s.web.protocol_errors >= 7, `${s.web.protocol_errors} malformed client messages counted`);
