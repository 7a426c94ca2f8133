// The web console's figures (issue 15 §5), one JSON line each: camera-to-browser latency
// of a frame (the robot's capture stamp to the frame decoded in the page, zero link delay)
// at 10 frames/s, 320×240, JPEG quality 75, p50 and p99, beside the robot's encode time
// alone; the stream's bytes per second per quality; the console's own CPU while streaming.
// The robot and the operator run as two processes of config/examples/console.yaml (tcp
// links on loopback), the page in Debian's headless chromium through playwright-core.
//
//   node tests/bench/web_console_bench.mjs --rhr build/bin/rhr [--seconds 10]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const source = path.resolve(here, '../..');
const e2e = path.join(source, 'plugins/web_console/tests/e2e');
const arg = (name, fallback) => {
  const i = process.argv.indexOf(name);
  return i >= 0 ? process.argv[i + 1] : fallback;
};
const rhrBin = path.resolve(arg('--rhr', path.join(source, 'build/bin/rhr')));
const seconds = Number(arg('--seconds', '10'));
const chromiumPath = fs.existsSync('/usr/lib/chromium/chromium') ? '/usr/lib/chromium/chromium' : '/usr/bin/chromium';
const { chromium } = await import(path.join(e2e, 'node_modules/playwright-core/index.mjs'));
const { prepareConsoleGraph, waitForPort } = await import(path.join(e2e, 'console_graph.mjs'));

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const emit = (metric, value, unit, peer, peerValue) => {
  const ratio = peerValue > 0 && Number.isFinite(value) ? Number((value / peerValue).toPrecision(4)) : null;
  console.log(JSON.stringify({ bench: 'web_console', metric, value: Number(value.toPrecision(5)), unit, peer, ratio }));
};
const quantile = (xs, q) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN;
};
// CPU seconds (user + system) of a process so far, from /proc.
const cpuSeconds = (pid) => {
  const f = fs.readFileSync(`/proc/${pid}/stat`, 'utf8');
  const fields = f.slice(f.lastIndexOf(')') + 2).split(' ');
  return (Number(fields[11]) + Number(fields[12])) / 100;  // utime, stime in clock ticks (100 Hz)
};

const { dir, graphFile, portFile } = await prepareConsoleGraph(source, rhrBin);
const procs = {};
const exited = {};
for (const role of ['robot', 'operator']) {
  const out = fs.openSync(path.join(dir, `${role}.log`), 'w');
  procs[role] = spawn(rhrBin, ['run', graphFile, '--role', role], { stdio: ['ignore', out, out] });
  exited[role] = null;
  procs[role].on('exit', (c, s) => { exited[role] = c ?? s; });
  if (role === 'robot') await sleep(2500);  // serving before the operator connects
}
let browser;
try {
  const port = await waitForPort(portFile, () => exited.operator);
  browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: ['--no-sandbox'] });
  const page = await browser.newPage();
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.getByLabel('User', { exact: true }).fill('demo');
  await page.getByLabel('Password', { exact: true }).fill('moonwalk');
  await page.getByRole('button', { name: 'Connect', exact: true }).click();
  await page.waitForFunction(() => document.body.dataset.loggedIn === 'yes', null, { timeout: 30000 });
  const setVideo = async (encoding, quality) => {
    await page.getByLabel('Rate (frames/s)', { exact: true }).fill('10');
    await page.getByLabel('Encoding', { exact: true }).selectOption(encoding);
    await page.getByLabel('Quality', { exact: true }).fill(String(quality));
    await page.getByRole('button', { name: 'Apply video' }).click();
    await sleep(1500);  // frames of the old setting leave the pipe
  };
  const window = async (s) => {
    const a = await page.evaluate(() => ({ n: rhrConsole.stats.latencies.length, bytes: rhrConsole.stats.bytes }));
    const cpu0 = cpuSeconds(procs.operator.pid);
    const robot0 = cpuSeconds(procs.robot.pid);
    const t0 = Date.now();
    await sleep(s * 1000);
    const cpu1 = cpuSeconds(procs.operator.pid);
    const robot1 = cpuSeconds(procs.robot.pid);
    const wall = (Date.now() - t0) / 1000;
    const b = await page.evaluate((n) => ({
      latencies: rhrConsole.stats.latencies.slice(n), encode: rhrConsole.stats.encodeMs.slice(n),
      bytes: rhrConsole.stats.bytes }), a.n);
    return { ...b, bytesPerS: (b.bytes - a.bytes) / wall, cpu: (cpu1 - cpu0) / wall,
      robotCpu: (robot1 - robot0) / wall, frames: b.latencies.length / wall };
  };

  await setVideo('jpeg', 75);
  const w = await window(seconds);
  const encodeP50 = quantile(w.encode, 0.5);
  emit('latency_p50_jpeg75_320x240_10fps', quantile(w.latencies, 0.5), 'ms', 'robot_encode_p50', encodeP50);
  emit('latency_p99_jpeg75_320x240_10fps', quantile(w.latencies, 0.99), 'ms', 'robot_encode_p50', encodeP50);
  emit('frames_per_s_both_cameras', w.frames, 'frames/s', 'asked_2x10', 20);
  // The operator's process is the console (its server, the page's socket, the host's
  // exchange); the robot's, which renders, perceives and encodes, is the peer.
  emit('console_cpu_streaming_jpeg75', w.cpu * 100, '% of a core', 'robot_process_cpu', w.robotCpu * 100);
  for (const [enc, q] of [['jpeg', 25], ['jpeg', 50], ['jpeg', 75], ['jpeg', 95], ['png', 1]]) {
    await setVideo(enc, q);
    const r = await window(Math.max(3, seconds / 2));
    // Beside the raw 8-bit BGR images of the same frames: the ratio is what the encoding keeps.
    emit(`stream_bytes_per_s_${enc}${enc === 'jpeg' ? q : ''}`, r.bytesPerS, 'B/s', 'raw_bgr_bytes_per_s', r.frames * 320 * 240 * 3);
    emit(`encode_p50_${enc}${enc === 'jpeg' ? q : ''}`, quantile(r.encode, 0.5), 'ms', 'none', 0);
  }
} finally {
  if (browser) await browser.close();
  for (const p of Object.values(procs)) p.kill('SIGTERM');
  await sleep(1500);
  fs.rmSync(dir, { recursive: true, force: true });
}
