// scene-ir viewer: the scene's light bake (a glTF with per-vertex linear radiance) drawn in three.js,
// plus the plastic spheres' Fresnel mirror reflections from cube maps rendered over the baked room.
// Everything is linear until the last step: each view (the camera, or each eye of a stereo rig) is drawn
// into a float render target (what the read-out and the snapshot read), the display mode composes those
// into a float target (one view, two side by side, or a red-cyan anaglyph), and that is copied to the
// canvas with sRGB encoding, no tone mapping.
// A scene with reflected lighting loads a second baked room: its objects are drawn from that room, and
// their cube maps see that room alone (three.js layers); everything else draws the scene's own room.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const api = (window.sceneIR = { ready: false, error: null });
const $ = (id) => document.getElementById(id);

function fail(message) {
  api.error = message;
  const box = $("message");
  box.textContent = message;
  box.style.display = "block";
  $("hud").textContent = "";
}
window.addEventListener("error", (e) => fail(`viewer error: ${e.message}`));
window.addEventListener("unhandledrejection", (e) => fail(`viewer error: ${e.reason?.message ?? e.reason}`));

// One vertex shader for every mesh: the baked radiance and the world position, per vertex.
// Alpha carries 1/distance from the camera (0 where nothing is hit: the clear value), so that a
// cube map rendered from a sphere's centre also knows where each texel's surface lies.
const FLAT_VS = `
attribute float _radiance;
varying float vL;
varying vec3 vWorld;
void main() {
  vL = _radiance;
  vec4 w = modelMatrix * vec4(position, 1.0);
  vWorld = w.xyz;
  gl_Position = projectionMatrix * viewMatrix * w;
}`;
const FLAT_FS = `
varying float vL;
varying vec3 vWorld;
void main() { gl_FragColor = vec4(vec3(vL), 1.0 / length(vWorld - cameraPosition)); }`;

// Smooth plastic as the scene-ir preview shades it: F(θ)·L(reflected ray) + (1 − F(θ))·base, with the
// eye ray intersected with the true sphere (the tessellation only bounds it) and F the unpolarized
// dielectric Fresnel reflectance for the IR's relative index.
const PLASTIC_FS = `
uniform samplerCube env;
uniform float useEnv;
uniform float eta;
uniform vec3 center;
uniform float radius;
uniform int sub;  // eye rays per pixel edge: 1 while the camera moves, STILL_SUB at rest
// The room's sphere lights, traced exactly (the cube maps leave them out): centre and radius (world), radiance.
uniform vec4 lamps[N_LAMPS > 0 ? N_LAMPS : 1];
uniform float lampRadiance[N_LAMPS > 0 ? N_LAMPS : 1];
varying float vL;  // the base under the coat (FLAT_VS)
varying vec3 vWorld;
float fresnel(float c, float eta) {
  float s2 = (1.0 - c * c) / (eta * eta);
  if (s2 >= 1.0) return 1.0;
  float ct = sqrt(max(0.0, 1.0 - s2));
  float rs = (c - eta * ct) / (c + eta * ct);
  float rp = (eta * c - ct) / (eta * c + ct);
  return 0.5 * (rs * rs + rp * rp);
}
// Light leaving the true sphere along the eye ray d (false when d misses it): F(θ)·L(reflected) + (1 − F)·base.
bool shadeRay(vec3 d, out float value, out vec3 p) {
  vec3 oc = cameraPosition - center;
  float b = dot(oc, d);
  float disc = b * b - dot(oc, oc) + radius * radius;
  p = cameraPosition + (-b - sqrt(max(disc, 0.0))) * d;
  vec3 n = normalize(p - center);
  float f = fresnel(clamp(-dot(d, n), 0.0, 1.0), eta);
  vec3 r = reflect(d, n);
  // Where the reflected ray from p (not from the centre, where the cube map was taken) meets the
  // room: fixed-point steps on the cube map's distances (a distance impostor).
  vec3 o = p - center;
  vec3 x = r;
  float tRoom = 1e30;  // distance along r from p to the room's surface (none: the ray escapes)
  for (int i = 0; i < 8; i++) {
    float inv = textureCube(env, x).a;
    if (inv <= 0.0) { x = r; tRoom = 1e30; break; }  // the ray escapes: the environment, seen along r
    float dist = 1.0 / inv;
    float b2 = dot(o, r);
    tRoom = -b2 + sqrt(max(b2 * b2 - dot(o, o) + dist * dist, 0.0));
    x = o + tRoom * r;
  }
  float seen = textureCube(env, x).r;
  // A sphere light in front of that surface is seen instead; from inside one (a light overlapping this
  // sphere) the ray meets its inside, which emits nothing.
  for (int i = 0; i < N_LAMPS; i++) {
    vec3 lc = lamps[i].xyz - p;
    float bl = dot(lc, r);
    float cl = dot(lc, lc) - lamps[i].w * lamps[i].w;
    if (cl < 0.0) { seen = 0.0; break; }
    float dl = bl * bl - cl;
    if (bl > 0.0 && dl >= 0.0 && bl - sqrt(dl) < tRoom) { tRoom = bl - sqrt(dl); seen = lampRadiance[i]; }
  }
  value = f * useEnv * seen + (1.0 - f) * vL;
  return disc >= 0.0;
}
// A mirror sphere's pixel averages what it reflects over the pixel: sub × sub eye rays spread over the
// pixel (from the screen-space derivatives of the ray direction), those that hit the sphere averaged.
void main() {
  vec3 d0 = normalize(vWorld - cameraPosition);
  vec3 ddx = dFdx(d0), ddy = dFdy(d0);
  float sum = 0.0, hits = 0.0, value;
  vec3 p, p0;
  shadeRay(d0, value, p0);
  float fallback = value;
  for (int i = 0; i < (sub > 1 ? sub : 0); i++)
    for (int j = 0; j < sub; j++) {
      vec2 o = (vec2(float(i), float(j)) + 0.5) / float(sub) - 0.5;
      if (shadeRay(normalize(d0 + o.x * ddx + o.y * ddy), value, p)) { sum += value; hits += 1.0; }
    }
  gl_FragColor = vec4(vec3(hits > 0.0 ? sum / hits : fallback), 1.0 / length(p0 - cameraPosition));
}`;

const BLIT_VS = `
varying vec2 vUv;
void main() { vUv = uv; gl_Position = vec4(position.xy, 0.0, 1.0); }`;
// The display mode, in linear units: one view as grey (layout 0), two views side by side (1: a on the
// left half, b on the right; the target is twice as wide), or the anaglyph (2: red = a, green = blue = b).
// Views are sampled at texel centres with nearest filtering, so every value is copied exactly.
const COMPOSE_FS = `
uniform sampler2D a;
uniform sampler2D b;
uniform int arrangement;
varying vec2 vUv;
void main() {
  vec3 c;
  if (arrangement == 1) {
    float u = 2.0 * vUv.x;
    c = vec3(u < 1.0 ? texture2D(a, vec2(u, vUv.y)).r : texture2D(b, vec2(u - 1.0, vUv.y)).r);
  } else if (arrangement == 2) {
    c = vec3(texture2D(a, vUv).r, texture2D(b, vUv).r, texture2D(b, vUv).r);
  } else {
    c = vec3(texture2D(a, vUv).r);
  }
  gl_FragColor = vec4(c, 1.0);
}`;
const BLIT_FS = `
uniform sampler2D image;
varying vec2 vUv;
void main() {
  gl_FragColor = vec4(texture2D(image, vUv).rgb, 1.0);
  #include <colorspace_fragment>
}`;

// Display modes: the views each one draws, and how they are laid out (see COMPOSE_FS). Side-by-side is
// for parallel (uncrossed) fusion, the left eye's image on the left; cross-eyed swaps the two.
const MODES = {
  mono: { views: ["mono"], layout: 0 },
  left: { views: ["left"], layout: 0 },
  right: { views: ["right"], layout: 0 },
  "side-by-side": { views: ["left", "right"], layout: 1 },
  "cross-eyed": { views: ["right", "left"], layout: 1 },
  anaglyph: { views: ["left", "right"], layout: 2 },
};

function decodeFloats(buffer) {
  return new Float32Array(buffer);
}

async function fetchOk(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r;
}

function referenceTexture(lum, w, h) {
  const flipped = new Float32Array(w * h); // DataTexture rows run bottom-up
  for (let y = 0; y < h; y++) flipped.set(lum.subarray((h - 1 - y) * w, (h - y) * w), y * w);
  const t = new THREE.DataTexture(flipped, w, h, THREE.RedFormat, THREE.FloatType);
  t.needsUpdate = true;
  return t;
}

// Eye rays per pixel edge on the mirror spheres when the camera is at rest (1 while it moves): at 512²
// this took single spheres from −6.6…+10.4% to −1.1…+10.0% of the reference, for about 2.5× the frame time.
const STILL_SUB = 3;

function materialsFor(root, cubeSize, lamps = []) {
  const flat = new THREE.ShaderMaterial({ vertexShader: FLAT_VS, fragmentShader: FLAT_FS });
  const spheres = [];
  root.traverse((obj) => {
    if (!obj.isMesh) return;
    const info = obj.userData?.scene_ir ?? {};
    if (!obj.geometry.getAttribute("_radiance")) throw new Error(`${obj.name}: no _RADIANCE attribute (not a scene-ir bake)`);
    if (info.face !== "plastic") {
      obj.material = flat;
      return;
    }
    const pl = info.plastic;
    const material = new THREE.ShaderMaterial({
      vertexShader: FLAT_VS,
      fragmentShader: PLASTIC_FS,
      defines: { N_LAMPS: lamps.length },
      uniforms: {
        lamps: { value: (lamps.length ? lamps : [{ center: [0, 0, 0], radius: 0 }]).map((l) => new THREE.Vector4(...l.center, l.radius)) },
        lampRadiance: { value: (lamps.length ? lamps : [{ radiance: 0 }]).map((l) => l.radiance) },
        env: { value: null },
        useEnv: { value: 0 },
        eta: { value: pl.eta },
        center: { value: new THREE.Vector3(...pl.center) },
        radius: { value: pl.radius },
        sub: { value: 1 },
      },
    });
    obj.material = material;
    const targets = [0, 1].map(
      () => new THREE.WebGLCubeRenderTarget(cubeSize, { type: THREE.HalfFloatType, generateMipmaps: false })
    );
    spheres.push({ mesh: obj, object: info.object, material, center: material.uniforms.center.value, radius: pl.radius, targets });
  });
  return spheres;
}

// Reflections `bounces` deep: pass k renders every sphere's surroundings with the spheres showing
// what pass k-1 gave them (pass 1: their base only), ping-ponging between two cube targets. The cube
// cameras see `layer` only: the room these spheres belong to.
function renderReflections(renderer, scene, spheres, bounces, far, layer = 0) {
  for (let k = 0; k < bounces; k++) {
    for (const s of spheres) {
      const cam = new THREE.CubeCamera(s.radius, far, s.targets[k % 2]);
      cam.layers.set(layer);
      cam.position.copy(s.center);
      s.mesh.visible = false;
      cam.update(renderer, scene);
      s.mesh.visible = true;
    }
    for (const s of spheres) {
      s.material.uniforms.env.value = s.targets[k % 2].texture;
      s.material.uniforms.useEnv.value = 1;
    }
  }
}

// Layers: the eye camera sees layer 0, the scene's own cube cameras layer 1, the reflected room's layer 2.
// Own room: every surface on 1, all but the reflected-lighting objects also on 0; reflected room: every
// surface on 2, the objects also on 0. So each eye ray's first surface decides its room. Sphere lights
// (emitter meshes) are left out of the cube maps, which trace them exactly (PLASTIC_FS); the eye sees
// the own room's, never the reflected room's.
const EYE_LAYER = 0;
const OWN_LAYER = 1;
const ALT_LAYER = 2;
function assignLayers(root, objects, own) {
  root.traverse((obj) => {
    if (!obj.isMesh) return;
    const info = obj.userData?.scene_ir ?? {};
    if (info.face === "emitter") {
      if (own) obj.layers.set(EYE_LAYER);
      else obj.layers.disableAll();
      return;
    }
    obj.layers.set(own ? OWN_LAYER : ALT_LAYER);
    if (objects.has(info.object) !== own) obj.layers.enable(EYE_LAYER);
  });
}

// Draw the scene's rooms and their reflections: returns the scene to render and the spheres the eye sees.
async function loadRooms(renderer, config) {
  const loader = new GLTFLoader();
  const gltf = await loader.loadAsync(config.glb);
  const world = gltf.scene;
  const own = materialsFor(world, config.cube_size, config.lamps ?? []);
  const glCam = gltf.cameras[0];
  glCam.updateMatrixWorld(true);
  const objects = new Set(config.reflected?.objects ?? []);
  assignLayers(world, objects, true);
  if (!config.reflected) {
    renderReflections(renderer, world, own, config.bounces, glCam.far, OWN_LAYER);
    return { gltf, world, glCam, spheres: own };
  }
  const alt = await loader.loadAsync(config.reflected.glb);
  const altSpheres = materialsFor(alt.scene, config.cube_size, config.reflected.lamps ?? []);
  assignLayers(alt.scene, objects, false);
  world.add(alt.scene);
  // Cube maps only where an eye ray can meet them: own spheres outside `objects` (which reflect all of
  // their own room, the objects' own-room selves included), and reflected-room spheres among `objects`.
  if (own.some((sp) => !objects.has(sp.object))) renderReflections(renderer, world, own, config.bounces, glCam.far, OWN_LAYER);
  if (altSpheres.some((sp) => objects.has(sp.object))) renderReflections(renderer, world, altSpheres, config.bounces, glCam.far, ALT_LAYER);
  const spheres = [...own.filter((sp) => !objects.has(sp.object)), ...altSpheres.filter((sp) => objects.has(sp.object))];
  return { gltf, world, glCam, spheres };
}

function floatTarget(w, h, type) {
  return new THREE.WebGLRenderTarget(w, h, {
    type, minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, generateMipmaps: false,
  });
}

function toBase64(floats) {
  let s = "";
  const bytes = new Uint8Array(floats.buffer);
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

async function main() {
  const t0 = performance.now();
  const config = await (await fetchOk("viewer.json")).json();
  const W = config.width;
  const H = config.height;
  const query = new URLSearchParams(window.location.search);
  let mode = query.get("mode") ?? config.default_mode ?? "mono";
  const modes = config.modes ?? ["mono"];
  if (!modes.includes(mode)) {
    fail(`unknown mode '${mode}': this scene offers ${modes.join(", ")}` + (modes.length === 1 ? " (its camera has no stereo rig)" : ""));
    return;
  }
  const canvas = document.createElement("canvas");
  canvas.width = W;
  canvas.height = H;
  const gl = canvas.getContext("webgl2", { antialias: false, premultipliedAlpha: false });
  if (!gl) {
    fail("WebGL2 is not available in this browser, so the viewer cannot draw the scene. Use a browser with WebGL2 enabled (hardware acceleration on).");
    return;
  }
  $("stage").prepend(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, context: gl, antialias: false, premultipliedAlpha: false });
  renderer.setPixelRatio(1);
  renderer.setSize(W, H);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.toneMapping = THREE.NoToneMapping;
  const exact = renderer.extensions.has("EXT_color_buffer_float");
  const type = exact ? THREE.FloatType : THREE.HalfFloatType;
  const viewConf = config.views ?? { mono: { offset: 0, shift_x: 0 } };
  const targets = Object.fromEntries(Object.keys(viewConf).map((v) => [v, floatTarget(W, H, type)]));
  const composite = floatTarget(W, H, type);

  // Rays that hit nothing see the uniform environment (alpha 0: no surface, see FLAT_FS).
  renderer.setClearColor(new THREE.Color(config.environment, config.environment, config.environment), 0);
  const { gltf, world: scene, glCam, spheres } = await loadRooms(renderer, config);
  showApproximations(config.approximations ?? gltf.parser.json.extras?.scene_ir?.approximations ?? []);

  // The head: the scene's camera (a rig's midpoint), which the orbit controls move. Each view's camera
  // follows it, moved `offset` along its right axis, with its window shifted by shift_x of the width
  // (an off-axis frustum, as scene_ir.raycast.camera_rays) and the IR's clip planes for that view.
  const irPose = glCam.matrixWorld.clone();
  const camera = new THREE.PerspectiveCamera(glCam.fov, W / H, glCam.near, glCam.far);
  const viewCam = new THREE.PerspectiveCamera(glCam.fov, W / H, glCam.near, glCam.far);
  const irTarget = new THREE.Vector3(...config.camera_target);
  function placeView(name) {
    const v = viewConf[name];
    viewCam.position.copy(camera.position);
    viewCam.quaternion.copy(camera.quaternion);
    if (v.offset) viewCam.position.add(new THREE.Vector3(1, 0, 0).applyQuaternion(camera.quaternion).multiplyScalar(v.offset));
    viewCam.near = v.near ?? camera.near;
    viewCam.far = atPose ? (v.far ?? camera.far) : Math.max(v.far ?? 0, camera.far + Math.abs(v.offset));
    if (v.shift_x) viewCam.setViewOffset(W, H, v.shift_x * W, 0, W, H);
    else viewCam.clearViewOffset();
    viewCam.updateProjectionMatrix();
    viewCam.updateMatrixWorld(true);
  }

  const composeMat = new THREE.ShaderMaterial({
    vertexShader: BLIT_VS, fragmentShader: COMPOSE_FS, uniforms: { a: { value: null }, b: { value: null }, arrangement: { value: 0 } },
  });
  const blitMat = new THREE.ShaderMaterial({ vertexShader: BLIT_VS, fragmentShader: BLIT_FS, uniforms: { image: { value: composite.texture } } });
  const quad = (material) => { const q = new THREE.Scene(); q.add(new THREE.Mesh(new THREE.PlaneGeometry(2, 2), material)); return q; };
  const compose = quad(composeMat);
  const blit = quad(blitMat);
  const blitCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);

  let ref = null;
  if (config.reference) {
    ref = {};
    for (const [name, files] of Object.entries(config.reference.views ?? { mono: config.reference })) {
      const lum = decodeFloats(await (await fetchOk(files.luminance)).arrayBuffer());
      const se = decodeFloats(await (await fetchOk(files.stderr)).arrayBuffer());
      ref[name] = { lum, se, texture: referenceTexture(lum, W, H) };
    }
  }

  const controls = new OrbitControls(camera, canvas);
  let atPose = true;
  let showRef = false;
  let cursor = null;
  const px = exact ? new Float32Array(4) : new Uint16Array(4);

  function resetPose() {
    irPose.decompose(camera.position, camera.quaternion, camera.scale);
    camera.far = glCam.far;
    camera.updateProjectionMatrix();
    controls.target.copy(irTarget);
    atPose = true;
  }
  let refine = null;
  function setSub(n) {
    for (const sp of spheres) sp.material.uniforms.sub.value = n;
  }
  function renderView(name, sub = STILL_SUB) {
    setSub(sub);
    placeView(name);
    renderer.setRenderTarget(targets[name]);
    renderer.render(scene, viewCam);
  }
  function setMode(m) {
    mode = m;
    const w = MODES[m].layout === 1 ? 2 * W : W;
    renderer.setSize(w, H);
    composite.setSize(w, H);
    const sel = $("views");
    if (sel) sel.value = m;
  }
  function draw(sub = STILL_SUB) {
    const { views, layout } = MODES[mode];
    for (const v of new Set(views)) renderView(v, sub);
    const shown = (v) => (showRef && ref?.[v] ? ref[v].texture : targets[v].texture);
    composeMat.uniforms.a.value = shown(views[0]);
    composeMat.uniforms.b.value = shown(views[views.length - 1]);
    composeMat.uniforms.arrangement.value = layout;
    renderer.setRenderTarget(composite);
    renderer.render(compose, blitCam);
    renderer.setRenderTarget(null);
    renderer.render(blit, blitCam);
    readout();
  }
  function liveAt(view, x, y) {
    renderer.readRenderTargetPixels(targets[view], x, H - 1 - y, 1, 1, px);
    return exact ? px[0] : THREE.DataUtils.fromHalfFloat(px[0]);
  }
  // Which view, and which of its pixels, lies under canvas pixel (x, y): one per view the mode shows there.
  function under(x, y) {
    const { views, layout } = MODES[mode];
    if (layout === 1) return [[views[x < W ? 0 : 1], x % W, y]];
    return [...new Set(views)].map((v) => [v, x, y]);
  }
  function readout() {
    $("mode").textContent = showRef && ref ? "reference" : "live";
    if (!cursor) {
      const what = mode === "mono" ? "" : ` · ${mode}`;
      $("hud").textContent = `${W}×${H}${what} · ${atPose ? "at the scene's camera" : "camera moved (R resets)"} · hover for luminance`;
      return;
    }
    const lines = [];
    for (const [v, x, y] of under(...cursor)) {
      const who = v === "mono" ? "" : `${v} eye, `;
      lines.push(`${who}pixel (${x}, ${y})  viewer: ${liveAt(v, x, y).toPrecision(5)} (linear luminance)`);
      if (!ref) lines.push("reference: none loaded (view --ref PREFIX)");
      else if (!ref[v]) lines.push(`reference: none for the ${v} view (the reference has ${Object.keys(ref).join(" and ")})`);
      else if (!atPose) lines.push("reference: shown only at the scene's camera (press R)");
      else {
        const i = y * W + x;
        lines.push(`reference: ${ref[v].lum[i].toPrecision(5)} ± ${ref[v].se[i].toPrecision(2)} (1 SE)`);
      }
    }
    $("hud").textContent = lines.join("\n");
  }

  // Moving away keeps the whole room inside the far plane (the IR pose keeps the scene's own planes).
  const bounds = new THREE.Box3().setFromObject(scene).getBoundingSphere(new THREE.Sphere());
  controls.addEventListener("change", () => {
    atPose = false;
    camera.far = Math.max(glCam.far, 1.01 * (camera.position.distanceTo(bounds.center) + bounds.radius));
    camera.updateProjectionMatrix();
    draw(1); // quick while moving, then the full frame once the camera rests
    clearTimeout(refine);
    refine = setTimeout(() => draw(), 150);
  });
  canvas.addEventListener("mousemove", (e) => {
    const w = MODES[mode].layout === 1 ? 2 * W : W;
    cursor = [Math.min(w - 1, Math.max(0, Math.floor(e.offsetX))), Math.min(H - 1, Math.max(0, Math.floor(e.offsetY)))];
    readout();
  });
  canvas.addEventListener("mouseleave", () => { cursor = null; readout(); });
  window.addEventListener("keydown", (e) => {
    if (e.key === "r" || e.key === "R") { resetPose(); draw(); }
    if ((e.key === "f" || e.key === "F") && ref) { showRef = !showRef; draw(); }
    if ((e.key === "m" || e.key === "M") && modes.length > 1) { setMode(modes[(modes.indexOf(mode) + 1) % modes.length]); draw(); }
  });
  if (modes.length > 1) {
    const sel = $("views");
    for (const m of modes) sel.add(new Option(m, m));
    sel.addEventListener("change", () => { setMode(sel.value); draw(); });
    $("viewsbox").style.display = "";
  }

  setMode(mode);
  resetPose();
  draw();

  // For tests and `scene-ir view --snapshot`: each view at the scene's camera, read back in float.
  function readTarget(t, channels = 1) {
    const w = t.width;
    const raw = exact ? new Float32Array(w * H * 4) : new Uint16Array(w * H * 4);
    renderer.readRenderTargetPixels(t, 0, 0, w, H, raw);
    const out = new Float32Array(w * H * channels);
    for (let y = 0; y < H; y++)
      for (let x = 0; x < w; x++)
        for (let c = 0; c < channels; c++) {
          const v = raw[((H - 1 - y) * w + x) * 4 + c];
          out[(y * w + x) * channels + c] = exact ? v : THREE.DataUtils.fromHalfFloat(v);
        }
    return out;
  }
  let lastSnapshot = null;
  // Every view of the scene (mono, or both eyes) at the IR pose; for a rig also the anaglyph composite
  // (linear RGB). The page's own mode is drawn again afterwards.
  api.snapshot = () => {
    const wasRef = showRef;
    const wasMode = mode;
    showRef = false;
    resetPose();
    const shot = { width: W, height: H, float: exact ? "float32" : "float16", views: {} };
    lastSnapshot = {};
    for (const v of config.snapshot_views ?? ["mono"]) {
      renderView(v);
      lastSnapshot[v] = readTarget(targets[v]);
      shot.views[v] = toBase64(lastSnapshot[v]);
    }
    if (modes.includes("anaglyph")) {
      setMode("anaglyph");
      draw();
      shot.anaglyph_base64 = toBase64(readTarget(composite, 3));
    }
    setMode(wasMode);
    draw();
    showRef = wasRef;
    return shot;
  };
  // Milliseconds per frame in the current mode (views into their float targets, the composition, the sRGB
  // copy to the canvas), each frame waited for with a one-pixel read.
  api.frameTimes = (n, sub = STILL_SUB) => {
    const times = [];
    for (let i = 0; i < n; i++) {
      const t = performance.now();
      draw(sub);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      times.push(performance.now() - t);
    }
    return times;
  };
  api.info = {
    three: THREE.REVISION, width: W, height: H, float_target: exact, spheres: spheres.length,
    cube_size: config.cube_size, bounces: config.bounces, still_sub: STILL_SUB, load_ms: performance.now() - t0,
    mode, modes, reflected: config.reflected?.name ?? null,
  };
  // The views the mode draws, as they stand (no reset), against the last snapshot: largest |difference|, and the pose.
  api.sinceSnapshot = () => {
    let most = 0;
    for (const v of new Set(MODES[mode].views)) {
      const cur = readTarget(targets[v]);
      const last = lastSnapshot[v];
      for (let i = 0; i < cur.length; i++) most = Math.max(most, Math.abs(cur[i] - last[i]));
    }
    return { max_abs_diff: most, at_pose: atPose };
  };
  api.flip = () => { if (ref) { showRef = !showRef; draw(); } return showRef; };
  api.setMode = (m) => { if (!modes.includes(m)) throw new Error(`unknown mode '${m}'`); setMode(m); draw(); return mode; };
  api.ready = true;
}

function showApproximations(items) {
  const table = document.querySelector("#approx table");
  for (const a of items) {
    const tr = table.insertRow();
    for (const k of ["item", "approximation", "error"]) tr.insertCell().textContent = a[k] ?? "";
  }
}

main().catch((e) => fail(`viewer error: ${e.message ?? e}`));
