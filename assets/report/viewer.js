// The replay viewer: one WebGL canvas showing one chosen trial at a time (a click on a row of
// the replay list loads it), with play/pause, a time slider and the stage at the current time.
// A link may name a replay and a moment, e.g. `#replay=3&at=lift:0.5` (half-way through lift;
// `#replay=none` shows the empty viewer); the page then says on <html data-viewer> when that
// frame is drawn.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const replays = JSON.parse(document.getElementById('mjgrasp-replays').textContent);
const canvas = document.getElementById('viewer-canvas');
const STAGE_COLOURS = ['#4e79a7', '#f28e2b', '#59a14f', '#e15759', '#76b7b2', '#edc948', '#b07aa1', '#9c755f', '#bab0ac'];

const $ = (id) => document.getElementById(id);

function decode(base64) {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  return bytes.buffer;
}

class Viewer {
  constructor() {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf5f5f2);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.0);
    sun.position.set(1, 2, 1.5);
    this.scene.add(sun);
    this.camera = new THREE.PerspectiveCamera(35, canvas.clientWidth / canvas.clientHeight, 0.002, 50);
    this.controls = new OrbitControls(this.camera, canvas);
    this.loader = new GLTFLoader();
    this.loaded = null;
    this.time = 0;
    this.playing = false;
    this.last = null;
    $('play').addEventListener('click', () => this.setPlaying(!this.playing));
    $('time').addEventListener('input', (e) => { this.setPlaying(false); this.seek(Number(e.target.value)); });
    requestAnimationFrame((t) => this.tick(t));
  }

  // Loads replay `index` — with its `pair` (the other run's trial of the same grasp) beside it,
  // the earlier of the two on the left; resolves when they are in the scene.
  load(index) {
    const pair = replays[index].pair;
    const shown = pair === undefined || pair === null ? [index] : [Math.min(index, pair), Math.max(index, pair)];
    const parse = (i) => new Promise((resolve, reject) => this.loader.parse(decode(replays[i].glb), '', resolve, reject));
    return Promise.all(shown.map(parse)).then((gltfs) => {
      if (this.loaded) this.scene.remove(this.loaded.root);
      const root = new THREE.Group();
      const trials = gltfs.map((gltf, k) => {
        const group = new THREE.Group();
        group.add(gltf.scene);
        root.add(group);
        const mixer = new THREE.AnimationMixer(gltf.scene);
        const clip = gltf.animations[0];
        mixer.clipAction(clip).play();
        return { group, mixer, info: gltf.scene.userData.mjgrasp, duration: clip.duration, replay: replays[shown[k]] };
      });
      this.scene.add(root);
      if (trials.length > 1) {
        // Side by side: the second trial shifted along x by one and a half of the first's width.
        trials[0].group.updateMatrixWorld(true);
        const size = new THREE.Box3().setFromObject(trials[0].group).getSize(new THREE.Vector3());
        trials[1].group.position.x = 1.5 * Math.max(size.x, size.z, 0.05);
      }
      const duration = Math.max(...trials.map((t) => t.duration));
      this.loaded = { root, trials, info: trials[0].info, duration, index };
      this.seek(0);
      this.frame(root);
      this.showInfo(replays[index]);
    });
  }

  // Points the camera at the scene as it is at the start, with a floor grid under it.
  frame(root) {
    root.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(root);
    const centre = box.getCenter(new THREE.Vector3());
    const size = Math.max(...box.getSize(new THREE.Vector3()).toArray(), 0.05);
    const grid = new THREE.GridHelper(size * 6, 24, 0xb0b0a8, 0xd8d8d0);
    grid.position.set(centre.x, box.min.y, centre.z);
    root.add(grid);
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).add(new THREE.Vector3(1.0, 0.6, 1.4).normalize().multiplyScalar(size * 2.6));
    this.camera.near = size / 100;
    this.camera.far = size * 100;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  showInfo(replay) {
    const { info, duration, trials } = this.loaded;
    $('title').textContent = trials.length > 1
      ? `${replay.object} · grasp ${replay.grasp} · left ${trials[0].replay.model}: ${trials[0].replay.why} · right ${trials[1].replay.model}: ${trials[1].replay.why}`
      : `${replay.model} · ${replay.object} · grasp ${replay.grasp} · ${replay.why}`;
    const slider = $('time');
    slider.max = String(duration);
    slider.step = String(1 / info.fps);
    const bar = $('stage-bar');
    bar.replaceChildren(...info.stages.map((span, i) => {
      const part = document.createElement('div');
      part.style.flexGrow = String(Math.max(span.end - span.start, 1 / info.fps));
      part.style.background = STAGE_COLOURS[i % STAGE_COLOURS.length];
      part.title = `${span.stage}: ${span.start.toFixed(2)}–${span.end.toFixed(2)} s`;
      part.textContent = span.stage;
      part.addEventListener('click', () => { this.setPlaying(false); this.seek(span.start); });
      return part;
    }));
    for (const row of document.querySelectorAll('#replay-list tbody tr')) {
      row.classList.toggle('current', Number(row.dataset.replay) === this.loaded.index);
    }
  }

  stageAt(time, info = this.loaded.info) {
    const stages = info.stages;
    let current = stages[0];
    for (const span of stages) if (span.start <= time + 1e-9) current = span;
    return current;
  }

  seek(time) {
    if (!this.loaded) return;
    const { trials, duration } = this.loaded;
    this.time = Math.min(Math.max(time, 0), duration);
    for (const trial of trials) trial.mixer.setTime(Math.min(this.time, trial.duration));
    $('time').value = String(this.time);
    $('clock').textContent = `${this.time.toFixed(2)} s`;
    const contacts = (trial) => {
      const frame = Math.round((Math.min(this.time, trial.duration) / Math.max(trial.duration, 1e-9)) * (trial.info.contacts.length - 1));
      const [left, right] = trial.info.contacts[frame] ?? [];
      return left === undefined ? '–' : `${left} left, ${right} right`;
    };
    $('stage').textContent = trials.map((t) => this.stageAt(Math.min(this.time, t.duration), t.info).stage).join(' | ');
    $('contacts').textContent = trials.map(contacts).join(' | ');
  }

  setPlaying(playing) {
    if (playing && this.loaded && this.time >= this.loaded.duration) this.seek(0);
    this.playing = playing && !!this.loaded;
    $('play').textContent = this.playing ? 'Pause' : 'Play';
  }

  tick(now) {
    if (this.playing && this.last !== null) {
      this.seek(this.time + (now - this.last) / 1000);
      if (this.time >= this.loaded.duration) this.setPlaying(false);
    }
    this.last = now;
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    requestAnimationFrame((t) => this.tick(t));
  }
}

// `#replay=3&at=lift:0.5`: replay 3, paused half-way through its lift stage.
async function openFromLink(viewer) {
  const link = new URLSearchParams(location.hash.slice(1));
  const asked = link.get('replay');
  if (asked === 'none') return 'empty';
  const index = asked === null ? 0 : Number(asked);
  if (!Number.isInteger(index) || index < 0 || index >= replays.length) throw new Error(`no replay ${asked} on this page`);
  await viewer.load(index);
  const at = link.get('at');
  if (at) {
    const [stage, fraction] = at.split(':');
    const span = viewer.loaded.info.stages.find((s) => s.stage === stage);
    if (!span) throw new Error(`replay ${index} has no stage ${stage}`);
    viewer.seek(span.start + Number(fraction ?? 0.5) * (span.end - span.start));
  }
  return viewer.stageAt(viewer.time).stage;
}

// A link in the page (`<a data-open-replay=3>`) opens that replay.
function openLinks(viewer) {
  for (const link of document.querySelectorAll('[data-open-replay]')) {
    link.addEventListener('click', (e) => {
      e.preventDefault();
      viewer.load(Number(link.dataset.openReplay)).then(() => viewer.setPlaying(true));
      $('viewer').scrollIntoView({ block: 'start' });
    });
  }
}

if (canvas && replays.length > 0) {
  const viewer = new Viewer();
  for (const row of document.querySelectorAll('#replay-list tbody tr')) {
    const open = () => viewer.load(Number(row.dataset.replay)).then(() => viewer.setPlaying(true));
    row.addEventListener('click', open);
    row.addEventListener('keydown', (e) => { if (e.key === 'Enter') open(); });
  }
  openLinks(viewer);
  openFromLink(viewer).then((shown) => {
    if (location.hash) $('viewer').scrollIntoView({ block: 'start' });
    // Two frames later the shown moment is on the canvas.
    requestAnimationFrame(() => requestAnimationFrame(() => {
      const rect = canvas.getBoundingClientRect();
      document.documentElement.dataset.canvasRect = [rect.left, rect.top, rect.width, rect.height].map(Math.round).join(',');
      document.documentElement.dataset.viewer = `drawn:${shown}`;
    }));
  }).catch((e) => console.error(`replay viewer: ${e.message || e}`));
}
