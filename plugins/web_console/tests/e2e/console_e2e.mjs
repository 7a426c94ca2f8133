// End to end in a real browser (issue 15 §4): starts config/examples/console.yaml (its
// ports, store and page port moved to free ones of this run), opens the page in Debian's
// headless Chromium through playwright-core and does what an operator does. Screenshots go
// to the artifacts directory. Exit 0: every step passed; 1: a step failed (named).
//
//   node console_e2e.mjs --rhr build/bin/rhr --source . --artifacts build/e2e-artifacts
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

import { prepareConsoleGraph, waitForPort } from './console_graph.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const arg = (name, fallback) => {
  const i = process.argv.indexOf(name);
  return i >= 0 ? process.argv[i + 1] : fallback;
};
const source = path.resolve(arg('--source', path.join(here, '../../../..')));
const rhrBin = path.resolve(arg('--rhr', path.join(source, 'build/bin/rhr')));
const artifacts = path.resolve(arg('--artifacts', path.join(source, 'build/e2e-artifacts')));
const chromiumPath = arg('--chromium', fs.existsSync('/usr/lib/chromium/chromium') ? '/usr/lib/chromium/chromium' : '/usr/bin/chromium');
fs.mkdirSync(artifacts, { recursive: true });
fs.rmSync(path.join(artifacts, 'failure.png'), { force: true });  // from an earlier run

let chromium;
try {
  ({ chromium } = await import(path.join(here, 'node_modules/playwright-core/index.mjs')));
} catch (e) {
  console.error(`console_e2e: playwright-core is not installed in ${here} (scripts/install-deps.sh runs npm ci there): ${e.message}`);
  process.exit(1);
}

const started = Date.now();
const log = (...a) => console.log(`[${((Date.now() - started) / 1000).toFixed(1).padStart(5)} s]`, ...a);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(what, fn, timeoutMs = 15000, everyMs = 100) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    try { last = await fn(); if (last) return last; } catch (e) { last = e.message; }
    await sleep(everyMs);
  }
  throw new Error(`timed out after ${timeoutMs} ms waiting for: ${what} (last: ${last})`);
}

// ---- the graph, as shipped, on this run's ports and store ----
const { dir, graphFile, portFile, rcpPort, videoPort } = await prepareConsoleGraph(source, rhrBin);

const robotLog = fs.openSync(path.join(artifacts, 'rhr-run.log'), 'w');
const rhr = spawn(rhrBin, ['run', graphFile], { stdio: ['ignore', robotLog, robotLog] });
let rhrExit = null;
rhr.on('exit', (code, signal) => { rhrExit = code ?? signal; });

let browser;
let failed = null;
let step = 'starting';
const screenshots = [];
try {
  const port = await waitForPort(portFile, () => rhrExit);
  log(`console on port ${port}; robot RCP ${rcpPort}, video ${videoPort}`);

  browser = await chromium.launch({ executablePath: chromiumPath, headless: true, args: ['--no-sandbox'] });
  const page = await browser.newPage({ viewport: { width: 1400, height: 1200 } });
  const dialogs = [];
  page.on('dialog', async (d) => { dialogs.push(d.message()); await d.dismiss(); });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(e.message));
  const shot = async (name) => {
    const file = path.join(artifacts, `${name}.png`);
    await page.screenshot({ path: file, fullPage: true });
    screenshots.push(file);
  };
  const logText = () => page.getByRole('region', { name: 'Log' }).innerText();
  const sentId = (pattern) => page.evaluate((p) => {
    const re = new RegExp(p);
    const li = [...document.querySelectorAll('#log-lines li.sent')].reverse().find((l) => re.test(l.textContent));
    return li ? Number(li.dataset.id) : 0;
  }, pattern.source);
  const replyTo = (id, final = false) => page.evaluate(([id, final]) => [...document.querySelectorAll('#log-lines li.received')]
    .map((l) => l.textContent).find((t) => t.includes(` COMMAND ${id} `) && (!final || /COMPLETED|KO/.test(t))) || '', [id, final]);

  step = 'open the page';
  await page.goto(`http://127.0.0.1:${port}/`);
  await until('the page to reach its console', async () => (await page.getByRole('status', { name: 'Link state' }).innerText()).includes('Not logged in'));

  step = 'connect and take control';
  await page.getByLabel('User', { exact: true }).fill('demo');
  await page.getByLabel('Password', { exact: true }).fill('moonwalk');
  await page.getByRole('button', { name: 'Connect', exact: true }).click();
  await until('logged in', async () => (await page.locator('body').getAttribute('data-logged-in')) === 'yes');
  if ((await page.getByLabel('Password', { exact: true }).inputValue()) !== '') throw new Error('the password stayed in the page');
  if ((await logText()).includes('moonwalk')) throw new Error('the password is shown in the log');
  await page.getByRole('button', { name: 'Take control' }).click();
  await until('control', async () => (await page.locator('body').getAttribute('data-control')) === 'yes');
  log('connected, in control');

  step = 'video frames with detections';
  const left = page.getByRole('img', { name: 'Left camera' });
  await until('frames on both cameras', async () => Number(await left.getAttribute('data-frames')) > 3 &&
    Number(await page.getByRole('img', { name: 'Right camera' }).getAttribute('data-frames')) > 3, 30000);
  const frameA = await left.evaluate((c) => c.toDataURL());
  await shot('01-connected-video');

  step = 'move the head and see COMPLETED';
  await page.getByRole('button', { name: 'Head left' }).click();
  const headId = await until('the head command in the log', () => sentId(/MOVE HEAD LEFT/));
  await until('MOVE HEAD LEFT completed', async () => (await replyTo(headId, true)).includes('COMPLETED'), 20000);
  log(`head moved: command ${headId} COMPLETED`);

  step = 'the camera image changes between two frames';
  const framesBefore = Number(await left.getAttribute('data-frames'));
  await until('newer frames', async () => Number(await left.getAttribute('data-frames')) > framesBefore + 2, 10000);
  const frameB = await left.evaluate((c) => c.toDataURL());
  if (frameA === frameB) throw new Error('the left camera showed the same image before and after the head moved');
  await page.getByRole('button', { name: 'Head right' }).click();  // back to look ahead
  await until('detections drawn', async () => Number(await left.getAttribute('data-detections')) > 0, 20000);
  await shot('02-detection');

  step = 'objects reported';
  await until('the antenna in the objects list', async () => (await page.getByRole('combobox', { name: 'Object', exact: true }).locator('option').allInnerTexts()).includes('antenna'), 20000);
  await page.getByRole('combobox', { name: 'Object', exact: true }).selectOption('antenna');

  step = 'drive forward with the pad and see the pose change';
  const poseText = page.getByRole('status', { name: 'Pose' });
  await until('a pose', async () => /Pose x/.test(await poseText.innerText()));
  const x0 = Number(/Pose x (-?[\d.]+)/.exec(await poseText.innerText())[1]);
  const fwd = page.getByRole('button', { name: 'Forward' });
  await fwd.hover();
  await page.mouse.down();
  await sleep(6000);
  await page.mouse.up();
  await until('STOP sent on release', async () => /> STOP/.test(await logText()));
  const x1 = await until('the pose to move forward', async () => {
    const x = Number(/Pose x (-?[\d.]+)/.exec(await poseText.innerText())[1]);
    return x > x0 + 0.02 ? x : 0;
  }, 20000);
  log(`walked: x ${x0} -> ${x1} m`);
  await shot('03-map-after-drive');

  step = 'GOTO an object from its button';
  await page.getByRole('button', { name: 'Go to' }).click();
  const gotoId = await until('GOTO OBJECT(antenna) sent', () => sentId(/GOTO OBJECT\(antenna\)/));
  const gotoReply = await until('a reply to GOTO', () => replyTo(gotoId), 15000);
  log(`GOTO: ${gotoReply.trim()}`);
  await page.getByRole('button', { name: 'Stop' }).click();

  step = 'answer the strategy dialog';
  await page.getByRole('button', { name: 'Use' }).click();
  const dialog = page.getByRole('dialog', { name: 'Select strategy' });
  await until('the strategy dialog', () => dialog.isVisible(), 15000);
  await shot('04-strategy-dialog');
  await dialog.getByRole('button', { name: 'reach' }).click();
  const useId = await until('USE STRATEGY sent', () => sentId(/USE STRATEGY FOR \d+ reach/));
  const useReply = await until('a reply to USE STRATEGY', () => replyTo(useId, true), 15000);
  log(`strategy answered: ${useReply.trim()}`);

  step = 'robot text is shown as text';
  // The robot echoes what it cannot find: its replies carry the markup back to the page.
  const hostile = '<img src=x onerror=alert(1)>';
  for (const line of [`DIRECT ${hostile}`, 'QUERY PARAM <img>']) {
    await page.getByLabel('Command', { exact: true }).fill(line);
    await page.getByRole('button', { name: 'Send' }).click();
  }
  await until('the robot\'s answers naming <img', async () => {
    const got = await page.locator('#log-lines li.received').allInnerTexts();
    return got.some((t) => t.includes("no component '<img'")) && got.some((t) => t.includes("'<img>' is not a name"));
  }, 15000);
  if (!(await logText()).includes(`> DIRECT ${hostile}`)) throw new Error('the hostile line is not shown literally');
  if ((await page.locator('img').count()) > 0) throw new Error('robot text became an <img> element');
  await sleep(300);
  if (dialogs.length) throw new Error(`a script ran from robot text: alert(${dialogs.join(', ')})`);
  log('robot text with markup shown literally; no element, no script');

  step = 'a 3 s delay: a reply no sooner than 6 s';
  await page.getByRole('spinbutton', { name: 'Delay (s)' }).fill('3');
  await page.getByRole('button', { name: 'Apply delay' }).click();
  await until('the delay in force', async () => (await page.getByRole('status', { name: 'Link state' }).innerText()).includes('delay 3.0 s'));
  const t0 = Date.now();
  await page.getByRole('button', { name: 'Head up' }).click();
  const upId = await until('MOVE HEAD UP sent', () => sentId(/MOVE HEAD UP/));
  await until('the reply to MOVE HEAD UP', () => replyTo(upId), 20000, 20);
  const roundTrip = (Date.now() - t0) / 1000;
  log(`round trip under a 3 s one-way delay: ${roundTrip.toFixed(2)} s`);
  if (roundTrip < 6) throw new Error(`a reply came ${roundTrip} s after the command, sooner than 6 s`);

  step = 'Space sends STOP';
  await page.getByRole('heading', { name: 'Log' }).click();
  const stops = (await logText()).split('> STOP').length;
  await page.keyboard.press('Space');
  await until('STOP sent by Space', async () => (await logText()).split('> STOP').length > stops);

  step = 'the predicted ghost under a Mars delay';
  await page.getByRole('button', { name: 'Mars, nearest (3 min)' }).click();
  await until('the Mars delay in force', async () => (await page.getByRole('status', { name: 'Link state' }).innerText()).includes('delay 180.0 s'));
  await page.getByRole('spinbutton', { name: 'Body rotation (°)' }).fill('45');
  await page.getByLabel('Command', { exact: true }).fill('MOVE WALKING FORWARD 20 STEPS');
  await page.getByRole('button', { name: 'Send' }).click();
  await until('the ghost drawn', async () => (await poseText.getAttribute('data-ghost')) === 'yes');
  await shot('05-ghost-mars');
  if (pageErrors.length) throw new Error(`the page threw: ${pageErrors.join('; ')}`);
  log(`screenshots: ${screenshots.join(' ')}`);
} catch (e) {
  failed = `${step}: ${e.message}`;
  try {
    const pages = browser ? browser.contexts().flatMap((c) => c.pages()) : [];
    if (pages[0]) await pages[0].screenshot({ path: path.join(artifacts, 'failure.png'), fullPage: true });
  } catch (_) { /* the failure is reported below */ }
} finally {
  if (browser) await browser.close();
  rhr.kill('SIGTERM');
  await until('rhr run to end', () => rhrExit !== null, 10000).catch(() => rhr.kill('SIGKILL'));
  fs.rmSync(dir, { recursive: true, force: true });
}
const took = ((Date.now() - started) / 1000).toFixed(1);
if (failed) {
  console.error(`console_e2e FAILED at "${failed}" after ${took} s (rhr log and screenshots in ${artifacts})`);
  console.log('0 passed, 1 failed');
  process.exit(1);
}
console.log(`console_e2e passed in ${took} s; screenshots in ${artifacts}`);
console.log('1 passed, 0 failed');
