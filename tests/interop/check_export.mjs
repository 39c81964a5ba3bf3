// Checks an MCAP file of `vorex export --mcap` against the database it came from:
//
//   node check_export.mjs FILE.mcap EXPECTED.json
//
// EXPECTED.json holds the episode's rows as the sqlite3 shell dumps them (run_export_interop.sh):
// episode totals, robots, poses, decisions, metrics, map snapshots (cells as hex), scans (ranges
// as hex, little-endian uint16 millimetres). First every structural check of mcap_checks.mjs,
// then per topic: the message count, each message's log time (= its header stamp, the stored
// stamp in ns) and its values. Exits 0 when everything holds, 1 with the failures listed.

import { readFileSync } from "node:fs";
import { checker, validateMcap } from "./mcap_checks.mjs";

const [file, expectedFile] = process.argv.slice(2);
if (!file || !expectedFile) {
  console.error("usage: node check_export.mjs FILE.mcap EXPECTED.json");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(file));
const db = JSON.parse(readFileSync(expectedFile, "utf8"));
const { check, same, near, report } = checker();
const { reader, byChannel, read } = await validateMcap(bytes, { check, same });
same(reader.header.profile, "ros2", "header profile");

const byTopic = new Map();
const typeOf = new Map();
for (const [id, channel] of reader.channelsById) {
  byTopic.set(channel.topic, byChannel.get(id) ?? []);
  typeOf.set(channel.topic, reader.schemasById.get(channel.schemaId).name);
}
const messages = (topic) => byTopic.get(topic) ?? [];
const ns = (s) => BigInt(Math.round(s * 1e9));
const f32 = (v) => Math.fround(v);
function stamped(entry, stampS, frame, what) {
  same(entry.m.logTime, ns(stampS), `${what} log time`);
  same(entry.m.publishTime, ns(stampS), `${what} publish time`);
  const h = entry.decoded.header;
  same(BigInt(h.stamp.sec) * 1000000000n + BigInt(h.stamp.nanosec), ns(stampS), `${what} stamp`);
  same(h.frame_id, frame, `${what} frame`);
}
function pose(p, x, y, yaw, what) {
  same(p.position.x, x, `${what} x`);
  same(p.position.y, y, `${what} y`);
  same(p.position.z, 0, `${what} z`);
  // The same rotation as yaw about z, whichever sign the quaternion has.
  near(2 * Math.atan2(p.orientation.z, p.orientation.w) - yaw -
       2 * Math.PI * Math.round((2 * Math.atan2(p.orientation.z, p.orientation.w) - yaw) / (2 * Math.PI)),
       0, 1e-9, `${what} yaw`);
}
function hexBytes(hex) {
  const out = new Uint8Array(hex.length / 2);
  for (let i = 0; i < out.length; ++i) out[i] = parseInt(hex.substr(2 * i, 2), 16);
  return out;
}

const robots = db.robots.map((r) => r.name);
const hasScans = db.scans.length > 0;
const want = new Map([["/map", "nav_msgs/msg/OccupancyGrid"],
                      ["/vorex/metrics", "vorex_msgs/msg/ExplorationMetrics"]]);
if (hasScans) want.set("/tf", "tf2_msgs/msg/TFMessage");
for (const r of robots) {
  want.set(`/${r}/pose`, "geometry_msgs/msg/PoseStamped");
  want.set(`/${r}/path`, "nav_msgs/msg/Path");
  want.set(`/${r}/goal_pose`, "geometry_msgs/msg/PoseStamped");
  // A Euclidean cell is a polygon; a geodesic cell (cell_kind "geodesic", map cells) an
  // occupancy grid, when it holds any cell.
  if (db.decisions.some((d) => d.name === r && d.cell_kind === "euclidean")) {
    want.set(`/${r}/cell`, "geometry_msgs/msg/PolygonStamped");
  }
  if (db.decisions.some((d) => d.name === r && d.cell_kind === "geodesic" &&
                               JSON.parse(d.cell).runs.length > 0)) {
    want.set(`/${r}/cell_grid`, "nav_msgs/msg/OccupancyGrid");
  }
  if (db.scans.some((s) => s.name === r)) want.set(`/${r}/scan`, "sensor_msgs/msg/LaserScan");
}
same([...byTopic.keys()].sort().join(" "), [...want.keys()].sort().join(" "), "topics");
for (const [topic, type] of want) same(typeOf.get(topic), type, `${topic} type`);

// --- Poses and paths.
for (const r of robots) {
  const rows = db.poses.filter((p) => p.name === r);
  const got = messages(`/${r}/pose`);
  same(got.length, rows.length, `/${r}/pose count`);
  rows.forEach((row, i) => {
    if (!got[i]) return;
    stamped(got[i], row.stamp_s, "map", `/${r}/pose[${i}]`);
    pose(got[i].decoded.pose, row.x, row.y, row.yaw, `/${r}/pose[${i}]`);
  });
  const paths = messages(`/${r}/path`);
  check(paths.length >= 1, `/${r}/path has messages`);
  let previous = 0;
  for (const [i, p] of paths.entries()) {
    check(p.decoded.poses.length > previous, `/${r}/path[${i}] grows`);
    previous = p.decoded.poses.length;
  }
  const last = paths.at(-1);
  if (last && rows.length > 0) {
    stamped(last, rows.at(-1).stamp_s, "map", `/${r}/path last`);
    same(last.decoded.poses.length, rows.length, `/${r}/path last holds every pose`);
    for (const k of [0, rows.length - 1]) {
      pose(last.decoded.poses[k].pose, rows[k].x, rows[k].y, rows[k].yaw, `/${r}/path pose ${k}`);
    }
  }
}

// --- Goals and cells, in decision order.
for (const r of robots) {
  const goals = db.decisions.filter((d) => d.name === r && d.target_x !== null);
  const got = messages(`/${r}/goal_pose`);
  same(got.length, goals.length, `/${r}/goal_pose count`);
  goals.forEach((d, i) => {
    if (!got[i]) return;
    stamped(got[i], d.stamp_s, "map", `/${r}/goal_pose[${i}]`);
    same(got[i].decoded.pose.position.x, d.target_x, `/${r}/goal_pose[${i}] x`);
    same(got[i].decoded.pose.position.y, d.target_y, `/${r}/goal_pose[${i}] y`);
    const yaw = 2 * Math.atan2(got[i].decoded.pose.orientation.z, got[i].decoded.pose.orientation.w);
    const heading = Math.atan2(d.target_y - d.pose_y, d.target_x - d.pose_x);
    near(Math.cos(yaw - heading), 1, 1e-9, `/${r}/goal_pose[${i}] faces away from the robot`);
  });
  // cost uses no cell: every record says so, and stores none; voronoi decides in geodesic cells.
  const mine = db.decisions.filter((d) => d.name === r);
  const kind = db.run[0].strategy === "voronoi" ? "geodesic" : "none";
  check(mine.length > 0 && mine.every((d) => d.cell_kind === kind && (d.cell === null) === (kind === "none")),
        `${r}'s decisions store cell_kind ${kind} and ${kind === "none" ? "no" : "a"} cell`);
  // Each geodesic cell of any map cell: a grid over the runs' bounding box, 100 on them, 0 elsewhere.
  const grids = mine.filter((d) => d.cell_kind === "geodesic" && JSON.parse(d.cell).runs.length > 0);
  const gotGrids = messages(`/${r}/cell_grid`);
  same(gotGrids.length, grids.length, `/${r}/cell_grid count`);
  grids.forEach((d, i) => {
    if (!gotGrids[i]) return;
    const what = `/${r}/cell_grid[${i}]`;
    stamped(gotGrids[i], d.stamp_s, "map", what);
    const c = JSON.parse(d.cell);
    const x0 = Math.min(...c.runs.map(([, b]) => b)), x1 = Math.max(...c.runs.map(([, , e]) => e));
    const y0 = Math.min(...c.runs.map(([y]) => y)), y1 = Math.max(...c.runs.map(([y]) => y)) + 1;
    const info = gotGrids[i].decoded.info;
    same(info.resolution, f32(c.resolution), `${what} resolution`);
    same(info.width, x1 - x0, `${what} width`);
    same(info.height, y1 - y0, `${what} height`);
    near(info.origin.position.x, c.origin[0] + x0 * c.resolution, 1e-9, `${what} origin x`);
    near(info.origin.position.y, c.origin[1] + y0 * c.resolution, 1e-9, `${what} origin y`);
    const want = new Array((x1 - x0) * (y1 - y0)).fill(0);
    for (const [y, b, e] of c.runs) {
      for (let x = b; x < e; ++x) want[(y - y0) * (x1 - x0) + (x - x0)] = 100;
    }
    const data = Array.from(gotGrids[i].decoded.data);
    same(data.length, want.length, `${what} cells`);
    check(data.every((v, k) => v === want[k]), `${what} cells are the stored runs`);
  });
  const cells = mine.filter((d) => d.cell_kind === "euclidean");
  const gotCells = messages(`/${r}/cell`);
  same(gotCells.length, cells.length, `/${r}/cell count`);
  cells.forEach((d, i) => {
    if (!gotCells[i]) return;
    stamped(gotCells[i], d.stamp_s, "map", `/${r}/cell[${i}]`);
    const vertices = JSON.parse(d.cell);
    const points = gotCells[i].decoded.polygon.points;
    same(points.length, vertices.length, `/${r}/cell[${i}] vertices`);
    vertices.forEach(([x, y], k) => {
      if (!points[k]) return;
      same(points[k].x, f32(x), `/${r}/cell[${i}] vertex ${k} x`);
      same(points[k].y, f32(y), `/${r}/cell[${i}] vertex ${k} y`);
    });
  });
}

// --- Maps: each snapshot at its step's stamp, the newest again at the end.
const maps = messages("/map");
const endS = Math.max(db.episode[0].time_s, ...db.poses.map((p) => p.stamp_s));
const stampOfStep = new Map(db.metrics.map((m) => [m.step, m.stamp_s]));
const mapStamps = db.snapshots.map((s) => stampOfStep.get(s.step));
const withEnd = mapStamps.at(-1) < endS;
check(db.snapshots.length >= 2, "the episode has several snapshots (--snapshot-every)");
same(maps.length, db.snapshots.length + (withEnd ? 1 : 0), "/map count");
maps.forEach((entry, i) => {
  const s = db.snapshots[Math.min(i, db.snapshots.length - 1)];
  const stamp = i < db.snapshots.length ? mapStamps[i] : endS;
  if (stamp === undefined) {
    check(false, `/map[${i}]: no metrics at step ${s.step}`);
    return;
  }
  stamped(entry, stamp, "map", `/map[${i}]`);
  const info = entry.decoded.info;
  same(info.width, s.width, `/map[${i}] width`);
  same(info.height, s.height, `/map[${i}] height`);
  same(info.resolution, f32(s.resolution), `/map[${i}] resolution`);
  same(info.origin.position.x, s.origin_x, `/map[${i}] origin x`);
  same(info.origin.position.y, s.origin_y, `/map[${i}] origin y`);
  const cells = hexBytes(s.cells);
  const data = new Uint8Array(entry.decoded.data.buffer, entry.decoded.data.byteOffset,
                              entry.decoded.data.byteLength);
  same(data.length, cells.length, `/map[${i}] cells`);
  check(data.every((v, k) => v === cells[k]), `/map[${i}] cells equal the snapshot's`);
});

// --- Metrics: each step, then the episode's totals at its end.
const metrics = messages("/vorex/metrics");
same(metrics.length, db.metrics.length + 1, "/vorex/metrics count");
db.metrics.forEach((m, i) => {
  if (!metrics[i]) return;
  stamped(metrics[i], m.stamp_s, "map", `/vorex/metrics[${i}]`);
  same(metrics[i].decoded.step, m.step, `/vorex/metrics[${i}] step`);
  same(metrics[i].decoded.coverage, m.coverage, `/vorex/metrics[${i}] coverage`);
  check(Number.isNaN(metrics[i].decoded.overlap), `/vorex/metrics[${i}] overlap unknown (NaN)`);
});
const totals = metrics.at(-1);
if (totals) {
  same(totals.m.logTime, ns(endS), "/vorex/metrics totals at the end");
  same(totals.decoded.step, db.episode[0].steps, "/vorex/metrics totals step");
  same(totals.decoded.coverage, db.episode[0].coverage, "/vorex/metrics totals coverage");
  same(totals.decoded.overlap, db.episode[0].overlap, "/vorex/metrics totals overlap");
}

// --- Scans and their transforms.
const tf = messages("/tf");
same(tf.length, db.scans.length, "/tf count (one per scan)");
let tfIndex = 0;
const tfSorted = [...tf];
for (const r of robots) {
  const rows = db.scans.filter((s) => s.name === r);
  const got = messages(`/${r}/scan`);
  same(got.length, rows.length, `/${r}/scan count`);
  rows.forEach((s, i) => {
    if (!got[i]) return;
    const what = `/${r}/scan[${i}]`;
    stamped(got[i], s.stamp_s, `${r}/base_link`, what);
    const d = got[i].decoded;
    same(d.angle_min, f32(s.angle_min), `${what} angle_min`);
    same(d.angle_increment, f32(s.angle_increment), `${what} angle_increment`);
    same(d.range_min, f32(s.range_min), `${what} range_min`);
    same(d.range_max, f32(s.range_max), `${what} range_max`);
    same(d.ranges.length, s.beams, `${what} beams`);
    const raw = hexBytes(s.ranges);
    let bad = 0;
    for (let k = 0; k < s.beams; ++k) {
      const mm = raw[2 * k] | (raw[2 * k + 1] << 8);
      const want = mm === 65535 ? Infinity : mm === 65534 ? NaN : f32(mm / 1000);
      const ok = Number.isNaN(want) ? Number.isNaN(d.ranges[k]) : d.ranges[k] === want;
      if (!ok) ++bad;
    }
    same(bad, 0, `${what} ranges that differ from the stored millimetres`);
    // Its transform: map -> <robot>/base_link at the scan's pose and stamp.
    const t = tfSorted.find((e) => e.m.logTime === ns(s.stamp_s) &&
                                   e.decoded.transforms[0].child_frame_id === `${r}/base_link`);
    check(t !== undefined, `${what} has its /tf`);
    if (!t) return;
    ++tfIndex;
    const tr = t.decoded.transforms[0];
    same(tr.header.frame_id, "map", `${what} /tf parent frame`);
    same(tr.transform.translation.x, s.pose_x, `${what} /tf x`);
    same(tr.transform.translation.y, s.pose_y, `${what} /tf y`);
    near(2 * Math.atan2(tr.transform.rotation.z, tr.transform.rotation.w), s.pose_yaw, 1e-9,
         `${what} /tf yaw`);
  });
}
same(tfIndex, db.scans.length, "every scan's /tf found");

report(file, `${read} messages, ${robots.length} robots, ${db.poses.length} poses, ` +
             `${db.scans.length} scans, ${maps.length} maps`);
