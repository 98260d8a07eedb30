// A whole emulated cell for the station's browser tests and benchmark: armlab-hil (paced,
// real-time bus thread, its twin's camera and a contest's board), armlab-controller on its
// pty and armlab-host station, each on an ephemeral port, in a temporary folder; and
// Debian's Chromium through playwright-core.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const source = process.env.ARMLAB_SOURCE;
export const build = process.env.ARMLAB_BUILD;
export const config = path.join(source, 'config/rx200.yaml');
export const hilExe = path.join(build, 'hil/armlab-hil');
export const controllerExe = path.join(build, 'controller/armlab-controller');
export const hostExe = path.join(build, 'host/armlab-host');
const chromiumPath = process.env.ARMLAB_CHROMIUM || '/usr/bin/chromium';

// Starts a program and waits for a line matching `ready` on its standard output.
export function start(exe, args, ready, dir, name) {
  return new Promise((resolve, reject) => {
    const log = fs.openSync(path.join(dir, `${name}.log`), 'w');
    const proc = spawn(exe, args, { cwd: dir, stdio: ['ignore', 'pipe', log] });
    let seen = '';
    const timer = setTimeout(() => reject(new Error(`${name}: not ready in 20 s; said: ${seen}`)), 20000);
    proc.stdout.on('data', (d) => {
      seen += d.toString();
      const m = seen.match(ready);
      if (m) { clearTimeout(timer); resolve({ proc, match: m, seen: () => seen }); }
    });
    proc.on('exit', (code) => { clearTimeout(timer); reject(new Error(`${name} exited (${code}): ${seen}`)); });
  });
}

export function stopProcess(p) {
  if (!p || p.exitCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    const t = setTimeout(() => { p.kill('SIGKILL'); }, 5000);
    p.once('exit', () => { clearTimeout(t); resolve(); });
    p.kill('SIGTERM');
  });
}

// The cell and the station; `fps` the camera's rate. Returns {dir, url, hilControl, camera,
// controller (its HOST:PORT), board (the contest, level and seed it started with), stop()}.
export async function startCell({ fps = 15, contest = 'pick-n-sort', level = 1, seed = 2 } = {}) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'armlab-station-'));
  const procs = [];
  const stop = async () => {
    for (const p of procs.reverse()) await stopProcess(p);
    if (!process.env.ARMLAB_KEEP) fs.rmSync(dir, { recursive: true, force: true });
  };
  try {
    // --realtime: the servos answer on time whatever the camera, the station and the browser
    // take of the machine (a warning where the scheduler refuses it).
    const hil = await start(hilExe, ['--config', config, '--link', path.join(dir, 'tty'), '--pace', '--realtime',
      '--camera', '127.0.0.1:0', '--fps', String(fps), '--contest', contest, '--level', String(level),
      '--seed', String(seed), '--log-level', 'warn'], /armlab-hil: camera (\S+)/, dir, 'hil');
    procs.push(hil.proc);
    const camera = hil.match[1];
    const hilControl = hil.seen().match(/armlab-hil: control (\S+)/)[1];
    const controller = await start(controllerExe, ['--config', config, '--port', path.join(dir, 'tty'), '--listen', '127.0.0.1:0'],
      /armlab-controller: listening (\S+)/, dir, 'controller');
    procs.push(controller.proc);
    const station = await start(hostExe, ['--config', config, '--controller', controller.match[1], 'station', '--listen',
      '127.0.0.1:0', '--camera', camera, '--hil', hilControl, '--teach-dir', dir], /armlab-host station: (http:\S+)/, dir, 'station');
    procs.push(station.proc);
    return { dir, url: station.match[1], hilControl, camera, controller: controller.match[1], board: { contest, level, seed }, stop };
  } catch (e) {
    await stop();
    throw e;
  }
}

// Headless Chromium with the flags a closed network needs.
export async function launchBrowser() {
  const { chromium } = await import(path.join(source, 'host/station/web/node_modules/playwright-core/index.mjs'));
  return chromium.launch({
    executablePath: chromiumPath,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
}
