// Reads an MCAP file that vorex wrote with independent readers, the ones Foxglove Studio uses,
// and checks it against the JSON of what the writer put in it (mcap_sample_main.cc):
//
//   node check_mcap.mjs FILE.mcap EXPECTED.json
//
// Every structural check of mcap_checks.mjs (indexes, CRCs, every message decoded against its
// schema), then the expected statistics, channels and field values.
// Exits 0 when everything holds, 1 with the failures listed otherwise.

import { readFileSync } from "node:fs";
import { checker, validateMcap } from "./mcap_checks.mjs";

const [file, expectedFile] = process.argv.slice(2);
if (!file || !expectedFile) {
  console.error("usage: node check_mcap.mjs FILE.mcap EXPECTED.json");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(file));
const expected = JSON.parse(readFileSync(expectedFile, "utf8"));
const { check, same, report } = checker();
const { reader, stats, byChannel, read } = await validateMcap(bytes, { check, same });

same(reader.header.profile, expected.profile, "header profile");
same(Number(stats.messageCount), expected.messages, "statistics message count");
same(stats.schemaCount, expected.schemas, "statistics schema count");
same(stats.channelCount, expected.channels.length, "statistics channel count");
expected.channels.forEach((want, id) => {
  const channel = reader.channelsById.get(id);
  check(channel !== undefined, `channel ${id} (${want.topic}) in the summary`);
  if (!channel) return;
  same(channel.topic, want.topic, `channel ${id} topic`);
  const schema = reader.schemasById.get(channel.schemaId);
  if (!schema) return;
  same(schema.name, want.schema, `channel ${id} schema name`);
  same(Number(stats.channelMessageCounts.get(id)), want.count, `channel ${id} message count`);
});
same(read, expected.messages, "messages read through the index");

function fnv1a(typed) {
  const b = new Uint8Array(typed.buffer, typed.byteOffset, typed.byteLength);
  let h = 2166136261;
  for (const x of b) h = Math.imul(h ^ x, 16777619) >>> 0;
  return h >>> 0;
}
function resolve(value, path) {
  for (const part of path.split(".")) {
    if (value === undefined || value === null) return undefined;
    value = part === "@fnv1a" ? fnv1a(value) : value[part];
  }
  return typeof value === "bigint" ? Number(value) : value;
}
for (const c of expected.checks) {
  const entry = (byChannel.get(c.channel) ?? [])[c.index];
  const what = `${expected.channels[c.channel].topic}[${c.index}]`;
  check(entry !== undefined, `${what} was read`);
  if (!entry) continue;
  same(entry.m.logTime, BigInt(c.log_time), `${what} log time`);
  same(entry.m.publishTime, BigInt(c.log_time), `${what} publish time`);
  same(entry.m.sequence, c.index, `${what} sequence`);
  same(entry.m.data.length, c.size, `${what} size`);
  for (const [path, want] of Object.entries(c.fields)) {
    same(resolve(entry.decoded, path), want, `${what}.${path}`);
  }
}

const topics = expected.channels.map((c) => c.topic).join(" ");
report(file, `${read} messages, ${reader.chunkIndexes.length} chunks, topics ${topics}`);
