// Reads an MCAP file with Foxglove's own libraries, as Foxglove and Lichtblick
// would: the indexed reader (summary, chunk indexes, every CRC) and the
// stream reader (every record from the start, the data section's CRC), then
// decodes every message against the file's own schema (ROS 2 CDR with
// @foxglove/rosmsg2-serialization, JSON with JSON.parse). Writes one JSON
// line per message, after a line that describes the file, to OUT.
//
//   node read_mcap.mjs FILE.mcap OUT.jsonl
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import decompressLz4 from "@foxglove/wasm-lz4";
import * as zstd from "@foxglove/wasm-zstd";
import { open, readFile, writeFile, rename } from "node:fs/promises";

const [file, out] = process.argv.slice(2);
if (!file || !out) {
  console.error("usage: node read_mcap.mjs FILE.mcap OUT.jsonl");
  process.exit(2);
}
await decompressLz4.isLoaded;
await zstd.isLoaded;
const decompressHandlers = {
  lz4: (buffer, size) => decompressLz4(buffer, Number(size)),
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
};

// Image bytes are summarised: their length and a checksum the C++ side can
// compute as well (the sum of the bytes, modulo 2^32).
function plain(value) {
  if (value instanceof Uint8Array) {
    let sum = 0;
    for (const b of value) sum = (sum + b) >>> 0;
    return { bytes: value.length, sum };
  }
  if (typeof value === "bigint") return value.toString();
  if (Array.isArray(value) || ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buffer = new Uint8Array(Number(size));
    const { bytesRead } = await handle.read(buffer, 0, Number(size), Number(offset));
    if (bytesRead !== Number(size)) throw new Error(`short read at ${offset}`);
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });

const decoders = new Map();
for (const [id, channel] of reader.channelsById) {
  const schema = reader.schemasById.get(channel.schemaId);
  if (channel.messageEncoding === "cdr") {
    if (schema?.encoding !== "ros2msg") throw new Error(`${channel.topic}: cdr without a ros2msg schema`);
    const definition = new TextDecoder().decode(schema.data);
    const reader2 = new MessageReader(parse(definition, { ros2: true }));
    decoders.set(id, (data) => reader2.readMessage(data));
  } else if (channel.messageEncoding === "json") {
    if (schema && schema.encoding === "jsonschema") JSON.parse(new TextDecoder().decode(schema.data));
    decoders.set(id, (data) => JSON.parse(new TextDecoder().decode(data)));
  } else {
    throw new Error(`${channel.topic}: unknown message encoding ${channel.messageEncoding}`);
  }
}

const lines = [];
let indexed = 0;
for await (const message of reader.readMessages({ validateCrcs: true })) {
  const channel = reader.channelsById.get(message.channelId);
  lines.push(JSON.stringify({
    topic: channel.topic,
    log_time: message.logTime.toString(),
    message: plain(decoders.get(message.channelId)(message.data)),
  }));
  ++indexed;
}

// The stream reader: every record in file order, every CRC including the
// data section's.
const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers });
stream.append(await readFile(file));
let streamed = 0, dataEnd = false, footer = false;
for (let record; (record = stream.nextRecord()) !== undefined;) {
  if (record.type === "Message") ++streamed;
  if (record.type === "DataEnd") dataEnd = true;
  if (record.type === "Footer") footer = true;
}
if (!stream.done()) throw new Error("the stream reader did not reach the end of the file");

const attachments = [];
for await (const a of reader.readAttachments({ validateCrcs: true })) {
  attachments.push({ name: a.name, mediaType: a.mediaType, bytes: a.data.length });
}
const metadata = [];
for await (const m of reader.readMetadata()) metadata.push({ name: m.name, metadata: Object.fromEntries(m.metadata) });

const channels = {};
for (const [id, c] of reader.channelsById) {
  channels[c.topic] = {
    schema: reader.schemasById.get(c.schemaId)?.name ?? "",
    encoding: c.messageEncoding,
    metadata: Object.fromEntries(c.metadata),
    count: Number(reader.statistics?.channelMessageCounts.get(id) ?? -1),
  };
}
const description = {
  profile: reader.header.profile,
  library: reader.header.library,
  chunks: reader.chunkIndexes.length,
  compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
  message_count: Number(reader.statistics?.messageCount ?? -1),
  indexed_messages: indexed,
  streamed_messages: streamed,
  data_end: dataEnd,
  footer,
  channels,
  attachments,
  metadata,
};
const temporary = `${out}.tmp`;
await writeFile(temporary, [JSON.stringify(description), ...lines].join("\n") + "\n");
await rename(temporary, out);
await handle.close();
