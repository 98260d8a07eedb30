// armlab station: the Contest panel. Its start, and while it runs a timeline of what the
// station's contest job reports (the "contest" log entries): the plan (the contest, its
// level and time budget, and at each look what is left), each step (a move) with its
// outcome (grasped, missed, landed, off target, given up), and the score so far as the
// twin's truth gives it after each step that changes the board; at the end the score.
import { send } from './controls.js';

const $ = (id) => document.getElementById(id);

// The run's steps as the job reported them: {t, what, outcomes: [{event, text}], score}.
const run = { active: false, plan: [], steps: [], score: null };

export function contestRun() {
  return run;
}

// The move under way while the run is active, from its step's words (task/plans: "green
// large to the large side at (100, -50) mm"): {what, colour, size, place_mm: [x, y]}; null
// when no move is under way or its words name no place.
export function nextMove() {
  const step = run.active ? run.steps[run.steps.length - 1] : null;
  if (!step || !['under way', 'holding'].includes(outcomeOf(step))) return null;
  const at = step.what.match(/at \((-?[0-9.]+), (-?[0-9.]+)\) mm/);
  const block = step.what.match(/^(\w+) (small|large)\b/);
  if (!at) return null;
  return { what: step.what, colour: block && block[1], size: block && block[2], place_mm: [Number(at[1]), Number(at[2])] };
}

function outcomeOf(step) {
  const kinds = step.outcomes.map((o) => o.event);
  if (kinds.includes('give-up')) return 'given up';
  if (kinds.includes('off-target')) return 'off target';
  if (kinds.includes('landed')) return 'landed';
  if (kinds.includes('miss') && !kinds.includes('grasp')) return 'missed';
  return kinds.includes('grasp') ? 'holding' : 'under way';
}

function renderTimeline() {
  $('contest-plan').textContent = run.plan.join('; ');
  const ol = $('timeline');
  ol.innerHTML = '';
  for (const step of run.steps) {
    const li = document.createElement('li');
    const outcome = outcomeOf(step);
    li.className = outcome === 'landed' ? 'ok' : ['under way', 'holding'].includes(outcome) ? 'running' : 'bad';
    li.dataset.outcome = outcome;
    const t = document.createElement('span');
    t.className = 'dim';
    t.textContent = `${step.t.toFixed(1)} s `;
    const what = document.createElement('b');
    what.textContent = step.what;
    const said = document.createElement('span');
    said.textContent = ` \u2192 ${outcome}` + step.outcomes.map((o) => `; ${o.event}: ${o.text}`).join('') +
      (step.score ? ` (score so far ${step.score.total})` : '');
    li.append(t, what, said);
    ol.appendChild(li);
  }
  const s = run.score;
  $('contest-score-now').hidden = !s;
  if (s) $('contest-score-now').textContent = `score so far: ${s.total} of ${s.full} points at ${s.time_s.toFixed(1)} s`;
}

// A "contest" log entry (station.js passes each one).
export function contestEvent(e) {
  $('contest-progress').textContent = e.text;
  const d = e.data || {};
  if (!d.event) {
    run.plan.push(e.text);  // before the run: the contest, level and budget
  } else if (d.event === 'look') {
    run.plan = run.plan.filter((p) => !p.startsWith('at the last look: ')).concat(`at the last look: ${e.text}`);
  } else if (d.event === 'done' || d.event === 'stopped') {
    run.plan.push(`${d.event === 'done' ? 'ended' : 'stopped'}: ${e.text}`);
  } else if (d.event === 'move') {
    run.steps.push({ t: d.t, what: e.text, outcomes: [], score: null });
  } else {
    let step = run.steps[run.steps.length - 1];
    // An outcome of the step before the look that checked it (landed, off target).
    if (!step) run.steps.push((step = { t: d.t, what: '(before the first move)', outcomes: [], score: null }));
    step.outcomes.push({ event: d.event, text: e.text });
    if (d.score) { step.score = d.score; run.score = d.score; }
  }
  renderTimeline();
}

function showScore(score) {
  if (!score) return;
  const lines = [`score: ${score.total} points` + (score.time_s !== undefined ? ` in ${score.time_s.toFixed(1)} s` : '')];
  for (const r of score.lines || []) lines.push(`  ${r.points >= 0 ? '+' : ''}${r.points}  ${r.rule}${r.detail ? ': ' + r.detail : ''}`);
  if (score.bonus_available) lines.push(`  +${score.bonus}  on-time bonus${score.bonus_detail ? ': ' + score.bonus_detail : ''}`);
  $('score').textContent = lines.join('\n');
}

// The contest job's end ("job" log entry's data).
export function contestEnded(d, station) {
  const r = d.result || {};
  run.active = false;
  $('contest-progress').textContent = d.ok ? `goal met in ${r.elapsed_s?.toFixed(1)} s` : `ended: ${r.why || d.error}`;
  showScore(r.score);
  station.score = r.score;
}

export function wireContest() {
  $('contest-start').addEventListener('click', () => {
    $('score').textContent = '';
    $('contest-progress').textContent = 'starting...';
    Object.assign(run, { active: true, plan: [], steps: [], score: null });
    renderTimeline();
    send($('contest-start'), 'contest', {
      name: $('contest-name').value,
      level: Number($('contest-level').value),
      budget: Number($('contest-budget').value) || 0,
    });
  });
}
