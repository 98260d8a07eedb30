// armlab station: the camera views. Frames as JPEG (/api/frame/VIEW.jpg?after=N, one
// request per frame, as wide as the view is shown), the detector's blocks and tags drawn
// over them (their labels placed by labels.js so that none covers another), the world
// point under the mouse, and click to grab and drop.
import { command } from './controls.js';
import { placeLabels } from './labels.js';

const $ = (id) => document.getElementById(id);
export const views = ['colour', 'depth', 'birdseye'];
const frameTimes = {};
const images = {};
const clicks = { armed: false, grab: null };
let station = null;

function viewOn(v) {
  return document.querySelector(`input[data-view="${v}"]`).checked;
}

function countFrame(view, after) {
  station.stats.frames[view] += 1;
  station.stats.lastIndex = Object.assign(station.stats.lastIndex || {}, { [view]: after });
  const now = performance.now();
  const t = frameTimes[view];
  t.push(now);
  while (t.length && now - t[0] > 2000) t.shift();
  station.stats.fps[view] = t.length > 1 ? ((t.length - 1) * 1000) / (t[t.length - 1] - t[0]) : 0;
  $('fps').textContent = views.filter(viewOn).map((v) => `${v} ${(station.stats.fps[v] || 0).toFixed(1)} fps`).join(', ');
}

async function frameLoop(view) {
  let after = 0;
  frameTimes[view] = [];
  station.stats.frames[view] = 0;
  for (;;) {
    if (!viewOn(view)) { await new Promise((r) => setTimeout(r, 300)); continue; }
    try {
      // As wide as the view is shown (device pixels), not wider: the station shrinks it.
      const shown = $(`view-${view}`).getBoundingClientRect().width * (window.devicePixelRatio || 1);
      const width = Math.max(160, Math.round(shown));
      const r = await fetch(`/api/frame/${view}.jpg?after=${after}&width=${width}`, { cache: 'no-store' });
      if (r.status === 200) {
        after = Number(r.headers.get('X-Frame-Index'));
        const scale = Number(r.headers.get('X-Frame-Scale')) || 1;
        const bitmap = await createImageBitmap(await r.blob());
        images[view] = { bitmap, index: after, scale };
        draw(view);
        countFrame(view, after);
      } else if (r.status !== 204) {
        await new Promise((res) => setTimeout(res, 1000));
      }
    } catch (e) {
      await new Promise((res) => setTimeout(res, 500));
    }
  }
}

function polygon(ctx, pts) {
  ctx.beginPath();
  pts.forEach((p, i) => (i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1])));
  ctx.closePath();
  ctx.stroke();
}

// The overlay's outlines and labels in `view`'s full-size pixels: the tags' labels first
// (they stay where they are wanted), then the blocks'.
export function overlayLabels(view, overlay, measure, size) {
  const above = view === 'birdseye';
  const wanted = [];
  if (!above) {
    // Below the tag, centred: the tag's own pattern stays in view.
    for (const t of overlay.tags || []) {
      const bottom = Math.max(...t.corners.map((c) => c[1]));
      wanted.push({ text: `tag ${t.id}`, kind: 'tag', colour: '#8cc8ff', anchor: [t.centre[0], bottom], centred: true, dy: 3 });
    }
  }
  for (const b of overlay.blocks || []) {
    const centre = above ? b.birdseye_pixel : b.pixel;
    if (!centre) continue;
    wanted.push({ text: `${b.colour} ${b.size} L${b.level}`, kind: 'block', colour: '#fff', anchor: centre, dx: 8, dy: -20 });
  }
  const boxes = wanted.map((l) => {
    const [w, h] = measure(l.text);
    return { ...l, x: l.anchor[0] + (l.centred ? -w / 2 : l.dx), y: l.anchor[1] + l.dy, w, h };
  });
  return placeLabels(boxes, { bounds: { x: 0, y: 0, w: size[0], h: size[1] } });
}

function drawOutlines(ctx, view) {
  const above = view === 'birdseye';
  for (const b of station.overlay.blocks || []) {
    const corners = above ? b.birdseye_corners : b.corners;
    if (!corners || corners.length < 4) continue;
    ctx.strokeStyle = b.distractor ? '#888' : '#fff';
    polygon(ctx, corners);
  }
  if (above) return;
  ctx.strokeStyle = '#4ea1ff';
  for (const t of station.overlay.tags || []) polygon(ctx, t.corners);
}

function draw(view) {
  const img = images[view];
  if (!img) return;
  const canvas = $(`view-${view}`);
  if (canvas.width !== img.bitmap.width) canvas.width = img.bitmap.width;
  if (canvas.height !== img.bitmap.height) canvas.height = img.bitmap.height;
  const ctx = canvas.getContext('2d');
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.drawImage(img.bitmap, 0, 0);
  if (!$('show-overlay').checked) return;
  // The overlay is in the view's full-size pixels.
  const k = 1 / img.scale;
  ctx.setTransform(k, 0, 0, k, 0, 0);
  ctx.lineWidth = 2 * img.scale;
  const px = Math.round(12 * img.scale);
  ctx.font = `${px}px system-ui`;
  ctx.textBaseline = 'top';
  drawOutlines(ctx, view);
  const size = [canvas.width * img.scale, canvas.height * img.scale];
  const labels = overlayLabels(view, station.overlay, (t) => [ctx.measureText(t).width, px * 1.2], size);
  for (const l of labels) {
    // A dark backing so that a label reads over the board and over another's outline.
    ctx.fillStyle = 'rgba(0, 0, 0, 0.55)';
    ctx.fillRect(l.x, l.y, l.w, l.h);
    ctx.fillStyle = l.colour;
    ctx.fillText(l.text, l.x, l.y + 0.1 * px);
  }
  station.labels[view] = labels.map(({ text, kind, x, y, w, h, free }) => ({ text, kind, x, y, w, h, free }));
  if (clicks.grab && view === 'colour') {
    ctx.strokeStyle = '#ffcf33';
    ctx.beginPath();
    ctx.arc(clicks.grab[0], clicks.grab[1], 10 * img.scale, 0, 2 * Math.PI);
    ctx.stroke();
  }
  ctx.setTransform(1, 0, 0, 1, 0, 0);
}

async function overlayLoop() {
  for (;;) {
    try {
      const r = await fetch('/api/overlay', { cache: 'no-store' });
      if (r.ok) station.overlay = await r.json();
    } catch (e) { /* the next try */ }
    await new Promise((res) => setTimeout(res, 300));
  }
}

// The view's full-size pixel under a mouse event.
function imagePixel(canvas, e, view) {
  const r = canvas.getBoundingClientRect();
  const s = images[view] ? images[view].scale : 1;
  return [((e.clientX - r.left) * canvas.width * s) / r.width - 0.5,
          ((e.clientY - r.top) * canvas.height * s) / r.height - 0.5];
}

let hoverBusy = false;
let hoverNext = null;
async function hoverQuery(view, p) {
  if (hoverBusy) { hoverNext = [view, p]; return; }
  hoverBusy = true;
  try {
    const r = await fetch(`/api/pixel?view=${view}&u=${p[0].toFixed(1)}&v=${p[1].toFixed(1)}`, { cache: 'no-store' });
    const a = await r.json();
    if (r.ok) {
      station.hover = a;
      const w = a.world_mm;
      $('hover').textContent = `${view} pixel (${p[0].toFixed(0)}, ${p[1].toFixed(0)})` +
        (a.depth_mm !== null && a.depth_mm !== undefined ? `, depth ${a.depth_mm.toFixed(0)} mm` : '') +
        (w ? `, world (${w[0].toFixed(1)}, ${w[1].toFixed(1)}, ${w[2].toFixed(1)}) mm` : ', not calibrated');
    } else {
      $('hover').textContent = a.error;
    }
  } catch (e) { /* leave the last readout */ }
  hoverBusy = false;
  if (hoverNext) { const [v, q] = hoverNext; hoverNext = null; hoverQuery(v, q); }
}

function clickOnColour(canvas, e) {
  if (!clicks.armed) return;
  const p = imagePixel(canvas, e, 'colour');
  if (!clicks.grab) {
    clicks.grab = p;
    $('click-state').textContent = 'now click where it goes (a free spot, or a block to stack on)';
    return;
  }
  const grab = clicks.grab;
  clicks.grab = null;
  clicks.armed = false;
  $('click-mode').classList.remove('on');
  $('click-state').textContent = 'moving the block...';
  command('click', { grab, drop: p }).catch((err) => { $('click-state').textContent = `Refused: ${err.message}`; });
}

function wire() {
  $('click-mode').addEventListener('click', () => {
    clicks.armed = !clicks.armed;
    clicks.grab = null;
    $('click-mode').classList.toggle('on', clicks.armed);
    $('click-state').textContent = clicks.armed ? 'click the block to grab' : '';
  });
  for (const view of views) {
    const canvas = $(`view-${view}`);
    canvas.addEventListener('mousemove', (e) => hoverQuery(view, imagePixel(canvas, e, view)));
    if (view === 'colour') canvas.addEventListener('click', (e) => clickOnColour(canvas, e));
    document.querySelector(`input[data-view="${view}"]`).addEventListener('change', (e) => {
      document.querySelector(`figure[data-view="${view}"]`).hidden = !e.target.checked;
    });
  }
}

const pause = (ms) => new Promise((r) => setTimeout(r, ms));

// The 3D view (view3d.js, and three.js with it, loaded when first shown): the arm from each
// state's solids, the detections when the overlay has new ones, the twin's truth when the
// Twin panel's last answer brought it; drawn about 15 times a second while shown.
async function loop3d() {
  let view = null;
  let index = null;
  let truth = null;
  let planned = null;
  for (;;) {
    if (!$('show-3d').checked) { await pause(300); continue; }
    if (!view) {
      try {
        const { View3d } = await import('./view3d.js');
        view = station.view3d = new View3d($('view-3d'), station.info);
        $('view3d-note').textContent = view.error || '';
      } catch (e) {
        $('view3d-note').textContent = `the 3D view did not load: ${e.message}`;
        await pause(3000);
        continue;
      }
    }
    if (station.state) view.setArm(station.state.solids);
    if (station.overlay.index !== index) { view.setDetected(station.overlay.blocks); index = station.overlay.index; }
    const t = station.twinBoard && station.twinBoard.truth;
    if (t && t !== truth) { view.setTruth(t); truth = t; }
    const move = station.nextMove();
    const key = move && JSON.stringify(move);
    if (key !== planned) { view.setPlan(move, station.overlay.blocks); planned = key; }
    view.render();
    await pause(66);
  }
}

// Wires the views to `s` (station.js's window.station) and starts their loops.
export function startViews(s) {
  station = s;
  station.labels = {};
  // The full-size size of a view's image (what pixels and the overlay are in).
  station.viewSize = (view) => {
    const c = $(`view-${view}`);
    const k = images[view] ? images[view].scale : 1;
    return [c.width * k, c.height * k];
  };
  wire();
  $('show-3d').addEventListener('change', (e) => {
    document.querySelector('figure[data-view="3d"]').hidden = !e.target.checked;
  });
  views.forEach((v) => frameLoop(v));
  overlayLoop();
  loop3d();
}
