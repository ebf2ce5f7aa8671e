// tests/mcap_reference/read_run_mcap.mjs — reads a run.mcap with the MCAP project's own reader
// (@mcap/core, McapIndexedReader: footer, summary, chunk and message indexes, CRCs; zstd from
// @mcap/support, the same project's decompressors) and decodes
// every message through the protobuf schema stored in the file (protobufjs).
// Usage: node read_run_mcap.mjs RUN.mcap MIN_COUNTS_JSON [--any]
// --any: a file a test wrote (not a run): channels of other encodings are counted, not decoded,
// and no telemetry_summary is required.
// Prints one JSON line of per-topic counts; exits 1 naming the first problem.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";

const [file, minCountsJson, mode] = process.argv.slice(2);
const minCounts = JSON.parse(minCountsJson ?? "{}");
const anyFile = mode === "--any";

function fail(msg) {
  console.error(`read_run_mcap: ${msg}`);
  process.exit(1);
}

const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
// Chunk CRCs and the summary CRC are checked by the reader itself.
const decompressHandlers = await loadDecompressHandlers();
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });

const types = new Map();  // schema id -> protobufjs Type
for (const [id, schema] of reader.schemasById) {
  if (schema.encoding !== "protobuf") {
    if (anyFile) continue;
    fail(`schema ${schema.name} is ${schema.encoding}`);
  }
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  const root = protobuf.Root.fromDescriptor(set);
  types.set(id, root.lookupType(schema.name));
}

const counts = {};
const lastTime = {};
for await (const m of reader.readMessages()) {
  const channel = reader.channelsById.get(m.channelId);
  const topic = channel.topic;
  const type = types.get(channel.schemaId);
  let decoded;
  if (type) {
    try {
      decoded = type.decode(m.data);
    } catch (e) {
      fail(`${topic}: message ${counts[topic] ?? 0} does not decode as ${type.fullName}: ${e}`);
    }
    if (type.fullName === "foxglove.PoseInFrame" || type.fullName === "foxglove.FrameTransform") {
      if (!decoded.timestamp) fail(`${topic}: no timestamp`);
    }
  } else if (!anyFile) {
    fail(`${topic}: no protobuf schema`);
  }
  if (lastTime[topic] !== undefined && m.logTime < lastTime[topic]) {
    fail(`${topic}: log time goes back at message ${counts[topic]}`);
  }
  lastTime[topic] = m.logTime;
  counts[topic] = (counts[topic] ?? 0) + 1;
}

// The statistics record agrees with what was read.
const stats = reader.statistics;
let total = 0;
for (const n of Object.values(counts)) total += n;
if (!stats || Number(stats.messageCount) !== total) {
  fail(`statistics say ${stats?.messageCount} messages, read ${total}`);
}
for (const [topic, min] of Object.entries(minCounts)) {
  if ((counts[topic] ?? 0) < min) fail(`${topic}: ${counts[topic] ?? 0} messages, want >= ${min}`);
}
const summary = [...reader.metadataIndexes].map((m) => m.name);
if (!anyFile && !summary.includes("telemetry_summary")) fail("no telemetry_summary metadata");

// The stream reader (no summary needed, what a killed run leaves) sees the same messages.
const stream = new McapStreamReader({ decompressHandlers });
stream.append(readFileSync(file));
let streamed = 0;
for (let r; (r = stream.nextRecord()); ) if (r.type === "Message") streamed++;
if (streamed !== total) fail(`stream reader read ${streamed}, indexed reader ${total}`);

console.log(JSON.stringify(counts));
await handle.close();
