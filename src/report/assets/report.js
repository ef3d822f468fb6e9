// The urtrace report's viewer: draws every figure of the page from the data the C++ writer inlined
// (<script id="urtrace-data">). Plotly comes inlined before this script (window.Plotly); three and
// its orbit controls are bundled into it by esbuild at build time. Nothing is fetched or imported
// at run time, so the page works from file://.
import {
  AmbientLight,
  BoxGeometry,
  BufferGeometry,
  CapsuleGeometry,
  Color,
  DirectionalLight,
  Float32BufferAttribute,
  GridHelper,
  Group,
  Line,
  LineBasicMaterial,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// what the browser test reads: every plot and viewer by figure id, any error drawing them, each
// figure's draw time [ms], the WebGL contexts the browser took back, and `ready` once the figures
// on the first screen are drawn
const state = { plots: {}, viewers: {}, errors: [], drawMs: {}, contextsLost: 0, ready: false };
window.urtraceReport = state;
document.addEventListener('webglcontextlost', () => { state.contextsLost += 1; }, true);

const kPlotConfig = { responsive: true, displaylogo: false };

function drawPlot(el, fig) {
  const layout = Object.assign(
    {
      margin: { l: 70, r: 20, t: 10, b: 50 },
      legend: { orientation: 'h', y: -0.2 },
      font: { size: 12 },
      height: 380,
    },
    fig.layout || {},
  );
  el.style.height = layout.height + 'px';
  return window.Plotly.newPlot(el, fig.traces, layout, kPlotConfig).then(() => {
    state.plots[fig.id] = el;
  });
}

// one mesh along a segment a-b: a capsule of the given radius whose axis (three's y) is turned
// onto the segment
const kUp = new Vector3(0, 1, 0);
function placeAlong(mesh, a, b) {
  const d = new Vector3().subVectors(b, a);
  const length = d.length();
  mesh.position.copy(a).addScaledVector(d, 0.5);
  if (length > 1e-9) mesh.quaternion.setFromUnitVectors(kUp, d.multiplyScalar(1 / length));
}

function polyline(points, color, opacity) {
  const g = new BufferGeometry();
  g.setAttribute('position', new Float32BufferAttribute(points, 3));
  const m = new LineBasicMaterial({ color, transparent: opacity < 1, opacity });
  return new Line(g, m);
}

function obstacleMesh(o) {
  const material = new MeshStandardMaterial({
    color: 0xd04040,
    transparent: true,
    opacity: 0.55,
    roughness: 0.6,
  });
  if (o.type === 'sphere') {
    const m = new Mesh(new SphereGeometry(o.radius_m, 32, 16), material);
    m.position.fromArray(o.center_m);
    return m;
  }
  if (o.type === 'capsule') {
    const a = new Vector3().fromArray(o.from_m), b = new Vector3().fromArray(o.to_m);
    const m = new Mesh(new CapsuleGeometry(o.radius_m, a.distanceTo(b), 8, 24), material);
    placeAlong(m, a, b);
    return m;
  }
  const h = o.half_extents_m;
  const m = new Mesh(new BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]), material);
  const r = o.rotation || [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const rot = new Matrix4().set(
    r[0][0], r[0][1], r[0][2], 0,
    r[1][0], r[1][1], r[1][2], 0,
    r[2][0], r[2][1], r[2][2], 0,
    0, 0, 0, 1);
  m.quaternion.setFromRotationMatrix(rot);
  m.position.fromArray(o.center_m);
  return m;
}

// A 3D view of the arm replaying one or more runs: the link capsules' end points per frame come
// from urtrace's forward kinematics on the robot table (computed by the C++ writer); this code
// only places meshes between them.
class Replay {
  constructor(el, fig) {
    this.fig = fig;
    this.el = el;
    this.run = 0;
    this.frame = 0;
    this.playing = false;
    this.speed = 1;
    this.clock = 0;
    this.build();
  }

  build() {
    const fig = this.fig;
    const controls = document.createElement('div');
    controls.className = 'replay-controls';
    this.playButton = document.createElement('button');
    this.playButton.type = 'button';
    this.playButton.dataset.role = 'play';
    this.playButton.textContent = '▶ play';
    this.slider = document.createElement('input');
    this.slider.type = 'range';
    this.slider.dataset.role = 'time';
    this.slider.min = '0';
    this.clockLabel = document.createElement('span');
    this.clockLabel.className = 'replay-clock';
    this.runSelect = document.createElement('select');
    this.runSelect.dataset.role = 'run';
    fig.runs.forEach((r, i) => {
      const o = document.createElement('option');
      o.value = String(i);
      o.textContent = r.label;
      this.runSelect.appendChild(o);
    });
    this.speedSelect = document.createElement('select');
    this.speedSelect.dataset.role = 'speed';
    for (const s of [0.25, 0.5, 1, 2, 4]) {
      const o = document.createElement('option');
      o.value = String(s);
      o.textContent = s + '×';
      if (s === 1) o.selected = true;
      this.speedSelect.appendChild(o);
    }
    controls.append(this.playButton, this.slider, this.clockLabel, this.runSelect,
                    this.speedSelect);
    if (fig.runs.length < 2) this.runSelect.style.display = 'none';
    this.canvas = document.createElement('canvas');
    this.canvas.className = 'replay-canvas';
    const hint = document.createElement('div');
    hint.className = 'replay-hint';
    hint.textContent = 'drag to rotate, right-drag to pan, wheel to zoom';
    this.el.append(controls, this.canvas, hint);

    const width = Math.max(320, this.el.clientWidth || 800), height = 460;
    this.renderer = new WebGLRenderer({
      canvas: this.canvas,
      antialias: true,
      preserveDrawingBuffer: true,  // the test reads the pixels back
    });
    this.renderer.setPixelRatio(1);
    this.renderer.setSize(width, height, false);
    this.canvas.style.width = '100%';
    this.scene = new Scene();
    this.scene.background = new Color(0xf4f6f8);
    this.scene.add(new AmbientLight(0xffffff, 0.9));
    const sun = new DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);
    const grid = new GridHelper(2, 20, 0x8899aa, 0xccd4dc);
    grid.rotation.x = Math.PI / 2;  // urtrace's z is up
    this.scene.add(grid);

    // the contour and the paths, drawn once
    for (const l of fig.lines || []) this.scene.add(polyline(l.points, l.color, l.opacity ?? 1));
    for (const o of fig.obstacles || []) this.scene.add(obstacleMesh(o));

    // one arm (six capsules) and its tool trail per run; only the chosen run's arm is shown
    this.arms = fig.runs.map((r, i) => {
      const group = new Group();
      const meshes = fig.radii.map((radius, k) => {
        const a = new Vector3().fromArray(r.seg, 6 * k);
        const b = new Vector3().fromArray(r.seg, 6 * k + 3);
        const color = k % 2 ? 0x5a6b7d : r.color;
        const m = new Mesh(new CapsuleGeometry(radius, a.distanceTo(b), 8, 24),
                           new MeshStandardMaterial({ color, roughness: 0.5, metalness: 0.1 }));
        group.add(m);
        return m;
      });
      const trail = polyline(r.tool, r.color, 1);
      trail.geometry.setDrawRange(0, 1);
      this.scene.add(trail);
      this.scene.add(group);
      group.visible = i === 0;
      return { group, meshes, trail };
    });

    const c = new Vector3().fromArray(fig.center || [0, 0, 0.3]);
    this.camera = new PerspectiveCamera(40, width / height, 0.01, 50);
    this.camera.up.set(0, 0, 1);
    const reach = fig.extent || 1.2;
    this.camera.position.set(c.x + 1.1 * reach, c.y - 1.4 * reach, c.z + 0.9 * reach);
    this.orbit = new OrbitControls(this.camera, this.canvas);
    this.orbit.target.copy(c);
    this.orbit.update();
    this.orbit.addEventListener('change', () => this.render());

    this.playButton.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    this.slider.addEventListener('input', () => {
      this.pause();
      this.show(Number(this.slider.value));
    });
    this.runSelect.addEventListener('change', () => this.choose(Number(this.runSelect.value)));
    this.speedSelect.addEventListener('change', () => {
      this.speed = Number(this.speedSelect.value);
    });
    this.choose(0);
  }

  frames() {
    return this.fig.runs[this.run].t.length;
  }

  choose(i) {
    this.run = i;
    this.arms.forEach((a, k) => (a.group.visible = k === i));
    this.slider.max = String(this.frames() - 1);
    this.show(Math.min(this.frame, this.frames() - 1));
  }

  show(frame) {
    const r = this.fig.runs[this.run];
    this.frame = frame;
    this.clock = r.t[frame];
    const arm = this.arms[this.run];
    const stride = 6 * this.fig.radii.length;
    const a = new Vector3(), b = new Vector3();
    arm.meshes.forEach((m, k) => {
      a.fromArray(r.seg, frame * stride + 6 * k);
      b.fromArray(r.seg, frame * stride + 6 * k + 3);
      placeAlong(m, a, b);
    });
    arm.trail.geometry.setDrawRange(0, frame + 1);
    this.slider.value = String(frame);
    this.clockLabel.textContent = r.t[frame].toFixed(2) + ' s';
    this.render();
  }

  play() {
    const r = this.fig.runs[this.run];
    if (this.frame >= this.frames() - 1) this.show(0);
    this.playing = true;
    this.playButton.textContent = '❚❚ pause';
    let last = performance.now();
    const step = (now) => {
      if (!this.playing) return;
      this.clock += ((now - last) / 1000) * this.speed;
      last = now;
      let f = this.frame;
      while (f < r.t.length - 1 && r.t[f + 1] <= this.clock) ++f;
      const clock = this.clock;
      this.show(f);
      this.clock = clock;
      if (f >= r.t.length - 1) {
        this.pause();
        this.playButton.textContent = '↻ replay';
        return;
      }
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  }

  pause() {
    this.playing = false;
    this.playButton.textContent = '▶ play';
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}

// one figure, timed from its start to the end of its drawing
function drawFigure(el, fig) {
  const start = performance.now();
  const done = () => { state.drawMs[fig.id] = performance.now() - start; };
  try {
    if (fig.kind === 'replay3d') {
      state.viewers[fig.id] = new Replay(el, fig);
      done();
      return Promise.resolve();
    }
    return drawPlot(el, fig).then(done).catch((e) => state.errors.push(fig.id + ': ' + e));
  } catch (e) {
    state.errors.push(fig.id + ': ' + e);
    console.error('urtrace report: figure ' + fig.id, e);
    return Promise.resolve();
  }
}

// Figures are drawn as they come near the screen: a long page (the study's) opens in a few
// seconds instead of drawing every plot first, and the 3D views take their WebGL contexts (which
// browsers cap) only when looked at. state.drawAll() draws the rest at once (printing, tests).
function drawAll() {
  const data = JSON.parse(document.getElementById('urtrace-data').textContent);
  const pending = new Map();  // element -> figure, not drawn yet
  for (const fig of data.figures) {
    const el = document.querySelector('[data-figure="' + fig.id + '"]');
    if (el) pending.set(el, fig);
    else state.errors.push('no element for figure ' + fig.id);
  }
  const draw = (el) => {
    const fig = pending.get(el);
    if (!fig) return Promise.resolve();
    pending.delete(el);
    return drawFigure(el, fig);
  };
  state.drawAll = () => Promise.all([...pending.keys()].map(draw));
  window.addEventListener('beforeprint', () => state.drawAll());  // a printout holds every figure
  if (!('IntersectionObserver' in window)) {
    state.drawAll().then(() => { state.ready = true; });
    return;
  }
  let first = true;
  const observer = new IntersectionObserver((entries) => {
    const drawn = [];
    for (const e of entries)
      if (e.isIntersecting) {
        observer.unobserve(e.target);
        drawn.push(draw(e.target));
      }
    if (first) {
      first = false;
      Promise.all(drawn).then(() => { state.ready = true; });
    }
  }, { rootMargin: '600px 0px' });
  for (const el of pending.keys()) observer.observe(el);
  if (pending.size === 0) state.ready = true;
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', drawAll);
else drawAll();
