// The page's shared state and small helpers: the test API object (window.sceneIR), the error box, fetching,
// and the one state object `S` that the passes, the UI and the test API share.
import * as THREE from "three";

export const api = (window.sceneIR = { ready: false, error: null });
export const $ = (id) => document.getElementById(id);

export function fail(message) {
  api.error = message;
  const box = $("message");
  box.textContent = message;
  box.style.display = "block";
  $("hud").textContent = "";
}

export async function fetchOk(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r;
}

export function decodeFloats(buffer) {
  return new Float32Array(buffer);
}

export function toBase64(floats) {
  let s = "";
  const bytes = new Uint8Array(floats.buffer);
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

// The state of one page, from its checked config. The renderer and its targets (passes.js: setupRenderer),
// the rooms and cameras (viewer.js) and the reference (loadReferences) are added as the page starts.
export function newState(config) {
  const query = new URLSearchParams(window.location.search);
  return {
    config,
    W: config.width,
    H: config.height,
    mode: query.get("mode") ?? config.default_mode ?? "mono",
    modes: config.modes ?? ["mono"],
    viewConf: config.views,
    atPose: true, // the camera is at the IR pose (R puts it back)
    showRef: false, // F: the reference is shown instead of the live view
    cursor: null, // canvas pixel under the mouse, or null
    refine: null, // timer of the full frame after the camera stops
    ref: null, // view name -> {lum, se, texture}, with --ref
    lastSnapshot: null, // view name -> floats of the last api.snapshot()
    onFrame: () => {}, // called after every frame (the read-out)
  };
}

// The reference's luminance as a texture (rows bottom-up); a colour page samples R, G, B, so it gets Y in all
// three (the reference is flipped to in grey).
function referenceTexture(lum, w, h, colour) {
  if (colour) return greyRgbaTexture(lum, w, h);
  const flipped = new Float32Array(w * h); // DataTexture rows run bottom-up
  for (let y = 0; y < h; y++) flipped.set(lum.subarray((h - 1 - y) * w, (h - y) * w), y * w);
  const t = new THREE.DataTexture(flipped, w, h, THREE.RedFormat, THREE.FloatType);
  t.needsUpdate = true;
  return t;
}

function greyRgbaTexture(lum, w, h) {
  const rgba = new Float32Array(w * h * 4);
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      const v = lum[(h - 1 - y) * w + x];
      rgba.set([v, v, v, 1], (y * w + x) * 4);
    }
  const t = new THREE.DataTexture(rgba, w, h, THREE.RGBAFormat, THREE.FloatType);
  t.needsUpdate = true;
  return t;
}

// The reference views given with --ref (luminance and 1 SE per view), as S.ref; none: S.ref stays null.
export async function loadReferences(S) {
  const reference = S.config.reference;
  if (!reference) return;
  S.ref = {};
  for (const [name, files] of Object.entries(reference.views)) {
    const lum = decodeFloats(await (await fetchOk(files.luminance)).arrayBuffer());
    const se = decodeFloats(await (await fetchOk(files.stderr)).arrayBuffer());
    S.ref[name] = { lum, se, texture: referenceTexture(lum, S.W, S.H, S.config.colour) };
  }
}
