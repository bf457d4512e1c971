#!/usr/bin/env node
// Reads an MCAP file with the TypeScript stack of Foxglove Studio / Lichtblick
// and prints one JSON line describing what it saw.
//
//   node read_bag.mjs FILE.mcap [--samples N] [--chunk-bytes N]
//
// Two passes over the file, each decoding every message with its channel's schema:
//   indexed   McapIndexedReader over a FileHandleReadable (random access through the
//             summary: chunk indexes, message indexes), readMessages() in log-time order;
//   streamed  McapStreamReader fed the file in pieces of --chunk-bytes (default 64 KiB),
//             as a player streaming a remote file does.
// Decoding as the apps' parseChannel does for ROS 2: schema encoding "ros2msg" parsed with
// @foxglove/rosmsg parse(text, {ros2: true}), message encoding "cdr" read with MessageReader
// from @foxglove/rosmsg2-serialization.  Chunks are decompressed with @mcap/support's handlers.
//
// Output: {"file", "header", "indexed": MODE, "streamed": MODE, "probe_check": {...}}, where
// MODE = {messages, per_topic: {topic: {count, schema, ..., max_trailing_bytes}},
//         pointcloud: {topic: {messages, width_sum, height_sum, data_bytes, data_sha256, data_set_sha256, ...}},
//         samples: {topic: [first N decoded messages]}, errors: ["<mode>: <text>", ...]}.
// Exit 0 only when both modes read every message without error and agree; otherwise exit 1
// with the error texts on stderr (and the JSON still on stdout).

import { createHash } from "node:crypto";
import { open } from "node:fs/promises";
import process from "node:process";

import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

const POINTCLOUD2 = new Set(["sensor_msgs/msg/PointCloud2", "sensor_msgs/PointCloud2"]);
const MAX_ERRORS = 50;

function usage(msg) {
  process.stderr.write(`${msg}\nusage: node read_bag.mjs FILE.mcap [--samples N] [--chunk-bytes N]\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const opts = { file: undefined, samples: 2, chunkBytes: 64 * 1024 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--samples" || a === "--chunk-bytes") {
      const v = Number(argv[++i]);
      if (!Number.isInteger(v) || v < 0 || (a === "--chunk-bytes" && v === 0)) usage(`bad value for ${a}`);
      if (a === "--samples") opts.samples = v;
      else opts.chunkBytes = v;
    } else if (a.startsWith("--")) {
      usage(`unknown option ${a}`);
    } else if (opts.file === undefined) {
      opts.file = a;
    } else {
      usage("only one file");
    }
  }
  if (opts.file === undefined) usage("no file given");
  return opts;
}

function errText(err) {
  return err instanceof Error ? err.message : String(err);
}

// -- decoding as Foxglove's / Lichtblick's parseChannel (ros2msg + cdr) ------------------------------
function makeDecoder(channel, schema) {
  if (channel.messageEncoding !== "cdr") {
    throw new Error(`unsupported message encoding ${JSON.stringify(channel.messageEncoding)}`);
  }
  if (schema == undefined) {
    throw new Error(`channel ${channel.id} (${channel.topic}): no schema (schema id ${channel.schemaId})`);
  }
  if (schema.encoding !== "ros2msg") {
    throw new Error(`unsupported schema encoding ${JSON.stringify(schema.encoding)} for cdr`);
  }
  const text = new TextDecoder().decode(schema.data);
  const definitions = parseMessageDefinition(text, { ros2: true });
  const reader = new MessageReader(definitions);
  return { reader, schemaName: schema.name, definitions };
}

// JSON-friendly copy of a decoded message: bigint -> string, long typed arrays -> summary.
function toJson(value) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) {
    if (value.length <= 64) return Array.from(value, (v) => (typeof v === "bigint" ? v.toString() : v));
    return { typed: value.constructor.name, length: value.length, sha256: sha256(value) };
  }
  if (Array.isArray(value)) return value.map(toJson);
  if (value instanceof Map) return Object.fromEntries([...value].map(([k, v]) => [k, toJson(v)]));
  if (value !== null && typeof value === "object") {
    const out = {};
    for (const [k, v] of Object.entries(value)) out[k] = toJson(v);
    return out;
  }
  if (typeof value === "number" && !Number.isFinite(value)) return String(value);
  return value;
}

function sha256(view) {
  return createHash("sha256").update(new Uint8Array(view.buffer, view.byteOffset, view.byteLength)).digest("hex");
}

// Collects what one reader mode sees.
class Tally {
  constructor(mode, samples) {
    this.mode = mode;
    this.samples = samples;
    this.messages = 0;
    this.perTopic = {};
    this.pointcloud = {};
    this.sampleValues = {};
    this.errors = [];
    this.errorCount = 0;
    this.decoders = new Map(); // channel id -> decoder | Error
    this.clouds = new Map(); // topic -> {hash, ...}
  }

  error(text) {
    this.errorCount++;
    if (this.errors.length < MAX_ERRORS) this.errors.push(`${this.mode}: ${text}`);
  }

  decoderFor(channel, schema) {
    let d = this.decoders.get(channel.id);
    if (d === undefined) {
      try {
        d = makeDecoder(channel, schema);
      } catch (err) {
        d = new Error(`${channel.topic}: cannot build a decoder: ${errText(err)}`);
        this.error(d.message);
      }
      this.decoders.set(channel.id, d);
    }
    return d;
  }

  // Decode one message now (its data may be a view into a buffer the reader reuses).
  add(message, channel, schema) {
    this.messages++;
    if (channel == undefined) {
      this.error(`message on unknown channel ${message.channelId} (log time ${message.logTime})`);
      return;
    }
    const topic = channel.topic;
    const t = (this.perTopic[topic] ??= {
      count: 0,
      decoded: 0,
      schema: schema?.name ?? null,
      schema_encoding: schema?.encoding ?? null,
      message_encoding: channel.messageEncoding,
      channel_ids: [],
      first_log_time: message.logTime.toString(),
      last_log_time: message.logTime.toString(),
      log_time_decreases: 0,
      max_trailing_bytes: 0,
      data_bytes: 0,
    });
    t.count++;
    t.data_bytes += message.data.byteLength;
    if (!t.channel_ids.includes(channel.id)) t.channel_ids.push(channel.id);
    if (message.logTime < BigInt(t.last_log_time)) t.log_time_decreases++;
    t.last_log_time = message.logTime.toString();
    if (BigInt(t.first_log_time) > message.logTime) t.first_log_time = message.logTime.toString();

    const d = this.decoderFor(channel, schema);
    if (d instanceof Error) return;
    let value;
    try {
      value = d.reader.readMessage(message.data);
    } catch (err) {
      this.error(`${topic}: cannot decode the message at log time ${message.logTime} ` +
        `(sequence ${message.sequence}, ${message.data.byteLength} bytes) as ${d.schemaName}: ${errText(err)}`);
      return;
    }
    t.decoded++;
    const trailing = message.data.byteLength - d.reader.lastReadByteLength();
    if (trailing > t.max_trailing_bytes) t.max_trailing_bytes = trailing;

    if (POINTCLOUD2.has(d.schemaName)) this.#cloud(topic, value, message);
    const s = (this.sampleValues[topic] ??= []);
    if (s.length < this.samples) {
      s.push({ log_time: message.logTime.toString(), publish_time: message.publishTime.toString(),
        sequence: message.sequence, value: toJson(value) });
    }
  }

  #cloud(topic, msg, message) {
    let c = this.clouds.get(topic);
    if (c === undefined) {
      c = { hash: createHash("sha256"), each: [], stats: { messages: 0, width_sum: 0, height_sum: 0, points: 0,
        data_bytes: 0, fields: null, point_step: null, layout_errors: 0 } };
      this.clouds.set(topic, c);
    }
    const s = c.stats;
    s.messages++;
    s.width_sum += msg.width;
    s.height_sum += msg.height;
    s.points += msg.width * msg.height;
    s.data_bytes += msg.data.byteLength;
    c.hash.update(new Uint8Array(msg.data.buffer, msg.data.byteOffset, msg.data.byteLength));
    c.each.push(sha256(msg.data));
    const fields = msg.fields.map((f) => `${f.name}:${f.offset}:${f.datatype}:${f.count}`);
    if (s.fields === null) {
      s.fields = fields;
      s.point_step = msg.point_step;
    }
    const expected = msg.row_step * msg.height;
    if (msg.data.byteLength !== expected || msg.row_step !== msg.width * msg.point_step) {
      s.layout_errors++;
      if (s.layout_errors === 1) {
        this.error(`${topic}: PointCloud2 at log time ${message.logTime}: data is ${msg.data.byteLength} bytes, ` +
          `row_step*height = ${expected}, width*point_step = ${msg.width * msg.point_step}`);
      }
    }
  }

  result(extra = {}) {
    for (const [topic, c] of this.clouds) {
      // data_sha256: of all data in read order; data_set_sha256: of the sorted per-message hashes
      // (the same for both modes even when the indexed reader reorders by log time)
      const set = createHash("sha256").update(c.each.sort().join("\n")).digest("hex");
      this.pointcloud[topic] = { ...c.stats, data_sha256: c.hash.digest("hex"), data_set_sha256: set };
    }
    this.clouds.clear();
    return { messages: this.messages, per_topic: this.perTopic, pointcloud: this.pointcloud,
      samples: this.sampleValues, ...extra, error_count: this.errorCount, errors: this.errors };
  }
}

// -- indexed ----------------------------------------------------------------------------------------
async function readIndexed(file, decompressHandlers, samples) {
  const tally = new Tally("indexed", samples);
  const extra = {};
  let handle;
  try {
    handle = await open(file, "r");
    const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    extra.profile = reader.header.profile;
    extra.library = reader.header.library;
    extra.chunks = reader.chunkIndexes.length;
    extra.compression = [...new Set(reader.chunkIndexes.map((c) => c.compression))];
    extra.channels = reader.channelsById.size;
    extra.schemas = reader.schemasById.size;
    if (reader.statistics) {
      const st = reader.statistics;
      const perTopic = {};
      for (const [id, n] of st.channelMessageCounts) {
        const topic = reader.channelsById.get(id)?.topic ?? `#${id}`;
        perTopic[topic] = (perTopic[topic] ?? 0) + Number(n);
      }
      extra.statistics = {
        message_count: Number(st.messageCount), schema_count: st.schemaCount, channel_count: st.channelCount,
        chunk_count: st.chunkCount, metadata_count: st.metadataCount, attachment_count: st.attachmentCount,
        message_start_time: st.messageStartTime.toString(), message_end_time: st.messageEndTime.toString(),
        per_topic: perTopic,
      };
    } else {
      extra.statistics = null;
    }
    extra.metadata = {};
    for await (const m of reader.readMetadata()) {
      extra.metadata[m.name] = [...m.metadata.keys()].sort();
    }
    for await (const message of reader.readMessages()) {
      const channel = reader.channelsById.get(message.channelId);
      tally.add(message, channel, channel && reader.schemasById.get(channel.schemaId));
    }
    if (extra.statistics && extra.statistics.message_count !== tally.messages) {
      tally.error(`readMessages() gave ${tally.messages} messages; the Statistics record says ` +
        `${extra.statistics.message_count}`);
    }
  } catch (err) {
    tally.error(errText(err));
  } finally {
    await handle?.close();
  }
  return tally.result(extra);
}

// -- streamed ---------------------------------------------------------------------------------------
async function readStreamed(file, decompressHandlers, samples, chunkBytes) {
  const tally = new Tally("streamed", samples);
  const counts = {};
  const schemas = new Map();
  const channels = new Map();
  let header;
  let done = false;
  let handle;
  try {
    const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    handle = await open(file, "r");
    const buf = new Uint8Array(chunkBytes);
    for (;;) {
      const { bytesRead } = await handle.read(buf, 0, chunkBytes, null);
      if (bytesRead === 0) break;
      reader.append(buf.subarray(0, bytesRead)); // copied into the reader's own buffer
      for (let rec; (rec = reader.nextRecord()); ) {
        counts[rec.type] = (counts[rec.type] ?? 0) + 1;
        switch (rec.type) {
          case "Header":
            header = rec;
            break;
          case "Schema": {
            const prev = schemas.get(rec.id);
            if (prev && (prev.name !== rec.name || prev.encoding !== rec.encoding ||
                Buffer.compare(Buffer.from(prev.data), Buffer.from(rec.data)) !== 0)) {
              tally.error(`Schema record for id ${rec.id} (${rec.name}) differs from the previous one`);
            }
            schemas.set(rec.id, { ...rec, data: new Uint8Array(rec.data) });
            break;
          }
          case "Channel":
            channels.set(rec.id, rec);
            break;
          case "Message": {
            const channel = channels.get(rec.channelId);
            tally.add(rec, channel, channel && schemas.get(channel.schemaId));
            break;
          }
          default:
            break;
        }
      }
      if (reader.done()) {
        done = true;
        break;
      }
    }
    if (!done) {
      tally.error(`the stream ended before the footer and closing magic (${reader.bytesRemaining()} bytes ` +
        "left unparsed): the file is truncated");
    }
  } catch (err) {
    tally.error(errText(err));
  } finally {
    await handle?.close();
  }
  return tally.result({ profile: header?.profile ?? null, library: header?.library ?? null, records: counts,
    complete: done });
}

// -- both, compared ---------------------------------------------------------------------------------
function probeCheck(indexed, streamed) {
  const topics = [...new Set([...Object.keys(indexed.pointcloud), ...Object.keys(streamed.pointcloud)])].sort();
  const out = { topics: {}, agree: true, problems: [] };
  for (const topic of topics) {
    const a = indexed.pointcloud[topic];
    const b = streamed.pointcloud[topic];
    const entry = { indexed: a ?? null, streamed: b ?? null };
    for (const key of ["messages", "width_sum", "data_bytes", "data_set_sha256"]) {
      if (a?.[key] !== b?.[key]) {
        out.agree = false;
        out.problems.push(`${topic}: ${key} indexed ${a?.[key]} vs streamed ${b?.[key]}`);
      }
    }
    out.topics[topic] = entry;
  }
  const ta = Object.keys(indexed.per_topic).sort();
  const tb = Object.keys(streamed.per_topic).sort();
  for (const topic of new Set([...ta, ...tb])) {
    const na = indexed.per_topic[topic]?.count ?? 0;
    const nb = streamed.per_topic[topic]?.count ?? 0;
    if (na !== nb) {
      out.agree = false;
      out.problems.push(`${topic}: ${na} messages indexed vs ${nb} streamed`);
    }
  }
  return out;
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const decompressHandlers = await loadDecompressHandlers();
  const indexed = await readIndexed(opts.file, decompressHandlers, opts.samples);
  const streamed = await readStreamed(opts.file, decompressHandlers, opts.samples, opts.chunkBytes);
  const probe_check = probeCheck(indexed, streamed);
  const out = { file: opts.file, indexed, streamed, probe_check };
  process.stdout.write(JSON.stringify(out) + "\n");
  const problems = [...indexed.errors, ...streamed.errors];
  if (indexed.error_count > indexed.errors.length) problems.push(`indexed: ... ${indexed.error_count} errors in all`);
  if (streamed.error_count > streamed.errors.length) problems.push(`streamed: ... ${streamed.error_count} errors in all`);
  if (problems.length === 0 && !probe_check.agree) problems.push(...probe_check.problems.map((p) => `compare: ${p}`));
  if (problems.length > 0) {
    process.stderr.write(problems.join("\n") + "\n");
    process.exitCode = 1;
  }
}

main().catch((err) => {
  process.stderr.write(`read_bag: ${err?.stack ?? err}\n`);
  process.exitCode = 1;
});
