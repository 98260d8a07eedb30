// What the station's browser tests share: the cell, the browser's page (ctx, set by
// station.test.mjs's before()), the truth from the twin and the controller, and the steps
// an operator would take (clear a fault, reset the latch, move the sliders).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { source, build, hostExe } from './cell.mjs';

// {cell, dir, browser, page, url, hilControl}
export const ctx = {};
export const shots = process.env.ARMLAB_SCREENSHOTS || path.join(build, 'screenshots');
export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
export const deg = (r) => (r * 180) / Math.PI;
export const dist = (a, b) => Math.hypot(...a.map((v, i) => v - b[i]));

export const truth = () => JSON.parse(execFileSync(hostExe, ['--json', 'world', '--hil', ctx.hilControl]).toString());
// The controller's own state (armlab-host state, an observer): its emergency stop's latch.
export const controllerState = () => JSON.parse(execFileSync(hostExe, ['--json', '--controller', ctx.cell.controller, 'state']).toString());
export const truthTop = (b) => [b.centre_mm[0], b.centre_mm[1], b.centre_mm[2] + b.size_mm / 2];

// The twin's camera as its description has it (config/camera.yaml: a pinhole without
// distortion, posed by position, look_at and roll with the image's top toward world +y):
// where the ray through pixel (u, v) meets the plane z = `z` [mm].
export const cameraYaml = fs.readFileSync(path.join(source, 'config/camera.yaml'), 'utf8');
export const yamlNumbers = (key) => cameraYaml.match(new RegExp(`${key}:\\s*\\[([^\\]]*)\\]`))[1].split(',').map(Number);
export const yamlNumber = (key) => Number(cameraYaml.match(new RegExp(`\\b${key}:\\s*(-?[0-9.]+)`))[1]);
export const camera = {
  fx: yamlNumber('fx'), fy: yamlNumber('fy'), cx: yamlNumber('cx'), cy: yamlNumber('cy'),
  position: yamlNumbers('position').map((v) => v * 1000), lookAt: yamlNumbers('look_at').map((v) => v * 1000),
  roll: yamlNumber('roll'),
};
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const unit = (a) => { const n = Math.hypot(...a); return a.map((v) => v / n); };
export function pixelOnPlane(u, v, z) {
  const zc = unit(camera.lookAt.map((l, i) => l - camera.position[i]));
  const xc = unit(cross(zc, [0, 1, 0]));
  const yc = cross(zc, xc);
  const [c, s] = [Math.cos(camera.roll), Math.sin(camera.roll)];
  const xr = xc.map((x, i) => c * x + s * yc[i]);   // the columns of R * Rz(roll)
  const yr = xc.map((x, i) => -s * x + c * yc[i]);
  const a = (u - camera.cx) / camera.fx, b = (v - camera.cy) / camera.fy;
  const ray = [0, 1, 2].map((i) => a * xr[i] + b * yr[i] + zc[i]);
  const t = (z - camera.position[2]) / ray[2];
  return camera.position.map((p, i) => p + t * ray[i]);
}
export const job = async (name, timeoutMs) => {
  await ctx.page.waitForFunction((n) => window.station.jobs.some((j) => j.name === n), name, { timeout: timeoutMs, polling: 200 });
  return ctx.page.evaluate((n) => window.station.jobs.filter((j) => j.name === n).pop(), name);
};
export const clearJobs = () => ctx.page.evaluate(() => { window.station.jobs.length = 0; });
export async function api(p) {
  const r = await fetch(ctx.url + p.replace(/^\//, ''));
  return r.json();
}
// The client point over image pixel `p` of view canvas `id`.
export async function clientPoint(id, p) {
  const box = await ctx.page.locator(`#${id}`).boundingBox();
  const size = await ctx.page.evaluate((i) => window.station.viewSize(i.replace('view-', '')), id);
  return [box.x + ((p[0] + 0.5) * box.width) / size[0], box.y + ((p[1] + 0.5) * box.height) / size[1]];
}
// The emulated bus under a loaded machine can leave the controller in FAULT ("no answer for
// 25 cycles", issue 11's artefact): as an operator would, press Clear fault, and say so.
export async function ensureActive(what) {
  const st = await ctx.page.evaluate(() => window.station.state.status);
  if (st.lifecycle !== 'FAULT') return 0;
  console.log(`${what}: the controller was in FAULT (${st.fault}); pressing Clear fault`);
  for (let i = 0; i < 10; ++i) {
    await ctx.page.click('button[data-command="clear-fault"]');
    try {
      await ctx.page.waitForFunction(() => window.station.state.status.lifecycle !== 'FAULT', null, { timeout: 2000 });
      return 1;
    } catch (e) {
      // the bus not answering yet: press again
    }
  }
  throw new Error(`${what}: the controller stayed in FAULT after ten presses of Clear fault`);
}
// The controller latches an emergency stop: press the header's Reset emergency stop, as an
// operator would, and wait for the controller's state to say it is clear.
export async function resetLatch(what) {
  if (!(await ctx.page.evaluate(() => window.station.state.status.estop_latched))) return;
  await ctx.page.click('#latch-reset');
  try {
    await ctx.page.waitForFunction(() => !window.station.state.status.estop_latched, null, { timeout: 5000 });
  } catch (e) {
    const note = await ctx.page.locator('#latch .note').allTextContents();
    throw new Error(`${what}: the latch stayed after Reset emergency stop (${note.join('; ') || 'no refusal shown'})`);
  }
}
// The jog sliders: the waist to `waist` [deg], the other joints where they are commanded.
export const setSliders = (waist) => ctx.page.evaluate((t) => {
  const s = document.querySelector('input.jog[data-joint="0"]');
  s.value = t;
  s.dispatchEvent(new Event('input'));
  for (const o of document.querySelectorAll('input.jog')) if (o !== s && o.dataset.joint !== '0') {
    const q = window.station.state.joints[Number(o.dataset.joint)].commanded;
    o.value = (q * 180 / Math.PI).toFixed(1);
  }
}, waist);
// Runs `step` again (at most twice) when the emulated bus's FAULT got in its way, or when a
// loaded machine delivered a press only after the move it was to stop had ended.
export const faulty = (text) => /FAULT|bus stopped answering|ended before the press/.test(text);
export async function retryOnFault(what, step) {
  for (let attempt = 0; ; ++attempt) {
    try {
      return await step();
    } catch (e) {
      if (attempt >= 2 || !faulty(e.message)) throw e;
      console.log(`${what}: interrupted by a FAULT of the emulated bus (${e.message.slice(0, 120)}); again`);
      await ctx.page.waitForFunction(() => !window.station.state.status.moving, null, { timeout: 10000 });
      await ensureActive(what);
    }
  }
}
export async function shot(name) {
  fs.mkdirSync(shots, { recursive: true });
  // From the top: a full-page capture of a scrolled page draws the sticky header where the
  // view was, over the panels.
  await ctx.page.evaluate(() => window.scrollTo(0, 0));
  await ctx.page.screenshot({ path: path.join(shots, `${name}.png`), fullPage: true });
}
