// The first-run guide: what it shows as the cell starts, and after torque on, home and
// calibrate pressed from it, against the controller's own state (armlab-host state) and the
// jobs' results; and the refusal of a command sent while a job runs, said beside its button.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ctx, controllerState, job, clearJobs, ensureActive, retryOnFault } from './helpers.mjs';

const guide = () => ctx.page.evaluate(() => [...document.querySelectorAll('#guide li')].map((li) =>
  ({ step: li.dataset.step, state: li.dataset.state, text: li.querySelector('.step-text').textContent })));
const show = (g) => g.map((x) => `${x.step} ${x.state} ("${x.text}")`).join('; ');
const step = (g, name) => g.find((x) => x.step === name);
// Waits until the guide's step `name` is in `state`; its text then.
async function waitStep(name, state, timeout = 10000) {
  try {
    await ctx.page.waitForFunction(([n, s]) => document.querySelector(`#guide li[data-step="${n}"]`).dataset.state === s,
      [name, state], { timeout });
  } catch (e) {
    throw new Error(`the guide's ${name} step is not ${state}: ${show(await guide())}`);
  }
  return step(await guide(), name).text;
}
// Presses `busySelector` (starting the job `busy`) and, as soon as the station says that job
// runs (GET /api/job, asked from the page: no round trip through the test), `selector`,
// expecting the refusal beside it: its words. On a loaded machine `busy` can still end
// before the press arrives, and then `name` runs instead: that try is said to have ended
// before the press (retryOnFault tries again).
async function refusedDuring(busySelector, busy, selector, name) {
  const { page } = ctx;
  const pressed = await page.evaluate(async ([b, n, p]) => {
    document.querySelector(b).click();
    for (let i = 0; i < 1000; ++i) {
      const j = await (await fetch('/api/job', { cache: 'no-store' })).json();
      if (j.running && j.name === n) { document.querySelector(p).click(); return true; }
      await new Promise((r) => setTimeout(r, 5));
    }
    return false;
  }, [busySelector, busy, selector]);
  if (!pressed) throw new Error(`${busy} did not start`);
  await page.waitForFunction(([sel, n]) => document.querySelector(`${sel} + .note`) ||
    window.station.jobs.some((j) => j.name === n) || (window.station.state.job.running && window.station.state.job.name === n),
  [selector, name], { timeout: 10000, polling: 20 });
  const note = page.locator(`${selector} + .note`);
  const said = (await note.count()) ? await note.textContent() : null;
  const done = await job(busy, 30000);
  if (!said) {
    await job(name, 30000);
    throw new Error(`${name} ran: ${busy} ended before the press reached the station`);
  }
  if (!done.ok) throw new Error(`${busy} failed: ${JSON.stringify(done)}`);
  return said;
}

// The arm at its sleep pose (where it starts), so that Home takes long enough to press
// Sleep during it: Sleep first when a try before left it elsewhere.
async function atSleepPose() {
  const { page } = ctx;
  const away = await page.evaluate(() => window.station.state.joints.slice(0, 5)
    .some((j, i) => Math.abs(j.position - window.station.info.sleep[i]) > 0.05));
  if (!away) return;
  await clearJobs();
  await page.click('button[data-command="sleep"]');
  const d = await job('sleep', 30000);
  if (!d.ok) throw new Error(`sleep failed: ${JSON.stringify(d)}`);
}

async function atStart() {
  const { page } = ctx;
  await page.waitForFunction(() => document.querySelector('#guide li[data-step="torque"]').dataset.state, null, { timeout: 10000 });
  const st = controllerState();
  const camera = await page.evaluate(() => window.station.state.camera);
  const g = await guide();
  console.log(`guide as the cell started (controller ${st.lifecycle}, camera calibrated ${camera.calibrated}): ${show(g)}`);
  if (st.lifecycle === 'TORQUE_OFF') {
    assert.equal(step(g, 'torque').state, 'next', show(g));
    assert.match(step(g, 'torque').text, /TORQUE_OFF/);
    assert.equal(step(g, 'home').state, 'waiting', show(g));
  } else {
    assert.equal(st.lifecycle, 'ACTIVE', `the controller started ${st.lifecycle}`);
    assert.equal(step(g, 'torque').state, 'done', show(g));
  }
  // Calibrated from the first frame's tags, or not: as the station's state says.
  assert.equal(step(g, 'calibrate').state === 'done', camera.calibrated, show(g));
  assert.equal(step(g, 'tasks').state, 'waiting', show(g));
}

export function guideTests() {
  test('the first-run guide says what the cell needs next, and follows torque on, home and calibrate', async () => {
    const { page } = ctx;
    await atStart();
    // Torque on from the guide: the controller goes ACTIVE, the guide's next step is Home.
    await retryOnFault('guide: torque on', async () => {
      await ensureActive('guide: torque on');
      await page.click('#guide-torque');
      await waitStep('torque', 'done');
    });
    assert.equal(controllerState().lifecycle, 'ACTIVE');
    assert.equal(await waitStep('home', 'next'), 'move the arm to its home pose (every joint at 0) before any task');

    // The arm starts at its sleep pose. The guide's Home, and Sleep while it runs: refused
    // (409) in words beside Sleep. Then Sleep, and the guide's Home while it runs: refused
    // beside the guide's button; then Home again, which runs and clears that note.
    const refusals = await retryOnFault('guide: home', async () => {
      await ensureActive('guide: home');
      await atSleepPose();
      await clearJobs();
      const sleep = await refusedDuring('#guide-home', 'home', 'button[data-command="sleep"]', 'sleep');
      await clearJobs();
      const home = await refusedDuring('button[data-command="sleep"]', 'sleep', '#guide-home', 'home');
      await clearJobs();
      await page.click('#guide-home');
      const again = await job('home', 30000);
      if (!again.ok) throw new Error(`home failed: ${JSON.stringify(again)}`);
      return { home, sleep };
    });
    console.log(`Home during Sleep: "${refusals.home}"; Sleep during Home: "${refusals.sleep}"`);
    assert.match(refusals.home, /^Refused: busy: sleep is running.*try again when sleep has ended/);
    assert.match(refusals.sleep, /^Refused: busy: home is running.*try again when home has ended/);
    assert.equal(await page.locator('#guide-home + .note').count(), 0, 'the refusal stayed beside the guide\'s Home after it ran');
    await waitStep('home', 'done');
    const at = controllerState();
    const arm = Object.entries(at.joints).slice(0, 5);
    console.log(`after Home: ${arm.map(([n, j]) => `${n} ${j.position.toFixed(4)}`).join(', ')} rad`);
    for (const [n, j] of arm) assert.ok(Math.abs(j.position) < 0.02, `${n} is at ${j.position} rad after Home`);
    assert.equal(await page.evaluate(() => window.station.state.job.homed), true);

    // Calibrate from the guide: the step shows the job's own figures, and the tasks are ready.
    const cal = await retryOnFault('guide: calibrate', async () => {
      await ensureActive('guide: calibrate');
      await clearJobs();
      await page.click('#guide-calibrate');
      await waitStep('calibrate', 'running');
      const d = await job('calibrate', 90000);
      if (!d.ok) throw new Error(`calibrate failed: ${JSON.stringify(d)}`);
      return d.result;
    });
    const text = await waitStep('calibrate', 'done');
    console.log(`after Calibrate (${cal.reprojection_rms_px.toFixed(3)} px over tags ${cal.tags_used}): "${text}"`);
    assert.equal(text, `calibrated: ${cal.reprojection_rms_px.toFixed(2)} px RMS over tags ${cal.tags_used.join(', ')}`);
    assert.match(await waitStep('tasks', 'next'), /^ready: /);
    assert.equal(await page.locator('#guide-summary').textContent(), 'the cell is ready');
  });
}
