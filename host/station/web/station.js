// armlab station: the page's logic. State and log lines come as Server-Sent Events
// (/api/events), frames as JPEG (/api/frame/VIEW.jpg?after=N, one request per frame),
// commands as JSON POSTs (/api/command/NAME). window.station holds the figures the page
// measures itself (frames per second per view, event lag, the emergency stop's latency).

// Commands go through controls.js: a refusal is said next to the control that sent it.
import { command, hooks, jobEnded, send, showLatch } from './controls.js';

const $ = (id) => document.getElementById(id);
const deg = (r) => (r * 180) / Math.PI;
const rad = (d) => (d * Math.PI) / 180;

const station = {
  info: null,
  state: null,
  overlay: { blocks: [], tags: [] },
  stats: { frames: {}, fps: {}, states: 0, stateRate: 0, lagMs: [], lagP50: 0, lagMax: 0 },
  // latencyMs: click to the reading in which the arm was at rest (the joint stream's own
  // time of it); seenMs: click to this page receiving the state that showed it.
  estop: { pressedAt: null, restAt: null, latencyMs: null, seenMs: null, history: [] },
  hover: null,
  jobs: [],
};
window.station = station;

// ---- the emergency stop -------------------------------------------------------------
function estop() {
  station.estop.pressedAt = Date.now();
  station.estop.restAt = null;
  station.estop.latencyMs = null;
  station.estop.seenMs = null;
  send($('estop'), 'emergency-stop');
}
$('estop').addEventListener('click', estop);
document.addEventListener('keydown', (e) => {
  const typing = ['INPUT', 'SELECT', 'TEXTAREA'].includes(document.activeElement?.tagName) &&
    document.activeElement.type !== 'range' && document.activeElement.type !== 'checkbox';
  if (e.key === 'Escape' || (e.key === ' ' && !typing)) {
    e.preventDefault();
    estop();
  }
});

// ---- the log ------------------------------------------------------------------------
hooks.log = addLog;
function addLog(e) {
  const li = document.createElement('li');
  // A job the emergency stop (or Stop) ended is marked stopped, not failed.
  const ended = e.data && e.data.ok === false ? (e.data.stopped ? ' stopped' : ' failed') : '';
  li.className = e.kind + ended;
  li.textContent = `${e.t !== undefined ? e.t.toFixed(1) + ' s ' : ''}[${e.kind}] ${e.text}`;
  const log = $('log');
  log.appendChild(li);
  while (log.children.length > 400) log.removeChild(log.firstChild);
  log.scrollTop = log.scrollHeight;
}

function onLog(e) {
  addLog(e);
  if (e.kind === 'contest') $('contest-progress').textContent = e.text;
  if (e.kind === 'job' && e.data && e.data.result !== undefined || (e.kind === 'job' && e.data && e.data.error)) {
    station.jobs.push(e.data);
    jobEnded(e.data);
    const r = e.data.result || {};
    if (e.data.name === 'contest') {
      $('contest-progress').textContent = e.data.ok ? `goal met in ${r.elapsed_s?.toFixed(1)} s` :
        `ended: ${r.why || e.data.error}`;
      showScore(r.score);
    }
    if (e.data.name === 'calibrate' && e.data.ok) showCalibration(r);
    if (e.data.name === 'click') $('click-state').textContent = e.data.ok ?
      `moved the ${r.block}` : `click: ${r.why || e.data.error}`;
  }
  if (e.kind === 'calibration' && e.data) showCalibration(e.data);
  if (e.kind === 'teach') refreshSteps();
}

function showCalibration(c) {
  if (c.reprojection_rms_px === undefined) return;
  $('calibration').textContent = `calibrated: ${c.reprojection_rms_px.toFixed(2)} px RMS over tags ${c.tags_used.join(', ')}`;
}

function showScore(score) {
  if (!score) return;
  const lines = [`score: ${score.total} points` + (score.time_s !== undefined ? ` in ${score.time_s.toFixed(1)} s` : '')];
  for (const r of score.lines || []) lines.push(`  ${r.points >= 0 ? '+' : ''}${r.points}  ${r.rule}${r.detail ? ': ' + r.detail : ''}`);
  if (score.bonus_available) lines.push(`  +${score.bonus}  on-time bonus${score.bonus_detail ? ': ' + score.bonus_detail : ''}`);
  $('score').textContent = lines.join('\n');
  station.score = score;
}

// ---- state --------------------------------------------------------------------------
const plotWindow = 20; // [s]
const plotData = [];
let plotOrigin = null; // [s] the controller's clock at the page's first state
let plot = null;
let lastPlot = 0;

function setupArm(info) {
  const tbody = $('joints').querySelector('tbody');
  tbody.innerHTML = '';
  info.joints.forEach((j, i) => {
    const tr = document.createElement('tr');
    const arm = i < info.arm_joints;
    tr.innerHTML = `<td>${j.name}</td><td class="q">-</td><td class="v">-</td><td class="e">-</td>` +
      (arm ? `<td><input type="range" class="jog" data-joint="${i}" min="${deg(j.lower).toFixed(0)}" max="${deg(j.upper).toFixed(0)}" step="0.5" value="0"><span class="jog-text">0</span></td>` : '<td></td>');
    tbody.appendChild(tr);
  });
  tbody.querySelectorAll('input.jog').forEach((s) => s.addEventListener('input', () => {
    s.nextElementSibling.textContent = Number(s.value).toFixed(1);
  }));
  const sbody = $('servos').querySelector('tbody');
  sbody.innerHTML = '';
  for (const s of info.servos) {
    const tr = document.createElement('tr');
    tr.dataset.id = s.id;
    tr.innerHTML = `<td>${s.id}</td><td>${s.name}</td><td class="temp">-</td><td class="volt">-</td><td class="err">-</td><td><button class="reboot">Reboot</button></td>`;
    tr.querySelector('.reboot').addEventListener('click', (e) => send(e.target, 'reboot', { id: s.id }));
    sbody.appendChild(tr);
  }
  const names = info.joints.map((j) => j.name);
  plotData.length = 0;
  plotData.push([]);
  names.forEach(() => plotData.push([]));
  const colours = ['#ff6b6b', '#ffd166', '#06d6a0', '#4ea1ff', '#c77dff', '#aaaaaa'];
  plot = new uPlot({
    width: Math.max(400, $('plot').clientWidth || 600), height: 220,
    scales: { x: { time: false } },
    // Time since the page's first state: short labels that do not run into each other
    // (the controller's clock counts from its boot, tens of thousands of seconds).
    axes: [{ stroke: '#8a94a3', label: 't [s] since the page opened', space: 60 }, { stroke: '#8a94a3', label: 'deg' }],
    series: [{}, ...names.map((n, i) => ({ label: n, stroke: colours[i % colours.length], width: 1.5 }))],
  }, plotData, $('plot'));
  for (const sel of [$('twin-joint')]) sel.innerHTML = names.map((n) => `<option>${n}</option>`).join('');
  for (const sel of [$('contest-name'), $('twin-contest')]) sel.innerHTML = info.contests.map((n) => `<option>${n}</option>`).join('');
  $('twin').hidden = !info.twin;
}

let pendingState = null;
// The arm joints' fastest speed [rad/s], from the positions of two states and their stamps
// (the servos' own Present Velocity is a noisy instant reading).
let previous = null;
function speed(s) {
  if (!previous || s.t <= previous.t) return station.speed || 0;
  const n = station.info ? station.info.arm_joints : 5;
  let fastest = 0;
  for (let i = 0; i < n; ++i)
    fastest = Math.max(fastest, Math.abs(s.joints[i].position - previous.joints[i].position) / (s.t - previous.t));
  return fastest;
}

// The station's wall clock read against this page's: the least of (arrival - sent_ms)
// over the last 250 states. Arrival can only be late, so the least has the least delay
// in it, and sampled_ms + offset is a state's reading time on this page's clock, late by
// at most the fastest delivery seen (and true when the two machines' clocks differ).
const offsets = [];
function pageOffset(s, now) {
  if (!s.sent_ms) return 0;
  offsets.push(now - s.sent_ms);
  if (offsets.length > 250) offsets.shift();
  return Math.min(...offsets);
}

function onState(s) {
  const now = Date.now();
  const before = previous;
  station.speed = speed(s);
  previous = s;
  station.state = s;
  if (station.listener) station.listener(s);
  station.stats.states += 1;
  const offset = pageOffset(s, now);
  station.clockOffset = offset;
  if (s.sent_ms) {
    const lag = now - s.sent_ms;
    const l = station.stats.lagMs;
    l.push(lag);
    if (l.length > 500) l.shift();
  }
  const e = station.estop;
  if (e.pressedAt !== null && e.restAt === null && station.speed < 0.02) {
    // At rest: no arm joint moved faster than 0.02 rad/s between the last two states, so
    // the arm was at rest by the earlier one's reading.
    const at = before && before.sampled_ms ? before : s;
    e.restAt = at.sampled_ms ? Math.max(e.pressedAt, at.sampled_ms + offset) : now;
    e.latencyMs = e.restAt - e.pressedAt;
    e.seenMs = now - e.pressedAt;
    e.history.push(e.latencyMs);
  }
  if (plotOrigin === null) plotOrigin = s.t;
  const t = s.t - plotOrigin;
  if (plotData.length) {
    plotData[0].push(t);
    s.joints.forEach((j, i) => plotData[i + 1] && plotData[i + 1].push(deg(j.position)));
    while (plotData[0].length && plotData[0][0] < t - plotWindow) plotData.forEach((a) => a.shift());
  }
  if (!pendingState) {
    pendingState = true;
    requestAnimationFrame(render);
  }
}

function render() {
  pendingState = null;
  const s = station.state;
  if (!s) return;
  const st = s.status;
  $('lifecycle').textContent = st.lifecycle;
  $('lifecycle').className = 'badge ' + st.lifecycle;
  $('loop').textContent = `loop ${st.measured_rate.toFixed(0)} / ${st.rate.toFixed(0)} Hz, ` +
    `${st.overruns} overruns of ${st.cycles}, jitter p99 ${st.jitter_p99_us.toFixed(0)} us`;
  $('fault').textContent = st.fault ? `fault: ${st.fault}` : '';
  showLatch(st, station.clockOffset);
  $('job').textContent = s.job.running ? `running: ${s.job.name} (${s.job.seconds.toFixed(0)} s)` : '';
  const rows = $('joints').querySelectorAll('tbody tr');
  s.joints.forEach((j, i) => {
    const tr = rows[i];
    if (!tr) return;
    tr.querySelector('.q').textContent = deg(j.position).toFixed(1);
    tr.querySelector('.v').textContent = deg(j.velocity).toFixed(1);
    tr.querySelector('.e').textContent = j.effort.toFixed(2);
  });
  const tool = s.tool;
  $('tool').textContent = `tool (${tool.x.toFixed(1)}, ${tool.y.toFixed(1)}, ${tool.z.toFixed(1)}) mm, ` +
    `roll ${tool.roll.toFixed(1)} pitch ${tool.pitch.toFixed(1)} yaw ${tool.yaw.toFixed(1)} deg`;
  for (const h of s.servos) {
    const tr = $('servos').querySelector(`tr[data-id="${h.id}"]`);
    if (!tr) continue;
    tr.querySelector('.temp').textContent = h.temperature || '-';
    tr.querySelector('.volt').textContent = h.voltage ? h.voltage.toFixed(1) : '-';
    tr.querySelector('.err').textContent = h.error_text || (h.responding ? 'none' : 'not answering');
    tr.className = h.error || !h.responding ? 'error' : '';
  }
  const now = performance.now();
  if (plot && now - lastPlot > 100) {
    lastPlot = now;
    plot.setData(plotData);
  }
  const l = [...station.stats.lagMs].sort((a, b) => a - b);
  if (l.length) {
    station.stats.lagP50 = l[Math.floor(l.length / 2)];
    station.stats.lagMax = l[l.length - 1];
  }
}

function connectEvents() {
  const events = new EventSource('/api/events');
  events.addEventListener('state', (m) => onState(JSON.parse(m.data)));
  events.addEventListener('log', (m) => onLog(JSON.parse(m.data)));
  events.onerror = () => { $('lifecycle').textContent = 'reconnecting'; };
}

// ---- views --------------------------------------------------------------------------
const views = ['colour', 'depth', 'birdseye'];
const frameTimes = {};
const images = {};

function viewOn(v) {
  return document.querySelector(`input[data-view="${v}"]`).checked;
}

async function frameLoop(view) {
  let after = 0;
  frameTimes[view] = [];
  station.stats.frames[view] = 0;
  for (;;) {
    if (!viewOn(view)) { await new Promise((r) => setTimeout(r, 300)); continue; }
    try {
      // As wide as the view is shown (device pixels), not wider: the station shrinks it.
      const shown = $(`view-${view}`).getBoundingClientRect().width * (window.devicePixelRatio || 1);
      const width = Math.max(160, Math.round(shown));
      const r = await fetch(`/api/frame/${view}.jpg?after=${after}&width=${width}`, { cache: 'no-store' });
      if (r.status === 200) {
        after = Number(r.headers.get('X-Frame-Index'));
        const scale = Number(r.headers.get('X-Frame-Scale')) || 1;
        const bitmap = await createImageBitmap(await r.blob());
        images[view] = { bitmap, index: after, scale };
        draw(view);
        station.stats.frames[view] += 1;
        station.stats.lastIndex = Object.assign(station.stats.lastIndex || {}, { [view]: after });
        const now = performance.now();
        const t = frameTimes[view];
        t.push(now);
        while (t.length && now - t[0] > 2000) t.shift();
        station.stats.fps[view] = t.length > 1 ? ((t.length - 1) * 1000) / (t[t.length - 1] - t[0]) : 0;
        $('fps').textContent = views.filter(viewOn).map((v) => `${v} ${(station.stats.fps[v] || 0).toFixed(1)} fps`).join(', ');
      } else if (r.status !== 204) {
        await new Promise((res) => setTimeout(res, 1000));
      }
    } catch (e) {
      await new Promise((res) => setTimeout(res, 500));
    }
  }
}

function polygon(ctx, pts) {
  ctx.beginPath();
  pts.forEach((p, i) => (i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1])));
  ctx.closePath();
  ctx.stroke();
}

function draw(view) {
  const img = images[view];
  if (!img) return;
  const canvas = $(`view-${view}`);
  if (canvas.width !== img.bitmap.width) canvas.width = img.bitmap.width;
  if (canvas.height !== img.bitmap.height) canvas.height = img.bitmap.height;
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.drawImage(img.bitmap, 0, 0);
  if (!$('show-overlay').checked) return;
  // The overlay is in the view's full-size pixels.
  const k = 1 / img.scale;
  ctx.setTransform(k, 0, 0, k, 0, 0);
  ctx.lineWidth = 2 * img.scale;
  ctx.font = `${Math.round(12 * img.scale)}px system-ui`;
  const above = view === 'birdseye';
  for (const b of station.overlay.blocks || []) {
    const corners = above ? b.birdseye_corners : b.corners;
    const centre = above ? b.birdseye_pixel : b.pixel;
    if (!corners || corners.length < 4 || !centre) continue;
    ctx.strokeStyle = b.distractor ? '#888' : '#fff';
    polygon(ctx, corners);
    ctx.fillStyle = '#fff';
    ctx.fillText(`${b.colour} ${b.size} L${b.level}`, centre[0] + 8, centre[1] - 8);
  }
  if (!above) {
    ctx.strokeStyle = '#4ea1ff';
    for (const t of station.overlay.tags || []) {
      polygon(ctx, t.corners);
      ctx.fillStyle = '#4ea1ff';
      ctx.fillText(`tag ${t.id}`, t.centre[0] - 14, t.centre[1] + 4);
    }
  }
  if (clicks.grab && view === 'colour') {
    ctx.strokeStyle = '#ffcf33';
    ctx.beginPath();
    ctx.arc(clicks.grab[0], clicks.grab[1], 10 * img.scale, 0, 2 * Math.PI);
    ctx.stroke();
  }
  ctx.setTransform(1, 0, 0, 1, 0, 0);
}

async function overlayLoop() {
  for (;;) {
    try {
      const r = await fetch('/api/overlay', { cache: 'no-store' });
      if (r.ok) station.overlay = await r.json();
    } catch (e) { /* the next try */ }
    await new Promise((res) => setTimeout(res, 300));
  }
}

// The view's full-size pixel under a mouse event.
function imagePixel(canvas, e, view) {
  const r = canvas.getBoundingClientRect();
  const s = images[view] ? images[view].scale : 1;
  return [((e.clientX - r.left) * canvas.width * s) / r.width - 0.5,
          ((e.clientY - r.top) * canvas.height * s) / r.height - 0.5];
}
// The full-size size of a view's image (what pixels and the overlay are in).
station.viewSize = (view) => {
  const c = $(`view-${view}`);
  const s = images[view] ? images[view].scale : 1;
  return [c.width * s, c.height * s];
};

let hoverBusy = false;
let hoverNext = null;
async function hoverQuery(view, p) {
  if (hoverBusy) { hoverNext = [view, p]; return; }
  hoverBusy = true;
  try {
    const r = await fetch(`/api/pixel?view=${view}&u=${p[0].toFixed(1)}&v=${p[1].toFixed(1)}`, { cache: 'no-store' });
    const a = await r.json();
    if (r.ok) {
      station.hover = a;
      const w = a.world_mm;
      $('hover').textContent = `${view} pixel (${p[0].toFixed(0)}, ${p[1].toFixed(0)})` +
        (a.depth_mm !== null && a.depth_mm !== undefined ? `, depth ${a.depth_mm.toFixed(0)} mm` : '') +
        (w ? `, world (${w[0].toFixed(1)}, ${w[1].toFixed(1)}, ${w[2].toFixed(1)}) mm` : ', not calibrated');
    } else {
      $('hover').textContent = a.error;
    }
  } catch (e) { /* leave the last readout */ }
  hoverBusy = false;
  if (hoverNext) { const [v, q] = hoverNext; hoverNext = null; hoverQuery(v, q); }
}

const clicks = { armed: false, grab: null };
$('click-mode').addEventListener('click', () => {
  clicks.armed = !clicks.armed;
  clicks.grab = null;
  $('click-mode').classList.toggle('on', clicks.armed);
  $('click-state').textContent = clicks.armed ? 'click the block to grab' : '';
});

for (const view of views) {
  const canvas = $(`view-${view}`);
  canvas.addEventListener('mousemove', (e) => hoverQuery(view, imagePixel(canvas, e, view)));
  if (view === 'colour') {
    canvas.addEventListener('click', (e) => {
      if (!clicks.armed) return;
      const p = imagePixel(canvas, e, view);
      if (!clicks.grab) {
        clicks.grab = p;
        $('click-state').textContent = 'now click where it goes (a free spot, or a block to stack on)';
        return;
      }
      const grab = clicks.grab;
      clicks.grab = null;
      clicks.armed = false;
      $('click-mode').classList.remove('on');
      $('click-state').textContent = 'moving the block...';
      command('click', { grab, drop: p }).catch((err) => { $('click-state').textContent = `Refused: ${err.message}`; });
    });
  }
  document.querySelector(`input[data-view="${view}"]`).addEventListener('change', (e) => {
    document.querySelector(`figure[data-view="${view}"]`).hidden = !e.target.checked;
  });
}

// ---- buttons ------------------------------------------------------------------------
// Each button sends its command; `body` (a function, read at the click) its arguments.
const sends = (id, name, body = () => ({})) => $(id).addEventListener('click', () => send($(id), name, body()));
document.querySelectorAll('button[data-command]').forEach((b) =>
  b.addEventListener('click', () => send(b, b.dataset.command)));
sends('torque-on', 'torque', () => ({ on: true }));
sends('torque-off', 'torque', () => ({ on: false }));
sends('gripper-open', 'gripper', () => ({ action: 'open' }));
sends('gripper-close', 'gripper', () => ({ action: 'close' }));
sends('jog', 'jog', () => ({
  joints: [...document.querySelectorAll('input.jog')].map((s) => rad(Number(s.value))),
  seconds: Number($('move-time').value) || 0,
}));
$('sliders-here').addEventListener('click', () => {
  if (!station.state) return;
  document.querySelectorAll('input.jog').forEach((s) => {
    const q = station.state.joints[Number(s.dataset.joint)].position;
    s.value = deg(q).toFixed(1);
    s.nextElementSibling.textContent = deg(q).toFixed(1);
  });
});
$('calibrate').addEventListener('click', () => {
  $('calibration').textContent = 'calibrating (the arm goes to its look pose)...';
  send($('calibrate'), 'calibrate');
});

async function refreshSteps() {
  try {
    const r = await command('teach-steps');
    $('teach-steps').innerHTML = r.steps.map((s) => `<li>${s.waypoint ?
      'waypoint ' + s.waypoint.map((q) => deg(q).toFixed(1)).join(', ') : 'gripper ' + s.gripper}</li>`).join('');
  } catch (e) { /* shown in the log */ }
}
for (const name of ['teach-start', 'teach-waypoint', 'teach-open', 'teach-close'])
  $(name).addEventListener('click', () => send($(name), name).then((a) => a && refreshSteps()));
sends('teach-save', 'teach-save', () => ({ name: $('teach-name').value }));
sends('teach-repeat', 'teach-repeat', () => ({ cycles: Number($('teach-cycles').value) }));

$('contest-start').addEventListener('click', () => {
  $('score').textContent = '';
  $('contest-progress').textContent = 'starting...';
  send($('contest-start'), 'contest', {
    name: $('contest-name').value,
    level: Number($('contest-level').value),
    budget: Number($('contest-budget').value) || 0,
  });
});

$('twin-angle').addEventListener('input', () => { $('twin-angle-text').textContent = `${$('twin-angle').value}\u00b0`; });
sends('twin-back-drive', 'twin-back-drive', () => ({
  joint: $('twin-joint').value, position: rad(Number($('twin-angle').value)), velocity: 1.0,
}));
sends('twin-load', 'twin-contest', () => ({
  name: $('twin-contest').value, level: Number($('twin-level').value), seed: Number($('twin-seed').value),
}));

// ---- start --------------------------------------------------------------------------
async function start() {
  const r = await fetch('/api/info');
  station.info = await r.json();
  setupArm(station.info);
  const c = station.info.views.calibration;
  if (c) showCalibration(c);
  connectEvents();
  views.forEach((v) => frameLoop(v));
  overlayLoop();
  refreshSteps();
  setInterval(() => {
    const now = performance.now();
    station.stats.stateRate = station.stats.states - (station.stats.lastStates || 0);
    station.stats.lastStates = station.stats.states;
    station.stats.sampledAt = now;
  }, 1000);
  station.ready = true;
}
start();
