// The control station in a real browser: Debian's Chromium, headless, driven by
// playwright-core, against a complete emulated cell (armlab-hil with its twin and camera,
// armlab-controller, armlab-host station), each on an ephemeral port in a temporary folder.
//
// node --test tests/browser/station.test.mjs, with ARMLAB_BUILD (the build folder),
// ARMLAB_SOURCE (the source tree) and ARMLAB_SCREENSHOTS (where the screenshots go).
// The truth each test checks against comes from the twin (armlab-host world --json), not
// from the station.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { config, hilExe, controllerExe, hostExe, start, stopProcess, startCell, launchBrowser } from './cell.mjs';
import { ctx, sleep, deg, dist, truth, controllerState, truthTop, pixelOnPlane, job, clearJobs, api, clientPoint, ensureActive,
  resetLatch, setSliders, faulty, retryOnFault, shot } from './helpers.mjs';
import { guideTests } from './guide.mjs';
import { layoutTests } from './layout.mjs';
import { effortTests } from './effort.mjs';
import { twinTests, teachRefusalTest } from './twin.mjs';
import { firstPlanned, planCheck, timelineCheck } from './timeline.mjs';
import { view3dTests } from './view3d.mjs';

let cell, dir, browser, page, url, hilControl;


describe('the station in Chromium', () => {
  before(async () => {
    cell = await startCell({ fps: Number(process.env.ARMLAB_FPS || 15) });
    ({ dir, url, hilControl } = cell);
    browser = await launchBrowser();
    page = await browser.newPage({ viewport: { width: 1600, height: 1200 } });
    Object.assign(ctx, { cell, dir, browser, page, url, hilControl });
    page.on('pageerror', (e) => console.log(`page error: ${e.message}`));
    await page.goto(url);
    await page.waitForFunction(() => window.station && window.station.ready, null, { timeout: 10000 });
  });

  after(async () => {
    if (browser) await browser.close();
    if (cell) await cell.stop();
  });

  test('the page loads and its video updates', async () => {
    await page.waitForFunction(() => (window.station.stats.frames.colour || 0) >= 2, null, { timeout: 15000 });
    const grab = () => page.evaluate(() => document.getElementById('view-colour').toDataURL('image/jpeg', 0.9));
    const first = await grab();
    const index0 = await page.evaluate(() => window.station.stats.lastIndex.colour);
    await page.waitForFunction((i) => window.station.stats.lastIndex.colour > i, index0, { timeout: 10000 });
    const second = await grab();
    assert.notEqual(first, second, 'two frames of the colour view are the same picture');
    await sleep(3000);
    const s = await page.evaluate(() => ({ fps: window.station.stats.fps, states: window.station.stats.stateRate,
      lagP50: window.station.stats.lagP50, lagMax: window.station.stats.lagMax }));
    console.log(`page: colour ${s.fps.colour?.toFixed(1)} fps, depth ${s.fps.depth?.toFixed(1)} fps, ` +
      `${s.states} states/s, event lag p50 ${s.lagP50?.toFixed(1)} ms, max ${s.lagMax?.toFixed(1)} ms`);
    assert.ok(s.states > 0, `no state events in a second: ${JSON.stringify(s)}`);
    await page.check('input[data-view="birdseye"]');
    await page.waitForFunction(() => (window.station.stats.frames.birdseye || 0) >= 1, null, { timeout: 10000 });
    await shot('station-loaded');
    // The moves from here on watch the colour view alone: fewer frames to encode and draw.
    await page.uncheck('input[data-view="depth"]');
    await page.uncheck('input[data-view="birdseye"]');
  });

  // The first-run guide (torque on, home, calibrate) while the cell is as it started; the
  // arm's effort while it holds; the layout at laptop and desktop sizes; the 3D view.
  guideTests();
  effortTests();
  layoutTests();
  view3dTests();

  test('hovering a block top shows its world coordinates within 3 mm of the twin', async () => {
    await page.waitForFunction(() => window.station.overlay.blocks.some((b) => !b.distractor && b.pixel),
      null, { timeout: 15000 });
    const blocks = (await page.evaluate(() => window.station.overlay.blocks)).filter((b) => !b.distractor && b.pixel);
    const world = truth();
    let checked = 0;
    for (const b of blocks) {
      const [x, y] = await clientPoint('view-colour', b.pixel);
      await page.evaluate(() => { window.station.hover = null; });
      await page.mouse.move(x, y);
      await page.waitForFunction((p) => window.station.hover && Math.abs(window.station.hover.u - p[0]) < 3 &&
        Math.abs(window.station.hover.v - p[1]) < 3, b.pixel, { timeout: 5000 });
      const hover = await page.evaluate(() => window.station.hover);
      const shown = hover.world_mm;
      const text = await page.locator('#hover').textContent();
      // The truth under the hovered pixel: its ray through the twin's camera onto the top of
      // the twin's block there.
      const under = world.blocks.map((t) => ({ t, p: pixelOnPlane(hover.u, hover.v, truthTop(t)[2]) }))
        .filter(({ t, p }) => dist(p.slice(0, 2), t.centre_mm.slice(0, 2)) < t.size_mm / 2)
        .sort((a, c) => c.t.centre_mm[2] - a.t.centre_mm[2])[0];
      assert.ok(under, `no block of the twin under pixel (${hover.u}, ${hover.v}) where the ${b.colour} block was detected`);
      const error = dist(under.p, shown);
      console.log(`hover ${b.colour} ${b.size} at pixel (${hover.u}, ${hover.v}): shown (${shown.join(', ')}) mm, ` +
        `the twin (${under.p.map((v) => v.toFixed(1)).join(', ')}) mm: ${error.toFixed(2)} mm; "${text}"`);
      assert.ok(error < 3, `hover over the ${b.colour} block: ${error.toFixed(2)} mm from the twin's truth`);
      assert.match(text, /world \(/);
      checked += 1;
    }
    assert.ok(checked >= 1);
  });

  test('a click on a block and one on a free spot move that block there in the twin', async () => {
    const world = truth();
    const blocks = (await page.evaluate(() => window.station.overlay.blocks)).filter((b) => !b.distractor && b.pixel);
    const b = blocks[0];
    const moving = world.blocks.map((t) => ({ t, d: dist(t.centre_mm.slice(0, 2), b.top_mm.slice(0, 2)) }))
      .sort((a, c) => a.d - c.d)[0].t;
    // A free spot on the board within reach: 80 mm from every block.
    let spot = null;
    const [w, h] = await page.evaluate(() => window.station.viewSize('colour'));
    const candidates = [];
    for (let fy = 0.3; fy <= 0.8; fy += 0.05) for (let fx = 0.25; fx <= 0.75; fx += 0.05) candidates.push([Math.round(fx * w), Math.round(fy * h)]);
    for (const [u, v] of candidates) {
      const p = await api(`/api/pixel?view=colour&u=${u}&v=${v}`);
      if (!p.world_mm || Math.abs(p.world_mm[2]) > 3) continue;
      const w = p.world_mm;
      const r = Math.hypot(w[0], w[1]);
      if (r < 150 || r > 300 || w[1] < 50) continue;
      if (world.blocks.every((t) => dist(t.centre_mm.slice(0, 2), w.slice(0, 2)) > 80)) { spot = { u, v, w }; break; }
    }
    assert.ok(spot, 'no free spot found to drop on');
    const done = await retryOnFault('click', async () => {
      await ensureActive('click');
      await clearJobs();
      await page.click('#click-mode');
      const [gx, gy] = await clientPoint('view-colour', b.pixel);
      await page.mouse.click(gx, gy);
      const [dx, dy] = await clientPoint('view-colour', [spot.u, spot.v]);
      await page.mouse.click(dx, dy);
      const d = await job('click', 120000);
      console.log(`click: ${JSON.stringify(d.result || d.error)}`);
      if (!d.ok) throw new Error(`the click job failed: ${JSON.stringify(d)}`);
      return d;
    });
    const moved = truth().blocks.find((t) => t.id === moving.id);
    const off = dist(moved.centre_mm.slice(0, 2), spot.w.slice(0, 2));
    console.log(`click: the ${moving.colour} block is at (${moved.centre_mm.map((v) => v.toFixed(1)).join(', ')}) mm, ${off.toFixed(1)} mm from the clicked point`);
    assert.ok(off < 10, `the block landed ${off.toFixed(1)} mm from the clicked point`);
    assert.equal(moved.level, 0);
    await shot('station-after-click');
  });

  test('the emergency stop brings the arm to rest within 100 ms of the click', async () => {
    const latencies = [];
    const seen = [];
    for (let k = 0; k < 10; ++k) {
      await page.fill('#move-time', '0');
      const latency = await retryOnFault(`press ${k}`, async () => {
        await resetLatch(`press ${k}`);  // the previous press's
        await ensureActive(`press ${k}`);
        // The waist to the far side of where it is, the other joints where they are.
        const target = (await page.evaluate(() => window.station.state.joints[0].commanded)) > 0 ? -60 : 60;
        await setSliders(target);

        await clearJobs();
        await page.click('#jog');
        try {
          await page.waitForFunction(() => window.station.speed > 0.5, null, { timeout: 10000, polling: 5 });
        } catch (e) {
          const seen = await page.evaluate(() => ({ status: window.station.state.status, jobs: window.station.jobs }));
          throw new Error(`press ${k}: the jog did not start: ${JSON.stringify(seen)}`);
        }
        await page.click('#estop');
        await page.waitForFunction(() => window.station.estop.latencyMs !== null, null, { timeout: 5000, polling: 5 });
        const l = await page.evaluate(() => ({ rest: window.station.estop.latencyMs, seen: window.station.estop.seenMs }));
        const jog = await job('jog', 10000);
        if (faulty(JSON.stringify(jog))) throw new Error(`press ${k}: ${JSON.stringify(jog)}`);
        if (jog.ok === true) throw new Error(`press ${k}: the jog ended before the press reached it (${jog.seconds?.toFixed(2)} s)`);
        // At rest in the first state after the press: the move was ending as the press came.
        if (l.rest <= 0) throw new Error(`press ${k}: the arm was at rest as the press came (the move ended before the press, ${l.seen} ms)`);
        return { ...l, jog };
      });
      latencies.push(latency.rest);
      seen.push(latency.seen);
      // The log says the jog was stopped (what the person asked for), not that it failed.
      assert.ok(latency.jog.ok === false && latency.jog.stopped === true,
        `press ${k}: the jog's end is not marked stopped: ${JSON.stringify(latency.jog).slice(0, 300)}`);
      await sleep(300);
    }
    const sorted = [...latencies].sort((a, b) => a - b);
    const seenSorted = [...seen].sort((a, b) => a - b);
    const list = (v) => v.map((x) => x.toFixed(1)).join(', ');
    console.log(`emergency stop, click to rest (the reading after which no arm joint moved faster than 0.02 rad/s) over 10 presses: ` +
      `median ${sorted[5].toFixed(1)} ms, worst ${sorted[9].toFixed(1)} ms; all: ${list(latencies)}`);
    console.log(`  click to the page seeing it: median ${seenSorted[5].toFixed(1)} ms, worst ${seenSorted[9].toFixed(1)} ms; all: ${list(seen)}`);
    // Every press within 100 ms, measured from the joint stream: the click on the page's
    // clock to the reading in which the arm was at rest, the stream's clock moved onto the
    // page's (station.js). The delivery of that state to the page is the second figure.
    assert.ok(sorted[9] < 100, `the slowest stop took ${sorted[9].toFixed(1)} ms (all: ${list(latencies)})`);
    for (const [i, v] of latencies.entries()) assert.ok(v > 0 && v <= seen[i], `press ${i}: rest at ${v.toFixed(1)} ms, seen at ${seen[i].toFixed(1)} ms`);
    await shot('station-after-estop');
  });

  test('the emergency stop latches: the header says so, a move is refused naming the latch, and after the reset a move runs', async () => {
    // The last press of the test before left the controller latched.
    await page.waitForFunction(() => window.station.state.status.estop_latched, null, { timeout: 5000 });
    const latched = controllerState();
    assert.equal(latched.estop_latched, true, `the controller's state: ${JSON.stringify(latched).slice(0, 300)}`);
    assert.match(latched.estop_reason, /emergency stop from 'armlab-host station/);
    assert.ok(await page.locator('#latch').isVisible(), 'no latch banner in the header');
    const banner = await page.locator('#latch-text').textContent();
    console.log(`latch banner: "${banner}${await page.locator('#latch-when').textContent()}"`);
    assert.equal(banner, `EMERGENCY STOP (latched): ${latched.estop_reason}`);
    // Across the whole header: as wide as the header less its padding.
    const [box, header] = [await page.locator('#latch').boundingBox(), await page.locator('header').boundingBox()];
    assert.ok(box.width > header.width - 40, `the banner is ${box.width} px wide in a header of ${header.width} px`);

    // A move sent during the latch: the page sends it, the controller refuses it, and the
    // page says why next to the button that sent it. Nothing moves.
    const before = await page.evaluate(() => window.station.state.joints.map((j) => j.commanded));
    const target = deg(before[0]) > 0 ? deg(before[0]) - 30 : deg(before[0]) + 30;
    await setSliders(target);
    await clearJobs();
    await page.click('#jog');
    const refused = await job('jog', 10000);
    assert.equal(refused.ok, false, `the jog ran during the latch: ${JSON.stringify(refused)}`);
    assert.notEqual(refused.stopped, true, 'the refused jog is marked stopped, not refused');
    const note = page.locator('.note[data-for="jog"]');
    await note.waitFor({ timeout: 5000 });
    const said = await note.textContent();
    console.log(`during the latch, Move to the sliders: "${said}"`);
    assert.match(said, /emergency stop is latched/);
    assert.match(said, /Reset emergency stop/);
    // A command that answers at once is refused at once, its note beside its own button.
    await page.click('#torque-on');
    const torque = page.locator('.note[data-for="torque-on"]');
    await torque.waitFor({ timeout: 5000 });
    console.log(`during the latch, Torque on: "${await torque.textContent()}"`);
    assert.match(await torque.textContent(), /^Refused: .*emergency stop is latched/);
    await sleep(500);
    const held = await page.evaluate(() => window.station.state.joints.map((j) => j.commanded));
    assert.ok(held.every((q, i) => Math.abs(q - before[i]) < 1e-6), `the arm moved during the latch: ${before} -> ${held}`);
    await shot('station-latched');

    // The reset from the banner's button: the banner goes, the controller is clear, and the
    // same move runs.
    await resetLatch('reset');
    await page.locator('#latch').waitFor({ state: 'hidden', timeout: 5000 });
    assert.equal(controllerState().estop_latched, false);
    assert.ok(await page.evaluate(() => !document.querySelector('header').classList.contains('latched')));
    const ran = await retryOnFault('after the reset', async () => {
      await ensureActive('after the reset');
      await clearJobs();
      await page.click('#jog');
      const d = await job('jog', 30000);
      if (!d.ok) throw new Error(`the jog after the reset failed: ${JSON.stringify(d)}`);
      return d;
    });
    assert.equal(await note.count(), 0, 'the refusal stayed beside Move to the sliders after the jog ran');
    const reached = await page.evaluate(() => window.station.state.joints[0].commanded);
    console.log(`after the reset the jog ran: waist ${deg(reached).toFixed(1)} deg (asked ${target.toFixed(1)}), ${ran.seconds.toFixed(2)} s`);
    assert.ok(Math.abs(deg(reached) - target) < 0.6, `the waist is at ${deg(reached)} deg, asked ${target} deg`);
  });

  teachRefusalTest();

  test('teach and repeat through the buttons', async () => {
    await ensureActive('teach');
    await clearJobs();
    await page.click('#teach-start');
    await page.waitForFunction(() => window.station.state.status.lifecycle === 'TORQUE_OFF', null, { timeout: 5000 });
    const poses = [{ waist: 0.5, shoulder: -0.3, elbow: 0.2 }, { waist: -0.4, shoulder: 0.1, elbow: -0.2 }, { waist: 0.1, shoulder: -0.5, elbow: 0.5 }];
    const taught = [];
    for (const [i, pose] of poses.entries()) {
      for (const [joint, q] of Object.entries(pose)) {
        await page.selectOption('#twin-joint', joint);
        await page.evaluate((d) => { const s = document.getElementById('twin-angle'); s.value = d; s.dispatchEvent(new Event('input')); }, (q * 180) / Math.PI);
        await page.click('#twin-back-drive');
      }
      await page.waitForFunction((p) => Object.entries(p).every(([n, q]) => {
        const j = window.station.state.joints.find((x) => x.name === n);
        return Math.abs(j.position - Math.round(q * 180 / Math.PI) * Math.PI / 180) < 0.01 && window.station.speed < 0.01;
      }), pose, { timeout: 10000 });
      await page.click('#teach-waypoint');
      await page.waitForFunction((n) => document.querySelectorAll('#teach-steps li').length === n, i + 1 + (i > 0 ? 1 : 0), { timeout: 5000 });
      taught.push(await page.evaluate(() => window.station.state.joints.slice(0, 5).map((j) => j.position)));
      if (i === 0) {
        await page.click('#teach-close');
        await page.waitForFunction(() => document.querySelectorAll('#teach-steps li').length === 2, null, { timeout: 5000 });
      }
    }
    await page.fill('#teach-name', 'station-test');
    await page.click('#teach-save');
    await page.waitForFunction(() => [...document.querySelectorAll('#log li')].some((l) => /saved 4 steps/.test(l.textContent)), null, { timeout: 5000 });
    assert.ok(fs.existsSync(path.join(dir, 'station-test.yaml')), 'the recording was not saved');
    // Watch every state during the repeat for the nearest approach to each taught pose.
    await page.evaluate((t) => {
      window.station.nearest = t.map(() => Infinity);
      window.station.listener = (s) => t.forEach((w, i) => {
        const d = Math.max(...w.map((q, j) => Math.abs(q - s.joints[j].position)));
        window.station.nearest[i] = Math.min(window.station.nearest[i], d);
      });
    }, taught);
    await page.fill('#teach-cycles', '2');
    const done = await retryOnFault('repeat', async () => {
      await ensureActive('repeat');
      await clearJobs();
      await page.click('#teach-repeat');
      const d = await job('teach-repeat', 90000);
      if (!d.ok) throw new Error(`repeat failed: ${JSON.stringify(d)}`);
      return d;
    });
    const nearest = await page.evaluate(() => window.station.nearest);
    console.log(`repeat: 2 cycles, ${done.result.moves} moves; nearest approach to each taught pose [rad]: ${nearest.map((v) => v.toFixed(4)).join(', ')}`);
    for (const [i, d] of nearest.entries()) assert.ok(d < 0.01, `waypoint ${i} was missed by ${d} rad`);
    await shot('station-after-repeat');
  });

  test('bad commands are refused naming the value and the rule, and move nothing', async () => {
    const before = await page.evaluate(() => window.station.state.joints.map((j) => j.commanded));
    const post = async (name, body, raw) => {
      const r = await fetch(`${url}api/command/${name}`, { method: 'POST', headers: { 'Content-Type': 'application/json' },
        body: raw ?? JSON.stringify(body) });
      return { status: r.status, body: await r.json() };
    };
    const cases = [
      [await post('jog', { joints: [0, 0, 0, 0] }), 400, /jog: give joints: 5 angles/],
      [await post('jog', { joints: [0, 0, 0, 0, 9] }), 400, /wrist_rotate/],
      [await post('jog', { joints: [0, 0, 0, 0, 0], seconds: -1 }), 400, /seconds: -1 is outside/],
      [await post('contest', { name: 'pick-n-fly' }), 400, /pick-n-fly/],
      [await post('contest', { name: 'to-the-sky', level: 2 }), 400, /level/],
      [await post('click', { grab: [1, 'a'] }), 400, /grab: give \[u, v\]/],
      [await post('reboot', { id: 99 }), 400, /servo 99 is not on the arm/],
      [await post('jog', null, 'not json'), 400, /not a JSON object/],
      [await post('fly', {}), 404, /'fly' is not known/],
    ];
    for (const [answer, status, rule] of cases) {
      assert.equal(answer.status, status, JSON.stringify(answer));
      assert.match(answer.body.error, rule);
    }
    const wide = await fetch(`${url}api/frame/colour.jpg?width=wide`);
    assert.equal(wide.status, 400);
    assert.match((await wide.json()).error, /width: 'wide' is not a width in pixels/);
    // A frame as wide as asked (in steps of 16 px), its scale to the full 1280 px image.
    const small = await fetch(`${url}api/frame/colour.jpg?width=320`);
    assert.equal(small.status, 200);
    assert.equal(Number(small.headers.get('X-Frame-Scale')), 4);
    const jpeg = Buffer.from(await small.arrayBuffer());
    const sof = jpeg.indexOf(Buffer.from([0xff, 0xc0]));
    assert.ok(sof > 0, 'no baseline JPEG frame header');
    assert.equal(jpeg.readUInt16BE(sof + 7), 320, 'the JPEG is not 320 px wide');
    const pixel = await fetch(`${url}api/pixel?u=5000&v=10`);
    assert.equal(pixel.status, 400);
    assert.match((await pixel.json()).error, /pixel \(5000.* is outside the 1280 x 720 image/);
    await sleep(300);
    const after = await page.evaluate(() => window.station.state.joints.map((j) => j.commanded));
    assert.ok(after.every((q, i) => Math.abs(q - before[i]) < 1e-6), `the arm moved: ${before} -> ${after}`);
  });

  twinTests();

  test('a contest started from the page runs and shows its score', async () => {
    await page.selectOption('#twin-contest', 'pick-n-sort');
    await page.selectOption('#twin-level', '1');
    await page.fill('#twin-seed', '2');
    await page.click('#twin-load');
    await sleep(500);
    await ensureActive('contest');
    await clearJobs();
    await page.selectOption('#contest-name', 'pick-n-sort');
    await page.selectOption('#contest-level', '1');
    const start = truth();
    await page.check('#show-3d');
    await page.click('#contest-start');
    const planned = await firstPlanned();
    const done = await job('contest', 300000);
    console.log(`contest: ${JSON.stringify(done.result ? { ...done.result, score: done.result.score?.total } : done.error)}`);
    const text = await page.locator('#score').textContent();
    console.log(text);
    assert.ok(done.result && done.result.score, `no score: ${JSON.stringify(done)}`);
    assert.match(text, /score: \d+ points/);
    assert.ok(done.result.score.total > 0, `scored ${done.result.score.total}`);
    await timelineCheck(done);
    planCheck(planned, start, truth());
    await shot('station-after-contest');
  });
});

describe('the station\'s access rule', () => {
  test('off loopback it will not start without an access token', () => {
    let failed = null;
    try {
      execFileSync(hostExe, ['--config', config, '--controller', '127.0.0.1:9', 'station', '--listen', '0.0.0.0:0',
        '--camera', '127.0.0.1:9'], { stdio: 'pipe' });
    } catch (e) {
      failed = e;
    }
    assert.ok(failed, 'the station started on 0.0.0.0 without a token');
    assert.match(failed.stderr.toString(), /--listen 0.0.0.0:0 is not a loopback address: give an access token/);
  });

  test('with a token every request needs it', async () => {
    const d = fs.mkdtempSync(path.join(os.tmpdir(), 'armlab-station-token-'));
    const procs = [];
    try {
      const h = await start(hilExe, ['--config', config, '--link', path.join(d, 'tty'), '--camera', '127.0.0.1:0', '--fps', '2',
        '--log-level', 'warn'], /armlab-hil: camera (\S+)/, d, 'hil');
      procs.push(h.proc);
      const c = await start(controllerExe, ['--config', config, '--port', path.join(d, 'tty'), '--listen', '127.0.0.1:0'],
        /armlab-controller: listening (\S+)/, d, 'controller');
      procs.push(c.proc);
      fs.writeFileSync(path.join(d, 'token'), 'correct-horse-battery\n');
      const s = await start(hostExe, ['--config', config, '--controller', c.match[1], 'station', '--listen', '127.0.0.1:0',
        '--camera', h.match[1], '--access-token-file', path.join(d, 'token')], /armlab-host station: (http:\S+)/, d, 'station');
      procs.push(s.proc);
      const u = s.match[1];
      const none = await fetch(`${u}api/info`);
      assert.equal(none.status, 401);
      assert.match((await none.json()).error, /access token/);
      assert.equal((await fetch(`${u}api/info`, { headers: { Authorization: 'Bearer wrong' } })).status, 401);
      const bearer = await fetch(`${u}api/info`, { headers: { Authorization: 'Bearer correct-horse-battery' } });
      assert.equal(bearer.status, 200);
      const once = await fetch(`${u}?token=correct-horse-battery`);
      assert.equal(once.status, 200);
      const cookie = once.headers.get('set-cookie').split(';')[0];
      assert.equal((await fetch(`${u}api/info`, { headers: { Cookie: cookie } })).status, 200);
      assert.equal((await fetch(`${u}api/command/emergency-stop`, { method: 'POST' })).status, 401);
    } finally {
      for (const p of procs.reverse()) await stopProcess(p);
      fs.rmSync(d, { recursive: true, force: true });
    }
  });
});
