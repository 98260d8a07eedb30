// armlab station: the commands and what the page says about them. A command sent from a
// control (a button: the Arm panel's, the first-run guide's, any other) that the station or
// the controller refuses, or a job it started that fails, gets a note in words next to that
// control, with what to do about it where the page knows; the emergency stop's latch, as the
// controller reports it, is a banner across the header with its reset. The page refuses
// nothing itself: the station and the controller decide, the page shows what they said.

const $ = (id) => document.getElementById(id);

// Where a refused command's line goes (the page's log); set by station.js.
export const hooks = { log: () => {} };

export async function command(name, body = {}) {
  const r = await fetch(`/api/command/${name}`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  const answer = await r.json().catch(() => ({}));
  if (!r.ok) {
    hooks.log({ kind: 'refused', text: `${name}: ${answer.error || r.status}` });
    throw new Error(answer.error || `${name}: HTTP ${r.status}`);
  }
  return answer;
}

const notes = new Map();  // control -> its note
const jobControls = new Map();  // job id -> the control that started it
// Jobs whose end came before their start's answer (a job the controller refuses at once
// can end first): id -> the end, kept for the answer to find.
const endedFirst = new Map();

// What to do about a refusal, after what it said: the latch (reset it first), a job that
// runs (wait for it; the station answers HTTP 409 "busy: home is running; ...").
const advice = [
  [/emergency stop is latched/i, 'Press "Reset emergency stop" at the top first.'],
  [/busy: (\S+) is running/i, (m) => `Nothing was sent to the arm: try again when ${m[1]} has ended.`],
];
function words(text) {
  for (const [rule, what] of advice) {
    const m = text.match(rule);
    if (m) return `${text.replace(/\.?$/, '.')} ${typeof what === 'function' ? what(m) : what}`;
  }
  return text;
}
function say(control, text) {
  clear(control);
  const n = document.createElement('span');
  n.className = 'note';
  n.setAttribute('role', 'alert');
  if (control.id) n.dataset.for = control.id;
  n.textContent = words(text);
  control.after(n);
  notes.set(control, n);
}
function clear(control) {
  notes.get(control)?.remove();
  notes.delete(control);
}

// Sends `name` from `control`: its note cleared, and a refusal (or, for a job, its failure
// when it ends: jobEnded) said next to it. The answer, or null when refused.
export async function send(control, name, body = {}) {
  if (control) clear(control);
  try {
    const answer = await command(name, body);
    if (control && answer.job !== undefined) {
      jobControls.set(answer.id, control);
      if (endedFirst.has(answer.id)) jobEnded(endedFirst.get(answer.id));
    }
    return answer;
  } catch (e) {
    if (control) say(control, `Refused: ${e.message}`);
    return null;
  }
}

// A job's end (its "job" log entry's data): a failure next to the control that started it.
// A job the emergency stop or Stop ended is not a failure: the person asked for it.
export function jobEnded(d) {
  const control = jobControls.get(d.id);
  if (!control) {
    endedFirst.set(d.id, d);
    for (const id of endedFirst.keys()) if (endedFirst.size > 20) endedFirst.delete(id);
    return;
  }
  jobControls.delete(d.id);
  endedFirst.delete(d.id);
  if (d.ok || d.stopped) return;
  const r = d.result || {};
  say(control, `${d.name} failed: ${d.error || r.reason || r.why || 'see the log'}`);
}

// The latch from the controller's status; `offsetMs` moves the station's clock onto this
// page's (station.js), for the time of the stop.
export function showLatch(st, offsetMs) {
  const on = Boolean(st.estop_latched);
  document.querySelector('header').classList.toggle('latched', on);
  $('latch').hidden = !on;
  if (!on) return;
  const when = st.estop_ms ? ` at ${new Date(st.estop_ms + (offsetMs || 0)).toLocaleTimeString()}` : '';
  $('latch-text').textContent = `EMERGENCY STOP (latched): ${st.estop_reason || 'no reason given'}`;
  $('latch-when').textContent = `${when}; nothing moves until it is reset`;
}
$('latch-reset').addEventListener('click', () => send($('latch-reset'), 'reset-emergency-stop'));
