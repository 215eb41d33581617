// The viewer's render passes: the baked rooms' materials and layers, the spheres' cube maps, each view's
// camera and float target, the display mode's composition and the sRGB copy to the canvas, and reading
// the float targets back. Everything is linear until the last step.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { checkBakedGltf } from "./contract.js";
import { BLIT_FS, BLIT_VS, COMPOSE_FS, FLAT_FS, FLAT_VS, PLASTIC_FS, colourDefines } from "./shaders.js";
import { $, fail } from "./state.js";

// Display modes: the views each one draws, and how they are laid out (see COMPOSE_FS). Side-by-side is
// for parallel (uncrossed) fusion, the left eye's image on the left; cross-eyed swaps the two.
export const MODES = {
  mono: { views: ["mono"], layout: 0 },
  left: { views: ["left"], layout: 0 },
  right: { views: ["right"], layout: 0 },
  "side-by-side": { views: ["left", "right"], layout: 1 },
  "cross-eyed": { views: ["right", "left"], layout: 1 },
  anaglyph: { views: ["left", "right"], layout: 2 },
};

// Eye rays per pixel edge on the mirror spheres when the camera is at rest (1 while it moves): at 512²
// this took single spheres from −6.6…+10.4% to −1.1…+10.0% of the reference, for about 2.5× the frame time.
export const STILL_SUB = 3;

// A lamp's radiance as its uniform: a number (grey), or linear Rec. 709 R, G, B (colour).
const lampValue = (r) => (Array.isArray(r) ? new THREE.Vector3(...r) : r);

function materialsFor(root, cubeSize, lamps = [], colour = null) {
  const defines = colourDefines(colour);
  const flat = new THREE.ShaderMaterial({ vertexShader: FLAT_VS, fragmentShader: FLAT_FS, defines });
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
      defines: { ...defines, N_LAMPS: lamps.length },
      uniforms: {
        lamps: { value: (lamps.length ? lamps : [{ center: [0, 0, 0], radius: 0 }]).map((l) => new THREE.Vector4(...l.center, l.radius)) },
        lampRadiance: { value: (lamps.length ? lamps : [{ radiance: colour ? [0, 0, 0] : 0 }]).map((l) => lampValue(l.radiance)) },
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
// Each glb's extras are checked against the contract before they are used.
export async function loadRooms(renderer, config, schema) {
  const loader = new GLTFLoader();
  const gltf = await loader.loadAsync(config.glb);
  checkBakedGltf(gltf, config.glb, schema);
  const world = gltf.scene;
  const own = materialsFor(world, config.cube_size, config.lamps ?? [], config.colour);
  const glCam = gltf.cameras[0];
  glCam.updateMatrixWorld(true);
  const objects = new Set(config.reflected?.objects ?? []);
  assignLayers(world, objects, true);
  if (!config.reflected) {
    renderReflections(renderer, world, own, config.bounces, glCam.far, OWN_LAYER);
    return { gltf, world, glCam, spheres: own };
  }
  const alt = await loader.loadAsync(config.reflected.glb);
  checkBakedGltf(alt, config.reflected.glb, schema);
  const altSpheres = materialsFor(alt.scene, config.cube_size, config.reflected.lamps ?? [], config.colour);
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

// The canvas (the camera's size at pixel ratio 1), the renderer, and a float target per view and for the
// composite: S.canvas, S.gl, S.renderer, S.exact (float32 targets), S.targets, S.composite. False (and the
// page's message) without WebGL2.
export function setupRenderer(S) {
  const { W, H } = S;
  const canvas = document.createElement("canvas");
  canvas.width = W;
  canvas.height = H;
  const gl = canvas.getContext("webgl2", { antialias: false, premultipliedAlpha: false });
  if (!gl) {
    fail("WebGL2 is not available in this browser, so the viewer cannot draw the scene. Use a browser with WebGL2 enabled (hardware acceleration on).");
    return false;
  }
  $("stage").prepend(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, context: gl, antialias: false, premultipliedAlpha: false });
  renderer.setPixelRatio(1);
  renderer.setSize(W, H);
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  renderer.toneMapping = THREE.NoToneMapping;
  const exact = renderer.extensions.has("EXT_color_buffer_float");
  const type = exact ? THREE.FloatType : THREE.HalfFloatType;
  S.targets = Object.fromEntries(Object.keys(S.viewConf).map((v) => [v, floatTarget(W, H, type)]));
  S.composite = floatTarget(W, H, type);
  Object.assign(S, { canvas, gl, renderer, exact, px: exact ? new Float32Array(4) : new Uint16Array(4) });
  // Rays that hit nothing see the uniform environment (alpha 0: no surface, see FLAT_FS); colour: its linear RGB.
  const env = S.config.environment;
  renderer.setClearColor(Array.isArray(env) ? new THREE.Color(...env) : new THREE.Color(env, env, env), 0);
  return true;
}

// The head: the scene's camera (a rig's midpoint), which the orbit controls move. Each view's camera
// follows it, moved `offset` along its right axis, with its window shifted by shift_x of the width
// (an off-axis frustum, as scene_ir.raycast.camera_rays) and the IR's clip planes for that view.
export function setupCameras(S, glCam) {
  const { W, H } = S;
  S.glCam = glCam;
  S.irPose = glCam.matrixWorld.clone();
  S.camera = new THREE.PerspectiveCamera(glCam.fov, W / H, glCam.near, glCam.far);
  S.viewCam = new THREE.PerspectiveCamera(glCam.fov, W / H, glCam.near, glCam.far);
  S.irTarget = new THREE.Vector3(...S.config.camera_target);
}

function placeView(S, name) {
  const { W, H, camera, viewCam } = S;
  const v = S.viewConf[name];
  viewCam.position.copy(camera.position);
  viewCam.quaternion.copy(camera.quaternion);
  if (v.offset) viewCam.position.add(new THREE.Vector3(1, 0, 0).applyQuaternion(camera.quaternion).multiplyScalar(v.offset));
  viewCam.near = v.near ?? camera.near;
  viewCam.far = S.atPose ? (v.far ?? camera.far) : Math.max(v.far ?? 0, camera.far + Math.abs(v.offset));
  if (v.shift_x) viewCam.setViewOffset(W, H, v.shift_x * W, 0, W, H);
  else viewCam.clearViewOffset();
  viewCam.updateProjectionMatrix();
  viewCam.updateMatrixWorld(true);
}

// The display passes: the mode's composition into S.composite, and its sRGB copy to the canvas.
export function setupComposition(S) {
  S.composeMat = new THREE.ShaderMaterial({
    vertexShader: BLIT_VS, fragmentShader: COMPOSE_FS, defines: colourDefines(S.config.colour),
    uniforms: { a: { value: null }, b: { value: null }, arrangement: { value: 0 }, yRow: { value: new THREE.Vector3(...(S.config.colour?.luminance ?? [1, 0, 0])) } },
  });
  const blitMat = new THREE.ShaderMaterial({ vertexShader: BLIT_VS, fragmentShader: BLIT_FS, uniforms: { image: { value: S.composite.texture } } });
  const quad = (material) => { const q = new THREE.Scene(); q.add(new THREE.Mesh(new THREE.PlaneGeometry(2, 2), material)); return q; };
  S.compose = quad(S.composeMat);
  S.blit = quad(blitMat);
  S.blitCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
}

// The camera back at the IR pose, its clip planes and the orbit target the scene's.
export function resetPose(S) {
  S.irPose.decompose(S.camera.position, S.camera.quaternion, S.camera.scale);
  S.camera.far = S.glCam.far;
  S.camera.updateProjectionMatrix();
  S.controls.target.copy(S.irTarget);
  S.atPose = true;
}

export function renderView(S, name, sub = STILL_SUB) {
  for (const sp of S.spheres) sp.material.uniforms.sub.value = sub;
  placeView(S, name);
  S.renderer.setRenderTarget(S.targets[name]);
  S.renderer.render(S.scene, S.viewCam);
}

export function setMode(S, m) {
  S.mode = m;
  const w = MODES[m].layout === 1 ? 2 * S.W : S.W;
  S.renderer.setSize(w, S.H);
  S.composite.setSize(w, S.H);
  const sel = $("views");
  if (sel) sel.value = m;
}

// One frame of the current mode: its views into their float targets, the composition, the canvas copy.
export function draw(S, sub = STILL_SUB) {
  const { renderer, composeMat, ref } = S;
  const { views, layout } = MODES[S.mode];
  for (const v of new Set(views)) renderView(S, v, sub);
  const shown = (v) => (S.showRef && ref?.[v] ? ref[v].texture : S.targets[v].texture);
  composeMat.uniforms.a.value = shown(views[0]);
  composeMat.uniforms.b.value = shown(views[views.length - 1]);
  composeMat.uniforms.arrangement.value = layout;
  renderer.setRenderTarget(S.composite);
  renderer.render(S.compose, S.blitCam);
  renderer.setRenderTarget(null);
  renderer.render(S.blit, S.blitCam);
  S.onFrame();
}

// One view's pixel (x, y) (row 0 at the top): linear luminance (grey), or linear Rec. 709 [R, G, B] (colour).
export function liveAt(S, view, x, y) {
  S.renderer.readRenderTargetPixels(S.targets[view], x, S.H - 1 - y, 1, 1, S.px);
  const value = (c) => (S.exact ? S.px[c] : THREE.DataUtils.fromHalfFloat(S.px[c]));
  return S.config.colour ? [0, 1, 2].map(value) : value(0);
}

// The channels of one view's float target: 1 (grey luminance) or 3 (linear Rec. 709 R, G, B).
export const viewChannels = (S) => (S.config.colour ? 3 : 1);

// A float target read back, row 0 at the top, with its first `channels` channels.
export function readTarget(S, t, channels = 1) {
  const { H, exact } = S;
  const w = t.width;
  const raw = exact ? new Float32Array(w * H * 4) : new Uint16Array(w * H * 4);
  S.renderer.readRenderTargetPixels(t, 0, 0, w, H, raw);
  const out = new Float32Array(w * H * channels);
  for (let y = 0; y < H; y++)
    for (let x = 0; x < w; x++)
      for (let c = 0; c < channels; c++) {
        const v = raw[((H - 1 - y) * w + x) * 4 + c];
        out[(y * w + x) * channels + c] = exact ? v : THREE.DataUtils.fromHalfFloat(v);
      }
  return out;
}
