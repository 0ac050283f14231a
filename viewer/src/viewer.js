// The browser viewer of a solved run (`penumbra view OUT -o viewer.html`):
// the solved mesh with orbit controls, element edges, critical curves, false
// colour and exposure, and a click that reads B and H at the picked point.
//
// The page is one HTML file: `penumbra view` writes the solution's data as
// JSON into <script id="penumbra-solution"> and this script (bundled with
// three.js by esbuild, viewer/CMakeLists.txt) after it; nothing is fetched.
// Data (src/output/viewer.h has the writer's side): per display vertex a
// position, B and H (one vertex per DOF, output/display_mesh.h, so values
// jump across degree-0 curves), triangles, the face of each triangle, for
// quadratic elements the six nodes of each element, element edges and
// critical curves as segments. Float arrays are little-endian float32,
// index arrays uint32, both base64.
//
// Picking is done here, in doubles, not by the GPU: a ray through the pixel
// against every front-facing triangle. B and H at the hit are the basis's
// values there, evaluated as src/basis/basis.cpp does: for constant,
// Gouraud and linear elements the barycentric blend of the triangle's three
// vertex values (the hat functions at the point: constant elements have the
// same value at their three vertices); for quadratic elements the six
// Lagrange functions of the element, lambda_k (2 lambda_k - 1) at the
// corners and 4 lambda_k lambda_(k+1) at the edge midpoints, at the point's
// barycentric coordinates in the whole element. The picture itself shows a
// quadratic element as its four linear sub-triangles (as radiosity.glb does).
import {
  BufferAttribute,
  BufferGeometry,
  ColorManagement,
  FrontSide,
  LinearSRGBColorSpace,
  LineBasicMaterial,
  LineSegments,
  Mesh,
  MeshBasicMaterial,
  PerspectiveCamera,
  Scene,
  ShaderMaterial,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// Colours are written as display (sRGB) values and the surface shader does
// its own tone mapping and sRGB encoding, so three.js converts nothing.
ColorManagement.enabled = false;

// Log-luminance false colour spans this many decades below the luminance
// that the exposure maps to white.
const kDecades = 3;
// False-colour ramp: dark blue, sky blue, green, yellow, red at t = 0,
// 0.25, 0.5, 0.75, 1 (display values, interpolated linearly). The same
// stops go into the shader and into the legend.
const kRamp = [
  [0.05, 0.03, 0.45],
  [0.0, 0.55, 1.0],
  [0.1, 0.8, 0.25],
  [1.0, 0.85, 0.0],
  [0.85, 0.1, 0.05],
];
// Element edges as `penumbra render --overlay mesh` draws them; critical
// curves coloured by degree as `penumbra lines` does (0 magenta, 1 orange,
// 2 red).
const kEdgeColour = [0.12, 0.2, 0.6];
const kDegreeColour = [
  [1.0, 0.0, 1.0],
  [1.0, 0.55, 0.0],
  [1.0, 0.0, 0.0],
];

function decode(base64, Type) {
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return new Type(bytes.buffer);
}

function readSolution() {
  const node = document.getElementById('penumbra-solution');
  const d = JSON.parse(node.textContent);
  if (d.format !== 'penumbra-viewer-1') throw new Error('not a Penumbra viewer file: ' + d.format);
  return {
    ...d,
    position: decode(d.position, Float32Array),
    radiosity: decode(d.radiosity, Float32Array),
    irradiance: decode(d.irradiance, Float32Array),
    triangles: decode(d.triangles, Uint32Array),
    triangleFace: decode(d.triangle_face, Uint32Array),
    elementNodes: d.element_nodes ? decode(d.element_nodes, Uint32Array) : null,
    edges: decode(d.element_edges, Float32Array),
    critical: decode(d.critical, Float32Array),
    criticalDegree: decode(d.critical_degree, Uint32Array),
  };
}

const vertexShader = `
attribute vec3 radiosity;
attribute vec3 irradiance;
uniform int quantity;
varying vec3 value;
void main() {
  value = quantity == 0 ? radiosity : irradiance;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;

function rampGlsl() {
  const c = kRamp.map((s) => `vec3(${s.map((x) => x.toFixed(4)).join(', ')})`);
  return `
vec3 ramp(float t) {
  float s = clamp(t, 0.0, 1.0) * 4.0;
  if (s < 1.0) return mix(${c[0]}, ${c[1]}, s);
  if (s < 2.0) return mix(${c[1]}, ${c[2]}, s - 1.0);
  if (s < 3.0) return mix(${c[2]}, ${c[3]}, s - 2.0);
  return mix(${c[3]}, ${c[4]}, s - 3.0);
}`;
}

// Tone mapping as image.png's (output/field.h): the value times the
// exposure, clamped to [0, 1], sRGB-encoded.
const fragmentShader = `
uniform float exposure;
uniform bool falseColour;
uniform vec3 lumaWeights;
varying vec3 value;
${rampGlsl()}
float encode(float x) {
  x = clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}
void main() {
  if (falseColour) {
    float y = dot(value, lumaWeights) * exposure;
    gl_FragColor = vec4(ramp((log(max(y, 1e-30)) / log(10.0) + ${kDecades.toFixed(1)}) / ${kDecades.toFixed(1)}), 1.0);
  } else {
    vec3 c = value * exposure;
    gl_FragColor = vec4(encode(c.r), encode(c.g), encode(c.b), 1.0);
  }
}`;

function rampJs(t) {
  const s = Math.min(Math.max(t, 0), 1) * 4;
  const i = Math.min(3, Math.floor(s));
  const f = s - i;
  return kRamp[i].map((a, k) => a + (kRamp[i + 1][k] - a) * f);
}

function cssColour(c) {
  return `rgb(${c.map((x) => Math.round(255 * x)).join(',')})`;
}

function format(x) {
  if (x === 0) return '0';
  const a = Math.abs(x);
  return a >= 1e4 || a < 1e-3 ? x.toExponential(4) : x.toPrecision(5);
}

// Barycentric coordinates of p in triangle (a, b, c), in doubles: the
// sub-areas measured along the triangle's normal.
function barycentric(p, a, b, c) {
  const ab = sub(b, a), ac = sub(c, a);
  const n = cross(ab, ac);
  const nn = dot(n, n);
  const l1 = dot(cross(sub(p, a), ac), n) / nn;
  const l2 = dot(cross(ab, sub(p, a)), n) / nn;
  return [1 - l1 - l2, l1, l2];
}
function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
function cross(a, b) {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

class Viewer {
  constructor(data) {
    this.data = data;
    this.autoExposure = data.exposure;
    this.stops = 0;
    this.picks = [];
    const params = new URLSearchParams(window.location.search);
    this.params = params;

    this.renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.outputColorSpace = LinearSRGBColorSpace;
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setSize(window.innerWidth, window.innerHeight);
    this.renderer.setClearColor(0x000000);
    document.body.appendChild(this.renderer.domElement);

    this.scene = new Scene();
    this.buildSurface();
    this.edges = this.buildLines(data.edges, () => kEdgeColour);
    this.criticalLines = this.buildLines(data.critical, (i) => kDegreeColour[Math.min(2, data.criticalDegree[i])]);
    const diagonal = Math.hypot(...sub(data.bounds.hi, data.bounds.lo));
    this.marker = new Mesh(new SphereGeometry(0.006 * diagonal, 16, 8), new MeshBasicMaterial({ color: 0xffff00 }));
    this.marker.visible = false;
    this.scene.add(this.marker);

    const c = data.camera;
    this.camera = new PerspectiveCamera(c.fov, window.innerWidth / window.innerHeight, diagonal * 1e-3, diagonal * 100);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.resetView();
    this.controls.addEventListener('change', () => this.render());

    this.buildPanel();
    this.edges.visible = params.get('edges') === '1';
    this.criticalLines.visible = params.get('critical') === '1';
    this.material.uniforms.falseColour.value = params.get('false') === '1';
    this.material.uniforms.quantity.value = params.get('quantity') === 'H' ? 1 : 0;
    if (params.has('ev')) this.stops = Number(params.get('ev')) || 0;
    this.panel.style.display = params.get('ui') === '0' ? 'none' : '';
    this.syncPanel();

    window.addEventListener('resize', () => {
      this.camera.aspect = window.innerWidth / window.innerHeight;
      this.camera.updateProjectionMatrix();
      this.renderer.setSize(window.innerWidth, window.innerHeight);
      this.render();
    });
    this.listenForClicks();
    window.addEventListener('keydown', (e) => this.key(e));
    this.render();
    // ?pick=px,py;x,y,z;... picks at load, so that a link can open with a
    // reading shown: two numbers are a canvas pixel (CSS pixels from the top
    // left), three a world point.
    if (params.has('pick')) {
      for (const item of params.get('pick').split(';')) {
        const v = item.split(',').map(Number);
        if (v.length === 3) this.showPick({ query: v, ...this.pickPoint(...v) });
        else if (v.length === 2) this.showPick(this.pickScreen(...v));
      }
    }
  }

  buildSurface() {
    const d = this.data;
    const g = new BufferGeometry();
    g.setAttribute('position', new BufferAttribute(d.position, 3));
    g.setAttribute('radiosity', new BufferAttribute(d.radiosity, 3));
    g.setAttribute('irradiance', new BufferAttribute(d.irradiance, 3));
    g.setIndex(new BufferAttribute(d.triangles, 1));
    g.computeBoundingSphere();
    this.material = new ShaderMaterial({
      vertexShader,
      fragmentShader,
      uniforms: {
        exposure: { value: d.exposure },
        falseColour: { value: false },
        // The luminance weights of the photometric units (the page's
        // data.photometric, written from output/photometric.h).
        lumaWeights: { value: d.photometric.weights },
        quantity: { value: 0 },
      },
      // One-sided faces: their backs are not drawn (from outside a room one
      // sees into it); the lines lie on the surfaces, which are pushed back
      // in depth so that the lines win.
      side: FrontSide,
      polygonOffset: true,
      polygonOffsetFactor: 1,
      polygonOffsetUnits: 1,
    });
    this.surface = new Mesh(g, this.material);
    this.scene.add(this.surface);
  }

  buildLines(segments, colourOf) {
    const g = new BufferGeometry();
    g.setAttribute('position', new BufferAttribute(segments, 3));
    const colours = new Float32Array(segments.length);
    for (let i = 0; i < segments.length / 6; ++i) {
      const c = colourOf(i);
      colours.set(c, 6 * i);
      colours.set(c, 6 * i + 3);
    }
    g.setAttribute('color', new BufferAttribute(colours, 3));
    const lines = new LineSegments(g, new LineBasicMaterial({ vertexColors: true }));
    lines.visible = false;
    this.scene.add(lines);
    return lines;
  }

  resetView() {
    const c = this.data.camera;
    this.camera.position.set(...c.eye);
    this.camera.up.set(...c.up);
    this.camera.fov = c.fov;
    this.camera.updateProjectionMatrix();
    this.controls.target.set(...c.look_at);
    this.camera.lookAt(this.controls.target);
    this.controls.update();
  }

  render() {
    this.material.uniforms.exposure.value = this.autoExposure * Math.pow(2, this.stops);
    this.renderer.render(this.scene, this.camera);
  }

  // The nearest front-facing triangle hit by the ray through canvas pixel
  // (px, py), CSS pixels from the top left; null when the ray hits nothing.
  pickScreen(px, py) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new Vector3((px / rect.width) * 2 - 1, 1 - (py / rect.height) * 2, 0.5);
    ndc.unproject(this.camera);
    const o = this.camera.position.toArray();
    const dir = sub(ndc.toArray(), o);
    const hit = this.intersect(o, dir);
    const canvas = [rect.width, rect.height];
    if (!hit) return { pixel: [px, py], canvas, hit: false };
    return { pixel: [px, py], canvas, ...this.evaluate(hit.triangle, hit.point) };
  }

  // B and H at a world point: the triangle nearest to it (for a point on the
  // surface, the one that contains it).
  // The reading is at the point of that triangle nearest to (x, y, z), its
  // `distance` away (clamped barycentric coordinates: nearest for points on
  // or next to the surface).
  pickPoint(x, y, z) {
    const d = this.data, p = [x, y, z];
    let best = null;
    for (let t = 0; t < d.triangles.length / 3; ++t) {
      const [a, b, c] = this.corners(t);
      const l = barycentric(p, a, b, c).map((v) => Math.max(0, v));
      const s = l[0] + l[1] + l[2];
      const q = [0, 1, 2].map((k) => (l[0] * a[k] + l[1] * b[k] + l[2] * c[k]) / s);
      const distance = Math.hypot(...sub(p, q));
      if (!best || distance < best.distance) best = { t, q, distance };
    }
    if (!best) return { hit: false };
    return { ...this.evaluate(best.t, best.q), distance: best.distance };
  }

  corners(t) {
    const d = this.data, tri = d.triangles;
    return [0, 1, 2].map((k) => {
      const v = tri[3 * t + k];
      return [d.position[3 * v], d.position[3 * v + 1], d.position[3 * v + 2]];
    });
  }

  // Moller-Trumbore against every triangle, in doubles; a ray reaching a
  // triangle's back side passes through it, as the picture does not draw it.
  intersect(o, dir) {
    const tri = this.data.triangles;
    let best = null;
    for (let t = 0; t < tri.length / 3; ++t) {
      const [a, b, c] = this.corners(t);
      const e1 = sub(b, a), e2 = sub(c, a);
      const pv = cross(dir, e2);
      const det = dot(e1, pv);
      if (!(det > 0)) continue;  // back side or edge-on (counter-clockwise is front)
      const tv = sub(o, a);
      const u = dot(tv, pv) / det;
      if (u < 0 || u > 1) continue;
      const qv = cross(tv, e1);
      const v = dot(dir, qv) / det;
      if (v < 0 || u + v > 1) continue;
      const s = dot(e2, qv) / det;
      if (s > 0 && (!best || s < best.s)) best = { s, triangle: t };
    }
    if (!best) return null;
    best.point = [0, 1, 2].map((k) => o[k] + dir[k] * best.s);
    return best;
  }

  // The basis's B and H at point p of display triangle t (see the header).
  evaluate(t, p) {
    const d = this.data;
    const [a, b, c] = this.corners(t);
    const n = cross(sub(b, a), sub(c, a));
    const normal = n.map((x) => x / Math.hypot(...n));
    let nodes, weights, barycentricInElement, element;
    if (d.basis === 'quadratic') {
      element = Math.floor(t / 4);
      nodes = Array.from(d.elementNodes.subarray(6 * element, 6 * element + 6));
      const corner = (k) => [0, 1, 2].map((j) => d.position[3 * nodes[k] + j]);
      const l = barycentric(p, corner(0), corner(1), corner(2));
      barycentricInElement = l;
      weights = [
        l[0] * (2 * l[0] - 1), l[1] * (2 * l[1] - 1), l[2] * (2 * l[2] - 1),
        4 * l[0] * l[1], 4 * l[1] * l[2], 4 * l[2] * l[0],
      ];
    } else {
      element = t;
      nodes = [0, 1, 2].map((k) => d.triangles[3 * t + k]);
      weights = barycentric(p, a, b, c);
      barycentricInElement = weights;
    }
    const blend = (values) => [0, 1, 2].map((ch) =>
      nodes.reduce((sum, v, k) => sum + weights[k] * values[3 * v + ch], 0));
    return {
      hit: true,
      point: p,
      normal,
      face: d.triangleFace[t],
      element,
      barycentric: barycentricInElement,
      B: blend(d.radiosity),
      H: blend(d.irradiance),
    };
  }

  showPick(result) {
    this.picks.push(result);
    document.getElementById('penumbra-pick').textContent = JSON.stringify(this.picks);
    const out = this.readout;
    if (!result.hit) {
      out.textContent = 'nothing here';
      this.marker.visible = false;
    } else {
      const rgb = (v) => v.map(format).join(', ');
      out.textContent =
        `point ${rgb(result.point)} m\nface ${result.face}, element ${result.element}\n` +
        `B ${rgb(result.B)} W/m²\nH ${rgb(result.H)} W/m²`;
      this.marker.position.set(...result.point);
      this.marker.visible = true;
    }
    this.render();
  }

  listenForClicks() {
    const el = this.renderer.domElement;
    let down = null;
    el.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
    el.addEventListener('pointerup', (e) => {
      // A click, not the end of an orbit drag.
      if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) {
        const rect = el.getBoundingClientRect();
        this.showPick(this.pickScreen(e.clientX - rect.left, e.clientY - rect.top));
      }
      down = null;
    });
  }

  key(e) {
    if (e.target instanceof HTMLInputElement && e.target.type === 'range') return;
    const k = e.key.toLowerCase();
    if (k === 'e') this.edges.visible = !this.edges.visible;
    else if (k === 'c') this.criticalLines.visible = !this.criticalLines.visible;
    else if (k === 'f') this.material.uniforms.falseColour.value = !this.material.uniforms.falseColour.value;
    else if (k === 'h') this.material.uniforms.quantity.value ^= 1;
    else if (k === 'r') this.resetView();
    else if (k === '+' || k === '=') this.stops += 0.5;
    else if (k === '-') this.stops -= 0.5;
    else if (k === '0') this.stops = 0;
    else return;
    this.syncPanel();
    this.render();
  }

  buildPanel() {
    const style = document.createElement('style');
    style.textContent = `
html, body { margin: 0; height: 100%; overflow: hidden; background: #000; }
canvas { display: block; }
#panel { position: absolute; top: 8px; left: 8px; padding: 8px 10px; width: 290px;
  background: rgba(20, 20, 24, 0.82); color: #eee; font: 12px/1.45 system-ui, sans-serif;
  border-radius: 6px; user-select: none; }
#panel h1 { font-size: 13px; margin: 0 0 4px; font-weight: 600; word-break: break-all; }
#panel label { display: block; }
#panel input[type=range] { width: 150px; vertical-align: middle; }
#panel pre { margin: 6px 0 0; font: 11px/1.4 ui-monospace, monospace; white-space: pre-wrap; }
#legend { margin-top: 4px; }
#legend canvas { width: 100%; height: 10px; }
#legend div { display: flex; justify-content: space-between; font-size: 11px; }
.hint { color: #aaa; font-size: 11px; }`;
    document.head.appendChild(style);
    const p = document.createElement('div');
    p.id = 'panel';
    p.innerHTML = `
<h1></h1>
<div class="hint"></div>
<label><input type="checkbox" id="edges"> element edges (E)</label>
<label><input type="checkbox" id="critical"> critical curves (C): degree
  <span style="color:${cssColour(kDegreeColour[0])}">0</span>
  <span style="color:${cssColour(kDegreeColour[1])}">1</span>
  <span style="color:${cssColour(kDegreeColour[2])}">2</span></label>
<label><input type="checkbox" id="false"> false colour (F)</label>
<label><input type="checkbox" id="quantity"> show H instead of B (H)</label>
<label>exposure <input type="range" id="ev" min="-8" max="8" step="0.1"> <span id="ev-text"></span></label>
<div id="legend"><canvas width="256" height="1"></canvas><div><span></span><span></span><span></span><span></span></div></div>
<div class="hint">drag: orbit, right drag: pan, wheel: zoom, R: reset view, click: read B and H</div>
<pre id="readout">click a surface</pre>`;
    document.body.appendChild(p);
    const result = document.createElement('script');
    result.type = 'application/json';
    result.id = 'penumbra-pick';
    result.textContent = '[]';
    document.body.appendChild(result);
    this.panel = p;
    this.readout = p.querySelector('#readout');
    p.querySelector('h1').textContent = this.data.title;
    p.querySelector('.hint').textContent =
      `${this.data.basis} basis, ${this.data.elements} elements, ${this.data.critical_count} critical segments`;
    const legend = p.querySelector('#legend canvas').getContext('2d');
    for (let i = 0; i < 256; ++i) {
      legend.fillStyle = cssColour(rampJs(i / 255));
      legend.fillRect(i, 0, 1, 1);
    }
    const toggle = (id, apply) => p.querySelector('#' + id).addEventListener('change', (e) => {
      apply(e.target.checked);
      this.syncPanel();
      this.render();
    });
    toggle('edges', (on) => { this.edges.visible = on; });
    toggle('critical', (on) => { this.criticalLines.visible = on; });
    toggle('false', (on) => { this.material.uniforms.falseColour.value = on; });
    toggle('quantity', (on) => { this.material.uniforms.quantity.value = on ? 1 : 0; });
    p.querySelector('#ev').addEventListener('input', (e) => {
      this.stops = Number(e.target.value);
      this.syncPanel();
      this.render();
    });
  }

  syncPanel() {
    const p = this.panel, u = this.material.uniforms;
    p.querySelector('#edges').checked = this.edges.visible;
    p.querySelector('#critical').checked = this.criticalLines.visible;
    p.querySelector('#false').checked = u.falseColour.value;
    p.querySelector('#quantity').checked = u.quantity.value === 1;
    p.querySelector('#ev').value = this.stops;
    const exposure = this.autoExposure * Math.pow(2, this.stops);
    p.querySelector('#ev-text').textContent = `${this.stops >= 0 ? '+' : ''}${this.stops.toFixed(1)} EV`;
    // The legend at t = 0, 1/3, 2/3, 1 of the ramp, in photometric units:
    // luminance (cd/m^2) of B, illuminance (lux) of H.
    const legend = p.querySelector('#legend');
    legend.style.display = u.falseColour.value ? '' : 'none';
    const irradiance = u.quantity.value === 1;
    const perWatt = this.data.photometric.efficacy_lm_per_w / (irradiance ? 1 : Math.PI);
    legend.querySelectorAll('span').forEach((s, i) => {
      s.textContent = format((perWatt * Math.pow(10, i - kDecades)) / exposure) +
        (i === 3 ? (irradiance ? ' lx' : ' cd/m²') : '');
    });
  }
}

try {
  window.penumbra = new Viewer(readSolution());
} catch (err) {
  document.body.textContent = 'Penumbra viewer: ' + err.message;
  throw err;
}
