// The Twin panel shows the board the twin has loaded (its contest, level and seed, from the
// twin), whoever loaded it; and teach's refusal of a waypoint before teaching has started.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { hostExe } from './cell.mjs';
import { ctx, sleep } from './helpers.mjs';

const panel = () => ctx.page.evaluate(() => ({
  contest: document.getElementById('twin-contest').value,
  level: Number(document.getElementById('twin-level').value),
  seed: Number(document.getElementById('twin-seed').value),
  text: document.getElementById('twin-board').textContent,
}));

export function twinTests() {
  test('the Twin panel shows the board the twin has loaded, not a default', async () => {
    const { page } = ctx;
    // As the cell started it (cell.mjs: pick-n-sort level 1, seed 2).
    const board = ctx.cell.board;
    await page.waitForFunction((s) => document.getElementById('twin-seed').value === String(s), board.seed, { timeout: 10000 });
    const first = await panel();
    console.log(`Twin panel with the cell's board (${JSON.stringify(board)}): ${JSON.stringify(first)}`);
    assert.deepEqual({ contest: first.contest, level: first.level, seed: first.seed }, board);
    // Another board loaded into the twin by someone else (armlab-host world --contest): the
    // panel follows within its 3 s poll.
    const other = { contest: 'pick-n-stack', level: 2, seed: 9301 };
    const truth = JSON.parse(execFileSync(hostExe, ['--json', 'world', '--hil', ctx.hilControl, '--contest', other.contest,
      '--level', String(other.level), '--seed', String(other.seed)]).toString());
    await page.waitForFunction((s) => document.getElementById('twin-seed').value === String(s), other.seed, { timeout: 10000 });
    const second = await panel();
    console.log(`after the twin loaded ${JSON.stringify(other)} (${truth.blocks.length} blocks): ${JSON.stringify(second)}`);
    assert.deepEqual({ contest: second.contest, level: second.level, seed: second.seed }, other);
    assert.equal(second.text, `the twin's board: ${other.contest} level ${other.level} seed ${other.seed}, ${truth.blocks.length} blocks`);
  });
}

export function teachRefusalTest() {
  test('"Record waypoint" before "Start teaching" is refused, saying to start teaching first', async () => {
    const { page } = ctx;
    const steps = async () => (await (await fetch(`${ctx.url}api/command/teach-steps`, { method: 'POST',
      headers: { 'Content-Type': 'application/json' }, body: '{}' })).json()).steps;
    assert.deepEqual(await steps(), [], 'something was recorded before the test');
    for (const id of ['teach-waypoint', 'teach-close']) {
      await page.click(`#${id}`);
      const note = page.locator(`.note[data-for="${id}"]`);
      await note.waitFor({ timeout: 5000 });
      const said = await note.textContent();
      console.log(`${id} before Start teaching: "${said}"`);
      assert.match(said, /^Refused: teach: cannot record a (waypoint|gripper event) before teaching has started: start teaching first/);
    }
    await sleep(300);
    assert.deepEqual(await steps(), [], 'a step was recorded before teaching started');
    assert.equal(await page.locator('#teach-steps li').count(), 0);
  });
}
