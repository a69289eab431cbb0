// The sceneflow viewer: frame t (red), frame t+1 (green) and frame t moved by a flow (blue), in three.js.
// The data block is written by sceneflow::viz::viewer_html (src/viz/viewer.cpp): per pair, int16 arrays with an
// offset and a step, base64.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const api = { ready: false, firstFrameMs: null, moduleStartMs: performance.now(), pairLoadedMs: null };
window.sceneflowViewer = api;

const COLOURS = { t: [220, 30, 30], t1: [20, 170, 40], warped: [0, 90, 255], arrows: [240, 200, 40] };

function base64Bytes(text) {
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

function decode(array, count) {
  const bytes = base64Bytes(array.data);
  const q = new Int16Array(bytes.buffer, 0, count * 3);
  const out = new Float32Array(count * 3);
  for (let i = 0; i < count; ++i) {
    for (let c = 0; c < 3; ++c) out[i * 3 + c] = array.offset[c] + array.scale * q[i * 3 + c];
  }
  return out;
}

function srgb(rgb) {
  return new THREE.Color().setRGB(rgb[0] / 255, rgb[1] / 255, rgb[2] / 255, THREE.SRGBColorSpace);
}

// As sceneflow::viz::flow_colours: hue = direction in the x-y plane, saturation = magnitude / largest magnitude.
function flowColours(flow, n) {
  const out = new Float32Array(n * 3);
  let largest = 0;
  for (let i = 0; i < n; ++i) largest = Math.max(largest, Math.hypot(flow[3 * i], flow[3 * i + 1], flow[3 * i + 2]));
  if (!(largest > 0)) largest = 1;
  const colour = new THREE.Color();
  for (let i = 0; i < n; ++i) {
    const m = Math.hypot(flow[3 * i], flow[3 * i + 1], flow[3 * i + 2]);
    const hue = (Math.atan2(flow[3 * i + 1], flow[3 * i]) / (2 * Math.PI) + 1) % 1;
    colour.setHSL(hue, 1, 1 - 0.5 * Math.min(1, m / largest), THREE.SRGBColorSpace);
    out[3 * i] = colour.r;
    out[3 * i + 1] = colour.g;
    out[3 * i + 2] = colour.b;
  }
  return out;
}

// End-point error: blue (0) through yellow to red (errorScale metres or more).
function errorColours(epe, n, scale) {
  const out = new Float32Array(n * 3);
  const colour = new THREE.Color();
  for (let i = 0; i < n; ++i) {
    const s = Math.min(1, epe[i] / scale);
    if (s < 0.5) colour.setRGB(0.2 + 1.6 * s, 0.4 + 1.2 * s, 1 - 2 * s, THREE.SRGBColorSpace);
    else colour.setRGB(1, 1 - 2 * (s - 0.5), 0, THREE.SRGBColorSpace);
    out[3 * i] = colour.r;
    out[3 * i + 1] = colour.g;
    out[3 * i + 2] = colour.b;
  }
  return out;
}

function errors(a, b, n) {
  const out = new Float32Array(n);
  for (let i = 0; i < n; ++i) {
    out[i] = Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);
  }
  return out;
}

function mean(values) {
  let sum = 0;
  for (const v of values) sum += v;
  return values.length ? sum / values.length : 0;
}

const data = JSON.parse(document.getElementById('sceneflow-data').textContent);
const $ = (id) => document.getElementById(id);
const ui = {
  t: $('layer-t'), t1: $('layer-t1'), warped: $('layer-warped'), arrows: $('layer-arrows'), source: $('flow-source'),
  colour: $('colour-mode'), side: $('side-by-side'), size: $('point-size'), frame: $('frame'), play: $('play'),
};
$('title').textContent = data.title;

const container = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: false });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(container.clientWidth, container.clientHeight);
renderer.setClearColor(0x16181c);
renderer.setScissorTest(true);
container.appendChild(renderer.domElement);

const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(60, 1, 0.1, 2000);
camera.up.set(0, 0, 1);  // z up, as the sensor frame
const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener('change', () => requestRender());

let current = null;  // the shown pair: decoded arrays and three.js objects

function pointsObject(positions, rgb) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const material = new THREE.PointsMaterial({ size: Number(ui.size.value), sizeAttenuation: false, color: srgb(rgb) });
  const points = new THREE.Points(geometry, material);
  scene.add(points);
  return points;
}

function warpedPositions(pos1, flow, n) {
  const out = new Float32Array(n * 3);
  for (let i = 0; i < 3 * n; ++i) out[i] = pos1[i] + flow[i];
  return out;
}

function arrowsObject(pos1, flow, n) {
  const count = Math.min(n, Math.max(0, data.arrowCount));
  const positions = new Float32Array(count * 6);
  for (let k = 0; k < count; ++k) {
    const i = Math.floor((k * n) / count);
    for (let c = 0; c < 3; ++c) {
      positions[6 * k + c] = pos1[3 * i + c];
      positions[6 * k + 3 + c] = pos1[3 * i + c] + flow[3 * i + c];
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  const lines = new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color: srgb(COLOURS.arrows) }));
  scene.add(lines);
  return lines;
}

function disposeCurrent() {
  if (!current) return;
  for (const object of current.objects) {
    scene.remove(object);
    object.geometry.dispose();
    object.material.dispose();
  }
}

// Flows of the shown pair by key: "p0", "p1", ... (predictions) and "gt".
function loadFrame(index) {
  disposeCurrent();
  const f = data.frames[index];
  const pos1 = decode(f.pos1, f.n1), pos2 = decode(f.pos2, f.n2);
  const flows = {};
  f.predictions.forEach((p, k) => { flows['p' + k] = { name: p.name, flow: decode(p.flow, f.n1) }; });
  if (f.groundTruth) flows.gt = { name: 'ground truth', flow: decode(f.groundTruth, f.n1) };
  const t = pointsObject(pos1, COLOURS.t), t1 = pointsObject(pos2, COLOURS.t1);
  const warped = {}, arrows = {};
  for (const [key, value] of Object.entries(flows)) {
    warped[key] = pointsObject(warpedPositions(pos1, value.flow, f.n1), COLOURS.warped);
    arrows[key] = arrowsObject(pos1, value.flow, f.n1);
  }
  const previous = ui.source.value;
  ui.source.replaceChildren();
  for (const [key, value] of Object.entries(flows)) ui.source.add(new Option('t + ' + value.name, key));
  if (flows[previous]) ui.source.value = previous;
  const epe = {};
  if (flows.gt) for (const key of Object.keys(flows)) if (key !== 'gt') epe[key] = errors(flows[key].flow, flows.gt.flow, f.n1);
  current = { index, f, pos1, pos2, flows, t, t1, warped, arrows, epe, colourKey: null,
              objects: [t, t1, ...Object.values(warped), ...Object.values(arrows)] };
  $('frame-name').textContent = `${index + 1}/${data.frames.length}  ${f.name}`;
  const lines = [`${f.n1} points at t, ${f.n2} at t+1`];
  for (const [key, value] of Object.entries(epe)) lines.push(`EPE3D ${flows[key].name}: ${mean(value).toFixed(4)} m`);
  $('stats').textContent = lines.join('\n');
  $('stats').style.whiteSpace = 'pre';
  ui.side.disabled = !(flows.gt && Object.keys(flows).length > 1);
  update();
}

function frameCamera() {
  const box = new THREE.Box3().setFromBufferAttribute(current.t.geometry.getAttribute('position'));
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const radius = Math.max(2, Math.min(80, 0.5 * size.length()));
  // From behind, left and above, far enough for the bounding sphere to fit the 60° field of view.
  const direction = new THREE.Vector3(-0.75, -0.35, 0.55).normalize();
  controls.target.copy(centre);
  camera.position.copy(centre).addScaledVector(direction, 1.4 * radius);
  camera.near = radius / 200;
  camera.far = radius * 40;
  camera.updateProjectionMatrix();
  controls.update();
}

// The flow shown as "t + flow" (and beside ground truth in side-by-side view).
function shownKey() {
  return ui.source.value || Object.keys(current.flows)[0];
}

function errorKey() {
  const key = shownKey();
  if (current.epe[key]) return key;
  return Object.keys(current.epe)[0];
}

function update() {
  if (!current) return;
  const size = Number(ui.size.value);
  for (const object of current.objects) if (object.isPoints) object.material.size = size;
  const mode = ui.colour.value;
  const key = mode === 'flow' ? shownKey() : mode === 'error' ? errorKey() : null;
  const colourKey = key ? mode + ':' + key : null;
  if (colourKey !== current.colourKey) {
    const geometry = current.t.geometry;
    if (key) {
      const colours = mode === 'flow' ? flowColours(current.flows[key].flow, current.f.n1)
                                      : errorColours(current.epe[key], current.f.n1, data.errorScale);
      geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
      current.t.material.vertexColors = true;
      current.t.material.color.set(0xffffff);
    } else {
      geometry.deleteAttribute('color');
      current.t.material.vertexColors = false;
      current.t.material.color.copy(srgb(COLOURS.t));
    }
    current.t.material.needsUpdate = true;
    current.colourKey = colourKey;
  }
  const legend = $('legend');
  if (mode === 'error' && !key) legend.textContent = 'no ground truth: no error to colour by';
  else if (mode === 'error') legend.textContent = `blue 0 m, yellow ${(data.errorScale / 2).toFixed(2)} m, red ≥ ${data.errorScale} m (${current.flows[key].name} vs ground truth)`;
  else if (mode === 'flow') legend.textContent = 'white: no motion; hue: direction; saturation: magnitude';
  else legend.textContent = '';
  requestRender();
}

// Viewports: one, or ground truth (left) beside the chosen flow (right).
function viewports() {
  const w = container.clientWidth, h = container.clientHeight;
  const side = !ui.side.disabled && ui.side.checked && shownKey() !== 'gt';
  if (!side) return [{ x: 0, y: 0, w, h, key: shownKey() }];
  const half = Math.floor(w / 2);
  return [{ x: 0, y: 0, w: half, h, key: 'gt' }, { x: half, y: 0, w: w - half, h, key: shownKey() }];
}

let pending = false;
function requestRender() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => {
    pending = false;
    render();
    if (!api.ready) {
      api.firstFrameMs = performance.now();
      api.ready = true;
    }
  });
}

function render() {
  if (!current) return;
  const ports = viewports();
  const captions = $('captions');
  captions.replaceChildren();
  for (const port of ports) {
    for (const [key, object] of Object.entries(current.warped)) object.visible = ui.warped.checked && key === port.key;
    for (const [key, object] of Object.entries(current.arrows)) object.visible = ui.arrows.checked && key === port.key;
    current.t.visible = ui.t.checked;
    current.t1.visible = ui.t1.checked;
    camera.aspect = port.w / port.h;
    camera.updateProjectionMatrix();
    renderer.setViewport(port.x, port.y, port.w, port.h);
    renderer.setScissor(port.x, port.y, port.w, port.h);
    renderer.render(scene, camera);
    if (ports.length > 1) {
      const caption = document.createElement('div');
      caption.textContent = 't + ' + current.flows[port.key].name;
      captions.appendChild(caption);
    }
  }
}

// Hover: the frame-t point nearest the cursor on screen (within 8 px), with its flows and end-point error.
const tooltip = $('tooltip');
function pick(clientX, clientY) {
  if (!current || !ui.t.checked) return null;
  const rect = renderer.domElement.getBoundingClientRect();
  const x = clientX - rect.left, y = clientY - rect.top;
  const port = viewports().find((p) => x >= p.x && x < p.x + p.w) || viewports()[0];
  camera.aspect = port.w / port.h;
  camera.updateProjectionMatrix();
  const m = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse).elements;
  const p = current.pos1;
  let best = -1, bestDepth = Infinity;
  for (let i = 0; i < current.f.n1; ++i) {
    const px = p[3 * i], py = p[3 * i + 1], pz = p[3 * i + 2];
    const w = m[3] * px + m[7] * py + m[11] * pz + m[15];
    if (w <= 0) continue;
    const sx = port.x + ((m[0] * px + m[4] * py + m[8] * pz + m[12]) / w * 0.5 + 0.5) * port.w;
    const sy = (1 - ((m[1] * px + m[5] * py + m[9] * pz + m[13]) / w * 0.5 + 0.5)) * port.h;
    if (Math.abs(sx - x) > 8 || Math.abs(sy - y) > 8) continue;
    if (w < bestDepth) { bestDepth = w; best = i; }
  }
  return best;
}

function describe(i) {
  const v = (a) => `(${a[3 * i].toFixed(3)}, ${a[3 * i + 1].toFixed(3)}, ${a[3 * i + 2].toFixed(3)})`;
  const lines = [`point ${i}  at ${v(current.pos1)}`];
  for (const [key, value] of Object.entries(current.flows)) {
    const f = value.flow;
    const norm = Math.hypot(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
    lines.push(`${value.name}: ${v(f)}  |${norm.toFixed(3)}| m`);
  }
  for (const [key, value] of Object.entries(current.epe)) lines.push(`EPE ${current.flows[key].name}: ${value[i].toFixed(4)} m`);
  return lines.join('\n');
}

let hoverQueued = null;
renderer.domElement.addEventListener('pointermove', (event) => {
  const first = hoverQueued === null;
  hoverQueued = { x: event.clientX, y: event.clientY };
  if (!first) return;
  requestAnimationFrame(() => {
    const { x, y } = hoverQueued;
    hoverQueued = null;
    const i = pick(x, y);
    if (i === null || i < 0) { tooltip.style.display = 'none'; return; }
    tooltip.textContent = describe(i);
    tooltip.style.left = x + 14 + 'px';
    tooltip.style.top = y + 14 + 'px';
    tooltip.style.display = 'block';
  });
});
renderer.domElement.addEventListener('pointerleave', () => { tooltip.style.display = 'none'; });

for (const element of [ui.t, ui.t1, ui.warped, ui.arrows, ui.source, ui.colour, ui.side, ui.size]) {
  element.addEventListener('input', update);
  element.addEventListener('change', update);
}
ui.frame.max = String(data.frames.length - 1);
ui.frame.addEventListener('input', () => loadFrame(Number(ui.frame.value)));
$('timeline').style.display = data.frames.length > 1 ? 'flex' : 'none';
let timer = null;
ui.play.addEventListener('click', () => {
  if (timer) {
    clearInterval(timer);
    timer = null;
    ui.play.textContent = 'play';
    return;
  }
  ui.play.textContent = 'pause';
  timer = setInterval(() => {
    ui.frame.value = String((Number(ui.frame.value) + 1) % data.frames.length);
    loadFrame(Number(ui.frame.value));
  }, 500);
});
window.addEventListener('resize', () => {
  renderer.setSize(container.clientWidth, container.clientHeight);
  requestRender();
});

// For scripted checks (the browser test): the shown pair's frame-t bounds on screen, in CSS pixels.
api.frameCount = data.frames.length;
api.showFrame = (i) => { ui.frame.value = String(i); loadFrame(i); };
api.screenBounds = () => {
  const port = viewports()[0];
  camera.aspect = port.w / port.h;
  camera.updateProjectionMatrix();
  const box = { left: Infinity, top: Infinity, right: -Infinity, bottom: -Infinity };
  const v = new THREE.Vector3();
  const warped = current.warped[shownKey()].geometry.getAttribute('position').array;
  for (const points of [current.pos1, current.pos2, warped]) {
    for (let i = 0; i < points.length; i += 3) {
      v.set(points[i], points[i + 1], points[i + 2]).project(camera);
      if (v.z < -1 || v.z > 1) continue;
      const sx = (v.x * 0.5 + 0.5) * port.w, sy = (1 - (v.y * 0.5 + 0.5)) * port.h;
      box.left = Math.min(box.left, sx); box.right = Math.max(box.right, sx);
      box.top = Math.min(box.top, sy); box.bottom = Math.max(box.bottom, sy);
    }
  }
  return box;
};

// The frame-t point whose projection is nearest the middle of the view, in CSS pixels (for hover checks).
api.nearestScreenPoint = () => {
  const port = viewports()[0];
  camera.aspect = port.w / port.h;
  camera.updateProjectionMatrix();
  const v = new THREE.Vector3();
  let best = null;
  for (let i = 0; i < current.f.n1; ++i) {
    v.set(current.pos1[3 * i], current.pos1[3 * i + 1], current.pos1[3 * i + 2]).project(camera);
    if (v.z < -1 || v.z > 1) continue;
    const x = (v.x * 0.5 + 0.5) * port.w, y = (1 - (v.y * 0.5 + 0.5)) * port.h;
    const d = Math.hypot(x - port.w * 0.6, y - port.h * 0.5);
    if (!best || d < best.d) best = { x, y, d, index: i };
  }
  return best;
};

loadFrame(0);
api.pairLoadedMs = performance.now();
frameCamera();
requestRender();
