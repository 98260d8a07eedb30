// armlab station: where the camera overlay's labels go. A greedy placement: the labels in
// the order given (the board's tags first, then the blocks), each at the first spot on
// rings around where it wants to be whose box touches no label placed before it. A pure
// function of boxes, so that the browser test checks its output as it is.

// Boxes are {x, y, w, h}: the top-left corner and the size, in the view's pixels.
export function overlaps(a, b, margin = 0) {
  return a.x < b.x + b.w + margin && b.x < a.x + a.w + margin &&
    a.y < b.y + b.h + margin && b.y < a.y + a.h + margin;
}

// The eight directions a label is moved in, nearest to its wanted spot first: up and down
// (a label's box is wider than tall), then sideways, then the diagonals.
const directions = [[0, -1], [0, 1], [1, 0], [-1, 0], [1, -1], [-1, -1], [1, 1], [-1, 1]];

function inside(box, bounds) {
  if (!bounds) return box;
  const x = Math.min(Math.max(box.x, bounds.x), bounds.x + bounds.w - box.w);
  const y = Math.min(Math.max(box.y, bounds.y), bounds.y + bounds.h - box.h);
  return { ...box, x, y };
}

// The area of `box` covered by the boxes in `placed` (0 when it is free).
function covered(box, placed, margin) {
  let area = 0;
  for (const p of placed) {
    if (!overlaps(box, p, margin)) continue;
    const w = Math.min(box.x + box.w, p.x + p.w) - Math.max(box.x, p.x);
    const h = Math.min(box.y + box.h, p.y + p.h) - Math.max(box.y, p.y);
    area += Math.max(w, 0.5) * Math.max(h, 0.5);
  }
  return area;
}

// `labels`: [{x, y, w, h, ...}] wanted boxes in priority order; `bounds` the image's box
// (labels are kept inside it); `gap` the free space kept between labels; `rings` how far a
// label may go (in steps of its own height). Returns the labels with their placed x, y
// and `moved` (how far from the wanted spot) and `free` (false when no spot on the rings
// was free: it then takes the least covered one).
export function placeLabels(labels, { bounds = null, gap = 2, rings = 10 } = {}) {
  const placed = [];
  for (const label of labels) {
    const wanted = inside(label, bounds);
    let best = null;
    let bestArea = Infinity;
    for (let r = 0; r <= rings && bestArea > 0; ++r) {
      for (const [dx, dy] of r === 0 ? [[0, 0]] : directions) {
        const step = dy !== 0 ? label.h + gap : Math.min(label.w, 3 * label.h);
        const box = inside({ ...wanted, x: wanted.x + dx * r * step, y: wanted.y + dy * r * step }, bounds);
        const area = covered(box, placed, gap / 2);
        if (area < bestArea) { best = box; bestArea = area; }
        if (area === 0) break;
      }
    }
    placed.push({ ...best, moved: Math.hypot(best.x - label.x, best.y - label.y), free: bestArea === 0 });
  }
  return placed;
}
