// The 3D view: its blocks are where the detections it is given put them (and those are the
// station's overlay's), its outlines where the twin's blocks truly are, and its arm the
// link solids of the state events.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ctx, dist, truth, api, shot } from './helpers.mjs';

export function view3dTests() {
  test('the 3D view draws the detections it is given where they are, the twin\'s blocks and the arm', async () => {
    const { page } = ctx;
    await page.check('#show-3d');
    try {
      const world = truth();
      await page.waitForFunction((n) => {
        const v = window.station.view3d;
        return v && v.blocks().given.length > 0 && v.blocks().truth.length === n && v.arm.children.length > 0;
      }, world.blocks.length, { timeout: 20000 });
      const seen = await page.evaluate(() => ({ ...window.station.view3d.blocks(), error: window.station.view3d.error || null,
        solids: window.station.state.solids.length, arm: window.station.view3d.arm.children.length }));
      console.log(`3D view: ${seen.detected.length} detected blocks, ${seen.truth.length} true ones, ${seen.arm} solids; ` +
        `${seen.error || 'drawn with WebGL'}`);
      // Each solid block where its detection says: the top face's centre less half an edge.
      assert.equal(seen.detected.length, seen.given.length);
      for (const [i, d] of seen.detected.entries()) {
        const g = seen.given[i];
        const want = [g.top_mm[0], g.top_mm[1], g.top_mm[2] - g.edge_mm / 2];
        assert.ok(dist(d.centre_mm, want) < 1e-3, `block ${i} (${g.colour}) drawn at ${d.centre_mm}, detected at ${want}`);
        assert.ok(Math.abs(d.edge_mm - g.edge_mm) < 1e-6 && Math.abs(d.yaw_deg - (g.yaw * 180) / Math.PI) < 1e-6,
          `block ${i}: ${JSON.stringify(d)} for ${JSON.stringify(g)}`);
        assert.equal(d.colour, g.distractor ? 'grey' : g.colour);
      }
      // The detections it was given are the station's (a detection a second: matched by
      // colour within 3 mm).
      const overlay = await api('/api/overlay');
      for (const g of seen.given) {
        const near = overlay.blocks.filter((b) => b.colour === g.colour).map((b) => dist(b.top_mm, g.top_mm)).sort((a, b) => a - b)[0];
        assert.ok(near < 3, `the 3D view's ${g.colour} block is ${near} mm from the station's overlay`);
      }
      // The outlines: the twin's blocks, within its 0.1 mm rounding.
      for (const t of world.blocks) {
        const d = Math.min(...seen.truth.filter((x) => x.colour === t.colour).map((x) => dist(x.centre_mm, t.centre_mm)));
        assert.ok(d < 0.2, `the twin's ${t.colour} block ${t.id} is ${d} mm from its outline`);
      }
      assert.equal(seen.arm, seen.solids);
      await shot('station-3d');
    } finally {
      await page.uncheck('#show-3d');
    }
  });
}
