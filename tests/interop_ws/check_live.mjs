// Watches a running vorexd's live view with an independent client, Foxglove's own: the
// FoxgloveClient of @foxglove/ws-protocol over the `ws` package, every message decoded with
// @foxglove/rosmsg + @foxglove/rosmsg2-serialization against the schema the server advertised.
//
//   node check_live.mjs ws://127.0.0.1:PORT ROBOTS READY_FILE FLEET_JSON
//
// It subscribes to /map and /vorex/metrics at once and to each robot's pose and goal_pose as
// the robot's channels are advertised, writes READY_FILE once /map is subscribed (the caller
// starts the fleet then), and ends when every robot's channels have been unadvertised again
// (the episode is over) or after 300 s. Then it checks what it received: the channels' encodings
// and types, ROBOTS robots, at least one map (sane geometry, some of it explored), poses and
// goals of every robot inside that map, metrics with steps and coverage in range, and the final
// metrics' step count and overlap as the fleet reported them (FLEET_JSON, written after the run;
// it waits for the file). Prints "N passed, M failed"; exits 0 when everything holds.

import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: its exports through the default
import { existsSync, readFileSync, writeFileSync } from "node:fs";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, robotsArg, readyFile, fleetFile] = process.argv.slice(2);
if (!url || !robotsArg || !readyFile || !fleetFile) {
  console.error("usage: node check_live.mjs ws://HOST:PORT ROBOTS READY_FILE FLEET_JSON");
  process.exit(2);
}
const robots = Number(robotsArg);

let passed = 0;
const failures = [];
function check(ok, what) {
  if (ok) {
    ++passed;
  } else {
    failures.push(what);
  }
}

const client = new FoxgloveClient({
  ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});

let serverInfo = null;
const channels = new Map(); // id -> channel
const decoders = new Map(); // channel id -> MessageReader
const subscriptions = new Map(); // subscription id -> channel
const received = new Map(); // topic -> [decoded message]
const robotChannels = new Map(); // robot name -> Set of its channel ids still advertised
const robotsSeen = new Set();
const decodeErrors = [];
const bytesOf = new Map(); // topic -> payload bytes received
let ready = false;

function subscribe(channel) {
  const id = client.subscribe(channel.id);
  subscriptions.set(id, channel);
}

let finish;
const done = new Promise((resolve) => {
  finish = resolve;
});
const timer = setTimeout(() => {
  failures.push("the episode did not end within 300 s (robots' channels still advertised)");
  finish();
}, 300_000);

client.on("error", (e) => {
  failures.push(`client error: ${e.message ?? e}`);
  finish();
});
client.on("close", () => finish());
client.on("serverInfo", (info) => {
  serverInfo = info;
});
client.on("advertise", (list) => {
  for (const ch of list) {
    channels.set(ch.id, ch);
    try {
      decoders.set(ch.id, new MessageReader(parseMessageDefinition(ch.schema, { ros2: true })));
    } catch (e) {
      failures.push(`channel ${ch.topic}: its schema does not parse: ${e.message}`);
    }
    if (ch.topic === "/map" || ch.topic === "/vorex/metrics") subscribe(ch);
    const m = /^\/([A-Za-z][A-Za-z0-9_]*)\/(pose|path|goal_pose|cell|scan)$/.exec(ch.topic);
    if (m) {
      robotsSeen.add(m[1]);
      if (!robotChannels.has(m[1])) robotChannels.set(m[1], new Set());
      robotChannels.get(m[1]).add(ch.id);
      if (m[2] === "pose" || m[2] === "goal_pose") subscribe(ch);
    }
  }
  if (!ready && [...channels.values()].some((c) => c.topic === "/map")) {
    ready = true;
    writeFileSync(readyFile, "ready\n");
  }
});
client.on("unadvertise", (ids) => {
  for (const id of ids) {
    for (const set of robotChannels.values()) set.delete(id);
  }
  const left = [...robotChannels.values()].every((set) => set.size === 0);
  if (robotsSeen.size >= robots && left) finish();
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const channel = subscriptions.get(subscriptionId);
  if (!channel) {
    decodeErrors.push(`a message for unknown subscription ${subscriptionId}`);
    return;
  }
  const decoder = decoders.get(channel.id);
  if (!decoder) return;
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  try {
    const message = decoder.readMessage(bytes);
    if (decoder.lastReadHadTrailingBytes()) {
      decodeErrors.push(`${channel.topic}: trailing bytes after the message`);
    }
    if (!received.has(channel.topic)) received.set(channel.topic, []);
    received.get(channel.topic).push({ message, timestamp });
    bytesOf.set(channel.topic, (bytesOf.get(channel.topic) ?? 0) + bytes.byteLength);
  } catch (e) {
    decodeErrors.push(`${channel.topic}: ${e.message}`);
  }
});

await done;
clearTimeout(timer);
client.close();

// --- What was received.
check(serverInfo !== null, "a serverInfo message");
for (const ch of channels.values()) {
  check(ch.encoding === "cdr", `${ch.topic}: encoding ${ch.encoding} is cdr`);
  check(ch.schemaEncoding === "ros2msg", `${ch.topic}: schemaEncoding ${ch.schemaEncoding}`);
}
const typeOf = (topic) => [...channels.values()].find((c) => c.topic === topic)?.schemaName;
check(typeOf("/map") === "nav_msgs/msg/OccupancyGrid", "/map is a nav_msgs/msg/OccupancyGrid");
check(typeOf("/vorex/metrics") === "vorex_msgs/msg/ExplorationMetrics",
      "/vorex/metrics is a vorex_msgs/msg/ExplorationMetrics");
check(typeOf("/tf") === "tf2_msgs/msg/TFMessage", "/tf is a tf2_msgs/msg/TFMessage");
check(robotsSeen.size === robots, `${robotsSeen.size} robots advertised, ${robots} expected`);
for (const e of decodeErrors.slice(0, 10)) check(false, `decoding: ${e}`);
check(decodeErrors.length === 0, `${decodeErrors.length} messages failed to decode`);

const maps = received.get("/map") ?? [];
check(maps.length >= 1, `${maps.length} maps received`);
let bounds = null;
if (maps.length > 0) {
  const { message: map } = maps[maps.length - 1];
  const info = map.info;
  check(map.header.frame_id === "map", `map frame ${map.header.frame_id}`);
  check(info.resolution > 0.01 && info.resolution <= 1.0, `map resolution ${info.resolution} m`);
  check(info.width > 10 && info.height > 10, `map size ${info.width} x ${info.height}`);
  check(map.data.length === info.width * info.height, "map data holds width x height cells");
  let known = 0;
  let bad = 0;
  for (const v of map.data) {
    if (v >= 0 && v <= 100) ++known; // an occupancy probability [%]
    else if (v !== -1) ++bad;
  }
  check(bad === 0, `${bad} map cells are neither -1 (unknown) nor in [0, 100]`);
  check(known > 0.01 * map.data.length, `the last map has ${known} known cells`);
  const o = info.origin.position;
  bounds = {
    x0: o.x, y0: o.y,
    x1: o.x + info.width * info.resolution, y1: o.y + info.height * info.resolution,
  };
  console.log(`check_live: ${maps.length} maps, the last ${info.width} x ${info.height} at ` +
              `${info.resolution.toFixed(3)} m, ${known} cells known`);
}
const inside = (p) => bounds !== null && p.x >= bounds.x0 && p.x <= bounds.x1 &&
  p.y >= bounds.y0 && p.y <= bounds.y1;
for (const robot of robotsSeen) {
  const poses = received.get(`/${robot}/pose`) ?? [];
  const goals = received.get(`/${robot}/goal_pose`) ?? [];
  check(poses.length >= 1, `${robot}: ${poses.length} poses received`);
  check(goals.length >= 1, `${robot}: ${goals.length} goals received`);
  let outside = 0;
  let badQuaternion = 0;
  let backwards = 0;
  let last = -1;
  for (const { message } of [...poses, ...goals]) {
    if (!inside(message.pose.position)) ++outside;
    const q = message.pose.orientation;
    if (Math.abs(Math.hypot(q.x, q.y, q.z, q.w) - 1) > 1e-9) ++badQuaternion;
  }
  for (const { message } of poses) {
    const t = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9;
    if (t < last) ++backwards;
    last = t;
  }
  check(outside === 0, `${robot}: ${outside} poses or goals outside the map`);
  check(badQuaternion === 0, `${robot}: ${badQuaternion} orientations are not unit quaternions`);
  check(backwards === 0, `${robot}: ${backwards} pose stamps go backwards`);
  check(poses.every(({ message }) => message.header.frame_id === "map"),
        `${robot}: poses in frame map`);
  console.log(`check_live: ${robot}: ${poses.length} poses, ${goals.length} goals`);
}

const metrics = received.get("/vorex/metrics") ?? [];
check(metrics.length >= 1, `${metrics.length} metrics received`);
for (const { message: m } of metrics) {
  if (!(m.coverage >= 0 && m.coverage <= 1)) {
    check(false, `metrics coverage ${m.coverage} outside [0, 1]`);
    break;
  }
}
// The fleet's own account of the episode, written once it finished.
for (let i = 0; i < 600 && !existsSync(fleetFile); ++i) {
  await new Promise((r) => setTimeout(r, 100));
}
if (metrics.length > 0 && existsSync(fleetFile)) {
  const lines = readFileSync(fleetFile, "utf8").trim().split("\n");
  const fleet = JSON.parse(lines[lines.length - 1]);
  const last = metrics[metrics.length - 1].message;
  check(last.step === fleet.steps, `final metrics step ${last.step}, the fleet's ${fleet.steps}`);
  check(Math.abs(last.overlap - fleet.overlap) < 1e-12,
        `final metrics overlap ${last.overlap}, the fleet's ${fleet.overlap}`);
  const rounds = metrics.slice(0, -1).map(({ message }) => message.step);
  check(rounds.every((s, k) => k === 0 || s >= rounds[k - 1]), "metrics steps never go back");
  console.log(`check_live: ${metrics.length} metrics, the last step ${last.step}, coverage ` +
              `${last.coverage.toFixed(3)}, overlap ${last.overlap.toFixed(3)}`);
} else {
  check(false, `no fleet result in ${fleetFile}`);
}

const total = [...bytesOf.values()].reduce((a, b) => a + b, 0);
console.log(`check_live: ${[...received.values()].reduce((a, l) => a + l.length, 0)} messages, ` +
            `${(total / 1000).toFixed(1)} kB of payload: ` +
            [...bytesOf].map(([t, b]) => `${t} ${(b / 1000).toFixed(1)} kB`).join(", "));
for (const f of failures) console.error(`check_live: FAILED: ${f}`);
console.log(`${passed} passed, ${failures.length} failed`);
process.exit(failures.length === 0 ? 0 : 1);
