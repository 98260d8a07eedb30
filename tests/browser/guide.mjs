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
// A note beside `selector`'s control, waited for.
async function noteBeside(selector) {
  const note = ctx.page.locator(`${selector} + .note`);
  await note.waitFor({ timeout: 5000 });
  return note.textContent();
}
// Waits for the job `name` to be running (the state events say so).
const running = (name) => ctx.page.waitForFunction((n) => window.station.state.job.running && window.station.state.job.name === n,
  name, { timeout: 10000, polling: 20 });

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
      await clearJobs();
      await page.click('#guide-home');
      await running('home');
      assert.equal(step(await guide(), 'home').state, 'running');
      await page.click('button[data-command="sleep"]');
      const sleep = await noteBeside('button[data-command="sleep"]');
      const homed = await job('home', 30000);
      if (!homed.ok) throw new Error(`home failed: ${JSON.stringify(homed)}`);
      await clearJobs();
      await page.click('button[data-command="sleep"]');
      await running('sleep');
      await page.click('#guide-home');
      const home = await noteBeside('#guide-home');
      const slept = await job('sleep', 30000);
      if (!slept.ok) throw new Error(`sleep failed: ${JSON.stringify(slept)}`);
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
