// The contest's timeline against the job's own report: a step per move with its outcome,
// as many places checked (landed or off target) as the job counts moves, its misses and
// blocks given up, and the score so far after the last place equal to the final score's
// points (the board as it ended).
import assert from 'node:assert/strict';
import { ctx, dist } from './helpers.mjs';

export async function timelineCheck(done) {
  const { page } = ctx;
  const r = done.result;
  const shown = await page.evaluate(() => ({
    run: window.station.contest,
    items: [...document.querySelectorAll('#timeline li')].map((li) => ({ outcome: li.dataset.outcome, text: li.textContent })),
    plan: document.getElementById('contest-plan').textContent,
    now: document.getElementById('contest-score-now').textContent,
  }));
  const count = (o) => shown.items.filter((i) => i.outcome === o).length;
  const events = (e) => shown.run.steps.reduce((n, s) => n + s.outcomes.filter((o) => o.event === e).length, 0);
  console.log(`timeline: plan "${shown.plan}"; ${shown.items.length} steps:\n  ${shown.items.map((i) => i.text).join('\n  ')}\n  ${shown.now}`);
  console.log(`the job: ${r.moves} moves, ${r.misses} misses, ${r.off_target} off target, ${r.given_up} given up; ` +
    `score ${r.score.total} (${r.score.points} points + ${r.score.bonus} bonus)`);
  assert.equal(shown.items.length, shown.run.steps.length);
  assert.ok(shown.items.length >= r.moves, `${shown.items.length} steps for ${r.moves} moves`);
  assert.equal(count('landed') + count('off target'), r.moves, 'places checked against the job\'s moves');
  assert.equal(count('off target'), r.off_target);
  assert.equal(events('miss'), r.misses);
  assert.equal(events('give-up'), r.given_up);
  assert.match(shown.plan, /pick-n-sort level 1: time budget \d+ s/);
  assert.ok(shown.plan.includes(`: ${r.why}`), `the plan does not end with the job's why ("${r.why}")`);
  // The score so far as the twin had it after the last place: the final board's points.
  const last = shown.run.score;
  assert.ok(last, 'no score so far was shown');
  assert.equal(last.points, r.score.points, `score so far ${JSON.stringify(last)}, final ${JSON.stringify(r.score).slice(0, 200)}`);
  assert.equal(shown.now, `score so far: ${last.total} of ${last.full} points at ${last.time_s.toFixed(1)} s`);
}

// The 3D view's first planned move of a contest (it is shown from before the start): its
// pick and place [mm]; the 3D view is then hidden again.
export async function firstPlanned() {
  const { page } = ctx;
  try {
    await page.waitForFunction(() => window.station.view3d && window.station.view3d.planned && window.station.view3d.planned.pick_mm,
      null, { timeout: 60000, polling: 50 });
    return await page.evaluate(() => window.station.view3d.planned);
  } finally {
    await page.uncheck('#show-3d');
  }
}

// The planned move against the twin: it takes a block of its colour from where one stood
// before the run, and that block ends where the plan put it.
export function planCheck(planned, before, after) {
  const colour = planned.what.split(' ')[0];
  const taken = before.blocks.filter((b) => b.colour === colour)
    .map((b) => ({ b, d: dist(b.centre_mm.slice(0, 2), planned.pick_mm.slice(0, 2)) })).sort((a, b) => a.d - b.d)[0];
  const ended = after.blocks.find((b) => b.id === taken.b.id);
  const off = dist(ended.centre_mm.slice(0, 2), planned.place_mm);
  console.log(`3D view's first planned move "${planned.what}": pick (${planned.pick_mm.map((v) => v.toFixed(1)).join(', ')}) mm, ` +
    `${taken.d.toFixed(1)} mm from the twin's ${colour} block ${taken.b.id}; place (${planned.place_mm.join(', ')}) mm, ` +
    `where it ended ${off.toFixed(1)} mm away`);
  assert.ok(taken.d < 10, `the planned pick is ${taken.d.toFixed(1)} mm from the nearest ${colour} block`);
  assert.ok(off < 10, `the ${colour} block ended ${off.toFixed(1)} mm from the planned place`);
}
