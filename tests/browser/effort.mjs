// Live effort: the Arm panel's effort column and the effort plot show each joint's current
// (XM430) or load (XL430) as the controller reports it (armlab-host --json state), in
// percent of the stall torque. The emulated servos report the torque their position loop
// asks for: 0 on the goal (the emulator's arm has no weight), growing with the following
// error during a move; the gripper, closed on nothing, stalls at its stop in PWM mode and
// reports its duty (about 35 %) for as long as it pushes: a steady reading to compare.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ctx, sleep, controllerState, ensureActive, clearJobs, job, setSliders, retryOnFault } from './helpers.mjs';

const column = () => ctx.page.evaluate(() => [...document.querySelectorAll('#joints tbody tr')].map((tr) =>
  ({ name: tr.cells[0].textContent, shown: Number(tr.querySelector('.e').textContent) })));

// During a jog of the waist: every state's waist effort as the page received it.
async function duringJog() {
  const { page } = ctx;
  await ensureActive('effort');
  const from = await page.evaluate(() => window.station.state.joints[0].commanded * 180 / Math.PI);
  await setSliders(from > 0 ? from - 60 : from + 60);
  await page.evaluate(() => {
    window.station.effortLog = [];
    window.station.listener = (s) => window.station.effortLog.push(100 * s.joints[0].effort);
  });
  await clearJobs();
  await page.click('#jog');
  const d = await job('jog', 30000);
  if (!d.ok) throw new Error(`the jog failed: ${JSON.stringify(d)}`);
  return page.evaluate(() => { window.station.listener = null; return window.station.effortLog; });
}

// Readings of the controller and the column, paired: each column read right after the
// controller's reading.
async function paired(n) {
  const out = [];
  for (let k = 0; k < n; ++k) {
    const c = controllerState().joints;
    out.push({ controller: c, shown: await column() });
    await sleep(150);
  }
  return out;
}

export function effortTests() {
  test('the effort column and plot show each joint\'s effort as the controller reports it', async () => {
    const { page } = ctx;
    const waist = await retryOnFault('effort', duringJog);
    const [lo, hi] = [Math.min(...waist), Math.max(...waist)];
    console.log(`waist effort [%] during a 60 deg jog, ${waist.length} states: ${lo.toFixed(2)} .. ${hi.toFixed(2)}`);
    assert.ok(Math.max(-lo, hi) > 0.2, `the waist's effort stayed within ${lo}..${hi} % during the jog`);
    // The gripper closed on nothing: it stalls at its stop, pushing.
    await page.click('#gripper-close');
    await page.waitForFunction(() => Math.abs(window.station.state.joints.find((j) => j.name === 'gripper').effort) > 0.05 && window.station.speed < 0.01,
      null, { timeout: 10000 });
    await sleep(500);
    const readings = await paired(5);
    const rows = readings[0].shown.map((r, i) => ({
      name: r.name,
      controller: readings.map((x) => 100 * x.controller[r.name].effort),
      shown: readings.map((x) => x.shown[i].shown),
    }));
    console.log(`effort [%] with the gripper closed, 5 readings (controller / column): ${rows.map((r) =>
      `${r.name} ${r.controller.map((v, k) => `${v.toFixed(2)}/${r.shown[k].toFixed(1)}`).join(' ')}`).join('; ')}`);
    const gripper = rows.find((r) => r.name === 'gripper');
    assert.ok(gripper.controller.every((v) => Math.abs(v) > 5), `the controller's gripper effort: ${gripper.controller}`);
    // The column shows what the controller reports, to the 0.1 % it shows.
    for (const r of rows)
      for (const [k, v] of r.controller.entries())
        assert.ok(Math.abs(r.shown[k] - v) <= 0.15, `${r.name}: shown ${r.shown[k]} %, the controller ${v.toFixed(3)} %`);
    // The plot holds the state events' efforts: its newest point per joint is the last state's.
    const plotted = await page.evaluate(() => ({ plot: window.station.plots.latestEffort(),
      state: window.station.state.joints.map((j) => 100 * j.effort),
      length: window.station.plots.effort.data[0].length }));
    console.log(`effort plot: ${plotted.length} points; newest [%] ${plotted.plot.map((v) => v.toFixed(2)).join(', ')}`);
    assert.ok(plotted.length > 50, `the effort plot holds ${plotted.length} points`);
    for (const [i, v] of plotted.plot.entries()) assert.ok(Math.abs(v - plotted.state[i]) < 0.5, `joint ${i}: plotted ${v}, state ${plotted.state[i]}`);
    await page.click('#gripper-open');
    await sleep(800);
  });
}
