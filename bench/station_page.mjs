// The station's page under its own timing: frames per second received per view, state
// events per second and their lag (sent by the station, received by the page, one clock),
// with the camera at --fps and the page as a person opens it (colour and depth shown).
//   node bench/station_page.mjs [SECONDS] [FPS]   (scripts/bench runs it; ARMLAB_SOURCE and
//   ARMLAB_BUILD name the tree and the build)
import { startCell, launchBrowser } from '../tests/browser/cell.mjs';

const seconds = Number(process.argv[2] || 10);
const fps = Number(process.argv[3] || 20);
const cell = await startCell({ fps });
const browser = await launchBrowser();
try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1200 } });
  await page.goto(cell.url);
  await page.waitForFunction(() => window.station && window.station.ready, null, { timeout: 10000 });
  await page.waitForFunction(() => (window.station.stats.frames.colour || 0) > 5, null, { timeout: 20000 });
  const begin = await page.evaluate(() => ({ frames: { ...window.station.stats.frames }, states: window.station.stats.states, t: performance.now() }));
  await page.evaluate(() => { window.station.stats.lagMs.length = 0; });
  await new Promise((r) => setTimeout(r, seconds * 1000));
  const end = await page.evaluate(() => ({ frames: { ...window.station.stats.frames }, states: window.station.stats.states, t: performance.now(),
    lag: [...window.station.stats.lagMs].sort((a, b) => a - b) }));
  const dt = (end.t - begin.t) / 1000;
  const rate = (v) => ((end.frames[v] - begin.frames[v]) / dt).toFixed(1);
  const q = (p) => end.lag[Math.min(end.lag.length - 1, Math.floor(p * end.lag.length))].toFixed(1);
  console.log(`station page over ${dt.toFixed(1)} s, camera at ${fps} fps: colour ${rate('colour')} fps, depth ${rate('depth')} fps, ` +
    `${((end.states - begin.states) / dt).toFixed(1)} state events/s, event lag p50 ${q(0.5)} ms, p99 ${q(0.99)} ms, max ${q(1)} ms`);
} finally {
  await browser.close();
  await cell.stop();
}
