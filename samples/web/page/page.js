// spir_station's page: the SPIR view and the controls over the Foxglove
// WebSocket protocol (foxglove.websocket.v1), from the station's own server.
// What the server sends is shown with textContent, never parsed as HTML.
"use strict";

const spir = {
  frames: 0,           // view frames shown
  latencies: [],       // ms, frame composed -> received here (same machine's clock)
  commandsSent: 0,
  myClient: 0,         // this page's client id, once the station says it
  holder: 0,           // who holds the controls (0: nobody)
  lastFrame: null,     // the newest /spir/frame facts
};
window.spir = spir;

const $ = (id) => document.getElementById(id);
const kDeadManMs = 500;
const kRepeatMs = 100;  // a held input is sent again this often
const kPollMs = 20;     // the gamepad is read this often; a change is sent at once
const kMaxYawRate = 0.8;  // rad/s at full steer

const token = new URLSearchParams(location.search).get("token");
const wsUrl = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/" +
              (token ? "?token=" + encodeURIComponent(token) : "");

let ws = null;
let topics = new Map();  // topic -> server channel id
let subscriptions = new Map();  // subscription id -> topic
const kTwist = 1, kViewSettings = 2, kControl = 3;  // this page's channels
let viewUrl = null;

function connect() {
  ws = new WebSocket(wsUrl, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { $("connection").textContent = "connected to " + location.host; };
  ws.onclose = () => {
    $("connection").textContent = "disconnected: reconnecting";
    stopDriving("the socket dropped");
    topics = new Map();
    subscriptions = new Map();
    setTimeout(connect, 1000);
  };
  ws.onmessage = (event) => {
    if (typeof event.data === "string") onText(JSON.parse(event.data));
    else onBinary(new DataView(event.data));
  };
}

function send(object) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(object));
}

function publish(channel, object) {
  if (!ws || ws.readyState !== WebSocket.OPEN) return false;
  const body = new TextEncoder().encode(JSON.stringify(object));
  const frame = new Uint8Array(5 + body.length);
  frame[0] = 1;
  new DataView(frame.buffer).setUint32(1, channel, true);
  frame.set(body, 5);
  ws.send(frame);
  return true;
}

function onText(message) {
  if (message.op === "serverInfo") {
    send({op: "advertise", channels: [
      {id: kTwist, topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist"},
      {id: kViewSettings, topic: "/spir/view_settings", encoding: "json", schemaName: "spir/view_settings"},
      {id: kControl, topic: "/spir/control", encoding: "json", schemaName: "spir/control"},
    ]});
  } else if (message.op === "advertise") {
    const wanted = [];
    let next = subscriptions.size + 1;
    for (const c of message.channels) {
      topics.set(c.topic, c.id);
      if (["/spir/view", "/spir/frame", "/spir/link"].includes(c.topic)) {
        subscriptions.set(next, c.topic);
        wanted.push({id: next++, channelId: c.id});
      }
    }
    if (wanted.length) send({op: "subscribe", subscriptions: wanted});
  } else if (message.op === "status") {
    $("status").textContent = String(message.message);
    const mine = /^you \(client (\d+)\) hold the controls/.exec(message.message);
    if (mine) spir.myClient = Number(mine[1]);
    const holder = /^client (\d+) holds the controls$/.exec(message.message);
    if (holder) setHolder(Number(holder[1]));
    if (/^nobody holds the controls/.test(message.message)) setHolder(0);
  }
}

function setHolder(id) {
  spir.holder = id;
  $("holder").textContent = id === 0 ? "nobody" : id === spir.myClient ? "this page" : "client " + id;
}

function onBinary(view) {
  if (view.getUint8(0) !== 1) return;
  const topic = subscriptions.get(view.getUint32(1, true));
  const stampMs = Number(view.getBigUint64(5, true)) / 1e6;
  const payload = new Uint8Array(view.buffer, view.byteOffset + 13);
  if (topic === "/spir/view") showView(payload, stampMs);
  else if (topic === "/spir/frame") showFacts(JSON.parse(new TextDecoder().decode(payload)));
  else if (topic === "/spir/link") showLink(JSON.parse(new TextDecoder().decode(payload)));
}

// foxglove_msgs/msg/CompressedImage in CDR: timestamp, frame_id, data, format.
function showView(cdr, stampMs) {
  const d = new DataView(cdr.buffer, cdr.byteOffset, cdr.byteLength);
  let at = 4 + 8;  // encapsulation, then sec and nanosec
  const idLength = d.getUint32(at, true);
  at += 4 + idLength;
  at = 4 + Math.ceil((at - 4) / 4) * 4;
  const dataLength = d.getUint32(at, true);
  at += 4;
  const jpeg = cdr.subarray(at, at + dataLength);
  const url = URL.createObjectURL(new Blob([jpeg], {type: "image/jpeg"}));
  const img = $("view");
  img.onload = () => { if (viewUrl) URL.revokeObjectURL(viewUrl); viewUrl = url; };
  img.src = url;
  spir.frames += 1;
  const latency = Date.now() - stampMs;
  spir.latencies.push(latency);
  if (spir.latencies.length > 10000) spir.latencies.shift();
  $("frames").textContent = String(spir.frames);
  $("latency").textContent = latency.toFixed(1) + " ms";
}

const fixed = (v, digits, unit) => (typeof v === "number" ? v.toFixed(digits) + unit : "-");

let shownCondition = null;
function showFacts(f) {
  spir.lastFrame = f;
  if (f.condition && f.condition !== shownCondition) {  // the station's view, as it is now
    shownCondition = f.condition;
    $("condition").value = f.condition;
  }
  if (typeof f.prediction === "string") $("prediction").checked = f.prediction !== "off";
  $("record").textContent = f.record_id === undefined ? "none" : "image " + f.record_id;
  $("image-age").textContent = fixed(f.image_age, 2, " s");
  $("state-age").textContent = fixed(f.state_age, 2, " s");
  $("horizon").textContent = f.prediction ? f.prediction + ", " + fixed(f.horizon, 2, " s") : "off";
  $("zoom").textContent = fixed(f.zoom, 2, "");
}

function showLink(l) {
  const el = $("link");
  el.textContent = l.stale ? "STALE" : "fresh";
  el.className = l.stale ? "stale" : "fresh";
  if (typeof l.controller === "number") setHolder(l.controller);
}

// Driving: what the keys and the gamepad ask for, sent every kRepeatMs while
// asked, and stopped by the dead-man rule.
const keys = new Set();
let inputTimeMs = 0;     // wall-clock ms of the newest input event
let gamepadSeenMs = 0;   // when the gamepad's state last changed
let gamepadStamp = -1;
let active = false;

function eventTime(event) {
  return performance.timeOrigin + (event ? event.timeStamp : performance.now());
}

function keyTarget() {
  const speed = Number($("speed").value);
  let v = 0, w = 0;
  if (keys.has("ArrowUp") || keys.has("w")) v += speed;
  if (keys.has("ArrowDown") || keys.has("s")) v -= speed;
  if (keys.has("ArrowLeft") || keys.has("a")) w += kMaxYawRate;
  if (keys.has("ArrowRight") || keys.has("d")) w -= kMaxYawRate;
  return {v, w, any: keys.size > 0};
}

// A standard-mapped pad: right trigger forward, left trigger back, left
// stick steering. Otherwise (a wheel): axis 0 the wheel, axis 1 the
// accelerator and axis 2 the brake, each pedal from -1 (up) to 1 (down) as
// the browser maps them.
function gamepadTarget(now) {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const pad of pads) {
    if (!pad || !pad.connected) continue;
    if (pad.timestamp !== gamepadStamp) {
      gamepadStamp = pad.timestamp;
      gamepadSeenMs = performance.timeOrigin + pad.timestamp;  // the Gamepad API's clock
    }
    if (now - gamepadSeenMs > kDeadManMs) return {v: 0, w: 0, any: false};  // gone quiet
    const speed = Number($("speed").value);
    const dz = (x) => (Math.abs(x) < 0.05 ? 0 : x);
    let forward, back;
    if (pad.mapping === "standard") {
      forward = pad.buttons[7] ? pad.buttons[7].value : 0;
      back = pad.buttons[6] ? pad.buttons[6].value : 0;
    } else {
      forward = ((pad.axes[1] ?? -1) + 1) / 2;
      back = ((pad.axes[2] ?? -1) + 1) / 2;
    }
    const v = speed * (dz(forward) - dz(back));
    const w = -kMaxYawRate * dz(pad.axes[0] ?? 0);
    return {v, w, any: v !== 0 || w !== 0};
  }
  return {v: 0, w: 0, any: false};
}

// keyTimeMs: the input event this command answers (the station measures its
// way to DDS); repeats of a held input carry none.
let lastAnsweredMs = 0;
function sendTwist(v, w, keyTimeMs) {
  const twist = {linear: {x: v, y: 0, z: 0}, angular: {x: 0, y: 0, z: w}};
  if (keyTimeMs > lastAnsweredMs) {
    twist.key_time_ms = keyTimeMs;
    lastAnsweredMs = keyTimeMs;
  }
  if (publish(kTwist, twist)) spir.commandsSent += 1;
}

function stopDriving(why) {
  if (active) sendTwist(0, 0, performance.timeOrigin + performance.now());
  active = false;
  keys.clear();
  $("driving").dataset.active = "false";
  $("driving").textContent = "not driving" + (why ? " (" + why + ")" : "");
}

function tick() {
  const now = performance.timeOrigin + performance.now();
  const pad = gamepadTarget(now);
  const key = keyTarget();
  const target = key.any ? key : pad;
  if (target.any && document.hasFocus()) {
    if (pad.any && !key.any && gamepadSeenMs > inputTimeMs) inputTimeMs = gamepadSeenMs;
    if (inputTimeMs <= lastAnsweredMs && now - lastSentMs < kRepeatMs) return;
    lastSentMs = now;
    sendTwist(target.v, target.w, inputTimeMs);
    active = true;
    $("driving").dataset.active = "true";
    $("driving").textContent = "driving " + target.v.toFixed(2) + " m/s, " + target.w.toFixed(2) + " rad/s";
  } else if (active) {
    stopDriving(target.any ? "the page lost the focus" : "");
  }
}
let lastSentMs = 0;
setInterval(tick, kPollMs);

const driveKeys = ["ArrowUp", "ArrowDown", "ArrowLeft", "ArrowRight", "w", "a", "s", "d"];
window.addEventListener("keydown", (event) => {
  if (!driveKeys.includes(event.key) || event.target.tagName === "INPUT" && event.target.type === "range") return;
  event.preventDefault();
  const fresh = !keys.has(event.key);
  keys.add(event.key);
  inputTimeMs = eventTime(event);
  if (fresh) tick();  // a new key is sent at once, not at the next repeat
});
window.addEventListener("keyup", (event) => {
  keys.delete(event.key);
  inputTimeMs = eventTime(event);
  tick();
});
window.addEventListener("blur", () => stopDriving("the page lost the focus"));
document.addEventListener("visibilitychange", () => {
  if (document.visibilityState !== "visible") stopDriving("the page is hidden");
});

function sendView() {
  publish(kViewSettings, {condition: $("condition").value, prediction: $("prediction").checked,
                          ghost: $("ghost").checked});
}
$("condition").addEventListener("change", () => {
  const d = $("condition").value === "D";
  $("prediction").checked = d;
  $("ghost").checked = d;
  sendView();
});
$("prediction").addEventListener("change", sendView);
$("ghost").addEventListener("change", sendView);
$("take").addEventListener("click", () => publish(kControl, {take: true}));
$("release").addEventListener("click", () => publish(kControl, {release: true}));
$("speed").addEventListener("input", () => { $("speed-value").textContent = Number($("speed").value).toFixed(1); });

connect();
