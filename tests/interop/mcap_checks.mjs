// What every MCAP file vorex writes must satisfy, checked with independent readers (the ones
// Foxglove Studio uses); shared by check_mcap.mjs (sample files) and check_export.mjs (`vorex
// export --mcap`):
//
// - @mcap/core's indexed reader: magic, footer, summary (its CRC), statistics, schemas, channels,
//   chunk indexes; every message through the chunk and message indexes with chunk CRCs checked;
// - @mcap/core's stream reader with CRC validation: the file front to back, every record;
// - by hand, with @foxglove/crc: the data section CRC, every chunk index's offsets, every message
//   index entry (it must point at a message of its channel and log time), every summary offset;
// - @foxglove/rosmsg + @foxglove/rosmsg2-serialization: every message decoded against its
//   channel's ros2msg schema with no trailing bytes.

import { crc32 } from "@foxglove/crc";
import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import decompressLz4 from "@foxglove/wasm-lz4";
import zstd from "@foxglove/wasm-zstd";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";

// Pass/fail bookkeeping: check(ok, what), same(actual, want, what), report(file) (exits 1 with
// the failures listed, or prints the count).
export function checker() {
  let passed = 0;
  const failures = [];
  const check = (ok, what) => {
    if (ok) {
      ++passed;
    } else {
      failures.push(what);
    }
  };
  const same = (actual, want, what) =>
    check(actual === want, `${what}: ${String(actual)} != ${String(want)}`);
  const near = (actual, want, tolerance, what) =>
    check(typeof actual === "number" && Math.abs(actual - want) <= tolerance,
          `${what}: ${String(actual)} != ${String(want)} (within ${tolerance})`);
  const report = (file, summary) => {
    if (failures.length > 0) {
      for (const f of failures.slice(0, 50)) console.error(`FAIL ${f}`);
      console.error(`${file}: ${failures.length} of ${passed + failures.length} checks failed`);
      process.exit(1);
    }
    console.log(`${file}: ${passed} checks passed (${summary})`);
  };
  return { check, same, near, report };
}

// Validates "bytes" as above. Returns the indexed reader, its statistics, and every message
// decoded, by channel id, sorted by log time then sequence: [{ m, decoded }].
export async function validateMcap(bytes, { check, same }) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  await zstd.isLoaded;
  await decompressLz4.isLoaded;
  const decompressHandlers = {
    zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
    lz4: (buffer, size) => decompressLz4(buffer, Number(size)),
  };
  const decompress = (compression, buffer, size) =>
    compression === "" ? buffer : decompressHandlers[compression](buffer, size);

  // --- The indexed reader: summary, statistics, schemas, channels.
  const reader = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.length),
      read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
    },
    decompressHandlers,
  });
  same(reader.header.library, "vorex", "header library");
  check(reader.footer.summaryCrc !== 0, "the footer has a summary CRC");
  const stats = reader.statistics;
  check(stats !== undefined, "a Statistics record");
  const messageCount = Number(stats.messageCount);
  same(stats.chunkCount, reader.chunkIndexes.length, "statistics chunk count = chunk indexes");
  check(reader.chunkIndexes.length > 0, "the file is chunked");
  same(reader.schemasById.size, stats.schemaCount, "schemas in the summary");
  same(reader.channelsById.size, stats.channelCount, "channels in the summary");
  for (const [id, channel] of reader.channelsById) {
    same(channel.messageEncoding, "cdr", `channel ${id} message encoding`);
    check(channel.metadata.has("offered_qos_profiles"), `channel ${id} has offered_qos_profiles`);
    const schema = reader.schemasById.get(channel.schemaId);
    check(schema !== undefined, `channel ${id}'s schema ${channel.schemaId}`);
    if (schema) same(schema.encoding, "ros2msg", `channel ${id} schema encoding`);
  }

  // --- By hand: data section CRC, chunks, message indexes, summary offsets.
  check(reader.dataSectionCrc !== undefined, "the DataEnd has a data section CRC");
  same(crc32(bytes.subarray(0, Number(reader.dataEndOffset))), reader.dataSectionCrc,
       "data section CRC");
  const u64 = (at) => Number(view.getBigUint64(at, true));
  const str = (at) => { // [string, next offset]
    const n = view.getUint32(at, true);
    return [new TextDecoder().decode(bytes.subarray(at + 4, at + 4 + n)), at + 4 + n];
  };
  let indexedMessages = 0;
  for (const [k, ci] of reader.chunkIndexes.entries()) {
    const at = Number(ci.chunkStartOffset);
    same(bytes[at], 0x06, `chunk ${k} opcode at its index's offset`);
    same(9 + u64(at + 1), Number(ci.chunkLength), `chunk ${k} length`);
    same(u64(at + 9), Number(ci.messageStartTime), `chunk ${k} start time`);
    same(u64(at + 17), Number(ci.messageEndTime), `chunk ${k} end time`);
    const uncompressedSize = u64(at + 25);
    const crc = view.getUint32(at + 33, true);
    const [compression, next] = str(at + 37);
    same(compression, ci.compression, `chunk ${k} compression`);
    same(uncompressedSize, Number(ci.uncompressedSize), `chunk ${k} uncompressed size`);
    const stored = u64(next);
    same(stored, Number(ci.compressedSize), `chunk ${k} compressed size`);
    const records = decompress(compression, bytes.subarray(next + 8, next + 8 + stored),
                               BigInt(uncompressedSize));
    same(records.length, uncompressedSize, `chunk ${k} decompressed size`);
    check(crc !== 0, `chunk ${k} has a CRC`);
    same(crc32(records), crc, `chunk ${k} CRC`);
    const rv = new DataView(records.buffer, records.byteOffset, records.byteLength);
    let indexLength = 0;
    let expectedIndexAt = at + Number(ci.chunkLength);
    for (const [channelId, offset] of [...ci.messageIndexOffsets].sort((a, b) => Number(a[1] - b[1]))) {
      const mi = Number(offset);
      same(mi, expectedIndexAt, `chunk ${k} message index of channel ${channelId} follows`);
      same(bytes[mi], 0x07, `chunk ${k} message index opcode`);
      const length = u64(mi + 1);
      expectedIndexAt = mi + 9 + length;
      indexLength += 9 + length;
      same(view.getUint16(mi + 9, true), channelId, `chunk ${k} message index channel`);
      const entries = view.getUint32(mi + 11, true) / 16;
      let previous = -1;
      for (let e = 0; e < entries; ++e) {
        const logTime = u64(mi + 15 + 16 * e);
        const messageAt = u64(mi + 15 + 16 * e + 8);
        check(logTime >= previous, `chunk ${k} channel ${channelId} index sorted by log time`);
        previous = logTime;
        same(records[messageAt], 0x05, `chunk ${k} index entry ${e} points at a message`);
        same(rv.getUint16(messageAt + 9, true), channelId, `chunk ${k} entry ${e} channel`);
        same(Number(rv.getBigUint64(messageAt + 15, true)), logTime, `chunk ${k} entry ${e} time`);
        ++indexedMessages;
      }
    }
    same(indexLength, Number(ci.messageIndexLength), `chunk ${k} message index length`);
  }
  same(indexedMessages, messageCount, "messages reachable through the message indexes");
  for (const [opcode, so] of reader.summaryOffsetsByOpcode) {
    let at = Number(so.groupStart);
    const end = at + Number(so.groupLength);
    let n = 0;
    while (at < end) {
      same(bytes[at], opcode, `summary group ${opcode} record ${n} opcode`);
      at += 9 + u64(at + 1);
      ++n;
    }
    same(at, end, `summary group ${opcode} length`);
  }
  for (const op of [0x03, 0x04, 0x08, 0x0b]) {
    check(reader.summaryOffsetsByOpcode.has(op), `a summary offset for opcode ${op}`);
  }

  // --- Every message, through the index, decoded against its schema.
  const decoders = new Map();
  const decoderOf = (channelId) => {
    if (!decoders.has(channelId)) {
      const channel = reader.channelsById.get(channelId);
      const schema = reader.schemasById.get(channel.schemaId);
      const text = new TextDecoder().decode(schema.data);
      decoders.set(channelId, new MessageReader(parseMessageDefinition(text, { ros2: true })));
    }
    return decoders.get(channelId);
  };
  const byChannel = new Map();
  let read = 0;
  let lastTime = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    ++read;
    check(m.logTime >= lastTime, "readMessages yields in log-time order");
    lastTime = m.logTime;
    const decoder = decoderOf(m.channelId);
    let decoded;
    try {
      decoded = decoder.readMessage(m.data);
    } catch (e) {
      check(false, `channel ${m.channelId} message ${m.sequence}: ${e.message}`);
      continue;
    }
    check(!decoder.lastReadHadTrailingBytes(),
          `channel ${m.channelId} message ${m.sequence} decodes with no trailing bytes`);
    if (!byChannel.has(m.channelId)) byChannel.set(m.channelId, []);
    byChannel.get(m.channelId).push({ m, decoded });
  }
  same(read, messageCount, "messages read through the index");
  for (const [id, list] of byChannel) {
    list.sort((a, b) => (a.m.logTime === b.m.logTime ? a.m.sequence - b.m.sequence
                                                      : (a.m.logTime < b.m.logTime ? -1 : 1)));
    same(list.length, Number(stats.channelMessageCounts.get(id)),
         `channel ${id} messages read = its statistics count`);
  }

  // --- The stream reader, front to back, CRCs validated.
  const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers, includeChunks: true });
  stream.append(bytes);
  const counts = {};
  let dataEnd;
  try {
    for (let record; (record = stream.nextRecord()); ) {
      counts[record.type] = (counts[record.type] ?? 0) + 1;
      if (record.type === "DataEnd") dataEnd = record;
    }
    check(stream.done(), "the stream reader reached the end");
  } catch (e) {
    check(false, `stream reader: ${e.message}`);
  }
  same(counts.Message, messageCount, "stream reader: messages");
  same(counts.Chunk, reader.chunkIndexes.length, "stream reader: chunks");
  same(counts.ChunkIndex, reader.chunkIndexes.length, "stream reader: chunk indexes");
  same(counts.Statistics, 1, "stream reader: one Statistics");
  same(counts.Footer, 1, "stream reader: one Footer");
  same(dataEnd?.dataSectionCrc, reader.dataSectionCrc, "stream reader: data section CRC");
  return { reader, stats, byChannel, read };
}
