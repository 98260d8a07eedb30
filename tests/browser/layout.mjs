// The layout from laptop to desktop size: no sideways scroll, no two of the page's panels,
// buttons, inputs, canvases and plots overlapping, each inside its panel, and the plots as
// wide as their boxes; and the camera overlay's labels placed so that none covers another
// (labels.js's placement, on made-up crowds and on the page's own overlay).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { source } from './cell.mjs';
import { ctx, sleep, shot } from './helpers.mjs';

const { placeLabels, overlaps } = await import(path.join(source, 'host/station/web/labels.js'));

// In the page: the boxes of what a person sees and uses, the pairs that overlap (neither
// inside the other), those that stick out of their panel, and the plots' widths.
export function measure() {
  const selector = 'header > *, section.panel, main button, main input, main select, main canvas, .uplot, main table, #timeline';
  const name = (e) => e.tagName.toLowerCase() + (e.id ? `#${e.id}` : '') +
    (e.className && typeof e.className === 'string' ? `.${e.className.trim().split(/\s+/).join('.')}` : '') +
    (e.dataset.command ? `[${e.dataset.command}]` : '') + (e.textContent && e.tagName === 'BUTTON' ? ` "${e.textContent.trim().slice(0, 20)}"` : '');
  const all = [...document.querySelectorAll(selector)].filter((e) => !e.closest('.uplot') || e.classList.contains('uplot'));
  const boxes = all.map((e) => ({ e, r: e.getBoundingClientRect() })).filter(({ r }) => r.width > 0 && r.height > 0)
    .map(({ e, r }) => ({ e, name: name(e), x: r.x + scrollX, y: r.y + scrollY, w: r.width, h: r.height }));
  const text = (b) => `${b.name} (${b.x.toFixed(0)}, ${b.y.toFixed(0)}, ${b.w.toFixed(0)} x ${b.h.toFixed(0)})`;
  const overlapping = [];
  for (let i = 0; i < boxes.length; ++i) {
    for (let j = i + 1; j < boxes.length; ++j) {
      const [a, b] = [boxes[i], boxes[j]];
      if (a.e.contains(b.e) || b.e.contains(a.e)) continue;
      const w = Math.min(a.x + a.w, b.x + b.w) - Math.max(a.x, b.x);
      const h = Math.min(a.y + a.h, b.y + b.h) - Math.max(a.y, b.y);
      if (w > 0.5 && h > 0.5) overlapping.push(`${text(a)} and ${text(b)}: ${w.toFixed(1)} x ${h.toFixed(1)} px`);
    }
  }
  const outside = [];
  for (const b of boxes) {
    const panel = b.e.parentElement && b.e.parentElement.closest('section.panel');
    if (!panel) continue;
    const p = panel.getBoundingClientRect();
    const [x, y] = [p.x + scrollX, p.y + scrollY];
    if (b.x < x - 0.5 || b.y < y - 0.5 || b.x + b.w > x + p.width + 0.5 || b.y + b.h > y + p.height + 0.5)
      outside.push(`${text(b)} outside ${panel.id} (${x.toFixed(0)}, ${y.toFixed(0)}, ${p.width.toFixed(0)} x ${p.height.toFixed(0)})`);
  }
  const plots = [...document.querySelectorAll('.plot-box')].map((f) => ({
    box: f.clientWidth, plot: f.querySelector('.uplot').getBoundingClientRect().width,
    canvas: f.querySelector('.uplot canvas').getBoundingClientRect().width,
  }));
  return { count: boxes.length, overlapping, outside, plots,
    scrollWidth: document.scrollingElement.scrollWidth, innerWidth };
}

async function checkSize(width, height) {
  const { page } = ctx;
  await page.setViewportSize({ width, height });
  await sleep(800);  // the ResizeObserver's setSize and a frame or two at the new width
  const m = await page.evaluate(measure);
  console.log(`layout at ${width}x${height}: ${m.count} boxes, scrollWidth ${m.scrollWidth} of ${m.innerWidth}, ` +
    `plots ${m.plots.map((p) => `${p.plot.toFixed(0)} px in ${p.box} px`).join(', ')}`);
  await shot(`station-${width}x${height}`);
  assert.ok(m.scrollWidth <= m.innerWidth, `${width}x${height}: the page scrolls sideways (${m.scrollWidth} > ${m.innerWidth})`);
  assert.deepEqual(m.overlapping, [], `${width}x${height}: overlapping:\n  ${m.overlapping.join('\n  ')}`);
  assert.deepEqual(m.outside, [], `${width}x${height}: outside their panels:\n  ${m.outside.join('\n  ')}`);
  for (const p of m.plots) {
    assert.ok(Math.abs(p.canvas - p.box) <= 1 && p.plot <= p.box + 1, `${width}x${height}: a plot ${p.plot} px (canvas ${p.canvas}) in a box of ${p.box} px`);
  }
  return m;
}

export function layoutTests() {
  test('the layout holds at 1280x720 and 1920x1200: no sideways scroll, nothing overlaps, the plots follow their panel', async () => {
    const { page } = ctx;
    try {
      const wide = await checkSize(1920, 1200);
      const narrow = await checkSize(1280, 720);
      assert.ok(narrow.plots[0].plot < wide.plots[0].plot - 50, `the joint plot kept its width: ${wide.plots[0].plot} -> ${narrow.plots[0].plot} px`);
      // With the 3D view shown beside the camera's as well.
      await page.check('#show-3d');
      await page.waitForFunction(() => window.station.view3d, null, { timeout: 20000 });
      const with3d = await checkSize(1280, 720);
      assert.ok(with3d.count > narrow.count, `the 3D view's canvas is not among the boxes (${with3d.count} vs ${narrow.count})`);
    } finally {
      await page.uncheck('#show-3d');
      await page.setViewportSize({ width: 1600, height: 1200 });
      await sleep(300);
    }
  });

  // Boxes of `placed` that overlap (pairs of their texts).
  const overlapped = (placed) => {
    const out = [];
    for (let i = 0; i < placed.length; ++i)
      for (let j = i + 1; j < placed.length; ++j)
        if (overlaps(placed[i], placed[j])) out.push(`${placed[i].text} ${JSON.stringify(placed[i])} / ${placed[j].text} ${JSON.stringify(placed[j])}`);
    return out;
  };

  test('overlay labels: the greedy placement leaves no label over another', () => {
    // A crowd: four tags and blocks around them, some wanting the tags' spots, seeded.
    let seed = 9301;
    const random = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
    for (let round = 0; round < 50; ++round) {
      const labels = [];
      for (const [x, y] of [[300, 500], [980, 500], [980, 150], [300, 150]]) labels.push({ text: `tag ${labels.length}`, x: x - 14, y: y - 8, w: 40, h: 15 });
      const blocks = 6 + Math.floor(random() * 14);
      for (let k = 0; k < blocks; ++k) {
        const near = labels[Math.floor(random() * 4)];
        labels.push({ text: `block ${k}`, x: near.x + (random() - 0.5) * 80, y: near.y + (random() - 0.5) * 40, w: 60 + random() * 40, h: 15 });
      }
      const bounds = { x: 0, y: 0, w: 1280, h: 720 };
      const placed = placeLabels(labels, { bounds });
      assert.equal(placed.length, labels.length);
      assert.deepEqual(overlapped(placed), [], `round ${round}`);
      for (const [i, p] of placed.entries()) {
        assert.ok(p.free, `round ${round}: ${labels[i].text} found no free spot`);
        assert.ok(p.x >= 0 && p.y >= 0 && p.x + p.w <= 1280 && p.y + p.h <= 720, `round ${round}: ${JSON.stringify(p)} outside the image`);
        assert.equal(p.w, labels[i].w);
      }
      // The tags come first: each stays where it wanted to be.
      for (let t = 0; t < 4; ++t) assert.equal(placed[t].moved, 0, `round ${round}: tag ${t} moved ${placed[t].moved} px`);
    }
  });

  test('overlay labels on the page: tag and block labels in the colour view cover none of each other', async () => {
    const { page } = ctx;
    await page.waitForFunction(() => {
      const l = window.station.labels.colour || [];
      return l.some((x) => x.kind === 'tag') && l.some((x) => x.kind === 'block');
    }, null, { timeout: 15000 });
    const labels = await page.evaluate(() => window.station.labels.colour);
    const size = await page.evaluate(() => window.station.viewSize('colour'));
    console.log(`colour view labels (${size.join(' x ')} px): ${labels.map((l) => `"${l.text}" at (${l.x.toFixed(0)}, ${l.y.toFixed(0)})`).join(', ')}`);
    assert.deepEqual(overlapped(labels), []);
    for (const l of labels) assert.ok(l.x >= 0 && l.y >= 0 && l.x + l.w <= size[0] + 0.5 && l.y + l.h <= size[1] + 0.5, `${l.text} outside the view`);
    assert.ok(labels.filter((l) => l.kind === 'tag').length >= 3, 'fewer than 3 tags labelled');
  });
}
