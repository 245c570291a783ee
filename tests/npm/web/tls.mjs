// spir_station --serve off loopback: it binds 0.0.0.0, makes a token (none
// was given) and prints it in its URL, and serves https and wss from a
// certificate and key (a throwaway pair made here with openssl). The page and
// Foxglove's client, verifying the certificate, get in with the token and
// not without it. Exit 77 (skipped, saying so) without the openssl program.
//   node tls.mjs --station BIN --dds CYCLONE.xml
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import https from "node:https";
import { join } from "node:path";
import { args, check, fail, scratch, sleep, startStation, summaryOf } from "./harness.mjs";

const { FoxgloveClient } = wsProtocol;
const opts = args();
const dir = scratch("tls");
const cert = join(dir, "cert.pem"), key = join(dir, "key.pem");
try {
  execFileSync("openssl", ["req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                           "-days", "1", "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                           "-keyout", key, "-out", cert], { stdio: "ignore" });
} catch (e) {
  console.log("SKIPPED: the openssl program is not installed or failed (apt-get install openssl): " + e.message);
  process.exit(77);
}
const ca = readFileSync(cert);
const { station, url } = await startStation(opts, dir, 15,
  ["--serve-bind", "0.0.0.0", "--serve-cert", cert, "--serve-key", key], { SPIR_SERVE_TOKEN: "" });
const m = /^https:\/\/0\.0\.0\.0:(\d+)\/\?token=([0-9a-f]{32})$/.exec(url);
check(m !== null, "off loopback the station serves https and made a 128-bit token: " + url.replace(/token=.*/, "token=..."));
const [, port, token] = m;
const base = `https://127.0.0.1:${port}/`;

const get = (u) => new Promise((resolve, reject) => {
  https.get(u, { ca }, (res) => { res.resume(); resolve(res.statusCode); }).on("error", reject);
});
check(await get(base) === 401, "https without the token: 401");
check(await get(base + "?token=" + token) === 200, "https with the token: 200, the certificate verified");

const refused = await new Promise((resolve) => {
  const ws = new WebSocket(base.replace("https", "wss"), ["foxglove.websocket.v1"], { ca });
  ws.on("unexpected-response", (_req, res) => resolve(res.statusCode));
  ws.on("open", () => { ws.close(); resolve(101); });
  ws.on("error", () => resolve(-1));
});
check(refused === 401, "wss without the token: 401");
const client = new FoxgloveClient({ ws: new WebSocket(base.replace("https", "wss") + "?token=" + token,
                                                      [FoxgloveClient.SUPPORTED_SUBPROTOCOL], { ca }) });
let info = null;
const channels = [];
client.on("serverInfo", (i) => { info = i; });
client.on("advertise", (cs) => channels.push(...cs));
client.on("error", (e) => fail("client error: " + e));
for (let t = 0; t < 5000 && channels.length < 4; t += 50) await sleep(50);
check(info !== null && channels.length === 4, "Foxglove's client over wss with the token: serverInfo and 4 channels");
client.close();
station.kill("SIGTERM");
const s = await summaryOf(station, dir);
check(s.web.refused >= 2, `the station counted ${s.web.refused} refused connections`);
