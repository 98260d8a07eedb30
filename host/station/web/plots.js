// armlab station: the joint plots (uPlot). The last 20 s of each joint's angle [deg] and
// effort [% of stall torque: the servo's current (XM430) or load (XL430) as the controller
// reports it], side by side. Each plot takes its box's width whenever the box changes size
// (a ResizeObserver), so that a narrower window narrows the plots rather than the plots
// running over their neighbours.
const $ = (id) => document.getElementById(id);
const deg = (r) => (r * 180) / Math.PI;

const plotWindow = 20; // [s]
const colours = ['#ff6b6b', '#ffd166', '#06d6a0', '#4ea1ff', '#c77dff', '#aaaaaa'];
const plotHeight = 200; // [px] the drawing, without the legend

// One plot of `names` in box `id`; `unit` its y axis's label.
function makePlot(id, names, unit) {
  const box = $(id);
  const data = [[], ...names.map(() => [])];
  const plot = new uPlot({
    width: Math.max(200, box.clientWidth), height: plotHeight,
    scales: { x: { time: false } },
    legend: { live: false },
    // Time since the page's first state: short labels that do not run into each other
    // (the controller's clock counts from its boot, tens of thousands of seconds).
    axes: [{ stroke: '#8a94a3', label: 't [s] since the page opened', space: 60 }, { stroke: '#8a94a3', label: unit, size: 44 }],
    series: [{}, ...names.map((n, i) => ({ label: n, stroke: colours[i % colours.length], width: 1.5 }))],
  }, data, box);
  new ResizeObserver(() => {
    const w = Math.max(200, Math.floor(box.clientWidth));
    if (w !== plot.width) plot.setSize({ width: w, height: plotHeight });
  }).observe(box);
  return { plot, data };
}

export class JointPlots {
  constructor(names) {
    this.origin = null; // [s] the controller's clock at the page's first state
    this.last = 0;
    box('plot');
    box('effort-plot');
    this.angles = makePlot('plot', names, 'deg');
    this.effort = makePlot('effort-plot', names, '%');
  }

  // A state event's joints: position [rad] and effort [-1..1].
  push(s) {
    if (this.origin === null) this.origin = s.t;
    const t = s.t - this.origin;
    const add = (d, f) => {
      d[0].push(t);
      s.joints.forEach((j, i) => d[i + 1] && d[i + 1].push(f(j)));
      while (d[0].length && d[0][0] < t - plotWindow) d.forEach((a) => a.shift());
    };
    add(this.angles.data, (j) => deg(j.position));
    add(this.effort.data, (j) => 100 * j.effort);
  }

  // Redraws at most ten times a second.
  draw() {
    const now = performance.now();
    if (now - this.last < 100) return;
    this.last = now;
    this.angles.plot.setData(this.angles.data);
    this.effort.plot.setData(this.effort.data);
  }

  // The newest effort each plot holds [%], per joint (what the browser test reads).
  latestEffort() {
    const d = this.effort.data;
    return d.slice(1).map((a) => (a.length ? a[a.length - 1] : null));
  }
}

function box(id) {
  $(id).innerHTML = '';
}
