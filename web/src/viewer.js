// The browser viewer of dem-replay --html: window.DEM_RUN (data.js, written by
// replay/html_viewer.cpp) drawn with three.js. Grains and event markers are two sets of point sprites
// refilled only when the frame or a filter changes; the scene is drawn on demand, not every
// animation frame. The page reports what it shows on document.body.dataset (frame, strain,
// crushes shown, ...): the browser tests read it there.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const BACKGROUND = '#f4f5f7';
const COLOURS = {
  intact: '#9aa3ad', fragment: '#f28e2b', softened: '#b07aa1',
  crush: '#d62728', bond: '#1f77b4', band: '#e8b800', platen: '#5b7083',
};
const CURSOR = '#2a6fdb';  // the current strain on the curve
const NEVER = 0xffff;  // html_viewer.cpp's kNever: no status change / never shown
const EVENT_CRUSH = 0, EVENT_BOND = 1;  // ViewerEventKind
const STATUS_FRAGMENT = 1, STATUS_SOFTENED = 2;

const $ = (id) => document.getElementById(id);
const state = document.body.dataset;

function fail(message) {
  $('error').textContent = message;
  state.error = message;
  throw new Error(message);
}

function decode(run, name, Type) {
  const text = atob(run.buffers[name]);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  if (bytes.length !== run.meta.buffers[name]) fail(`data.js: buffer ${name} has ${bytes.length} bytes, the meta data says ${run.meta.buffers[name]}`);
  return new Type(bytes.buffer);
}

// Perceptually even blue-to-yellow ramp (viridis stops) for colouring by strain.
const RAMP = ['#440154', '#3b528b', '#21918c', '#5ec962', '#fde725'].map((c) => new THREE.Color(c));
function ramp(t, out) {
  const x = Math.min(Math.max(t, 0), 1) * (RAMP.length - 1);
  const i = Math.min(Math.floor(x), RAMP.length - 2);
  return out.copy(RAMP[i]).lerp(RAMP[i + 1], x - i);
}

// Spheres as point sprites shaded as spheres: one vertex a sphere in one draw call. (Instanced
// meshes cost SwiftShader, the software renderer of machines without a GPU, a draw per instance:
// 2 s a frame for 58,000 grains.) The point's size is the sphere's projected diameter; it stands
// at the sphere's front, so that the nearer of two spheres hides the other.
const SPHERE_VERTEX = `
  attribute float radius;
  attribute vec3 colour;
  uniform float pixelsPerUnit;  // viewport height / (2 tan(fov / 2))
  varying vec3 vColour;
  void main() {
    vec4 centre = modelViewMatrix * vec4(position, 1.0);
    gl_PointSize = 2.0 * radius * pixelsPerUnit / -centre.z;
    gl_Position = projectionMatrix * (centre + vec4(0.0, 0.0, radius, 0.0));
    vColour = colour;
  }`;
const SPHERE_FRAGMENT = `
  varying vec3 vColour;
  void main() {
    vec2 xy = vec2(2.0 * gl_PointCoord.x - 1.0, 1.0 - 2.0 * gl_PointCoord.y);
    float d2 = dot(xy, xy);
    if (d2 > 1.0) discard;
    vec3 n = vec3(xy, sqrt(1.0 - d2));  // the sphere's normal, in view space
    float light = 0.42 + 0.58 * max(dot(n, normalize(vec3(0.35, 0.45, 1.0))), 0.0);
    gl_FragColor = vec4(vColour * light, 1.0);
    #include <colorspace_fragment>
  }`;
const pixelsPerUnit = { value: 1 };
// Fill centre (xyz), radius and colour of the first n spheres, then call done(n).
function spheres(capacity) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * capacity), 3));
  g.setAttribute('radius', new THREE.BufferAttribute(new Float32Array(capacity), 1));
  g.setAttribute('colour', new THREE.BufferAttribute(new Float32Array(3 * capacity), 3));
  const material = new THREE.ShaderMaterial({ vertexShader: SPHERE_VERTEX, fragmentShader: SPHERE_FRAGMENT, uniforms: { pixelsPerUnit } });
  const points = new THREE.Points(g, material);
  points.frustumCulled = false;  // the bounds would have to be recomputed at every fill
  return Object.assign(points, {
    xyz: g.attributes.position.array, r: g.attributes.radius.array, rgb: g.attributes.colour.array,
    done(n) {
      g.setDrawRange(0, n);
      for (const a of Object.values(g.attributes)) { a.clearUpdateRanges(); a.addUpdateRange(0, n * a.itemSize); a.needsUpdate = true; }
    },
  });
}

const mm = (m) => m * 1e3;
const pct = (s) => (100 * s).toFixed(3) + ' %';

function main() {
  const run = window.DEM_RUN;
  if (!run) fail('data.js did not load: it must sit beside index.html (dem-replay RUN.db --html DIR writes both)');
  const meta = run.meta;
  const frames = meta.frames;
  const nframes = frames.strain.length;
  const H0 = mm(meta.H0);
  const bx = mm(meta.box_x ?? 0) || H0, by = mm(meta.box_y ?? 0) || H0;
  const maxStrain = frames.strain.reduce((a, b) => Math.max(a, b), 0) || 1;

  // 16-bit codes to values (html_viewer.cpp's Quantiser), lengths in mm.
  const q = meta.quantum;
  const qx = (c) => mm(q.x.origin + q.x.step * c), qy = (c) => mm(q.y.origin + q.y.step * c), qz = (c) => mm(q.z.origin + q.z.step * c);
  const qr = (c) => mm(q.radius.origin + q.radius.step * c), qs = (c) => q.strain.origin + q.strain.step * c;

  // Every grain of the run once (grains: first frame, last frame, frame softened, status at its
  // first frame, radius, strain at which it became a fragment or softened); each base snapshot
  // adds only the positions of the grains live in its frames, in this order.
  const grainCodes = decode(run, 'grains', Uint16Array);
  const ngrains = grainCodes.length / 6;
  const life = new Uint16Array(4 * ngrains), radius = new Float32Array(ngrains), since = new Float32Array(ngrains);
  for (let g = 0; g < ngrains; ++g) {
    for (let j = 0; j < 4; ++j) life[4 * g + j] = grainCodes[6 * g + j];
    radius[g] = qr(grainCodes[6 * g + 4]);
    since[g] = grainCodes[6 * g + 5] === NEVER ? NaN : qs(grainCodes[6 * g + 5]);
  }

  // Each base snapshot's positions come in their own script, loaded when first needed and then,
  // once the first frame is drawn, one after the other in the background.
  const keyframes = meta.keyframes.map((k) => ({ ...k, xyz: null, requested: false }));
  for (const [i, k] of keyframes.entries()) {
    const first = frames.keyframe.indexOf(i), last = frames.keyframe.lastIndexOf(i);
    const members = [];
    for (let g = 0; g < ngrains; ++g) if (life[4 * g] <= last && life[4 * g + 1] >= first) members.push(g);
    if (members.length !== k.particles) fail(`data.js: snapshot ${i} has ${members.length} grains, the meta data says ${k.particles}`);
    k.grains = Uint32Array.from(members);
  }
  let unloaded = keyframes.length;
  run.add = (i, buffers) => {
    Object.assign(run.buffers, buffers);
    const k = keyframes[i];
    const codes = decode(run, `kf${i}_xyz`, Uint16Array);
    if (codes.length !== 3 * k.particles) fail(`snapshot-${i}.js: ${codes.length / 3} positions for ${k.particles} grains`);
    const xyz = new Float32Array(codes.length);
    for (let j = 0; j < codes.length; j += 3) { xyz[j] = qx(codes[j]); xyz[j + 1] = qy(codes[j + 1]); xyz[j + 2] = qz(codes[j + 2]); }
    k.xyz = xyz;
    for (const name of Object.keys(buffers)) delete run.buffers[name];  // decoded: the text can go
    state.loading = --unloaded;
  };
  function request(i, then) {
    const k = keyframes[i];
    if (k.xyz) return then();
    (k.waiting ??= []).push(then);
    if (k.requested) return;
    k.requested = true;
    const script = document.createElement('script');
    script.src = `snapshot-${i}.js`;
    script.onload = () => { for (const w of k.waiting) w(); };
    script.onerror = () => fail(`snapshot-${i}.js did not load: it must sit beside index.html`);
    document.head.appendChild(script);
  }
  function loadRest() {
    const next = keyframes.findIndex((k) => !k.requested);
    if (next >= 0) request(next, () => { if (frames.keyframe[frame] === next) show(); loadRest(); });
  }
  // Events as x, y, z, r [mm], strain, then frame and kind (evInfo).
  const eventCodes = decode(run, 'events', Uint16Array);
  const nevents = eventCodes.length / 7;
  const evPos = new Float32Array(5 * nevents), evInfo = new Uint16Array(2 * nevents);
  for (let i = 0, c = 0; i < nevents; ++i, c += 7) {
    evPos.set([qx(eventCodes[c]), qy(eventCodes[c + 1]), qz(eventCodes[c + 2]), qr(eventCodes[c + 3]), qs(eventCodes[c + 4])], 5 * i);
    evInfo[2 * i] = eventCodes[c + 5]; evInfo[2 * i + 1] = eventCodes[c + 6];
  }
  const macro = decode(run, 'macro', Float32Array);

  // ---- scene: z up, millimetres ----
  const view = $('view');
  // Multisampling costs a software renderer dearly; the sprites need it least.
  const maxGrains = Math.max(1, ...keyframes.map((k) => k.particles));
  const renderer = new THREE.WebGLRenderer({ antialias: maxGrains <= 20000 });
  renderer.setPixelRatio(window.devicePixelRatio);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(BACKGROUND);
  state.background = BACKGROUND;
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 100 * H0);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.AmbientLight(0xffffff, 1.3));
  const light = new THREE.DirectionalLight(0xffffff, 2.0);
  light.position.set(1, -2, 3);
  camera.add(light);  // a head light: the lit side is the one looked at
  scene.add(camera);
  const controls = new OrbitControls(camera, renderer.domElement);
  const centre = new THREE.Vector3(bx / 2, by / 2, H0 / 2);

  const box = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(bx, by, H0)),
                                     new THREE.LineBasicMaterial({ color: 0x667788 }));
  box.position.copy(centre);
  scene.add(box);
  const platenThickness = 0.02 * H0;
  const platenGeometry = new THREE.BoxGeometry(bx, by, platenThickness);
  const platenMaterial = new THREE.MeshLambertMaterial({ color: COLOURS.platen, transparent: true, opacity: 0.35, depthWrite: false });
  const bottom = new THREE.Mesh(platenGeometry, platenMaterial);
  bottom.position.set(bx / 2, by / 2, -platenThickness / 2);
  const top = new THREE.Mesh(platenGeometry, platenMaterial);
  scene.add(bottom, top);

  const band = meta.band;
  const bandMesh = new THREE.Group();
  if (band.found) {
    const h = mm(band.hi - band.lo);
    const g = new THREE.BoxGeometry(bx * 1.001, by * 1.001, h);
    const slab = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: COLOURS.band, transparent: true, opacity: 0.18, depthWrite: false }));
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(g), new THREE.LineBasicMaterial({ color: COLOURS.band }));
    bandMesh.add(slab, edges);
    bandMesh.position.set(bx / 2, by / 2, mm(band.lo) + h / 2);
    scene.add(bandMesh);
  }

  // Grains and markers, sized for the largest base snapshot and for every event.
  const grains = spheres(maxGrains);
  const markers = spheres(Math.max(1, nevents));
  scene.add(grains, markers);

  // ---- controls ----
  const slider = $('frame');
  slider.max = nframes - 1;
  const slabLo = $('slab-lo'), slabHi = $('slab-hi');
  for (const s of [slabLo, slabHi]) { s.min = 0; s.max = H0; }
  slabLo.value = 0; slabHi.value = H0;

  const colour = new THREE.Color();
  const palette = Object.fromEntries(Object.entries(COLOURS).map(([k, v]) => [k, new THREE.Color(v)]));
  let frame = 0;

  // Fills both sets of spheres for the current frame and filters; returns what is shown.
  function refill() {
    const f = frame;
    const byStrain = $('colour').value === 'strain';
    const lo = Math.min(+slabLo.value, +slabHi.value), hi = Math.max(+slabLo.value, +slabHi.value);
    const showIntact = $('show-intact').checked, showChanged = $('show-changed').checked;
    const k = keyframes[frames.keyframe[f]];
    const { xyz, r, rgb } = grains;
    let n = 0;
    if (!k.xyz) request(frames.keyframe[f], () => { if (keyframes[frames.keyframe[frame]] === k) show(); });
    for (let i = 0; k.xyz && i < k.particles; ++i) {
      const g = k.grains[i];
      const from = life[4 * g], to = life[4 * g + 1];
      if (f < from || f > to) continue;
      const z = k.xyz[3 * i + 2];
      if (z < lo || z > hi) continue;
      const changedFrame = life[4 * g + 2];
      const status = changedFrame !== NEVER && f >= changedFrame ? STATUS_SOFTENED : life[4 * g + 3];
      if (status === 0 ? !showIntact : !showChanged) continue;
      if (status === 0) colour.copy(palette.intact);
      else if (byStrain && !Number.isNaN(since[g])) ramp(since[g] / maxStrain, colour);
      else colour.copy(status === STATUS_FRAGMENT ? palette.fragment : palette.softened);
      xyz[3 * n] = k.xyz[3 * i]; xyz[3 * n + 1] = k.xyz[3 * i + 1]; xyz[3 * n + 2] = z;
      r[n] = radius[g];
      rgb[3 * n] = colour.r; rgb[3 * n + 1] = colour.g; rgb[3 * n + 2] = colour.b;
      ++n;
    }
    grains.done(n);

    const showCrush = $('show-crush').checked, showBond = $('show-bond').checked;
    const { xyz: me, r: re, rgb: ce } = markers;
    let ne = 0, crushes = 0, breaks = 0;
    for (let i = 0; i < nevents; ++i) {
      const ef = evInfo[2 * i], kind = evInfo[2 * i + 1];
      if (ef === NEVER || ef > f) continue;
      const z = evPos[5 * i + 2];
      if (z < lo || z > hi) continue;
      const crush = kind === EVENT_CRUSH;
      if (crush ? !showCrush : !showBond) continue;
      if (crush) ++crushes; else ++breaks;
      if (byStrain) ramp(evPos[5 * i + 4] / maxStrain, colour);
      else colour.copy(crush ? palette.crush : palette.bond);
      // a marker inside the grain it stands for; this frame's events larger, to catch the eye
      re[ne] = evPos[5 * i + 3] * (crush ? 0.55 : 0.3) * (ef === f && f > 0 ? 1.6 : 1);
      me[3 * ne] = evPos[5 * i]; me[3 * ne + 1] = evPos[5 * i + 1]; me[3 * ne + 2] = z;
      ce[3 * ne] = colour.r; ce[3 * ne + 1] = colour.g; ce[3 * ne + 2] = colour.b;
      ++ne;
    }
    markers.done(ne);

    // The platens stand H0 (1 - strain) apart; in a symmetric test the bottom one has risen by
    // its share of the strain (meta.bottom_share), and the grains' z are absolute.
    const zBottom = H0 * (meta.bottom_share ?? 0) * frames.strain[f];
    const H = H0 * (1 - frames.strain[f]);
    bottom.position.set(bx / 2, by / 2, zBottom - platenThickness / 2);
    top.position.set(bx / 2, by / 2, zBottom + H + platenThickness / 2);
    bandMesh.visible = band.frame >= 0 && $('show-band').checked && f >= band.frame;
    return { grains: n, crushes, breaks, keyframe: k };
  }

  let pending = false;
  function redraw() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; renderer.render(scene, camera); });
  }

  function show() {
    const t0 = performance.now();
    const s = refill();
    const f = frame;
    slider.value = f;
    const posNote = !s.keyframe.xyz ? ' &middot; <b>loading the grains</b>'
      : s.keyframe.step !== frames.step[f] ? ` &middot; positions of strain ${pct(s.keyframe.strain)}` : '';
    $('frameinfo').innerHTML = `frame ${f} / ${nframes - 1} &middot; strain <b>${pct(frames.strain[f])}</b> &middot; step ${frames.step[f]}`;
    $('hud').innerHTML = `<b>strain ${pct(frames.strain[f])}</b> &middot; ${stressAt(frames.strain[f]).toFixed(2)} MPa<br>` +
      `crushes ${s.crushes} shown (${frames.crushes[f]} of ${meta.crushes} so far) &middot; bond breaks ${s.breaks} shown` +
      `<br>grains ${s.grains} shown of ${frames.live[f]} live${posNote}` +
      (band.frame >= 0 && f >= band.frame ? `<br>band: z ${mm(band.lo).toFixed(1)}&ndash;${mm(band.hi).toFixed(1)} mm` : '');
    Object.assign(state, {
      frame: f, frames: nframes, strain: frames.strain[f], crushesShown: s.crushes, crushesTotal: meta.crushes,
      bondBreaksShown: s.breaks, grainsShown: s.grains, bandShown: bandMesh.visible ? 1 : 0,
    });
    drawCurve();
    redraw();
    state.updateMs = (performance.now() - t0).toFixed(2);
  }

  function setFrame(f) {
    frame = Math.min(Math.max(Math.round(f), 0), nframes - 1);
    show();
  }

  // ---- stress-strain curve with the current strain ----
  const curve = $('curve');
  let sMax = maxStrain, pMax = 0;
  for (let i = 0; i < macro.length; i += 2) { sMax = Math.max(sMax, macro[i]); pMax = Math.max(pMax, macro[i + 1] / 1e6); }
  pMax = pMax > 0 ? pMax * 1.08 : 1;
  function stressAt(s) {
    let best = 0, d = Infinity;
    for (let i = 0; i < macro.length; i += 2) {
      const e = Math.abs(macro[i] - s);
      if (e < d) { d = e; best = macro[i + 1] / 1e6; }
    }
    return best;
  }
  const pad = { l: 44, r: 40, t: 8, b: 30 };
  function drawCurve() {
    const dpr = window.devicePixelRatio || 1;
    const w = curve.clientWidth, h = curve.clientHeight;
    if (curve.width !== w * dpr) { curve.width = w * dpr; curve.height = h * dpr; }
    const g = curve.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const X = (s) => pad.l + (w - pad.l - pad.r) * s / sMax, Y = (p) => h - pad.b - (h - pad.t - pad.b) * p / pMax;
    const Yc = (n) => h - pad.b - (h - pad.t - pad.b) * n / Math.max(1, meta.crushes);
    g.strokeStyle = '#889'; g.fillStyle = '#445'; g.font = '11px system-ui'; g.lineWidth = 1;
    g.strokeRect(pad.l, pad.t, w - pad.l - pad.r, h - pad.t - pad.b);
    g.textAlign = 'center';
    for (let i = 0; i <= 4; ++i) g.fillText((100 * sMax * i / 4).toFixed(2), X(sMax * i / 4), h - pad.b + 13);
    g.fillText('axial strain [%]', (pad.l + w - pad.r) / 2, h - 3);
    g.textAlign = 'right';
    for (let i = 0; i <= 4; ++i) g.fillText((pMax * i / 4).toFixed(1), pad.l - 4, Y(pMax * i / 4) + 4);
    g.save(); g.translate(11, (pad.t + h - pad.b) / 2); g.rotate(-Math.PI / 2); g.textAlign = 'center';
    g.fillText('stress σzz [MPa]', 0, 0); g.restore();
    g.fillStyle = COLOURS.crush; g.textAlign = 'left';
    g.fillText(String(meta.crushes), w - pad.r + 4, pad.t + 8);
    g.save(); g.translate(w - 8, (pad.t + h - pad.b) / 2); g.rotate(Math.PI / 2); g.textAlign = 'center';
    g.fillText('crushes so far', 0, 0); g.restore();
    if (band.frame >= 0) {
      g.strokeStyle = COLOURS.band; g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(X(band.onset_strain), pad.t); g.lineTo(X(band.onset_strain), h - pad.b); g.stroke();
      g.setLineDash([]);
    }
    g.strokeStyle = COLOURS.crush; g.lineWidth = 1.2; g.beginPath();
    for (let f = 0; f < nframes; ++f) (f ? g.lineTo : g.moveTo).call(g, X(frames.strain[f]), Yc(frames.crushes[f]));
    g.stroke();
    g.strokeStyle = '#223'; g.lineWidth = 1.5; g.beginPath();
    for (let i = 0; i < macro.length; i += 2) (i ? g.lineTo : g.moveTo).call(g, X(macro[i]), Y(macro[i + 1] / 1e6));
    g.stroke();
    const s = frames.strain[frame];
    g.strokeStyle = CURSOR; g.lineWidth = 1; g.beginPath(); g.moveTo(X(s), pad.t); g.lineTo(X(s), h - pad.b); g.stroke();
    g.fillStyle = CURSOR; g.beginPath(); g.arc(X(s), Y(stressAt(s)), 3.5, 0, 2 * Math.PI); g.fill();
  }
  function curveToFrame(ev) {
    const rect = curve.getBoundingClientRect();
    const s = sMax * (ev.clientX - rect.left - pad.l) / (rect.width - pad.l - pad.r);
    let best = 0;
    for (let f = 0; f < nframes; ++f) if (Math.abs(frames.strain[f] - s) < Math.abs(frames.strain[best] - s)) best = f;
    setFrame(best);
  }
  curve.addEventListener('pointerdown', (ev) => { curve.setPointerCapture(ev.pointerId); curveToFrame(ev); });
  curve.addEventListener('pointermove', (ev) => { if (ev.buttons) curveToFrame(ev); });

  // ---- play / pause ----
  let playing = false, last = 0;
  function tick(t) {
    if (!playing) return;
    if (t - last >= 1000 / +$('speed').value) {
      last = t;
      if (frame >= nframes - 1) { playing = false; $('play').innerHTML = '&#9654;'; return; }
      setFrame(frame + 1);
    }
    requestAnimationFrame(tick);
  }
  function togglePlay() {
    playing = !playing;
    $('play').innerHTML = playing ? '&#10074;&#10074;' : '&#9654;';
    if (playing) { if (frame >= nframes - 1) setFrame(0); requestAnimationFrame(tick); }
  }
  $('play').addEventListener('click', togglePlay);
  document.addEventListener('keydown', (ev) => {
    if (ev.key === ' ' && ev.target.tagName !== 'BUTTON') { ev.preventDefault(); togglePlay(); }
  });
  slider.addEventListener('input', () => setFrame(+slider.value));
  for (const id of ['colour', 'show-intact', 'show-changed', 'show-crush', 'show-bond', 'show-band'])
    $(id).addEventListener('input', () => { show(); legend(); });
  function slabChanged() {
    $('slab-lo-v').textContent = (+slabLo.value).toFixed(1) + ' mm';
    $('slab-hi-v').textContent = (+slabHi.value).toFixed(1) + ' mm';
    show();
  }
  slabLo.addEventListener('input', slabChanged);
  slabHi.addEventListener('input', slabChanged);
  $('slab-all').addEventListener('click', () => { slabLo.value = 0; slabHi.value = H0; slabChanged(); });
  $('slab-band').disabled = band.frame < 0;
  $('slab-band').addEventListener('click', () => { slabLo.value = mm(band.lo); slabHi.value = mm(band.hi); slabChanged(); });

  // ---- camera ----
  const diag = Math.hypot(bx, by, H0);
  function look(dir) {
    controls.target.copy(centre);
    camera.position.copy(centre).addScaledVector(dir.normalize(), 1.9 * diag);
    controls.update();
    redraw();
  }
  const home = () => look(new THREE.Vector3(0.9, -1.6, 0.7));
  $('cam-reset').addEventListener('click', home);
  $('cam-side').addEventListener('click', () => look(new THREE.Vector3(0, -1, 0)));
  $('cam-top').addEventListener('click', () => look(new THREE.Vector3(0, -1e-4, 1)));
  controls.addEventListener('change', redraw);
  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    pixelsPerUnit.value = h * renderer.getPixelRatio() / (2 * Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2));
    drawCurve();
    redraw();
  }
  new ResizeObserver(resize).observe(view);

  // ---- legend and run facts ----
  function legend() {
    const sw = (c) => `<span class="sw" style="background:${c}"></span>`;
    let html = $('colour').value === 'kind'
      ? `${sw(COLOURS.crush)}crush (marker at the crushed grain's centre)<br>${sw(COLOURS.bond)}bond break (at the bond's centre)<br>` +
        `${sw(COLOURS.fragment)}fragment<br>${sw(COLOURS.softened)}softened grain<br>`
      : `crushes, bond breaks, fragments and softened grains by the strain they happened at:<div id="ramp" style="background:linear-gradient(90deg,${RAMP.map((c) => '#' + c.getHexString()).join(',')})"></div>` +
        `<div class="ticks"><span>0 %</span><span>${(50 * maxStrain).toFixed(2)} %</span><span>${(100 * maxStrain).toFixed(2)} %</span></div>`;
    html += `${sw(COLOURS.intact)}intact grain<br>${sw(COLOURS.platen)}platens (H = H0 (1 - strain) apart)<br>`;
    if (band.frame >= 0)
      html += `${sw(COLOURS.band)}compaction band (dem-analyze): z ${mm(band.lo).toFixed(1)}&ndash;${mm(band.hi).toFixed(1)} mm, ` +
        `${(100 * band.share).toFixed(0)} % of the crushes; shown from its onset at strain ${pct(band.onset_strain)}<br>`;
    else if (band.found)
      html += `dem-analyze's band (z ${mm(band.lo).toFixed(1)}&ndash;${mm(band.hi).toFixed(1)} mm) has no onset (too few crushes): not drawn<br>`;
    else html += 'no compaction band found (dem-analyze)<br>';
    html += '<span style="font-size:11px;color:#556">this frame\'s events drawn larger &middot; lengths in mm, stress in MPa (compression positive), strain = (H0 - H) / H0</span>';
    $('legend').innerHTML = html;
  }
  $('runinfo').innerHTML = [
    `log <b>${meta.log}</b> (${meta.status || 'status unknown'})`,
    `box ${bx.toFixed(1)} &times; ${by.toFixed(1)} mm, H0 ${H0.toFixed(1)} mm, mean diameter ${mm(meta.mean_diameter).toFixed(2)} mm`,
    `effects: ${meta.effects || '-'}${meta.crushing_mode ? ' (crushing: ' + meta.crushing_mode + ')' : ''}`,
    `${meta.crushes} crushes, ${meta.bond_breaks} bond breaks; ${nframes} frames, ${keyframes.length} snapshots`,
    meta.program_version ? `dem-sim ${meta.program_version}` : '',
  ].filter(Boolean).join('<br>');

  legend();
  home();
  slabChanged();
  const want = new URLSearchParams(location.search).get('frame');
  setFrame(want === 'last' ? nframes - 1 : +(want ?? 0) || 0);
  resize();
  state.loading = unloaded;
  // Ready once the first frame's grains are drawn, so that a screenshot taken then shows them.
  request(frames.keyframe[frame], () => {
    show();
    requestAnimationFrame(() => requestAnimationFrame(() => {
      state.loadMs = performance.now().toFixed(0);
      state.ready = 1;
      loadRest();
    }));
  });
}

try {
  main();
} catch (e) {
  if (!state.error) { state.error = String(e); $('error').textContent = String(e); }
  throw e;
}
