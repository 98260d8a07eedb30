// armlab station: the page's logic. State and log lines come as Server-Sent Events
// (/api/events), frames as JPEG (/api/frame/VIEW.jpg?after=N, one request per frame),
// commands as JSON POSTs (/api/command/NAME). window.station holds the figures the page
// measures itself (frames per second per view, event lag, the emergency stop's latency).

// Commands go through controls.js: a refusal is said next to the control that sent it.
// The views are views.js's, the plots plots.js's, the first-run guide guide.js's and the
// contest's timeline contest.js's.
import { command, hooks, jobEnded, send, showLatch } from './controls.js';
import { contestEnded, contestEvent, contestRun, nextMove, wireContest } from './contest.js';
import { showGuide, wireGuide } from './guide.js';
import { JointPlots } from './plots.js';
import { startViews } from './views.js';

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
  contest: contestRun(),  // the contest's plan, steps and score so far (contest.js)
  nextMove,  // the move under way in a contest (contest.js)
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
  if (e.kind === 'contest') contestEvent(e);
  if (e.kind === 'twin') refreshBoard();
  if (e.kind === 'job' && e.data && (e.data.result !== undefined || e.data.error)) {
    station.jobs.push(e.data);
    jobEnded(e.data);
    const r = e.data.result || {};
    if (e.data.name === 'contest') contestEnded(e.data, station);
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

// ---- state --------------------------------------------------------------------------
let plots = null;

function setupArm(info) {
  const tbody = $('joints').querySelector('tbody');
  tbody.innerHTML = '';
  info.joints.forEach((j, i) => {
    const tr = document.createElement('tr');
    const arm = i < info.arm_joints;
    tr.innerHTML = `<td>${j.name}</td><td class="q">-</td><td class="v">-</td><td class="e">-</td>` +
      (arm ? `<td class="jog-cell"><span class="jog-wrap"><input type="range" class="jog" data-joint="${i}" min="${deg(j.lower).toFixed(0)}" max="${deg(j.upper).toFixed(0)}" step="0.5" value="0"><span class="jog-text">0</span></span></td>` : '<td></td>');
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
  plots = new JointPlots(names);
  station.plots = plots;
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
  if (plots) plots.push(s);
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
    // [-1..1] of the stall torque, shown in percent.
    tr.querySelector('.e').textContent = (100 * j.effort).toFixed(1);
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
  showGuide(s);
  if (plots) plots.draw();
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

$('twin-angle').addEventListener('input', () => { $('twin-angle-text').textContent = `${$('twin-angle').value}\u00b0`; });
sends('twin-back-drive', 'twin-back-drive', () => ({
  joint: $('twin-joint').value, position: rad(Number($('twin-angle').value)), velocity: 1.0,
}));
sends('twin-load', 'twin-contest', () => ({
  name: $('twin-contest').value, level: Number($('twin-level').value), seed: Number($('twin-seed').value),
}));

// The board the twin has loaded (whoever loaded it): shown, and the panel's fields set to
// it when it changes, so that "Set the board" sets this board again unless they are changed.
let board = null;
async function refreshBoard() {
  try {
    const r = await fetch('/api/twin', { cache: 'no-store' });
    const b = await r.json();
    if (!r.ok) throw new Error(b.error || `HTTP ${r.status}`);
    station.twinBoard = b;
    const key = `${b.contest} ${b.level} ${b.seed}`;
    $('twin-board').textContent = b.contest ? `the twin's board: ${b.contest} level ${b.level} seed ${b.seed}, ${b.blocks} blocks` :
      `the twin's board: not a contest's (a scene file or a random scene), ${b.blocks} blocks`;
    if (key !== board && b.contest) {
      $('twin-contest').value = b.contest;
      $('twin-level').value = String(b.level);
      $('twin-seed').value = String(b.seed);
    }
    board = key;
    return true;
  } catch (e) {
    $('twin-board').textContent = `the twin's board: not known (${e.message})`;
    return false;
  }
}
// Every 3 s (GET /api/twin: on the station's page threads, not the commands' one that the
// emergency stop goes through); 10 s while the twin does not answer.
async function twinLoop() {
  for (;;) {
    const ok = await refreshBoard();
    await new Promise((res) => setTimeout(res, ok ? 3000 : 10000));
  }
}

// ---- start --------------------------------------------------------------------------
async function start() {
  const r = await fetch('/api/info');
  station.info = await r.json();
  setupArm(station.info);
  const c = station.info.views.calibration;
  if (c) showCalibration(c);
  connectEvents();
  startViews(station);
  wireGuide();
  wireContest();
  refreshSteps();
  if (station.info.twin) twinLoop();
  setInterval(() => {
    const now = performance.now();
    station.stats.stateRate = station.stats.states - (station.stats.lastStates || 0);
    station.stats.lastStates = station.stats.states;
    station.stats.sampledAt = now;
  }, 1000);
  station.ready = true;
}
start();
