// The operator's console page (plugins/web_console). Every text that comes from the robot
// is put on the page with textContent or drawn on a canvas: never parsed as HTML.
'use strict';

const $ = (id) => document.getElementById(id);

const state = {
  ws: null,
  config: { keep_out: [], step_m: 0.04, drive_steps: 20 },
  link: false, loggedIn: false, control: false, busy: false, delay: 0,
  pose: null,            // {x, y, heading} from POSITION (heading: turns completed)
  heading: 0,
  path: [],
  objects: new Map(),    // id -> {x, y, z, age, confidence}
  sent: new Map(),       // command id -> {line, motion}
  pollPending: { position: 0, objects: 0 },
  stats: { frames: 0, latencies: [], decodeMs: [], encodeMs: [], bytes: 0 },
  lastCamera: {},
};
window.rhrConsole = state;  // for tests and benchmarks: read-only use

// ---- WebSocket ----
function connectSocket() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => note('info', 'console server connected');
  ws.onclose = () => {
    note('error', 'the console server closed the connection; reload the page to reconnect');
    state.ws = null;
    showState();
  };
  ws.onmessage = (ev) => {
    if (typeof ev.data === 'string') onText(ev.data); else onFrame(ev.data);
  };
  state.ws = ws;
}

function send(text) {
  if (!state.ws || state.ws.readyState !== WebSocket.OPEN) {
    note('error', 'not sent: the console server is not connected');
    return false;
  }
  state.ws.send(text);
  return true;
}
const rcp = (line) => send('rcp ' + line);

function onText(text) {
  let m;
  try { m = JSON.parse(text); } catch (e) { note('error', 'a message from the console was not JSON'); return; }
  switch (m.t) {
    case 'hello': state.config = m; applyConfig(); break;
    case 'state': onState(m); break;
    case 'note': note(m.level, m.text); break;
    case 'log': onLog(m); break;
    default: note('warn', 'unknown message from the console: ' + String(m.t));
  }
}

function applyConfig() {
  const c = state.config;
  $('robot-address').textContent = c.robot || '—';
  $('video-address').textContent = c.video_link || '—';
  if (c.video) {
    $('video-rate').value = c.video.rate_hz;
    $('video-encoding').value = c.video.encoding;
    $('video-quality').value = c.video.quality;
  }
  drawMap();
}

function onState(m) {
  const wasLoggedIn = state.loggedIn;
  state.link = m.link; state.loggedIn = m.logged_in; state.control = m.control;
  state.busy = m.busy; state.delay = m.delay_s;
  $('robot-address').textContent = m.robot || '—';
  $('video-address').textContent = m.video_link || '—';
  if (document.activeElement !== $('delay')) $('delay').value = String(m.delay_s);
  if (!wasLoggedIn && state.loggedIn) { state.sent.clear(); state.pollPending = { position: 0, objects: 0 }; }
  if (!state.loggedIn) state.sent.clear();
  showState();
}

function showState() {
  let s;
  if (!state.ws) s = 'Console server not connected';
  else if (state.busy) s = 'Another page holds this console';
  else if (!state.link) s = 'Robot link closed';
  else if (!state.loggedIn) s = 'Not logged in';
  else s = state.control ? 'Connected — you have control' : 'Connected — observing';
  s += ` · one-way delay ${Number(state.delay).toFixed(1)} s`;
  $('link-state').textContent = s;
  document.body.dataset.control = state.control ? 'yes' : 'no';
  document.body.dataset.loggedIn = state.loggedIn ? 'yes' : 'no';
}

// ---- log, notifications, replies ----
function note(level, text) {
  const li = document.createElement('li');
  li.className = level;
  li.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  const list = $('notes');
  list.appendChild(li);
  while (list.children.length > 200) list.removeChild(list.firstChild);
  list.scrollTop = list.scrollHeight;
}

function onLog(m) {
  const li = document.createElement('li');
  const sent = m.dir === '>';
  li.className = sent ? 'sent' : 'received' + (m.text.startsWith('KO') ? ' ko' : '');
  li.textContent = `${Number(m.time_s).toFixed(3).padStart(10)} ${m.dir} ${m.text}`;
  li.dataset.time = String(performance.now());
  if (sent && m.id) li.dataset.id = String(m.id);
  const list = $('log-lines');
  list.appendChild(li);
  while (list.children.length > 1000) list.removeChild(list.firstChild);
  list.scrollTop = list.scrollHeight;
  if (sent) onSent(m); else onReceived(m.text);
}

const MOTION = /^(MOVE|GOTO|GRAB|DROP|USE)\b/i;
const pendingPolls = [];

function onSent(m) {
  const line = m.text;
  if (m.id) state.sent.set(m.id, { line, motion: MOTION.test(line), acked: false });
  // The sent line of a poll: its COMPLETED frees the next one.
  if (/^QUERY\s+(POSITION|SENSOR)/i.test(line) && pendingPolls.length && state.sent.has(m.id)) {
    state.sent.get(m.id).poll = pendingPolls.shift();
  }
  if (/^STOP\b/i.test(line)) for (const c of state.sent.values()) c.motion = false;
  drawMap();
}

function onReceived(line) {
  const w = line.split(/\s+/);
  if ((w[0] === 'OK' || w[0] === 'KO') && w[1] === 'COMMAND') {
    const id = Number(w[2]);
    const cmd = state.sent.get(id);
    if (cmd) {
      cmd.acked = true;
      const final = w[0] === 'KO' || w[3] === 'COMPLETED';
      if (final) {
        if (w[0] === 'OK') applyCompleted(cmd.line);
        state.sent.delete(id);
        if (cmd.poll) state.pollPending[cmd.poll] = 0;
      }
    }
    drawMap();
  } else if (w[0] === 'POSITION' && w.length >= 3) {
    const x = Number(w[1]), y = Number(w[2]);
    if (Number.isFinite(x) && Number.isFinite(y)) {
      state.pose = { x, y, heading: state.heading };
      const last = state.path[state.path.length - 1];
      if (!last || Math.hypot(last.x - x, last.y - y) > 0.005) state.path.push({ x, y });
      if (state.path.length > 2000) state.path.shift();
      $('map-text').textContent = `Pose x ${x.toFixed(3)} m, y ${y.toFixed(3)} m`;
      drawMap();
    }
  } else if (w[0] === 'SENSOR' && w[1] === 'objects' && w.length >= 8) {
    const [id, x, y, z, age, conf] = w.slice(2, 8);
    state.objects.set(id, { x: Number(x), y: Number(y), z: Number(z), age: Number(age), confidence: Number(conf) });
    showObjects();
    drawMap();
  } else if (w[0] === 'SELECT' && w[1] === 'STRATEGY') {
    note('info', line);
    showStrategyDialog(line);
  } else if (w[0] === 'NOTIFY') {
    note(w[1] === 'SKILL' ? 'warn' : 'info', line);
  }
}

// What a completed motion did to the heading the map draws (POSITION has no heading).
function applyCompleted(line) {
  const turn = /^MOVE\s+TURNING\s+(LEFT|RIGHT)\s+([\d.]+)\s+DEGREES/i.exec(line);
  if (turn) state.heading += (turn[1].toUpperCase() === 'LEFT' ? 1 : -1) * Number(turn[2]) * Math.PI / 180;
}

// ---- predicted state: where the robot will be once what is in flight has arrived and run ----
function predictedPose() {
  if (!state.pose) return null;
  let { x, y } = state.pose;
  let h = state.heading;
  let any = false;
  for (const c of state.sent.values()) {
    if (!c.motion) continue;
    any = true;
    let m;
    if ((m = /^MOVE\s+WALKING\s+(FORWARD|BACKWARD)\s+(\d+)\s+STEPS/i.exec(c.line))) {
      const d = (m[1].toUpperCase() === 'FORWARD' ? 1 : -1) * Number(m[2]) * state.config.step_m;
      x += d * Math.cos(h); y += d * Math.sin(h);
    } else if ((m = /^MOVE\s+TURNING\s+(LEFT|RIGHT)\s+([\d.]+)\s+DEGREES/i.exec(c.line))) {
      h += (m[1].toUpperCase() === 'LEFT' ? 1 : -1) * Number(m[2]) * Math.PI / 180;
    } else if ((m = /^GOTO\s+(-?[\d.]+)\s+(-?[\d.]+)/i.exec(c.line))) {
      h = Math.atan2(Number(m[2]) - y, Number(m[1]) - x); x = Number(m[1]); y = Number(m[2]);
    } else if ((m = /^GOTO\s+OBJECT\s*\(\s*([^)\s]+)\s*\)/i.exec(c.line))) {
      const o = state.objects.get(m[1]);
      if (o) {
        const d = Math.hypot(o.x - x, o.y - y);
        const k = d > 0.2 ? (d - 0.2) / d : 0;
        h = Math.atan2(o.y - y, o.x - x); x += (o.x - x) * k; y += (o.y - y) * k;
      }
    }
  }
  return any ? { x, y, heading: h } : null;
}

// ---- map ----
function drawMap() {
  const cv = $('map');
  const g = cv.getContext('2d');
  const W = cv.width, H = cv.height;
  g.clearRect(0, 0, W, H);
  // World window: x from -1 to 13 m, y from -2.5 to 2.5 m (the Moon corridor), fitted.
  const x0 = -1, x1 = 13, y0 = -2.5, y1 = 2.5;
  const s = Math.min(W / (x1 - x0), H / (y1 - y0));
  const px = (x) => (x - x0) * s, py = (y) => H - (y - y0) * s;
  g.strokeStyle = '#ddd'; g.lineWidth = 1;
  for (let x = Math.ceil(x0); x <= x1; ++x) { g.beginPath(); g.moveTo(px(x), 0); g.lineTo(px(x), H); g.stroke(); }
  for (let y = Math.ceil(y0); y <= y1; ++y) { g.beginPath(); g.moveTo(0, py(y)); g.lineTo(W, py(y)); g.stroke(); }
  g.fillStyle = 'rgba(198, 40, 40, 0.25)'; g.strokeStyle = '#c62828';
  for (const [x, y, r] of state.config.keep_out || []) {
    g.beginPath(); g.arc(px(x), py(y), r * s, 0, 2 * Math.PI); g.fill(); g.stroke();
  }
  if (state.path.length > 1) {
    g.strokeStyle = '#1565c0'; g.lineWidth = 2; g.beginPath();
    state.path.forEach((p, i) => (i ? g.lineTo(px(p.x), py(p.y)) : g.moveTo(px(p.x), py(p.y))));
    g.stroke();
  }
  g.font = '11px sans-serif';
  for (const [id, o] of state.objects) {
    g.fillStyle = '#6a1b9a';
    g.fillRect(px(o.x) - 3, py(o.y) - 3, 6, 6);
    g.fillText(id, px(o.x) + 5, py(o.y) - 5);  // canvas text: never HTML
  }
  const robot = (p, fill, stroke) => {
    g.fillStyle = fill; g.strokeStyle = stroke; g.lineWidth = 2;
    g.beginPath(); g.arc(px(p.x), py(p.y), 7, 0, 2 * Math.PI); g.fill(); g.stroke();
    g.beginPath(); g.moveTo(px(p.x), py(p.y));
    g.lineTo(px(p.x + 0.5 * Math.cos(p.heading)), py(p.y + 0.5 * Math.sin(p.heading))); g.stroke();
  };
  const ghost = predictedPose();
  if (ghost) robot(ghost, 'rgba(120, 120, 120, 0.35)', 'rgba(80, 80, 80, 0.6)');
  if (state.pose) robot({ ...state.pose, heading: state.heading }, '#ffb300', '#5d4037');
  const text = $('map-text');
  text.dataset.ghost = ghost ? 'yes' : 'no';
  if (state.pose) {
    text.textContent = `Pose x ${state.pose.x.toFixed(3)} m, y ${state.pose.y.toFixed(3)} m` +
      (ghost ? ` · predicted x ${ghost.x.toFixed(3)} m, y ${ghost.y.toFixed(3)} m` : '');
  }
}

function showObjects() {
  const sel = $('object');
  const chosen = sel.value;
  sel.replaceChildren();
  const list = $('objects');
  list.replaceChildren();
  for (const [id, o] of state.objects) {
    const opt = document.createElement('option');
    opt.value = id; opt.textContent = id;
    sel.appendChild(opt);
    const li = document.createElement('li');
    li.textContent = `${id}: x ${o.x.toFixed(2)} m, y ${o.y.toFixed(2)} m, seen ${o.age.toFixed(1)} s ago, confidence ${o.confidence.toFixed(2)}`;
    list.appendChild(li);
  }
  if (state.objects.has(chosen)) sel.value = chosen;
}

// ---- strategy dialog ----
function showStrategyDialog(line) {
  const m = /^SELECT\s+STRATEGY\s+FOR\s+(\d+)\s*\[(.*)\]\s*$/i.exec(line);
  if (!m) { note('error', 'could not read: ' + line); return; }
  const id = m[1];
  const names = m[2].split(',').map((s) => s.trim()).filter((s) => s.length);
  $('strategy-text').textContent = `Command ${id} waits for a strategy: choose one.`;
  const box = $('strategy-buttons');
  box.replaceChildren();
  for (const name of names) {
    const b = document.createElement('button');
    b.type = 'button'; b.textContent = name;
    b.addEventListener('click', () => { rcp(`USE STRATEGY FOR ${id} ${name}`); $('strategy').close(); });
    box.appendChild(b);
  }
  const d = $('strategy');
  if (!d.open) d.showModal();
}

// ---- video ----
async function onFrame(buf) {
  try { await drawFrame(buf); } finally { send('ack'); }  // the console sends the next frame on ack
}

async function drawFrame(buf) {
  const t0 = performance.now();
  const view = new DataView(buf);
  if (buf.byteLength < 4) return;
  const n = view.getUint32(0);
  if (4 + n > buf.byteLength) { note('error', 'a video frame was cut short'); return; }
  let h;
  try { h = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n))); } catch (e) { note('error', 'a video frame header was not JSON'); return; }
  const type = h.encoding === 'png' ? 'image/png' : 'image/jpeg';
  const blob = new Blob([new Uint8Array(buf, 4 + n)], { type });
  let bmp;
  try { bmp = await createImageBitmap(blob); } catch (e) { note('error', `the ${h.camera} camera's frame could not be decoded`); return; }
  const decoded = performance.timeOrigin + performance.now();
  const cv = $(h.camera === 'right' ? 'right-camera' : 'left-camera');
  if (cv.width !== bmp.width || cv.height !== bmp.height) { cv.width = bmp.width; cv.height = bmp.height; }
  const g = cv.getContext('2d');
  g.drawImage(bmp, 0, 0);
  bmp.close();
  g.lineWidth = 2; g.font = '12px sans-serif';
  for (const d of h.detections || []) {
    g.strokeStyle = '#00e676';
    g.strokeRect(d.x, d.y, d.w, d.h);
    const label = `${d.id || d.colour} ${Number(d.distance_m).toFixed(2)} m`;
    g.fillStyle = 'rgba(0,0,0,0.6)';
    g.fillRect(d.x, Math.max(0, d.y - 15), g.measureText(label).width + 6, 15);
    g.fillStyle = '#fff';
    g.fillText(label, d.x + 3, Math.max(11, d.y - 4));  // canvas text: never HTML
  }
  // The robot's wall-clock stamp when it has one (robot and console may be two processes
  // whose graph clocks started apart), else its graph time on the console's clock.
  const latency = decoded - (h.capture_unix_ms > 0 ? h.capture_unix_ms : h.graph_epoch_ms + h.capture_s * 1000);
  const st = state.stats;
  st.frames += 1; st.bytes += buf.byteLength;
  st.latencies.push(latency); st.decodeMs.push(performance.now() - t0);
  st.encodeMs.push(Number(h.encode_s) * 1000);
  if (st.latencies.length > 5000) { st.latencies.shift(); st.decodeMs.shift(); st.encodeMs.shift(); }
  state.lastCamera[h.camera] = { sequence: h.sequence, capture_s: h.capture_s, detections: h.detections.length };
  cv.dataset.frames = String((Number(cv.dataset.frames) || 0) + 1);
  cv.dataset.detections = String(h.detections.length);
  $(h.camera === 'right' ? 'right-info' : 'left-info').textContent =
    `#${h.sequence} · ${h.detections.length} detection(s) · ${latency.toFixed(0)} ms`;
}

// ---- controls ----
const num = (id, lo, hi) => {
  const v = Number($(id).value);
  if (!Number.isFinite(v) || v < lo || v > hi) { note('error', `${$(id).labels[0]?.textContent || id}: ${$(id).value} is not a number in [${lo}, ${hi}]`); return null; }
  return v;
};

function hold(id, line) {
  const b = $(id);
  let held = false;
  const press = (ev) => {
    ev.preventDefault();
    if (held) return;
    held = true; b.classList.add('held');
    rcp(line());
  };
  const release = () => {
    if (!held) return;
    held = false; b.classList.remove('held');
    rcp('STOP');
  };
  b.addEventListener('pointerdown', press);
  b.addEventListener('pointerup', release);
  b.addEventListener('pointerleave', release);
  b.addEventListener('pointercancel', release);
  b.addEventListener('blur', release);
  b.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') press(ev); });
  b.addEventListener('keyup', (ev) => { if (ev.key === 'Enter') release(); });
}

function objectCommand(verb) {
  const id = $('object').value;
  if (!id) { note('error', `${verb}: the robot has reported no object yet`); return; }
  if (verb === 'USE') rcp(`USE OBJECT(${id})`);
  else rcp(`${verb} OBJECT(${id})`);
}

function setDelay(seconds) {
  $('delay').value = String(seconds);
  const v = Number(seconds);
  if (String(seconds).trim() === '' || !Number.isFinite(v) || v < 0 || v > 86400) {
    note('error', `delay refused: '${seconds}' is not a one-way delay in seconds (0 to 86400)`);
    return;
  }
  send('delay ' + v);
}

function poll() {
  if (!state.loggedIn || !state.ws) return;
  // One query of each kind in flight at a time: under a Mars delay they do not pile up.
  for (const [kind, line] of [['position', 'QUERY POSITION'], ['objects', 'QUERY SENSOR [objects]']]) {
    if (state.pollPending[kind] && performance.now() - state.pollPending[kind] < 3600e3) continue;
    state.pollPending[kind] = performance.now();
    pendingPolls.push(kind);
    rcp(line);
  }
}

function init() {
  $('login').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const user = $('user').value.trim();
    const password = $('password').value;
    if (!user || /\s/.test(user)) { note('error', 'User: one word, not empty'); return; }
    if (rcp(`CONNECT ${$('profile').value} ${user} ${password}`)) $('password').value = '';  // never kept
  });
  $('disconnect').addEventListener('click', () => rcp('DISCONNECT'));
  $('take-control').addEventListener('click', () => rcp('CONTROL BEGIN'));
  $('release-control').addEventListener('click', () => rcp('CONTROL END'));
  $('stop').addEventListener('click', () => rcp('STOP'));
  document.addEventListener('keydown', (ev) => {
    if (ev.code !== 'Space' && ev.key !== ' ') return;
    const t = ev.target;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA')) return;
    ev.preventDefault();
    rcp('STOP');
  });
  const steps = () => Number($('speed').value) || state.config.drive_steps;
  hold('forward', () => `MOVE WALKING FORWARD ${steps()} STEPS`);
  hold('back', () => `MOVE WALKING BACKWARD ${steps()} STEPS`);
  hold('turn-left', () => 'MOVE TURNING LEFT 90 DEGREES');
  hold('turn-right', () => 'MOVE TURNING RIGHT 90 DEGREES');
  $('rotate').addEventListener('click', () => {
    const v = num('rotation', -360, 360);
    if (v === null || v === 0) return;
    rcp(`MOVE TURNING ${v > 0 ? 'LEFT' : 'RIGHT'} ${Math.abs(v)} DEGREES`);
  });
  for (const [id, dir] of [['head-left', 'LEFT'], ['head-right', 'RIGHT'], ['head-up', 'UP'], ['head-down', 'DOWN']]) {
    $(id).addEventListener('click', () => {
      const v = num('head-step', 1, 90);
      if (v !== null) rcp(`MOVE HEAD ${dir} ${v} DEGREES`);
    });
  }
  $('goto').addEventListener('click', () => objectCommand('GOTO'));
  $('grab').addEventListener('click', () => objectCommand('GRAB'));
  $('drop').addEventListener('click', () => objectCommand('DROP'));
  $('use').addEventListener('click', () => objectCommand('USE'));
  $('command-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const line = $('command').value.trim();
    if (!line) return;
    if (rcp(line)) $('command').value = '';
  });
  $('apply-video').addEventListener('click', () => {
    const rate = num('video-rate', 0.1, 30), q = num('video-quality', 1, 100);
    if (rate !== null && q !== null) send(`video ${rate} ${$('video-encoding').value} ${Math.round(q)}`);
  });
  $('apply-delay').addEventListener('click', () => setDelay($('delay').value));
  $('preset-earth').addEventListener('click', () => setDelay(0));
  $('preset-moon').addEventListener('click', () => setDelay(1.3));
  $('preset-mars-near').addEventListener('click', () => setDelay(180));
  $('preset-mars-far').addEventListener('click', () => setDelay(1320));
  $('strategy-cancel').addEventListener('click', () => $('strategy').close());
  connectSocket();
  showState();
  drawMap();
  setInterval(poll, 1000);
}

document.addEventListener('DOMContentLoaded', init);
