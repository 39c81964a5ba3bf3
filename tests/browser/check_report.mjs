// Checks vorex's HTML report in headless Chromium, driven over the DevTools protocol
// (chrome-remote-interface): loads the file from disk with the network off and fails on any
// console error, uncaught exception, browser log error (CSP violations among them) or request
// for anything but the file itself and data: URIs; checks the plot's points, the goals, the
// tables and the replay's slider against what the database holds; saves a screenshot.
//
//   node check_report.mjs CHROMIUM REPORT.html EXPECTED.json SCREENSHOT.png [SCALE]
//
// SCALE (default 1) shrinks the screenshot (0.7: 70 % of the page's CSS pixels).
//
// EXPECTED.json (from run_report_browser.sh's sqlite3 queries):
//   {"episodes": [{"index": 0, "metrics": 12, "goals": 24, "snapshots": 6, "cells": 24}, ...],
//    "strategies": 2}
// Exit 0 when every check passes, 1 (with one line per failure) otherwise.

import CDP from 'chrome-remote-interface';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [chromiumPath, reportPath, expectedPath, screenshotPath, scaleArg] = process.argv.slice(2);
const screenshotScale = Number(scaleArg ?? 1);
const expected = JSON.parse(fs.readFileSync(expectedPath, 'utf8'));
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

function killGroup(child) {
  try {
    process.kill(-child.pid, 'SIGKILL');
  } catch {
    // already gone
  }
}

// Starts Chromium with a fresh profile and the DevTools port it picks; returns the process and
// the port (Chromium writes it to DevToolsActivePort in the profile).
async function launch() {
  // The profile lives beside the report, in the test's own directory.
  const profile = fs.mkdtempSync(path.join(path.dirname(path.resolve(reportPath)), 'chromium-'));
  const args = [
    '--headless', '--disable-gpu', '--no-first-run', '--no-default-browser-check',
    '--disable-extensions', '--disable-background-networking', '--disable-sync',
    '--disable-component-update', '--remote-debugging-port=0', `--user-data-dir=${profile}`,
    '--window-size=1100,900', 'about:blank',
  ];
  if (process.getuid && process.getuid() === 0) args.unshift('--no-sandbox');
  // Its own process group, so that a kill reaches its helper processes too.
  const child = spawn(chromiumPath, args, { stdio: ['ignore', 'ignore', 'pipe'], detached: true });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const portFile = path.join(profile, 'DevToolsActivePort');
  for (let i = 0; i < 300; ++i) {
    if (fs.existsSync(portFile)) {
      const port = Number(fs.readFileSync(portFile, 'utf8').split('\n')[0]);
      if (port > 0) return { child, port, profile };
    }
    if (child.exitCode !== null) break;
    await sleep(100);
  }
  killGroup(child);
  throw new Error(`chromium did not start: ${stderr.slice(-500)}`);
}

const { child, port, profile } = await launch();
let client;
try {
  client = await CDP({ port });
  const { Page, Runtime, Network, Log, Emulation } = client;
  const reportUrl = pathToFileURL(path.resolve(reportPath)).href;
  Runtime.consoleAPICalled(({ type, args }) => {
    if (type === 'error' || type === 'assert') {
      failures.push(`console.${type}: ${args.map((a) => a.value ?? a.description).join(' ')}`);
    }
  });
  Runtime.exceptionThrown(({ exceptionDetails }) => {
    failures.push(`uncaught exception: ${exceptionDetails.exception?.description ?? exceptionDetails.text}`);
  });
  Log.entryAdded(({ entry }) => {
    if (entry.level === 'error') failures.push(`browser log error: ${entry.text} (${entry.url ?? ''})`);
  });
  Network.requestWillBeSent(({ request }) => {
    if (request.url !== reportUrl && !request.url.startsWith('data:')) {
      failures.push(`request for ${request.url}: the report must be self-contained`);
    }
  });
  await Promise.all([Page.enable(), Runtime.enable(), Network.enable(), Log.enable()]);
  // In the page itself, before any of its own script: every CSP violation (an external URL the
  // report's policy blocked), uncaught error and console.error, which the checks read back.
  await Page.addScriptToEvaluateOnNewDocument({
    source: `window.__vorexErrors = [];
      document.addEventListener('securitypolicyviolation', (e) =>
        window.__vorexErrors.push('blocked by the content security policy: ' + e.blockedURI + ' (' + e.violatedDirective + ')'));
      window.addEventListener('error', (e) => window.__vorexErrors.push('error: ' + (e.message || e.target?.outerHTML)), true);
      const consoleError = console.error.bind(console);
      console.error = (...args) => { window.__vorexErrors.push('console.error: ' + args.join(' ')); consoleError(...args); };`,
  });
  await Network.emulateNetworkConditions({
    offline: true, latency: 0, downloadThroughput: -1, uploadThroughput: -1,
  });
  await Emulation.setDeviceMetricsOverride({ width: 1100, height: 900, deviceScaleFactor: 1, mobile: false });
  const loaded = Page.loadEventFired();
  const { errorText } = await Page.navigate({ url: reportUrl });
  check(!errorText, `navigation failed: ${errorText}`);
  await loaded;

  const evaluate = async (expression) => {
    const { result, exceptionDetails } = await Runtime.evaluate({ expression, returnByValue: true });
    if (exceptionDetails) throw new Error(`in-page check threw: ${exceptionDetails.exception?.description}`);
    return result.value;
  };

  // Give the page's asynchronous reports (CSP violations are queued as tasks) time to arrive.
  await sleep(300);
  for (const e of await evaluate(`window.__vorexErrors`)) failures.push(`in the page: ${e}`);
  check(!(await evaluate(`performance.getEntriesByType('resource').some((r) => !r.name.startsWith('data:'))`)),
    'the page loaded a resource that is not a data: URI');

  // The page's own script ran to its end.
  check(await evaluate(`document.body.dataset.ready === 'true'`), 'the report script did not finish');

  // The plot: one coverage series per episode, one vertex per stored step metric.
  const series = await evaluate(`[...document.querySelectorAll('#coverage-plot polyline.coverage')].map((p) => ({
      episode: Number(p.dataset.episode), rows: Number(p.dataset.rows), points: Number(p.dataset.points),
      vertices: p.points.numberOfItems }))`);
  check(series.length === expected.episodes.length,
    `plot: ${series.length} coverage series, expected ${expected.episodes.length}`);
  for (const e of expected.episodes) {
    const s = series.find((x) => x.episode === e.index);
    if (!s) { failures.push(`plot: no series for episode ${e.index}`); continue; }
    check(s.rows === e.metrics, `plot: episode ${e.index} says ${s.rows} stored steps, the database has ${e.metrics}`);
    check(s.vertices === e.metrics, `plot: episode ${e.index} draws ${s.vertices} points, the database has ${e.metrics} step metrics`);
    check(s.points === s.vertices, `plot: episode ${e.index} data-points ${s.points} != ${s.vertices} drawn`);
  }
  const endDots = await evaluate(`document.querySelectorAll('#coverage-plot circle.coverage-end').length`);
  check(endDots === expected.episodes.length, `plot: ${endDots} final-coverage dots`);

  // The tables.
  const rows = await evaluate(`document.querySelectorAll('table.episodes tr').length - 1`);
  check(rows === expected.episodes.length, `episode table: ${rows} rows, expected ${expected.episodes.length}`);
  const comparison = await evaluate(`(() => { const t = document.querySelector('table.comparison');
      const p = document.getElementById('comparison-plot');
      return { rows: t ? t.querySelectorAll('tr').length - 1 : 0, bars: p ? p.querySelectorAll('rect.bar').length : 0 }; })()`);
  const strategies = expected.strategies > 1 ? expected.strategies : 0;
  check(comparison.rows === strategies, `comparison table: ${comparison.rows} rows, expected ${strategies}`);
  check(comparison.bars === strategies, `comparison plot: ${comparison.bars} bars, expected ${strategies}`);

  // Each replay: its goals, snapshots and cells; then the slider moves the robots.
  for (const e of expected.episodes) {
    const counts = await evaluate(`(() => { const r = document.querySelector('.replay[data-episode="${e.index}"]');
        if (!r) return null;
        return { goals: r.querySelectorAll('g.goal').length, snapshots: r.querySelectorAll('image.snapshot').length,
                 cells: r.querySelectorAll('.cell:not(.computed)').length,
                 robots: r.querySelectorAll('circle.robot').length }; })()`);
    if (!counts) { failures.push(`no replay for episode ${e.index}`); continue; }
    check(counts.goals === e.goals, `replay ${e.index}: ${counts.goals} goals, the database has ${e.goals}`);
    check(counts.snapshots === e.snapshots, `replay ${e.index}: ${counts.snapshots} map snapshots, the database has ${e.snapshots}`);
    check(counts.cells === e.cells, `replay ${e.index}: ${counts.cells} stored cells, the database has ${e.cells}`);
    check(counts.robots === e.robots, `replay ${e.index}: ${counts.robots} robots, the database has ${e.robots}`);
  }
  // Episode 0 is shown first; its slider at 30 % and at the end.
  const atFraction = (fraction) => evaluate(`(() => {
      const r = document.querySelector('.replay[data-episode="${expected.episodes[0].index}"]');
      const slider = r.querySelector('.slider');
      slider.value = String(Number(slider.max) * ${fraction});
      slider.dispatchEvent(new Event('input', { bubbles: true }));
      const visible = (el) => getComputedStyle(el).display !== 'none';
      const snap = [...r.querySelectorAll('image.snapshot')].find(visible);
      return { robots: [...r.querySelectorAll('circle.robot')].map((c) => [Number(c.getAttribute('cx')), Number(c.getAttribute('cy'))]),
               goals: [...r.querySelectorAll('g.goal')].filter(visible).length,
               cells: [...r.querySelectorAll('.cell')].filter(visible).length,
               step: snap ? Number(snap.dataset.step) : null,
               clock: r.querySelector('.clock').textContent }; })()`);
  const early = await atFraction(0.3);
  const late = await atFraction(1.0);
  const moved = early.robots.some(([x, y], i) => Math.hypot(x - late.robots[i][0], y - late.robots[i][1]) > 1);
  check(early.robots.every(([x, y]) => Number.isFinite(x) && Number.isFinite(y)), 'slider: robot positions not numbers');
  check(moved, `slider: no robot moved between 30 % and the end (${JSON.stringify(early.robots)} vs ${JSON.stringify(late.robots)})`);
  check(early.goals < late.goals, `slider: ${early.goals} goals at 30 %, ${late.goals} at the end`);
  check(late.goals === expected.episodes[0].goals, `slider: ${late.goals} goals visible at the end, expected ${expected.episodes[0].goals}`);
  if (expected.episodes[0].snapshots > 1) {
    check(early.step < late.step, `slider: map snapshot of step ${early.step} at 30 %, ${late.step} at the end`);
  }
  check(late.cells <= expected.episodes[0].robots, `slider: ${late.cells} cells shown, more than one per robot`);
  check(early.clock !== late.clock, 'slider: the clock did not change');
  console.log(`check_report: robots at 30 % ${JSON.stringify(early.robots)}, at the end ${JSON.stringify(late.robots)}; ` +
    `goals ${early.goals} -> ${late.goals}; map step ${early.step} -> ${late.step}`);

  // The episode chooser shows one replay at a time.
  if (expected.episodes.length > 1) {
    const last = expected.episodes[expected.episodes.length - 1].index;
    const shown = await evaluate(`(() => { const c = document.getElementById('episode-chooser');
        c.value = '${last}'; c.dispatchEvent(new Event('change'));
        const visible = [...document.querySelectorAll('.replay')].filter((r) => !r.hidden).map((r) => Number(r.dataset.episode));
        c.value = '${expected.episodes[0].index}'; c.dispatchEvent(new Event('change'));
        return visible; })()`);
    check(shown.length === 1 && shown[0] === last, `episode chooser: replays ${JSON.stringify(shown)} shown, expected [${last}]`);
  }

  // The screenshot: the whole page, at the end of the episode.
  const { cssContentSize } = await Page.getLayoutMetrics();
  const { data } = await Page.captureScreenshot({
    format: 'png', captureBeyondViewport: true,
    clip: { x: 0, y: 0, width: Math.ceil(cssContentSize.width), height: Math.ceil(cssContentSize.height), scale: screenshotScale },
  });
  fs.writeFileSync(screenshotPath, Buffer.from(data, 'base64'));
  // Events still in flight (a late console error) are counted too.
  await sleep(200);
} catch (error) {
  failures.push(String(error?.stack ?? error));
} finally {
  // A clean shutdown (Browser.close) ends Chromium's helpers too; a kill of its group if that
  // takes more than 5 s.
  const exited = child.exitCode !== null ? Promise.resolve()
    : new Promise((resolve) => child.once('exit', resolve));
  if (client) {
    await client.Browser.close().catch(() => {});
    await client.close().catch(() => {});
  }
  const timer = setTimeout(() => killGroup(child), 5000);
  await exited;
  clearTimeout(timer);
  killGroup(child);
  try {
    fs.rmSync(profile, { recursive: true, force: true, maxRetries: 5, retryDelay: 200 });
  } catch {
    // run_report_browser.sh removes its whole directory anyway
  }
}

for (const f of failures) console.error(`check_report: FAIL: ${f}`);
if (failures.length === 0) console.log(`check_report: ${reportPath}: every check passed; screenshot ${screenshotPath}`);
process.exit(failures.length === 0 ? 0 : 1);
