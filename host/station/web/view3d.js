// armlab station: a 3D view of what the system believes (three.js, bundled into armlab-host
// like uPlot): the arm from the joint state as the project's link solids (the boxes of
// common/arm_solids.hpp, placed by the station's FK in each state event), the board with
// its grid and tags, the blocks as detected (solid), and with a twin the blocks as they
// truly are (outlines in the same colours, beside them, so that their difference shows),
// and while a contest runs the move under way: where it takes a block and where it puts it.
// World frame: x to the right, y away from the arm over the board, z up; metres here.
import * as THREE from 'three';

const blockColours = { red: 0xd0302a, orange: 0xf08a24, yellow: 0xf2d43a, green: 0x3aa655, blue: 0x3a6fd0, violet: 0x8a4fd0 };
const partColours = [0x30353d, 0x9aa3ad, 0xd8dce2]; // servo, link, finger (kin::Solid::Part)
const mm = (v) => v / 1000;

function boardMeshes(b) {
  const group = new THREE.Group();
  const [x0, x1] = b.x_mm.map(mm);
  const [y0, y1] = b.y_mm.map(mm);
  const mat = new THREE.Mesh(new THREE.BoxGeometry(x1 - x0, y1 - y0, 0.004),
    new THREE.MeshLambertMaterial({ color: 0x484a4c }));
  mat.position.set((x0 + x1) / 2, (y0 + y1) / 2, -0.002);
  group.add(mat);
  const lines = [];
  const g = mm(b.grid_mm);
  for (let x = Math.ceil(x0 / g) * g; x <= x1 + 1e-9; x += g) lines.push(x, y0, 0.0005, x, y1, 0.0005);
  for (let y = Math.ceil(y0 / g) * g; y <= y1 + 1e-9; y += g) lines.push(x0, y, 0.0005, x1, y, 0.0005);
  const grid = new THREE.BufferGeometry();
  grid.setAttribute('position', new THREE.Float32BufferAttribute(lines, 3));
  group.add(new THREE.LineSegments(grid, new THREE.LineBasicMaterial({ color: 0x8c8c8c })));
  const s = mm(b.tag_size_mm);
  for (const t of b.tags) {
    const tag = new THREE.Mesh(new THREE.PlaneGeometry(s * 1.25, s * 1.25), new THREE.MeshBasicMaterial({ color: 0x111111 }));
    tag.position.set(mm(t.centre_mm[0]), mm(t.centre_mm[1]), 0.001);
    tag.rotation.z = (t.yaw_deg * Math.PI) / 180;
    tag.name = `tag ${t.id}`;
    group.add(tag);
  }
  return group;
}

// A block: `centre` [m] world, `edge` [m], `yaw` [rad]; solid or as outlines.
function blockMesh(colour, centre, edge, yaw, outline) {
  const geometry = new THREE.BoxGeometry(edge, edge, edge);
  const color = blockColours[colour] ?? 0x888888;
  const mesh = outline ? new THREE.LineSegments(new THREE.EdgesGeometry(geometry), new THREE.LineBasicMaterial({ color }))
    : new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ color, transparent: true, opacity: 0.85 }));
  mesh.position.set(centre[0], centre[1], centre[2]);
  mesh.rotation.z = yaw;
  mesh.userData = { colour, edge };
  return mesh;
}

export class View3d {
  constructor(canvas, info) {
    this.canvas = canvas;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x0f1216);
    this.camera = new THREE.PerspectiveCamera(38, 16 / 9, 0.01, 10);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(0.05, -0.62, 0.62);
    this.camera.lookAt(0, 0.13, 0.05);
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(0.3, -0.5, 1);
    this.scene.add(sun);
    if (info.board) this.scene.add(boardMeshes(info.board));
    this.arm = new THREE.Group();
    this.detected = new THREE.Group();
    this.truth = new THREE.Group();
    this.scene.add(this.arm, this.detected, this.truth);
    this.given = [];
    this.renderer = null;
    try {
      this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    } catch (e) {
      this.error = `no WebGL in this browser (${e.message}): the scene is kept but not drawn`;
    }
  }

  // The link solids of a state event (station.cpp: {part, half_mm, m}).
  setArm(solids) {
    if (!solids) return;
    while (this.arm.children.length < solids.length) {
      const s = solids[this.arm.children.length];
      const mesh = new THREE.Mesh(new THREE.BoxGeometry(1, 1, 1), new THREE.MeshLambertMaterial({ color: partColours[s.part] ?? 0x9aa3ad }));
      mesh.matrixAutoUpdate = false;
      this.arm.add(mesh);
    }
    solids.forEach((s, i) => {
      const m = s.m;
      const [hx, hy, hz] = s.half_mm.map((v) => 2 * mm(v));
      // world_from_solid, then the unit box scaled to the solid's size.
      this.arm.children[i].matrix.set(m[0] * hx, m[1] * hy, m[2] * hz, mm(m[3]), m[4] * hx, m[5] * hy, m[6] * hz, mm(m[7]),
        m[8] * hx, m[9] * hy, m[10] * hz, mm(m[11]), 0, 0, 0, 1);
    });
  }

  // The detector's blocks (the overlay's: top_mm, edge_mm, yaw [rad], colour).
  setDetected(blocks) {
    this.given = blocks || [];
    this.detected.clear();
    for (const b of this.given) {
      const e = mm(b.edge_mm);
      const c = b.top_mm.map(mm);
      this.detected.add(blockMesh(b.distractor ? 'grey' : b.colour, [c[0], c[1], c[2] - e / 2], e, b.yaw, false));
    }
  }

  // The twin's blocks (GET /api/twin's truth: centre_mm, size_mm, yaw_deg, colour).
  setTruth(truth) {
    this.truth.clear();
    for (const b of truth || [])
      this.truth.add(blockMesh(b.colour, b.centre_mm.map(mm), mm(b.size_mm), (b.yaw_deg * Math.PI) / 180, true));
  }

  // The move under way (contest.js's nextMove) and the detected block it takes: a ring on
  // that block's top, one where it goes, and the path between them over the board.
  setPlan(move, blocks) {
    if (!this.plan) {
      this.plan = new THREE.Group();
      this.scene.add(this.plan);
    }
    this.plan.clear();
    this.planned = null;
    if (!move) return;
    const take = (blocks || []).filter((b) => !b.distractor && b.colour === move.colour && b.size === move.size)[0];
    const place = [mm(move.place_mm[0]), mm(move.place_mm[1]), 0.002];
    const ring = (p, color) => {
      const r = new THREE.Mesh(new THREE.RingGeometry(0.018, 0.024, 32), new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide }));
      r.position.set(p[0], p[1], p[2]);
      this.plan.add(r);
    };
    ring(place, 0x4ea1ff);
    const pick = take ? take.top_mm.map(mm) : null;
    if (pick) {
      ring([pick[0], pick[1], pick[2] + 0.002], 0xffcf33);
      const up = Math.max(pick[2], place[2]) + 0.08;
      const path = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(...pick), new THREE.Vector3(pick[0], pick[1], up),
        new THREE.Vector3(place[0], place[1], up), new THREE.Vector3(...place)]);
      this.plan.add(new THREE.Line(path, new THREE.LineBasicMaterial({ color: 0xffcf33 })));
    }
    this.planned = { what: move.what, pick_mm: pick && pick.map((v) => v * 1000), place_mm: place.slice(0, 2).map((v) => v * 1000) };
  }

  // What the view holds, in mm and degrees (what the browser test reads).
  blocks() {
    const of = (group) => group.children.map((m) => ({ colour: m.userData.colour, edge_mm: m.userData.edge * 1000,
      centre_mm: m.position.toArray().map((v) => v * 1000), yaw_deg: (m.rotation.z * 180) / Math.PI }));
    return { detected: of(this.detected), truth: of(this.truth), given: this.given };
  }

  render() {
    if (!this.renderer) return;
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    if (w > 0 && h > 0 && (this.canvas.width !== w || this.canvas.height !== h)) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
    this.renderer.render(this.scene, this.camera);
  }
}
