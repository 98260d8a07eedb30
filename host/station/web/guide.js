// armlab station: the first-run guide. What the cell needs next (torque on, home,
// calibrate, then the tasks), each step's state as the station's state events say it, and
// the button for it. The guide decides nothing: a step's button sends its command as the
// Arm panel's does, and a refusal is said next to the button that sent it (controls.js).
import { send } from './controls.js';

const $ = (id) => document.getElementById(id);

// Each step's state and words from a state event `s`: done, next (the first to do),
// running, blocked (something else first), or waiting (after an earlier step).
function torqueStep(st) {
  if (st.estop_latched) return ['blocked', 'the emergency stop is latched: press "Reset emergency stop" at the top first'];
  if (st.lifecycle === 'ACTIVE') return ['done', 'the servos hold the arm (ACTIVE)'];
  if (st.lifecycle === 'FAULT') return ['blocked', `the controller is in FAULT (${st.fault || 'no reason given'}): press "Clear fault" in the Arm panel`];
  if (st.lifecycle === 'TORQUE_OFF') return ['todo', 'the servos are off (TORQUE_OFF): the arm is limp until the torque goes on'];
  return ['blocked', `the controller is ${st.lifecycle}: wait for it`];
}

function homeStep(s) {
  if (s.job.running && s.job.name === 'home') return ['running', 'moving to the home pose...'];
  if (s.job.homed) return ['done', 'the arm went home since the torque last went off'];
  return ['todo', 'move the arm to its home pose (every joint at 0) before any task'];
}

function calibrateStep(s) {
  if (s.job.running && s.job.name === 'calibrate') return ['running', 'calibrating: the arm goes to its look pose and the camera finds the tags...'];
  const c = s.camera || {};
  if (c.calibrated && c.calibration) {
    const k = c.calibration;
    return ['done', `calibrated: ${k.reprojection_rms_px.toFixed(2)} px RMS over tags ${k.tags_used.join(', ')}`];
  }
  if (!c.connected) return ['blocked', 'no camera frames yet: the camera is not connected'];
  return ['todo', 'the camera does not know where the board is: the arm goes to its look pose and the camera finds the board\'s tags'];
}

// The steps in order; a step to do after one that is not done yet is "waiting".
export function guideSteps(s) {
  const steps = [
    ['torque', ...torqueStep(s.status)],
    ['home', ...homeStep(s)],
    ['calibrate', ...calibrateStep(s)],
  ];
  let next = null;
  for (const step of steps) {
    if (step[1] === 'done') continue;
    if (next === null) {
      next = step[0];
      if (step[1] === 'todo') step[1] = 'next';
    } else if (step[1] === 'todo') {
      step[1] = 'waiting';
    }
  }
  const ready = next === null;
  steps.push(['tasks', ready ? 'next' : 'waiting', ready ?
    'ready: teach and repeat, click to grab and drop, or a contest (below)' : 'after the steps above']);
  return steps.map(([name, state, text]) => ({ name, state, text }));
}

const marks = { done: '\u2713', next: '\u2192', running: '\u2026', blocked: '!', waiting: '\u00b7' };
const words = { done: 'done', next: 'next', running: 'running', blocked: 'first', waiting: 'later' };

export function showGuide(s) {
  const steps = guideSteps(s);
  for (const step of steps) {
    const li = document.querySelector(`#guide li[data-step="${step.name}"]`);
    li.className = step.state;
    li.dataset.state = step.state;
    li.querySelector('.step-state').textContent = `${marks[step.state]} ${words[step.state]}`;
    li.querySelector('.step-text').textContent = step.text;
  }
  const next = steps.find((x) => x.state !== 'done');
  $('guide-summary').textContent = next && next.name !== 'tasks' ? `next: ${next.name}` : 'the cell is ready';
}

export function wireGuide() {
  $('guide-torque').addEventListener('click', () => send($('guide-torque'), 'torque', { on: true }));
  $('guide-home').addEventListener('click', () => send($('guide-home'), 'home'));
  $('guide-calibrate').addEventListener('click', () => send($('guide-calibrate'), 'calibrate'));
}
