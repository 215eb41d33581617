// The page's test API on window.sceneIR, for tests and `scene-ir view --snapshot`: each view at the scene's
// camera read back in float, frame times, the pose since the last snapshot, flip and mode. `error` (set by
// fail) holds the page's error, a contract mismatch included (then also `contract_error`).
import * as THREE from "three";
import { CONTRACT_VERSION } from "./contract.js";
import { MODES, STILL_SUB, draw, readTarget, renderView, resetPose, setMode, viewChannels } from "./passes.js";
import { api, toBase64 } from "./state.js";

// Every view of the scene (mono, or both eyes) at the IR pose, each in its channels (grey: luminance;
// colour: linear Rec. 709 R, G, B interleaved, named in `channels`); for a rig also the anaglyph composite
// (linear RGB). The page's own mode is drawn again afterwards.
function snapshot(S) {
  const wasRef = S.showRef;
  const wasMode = S.mode;
  S.showRef = false;
  resetPose(S);
  const shot = { width: S.W, height: S.H, float: S.exact ? "float32" : "float16", views: {} };
  if (S.config.colour) shot.channels = S.config.colour.channels;
  S.lastSnapshot = {};
  for (const v of S.config.snapshot_views ?? ["mono"]) {
    renderView(S, v);
    S.lastSnapshot[v] = readTarget(S, S.targets[v], viewChannels(S));
    shot.views[v] = toBase64(S.lastSnapshot[v]);
  }
  if (S.modes.includes("anaglyph")) {
    setMode(S, "anaglyph");
    draw(S);
    shot.anaglyph_base64 = toBase64(readTarget(S, S.composite, 3));
  }
  setMode(S, wasMode);
  draw(S);
  S.showRef = wasRef;
  return shot;
}

// Milliseconds per frame in the current mode (views into their float targets, the composition, the sRGB
// copy to the canvas), each frame waited for with a one-pixel read.
function frameTimes(S, n, sub = STILL_SUB) {
  const times = [];
  for (let i = 0; i < n; i++) {
    const t = performance.now();
    draw(S, sub);
    S.gl.readPixels(0, 0, 1, 1, S.gl.RGBA, S.gl.UNSIGNED_BYTE, new Uint8Array(4));
    times.push(performance.now() - t);
  }
  return times;
}

// The views the mode draws, as they stand (no reset), against the last snapshot: largest |difference|, and the pose.
function sinceSnapshot(S) {
  let most = 0;
  for (const v of new Set(MODES[S.mode].views)) {
    const cur = readTarget(S, S.targets[v], viewChannels(S));
    const last = S.lastSnapshot[v];
    for (let i = 0; i < cur.length; i++) most = Math.max(most, Math.abs(cur[i] - last[i]));
  }
  return { max_abs_diff: most, at_pose: S.atPose };
}

export function installTestApi(S, t0) {
  const { config, modes } = S;
  api.snapshot = () => snapshot(S);
  api.frameTimes = (n, sub = STILL_SUB) => frameTimes(S, n, sub);
  api.info = {
    three: THREE.REVISION, width: S.W, height: S.H, float_target: S.exact, spheres: S.spheres.length,
    cube_size: config.cube_size, bounces: config.bounces, still_sub: STILL_SUB, load_ms: performance.now() - t0,
    mode: S.mode, modes, reflected: config.reflected?.name ?? null, contract_version: CONTRACT_VERSION,
  };
  api.sinceSnapshot = () => sinceSnapshot(S);
  api.flip = () => { if (S.ref) { S.showRef = !S.showRef; draw(S); } return S.showRef; };
  api.setMode = (m) => { if (!modes.includes(m)) throw new Error(`unknown mode '${m}'`); setMode(S, m); draw(S); return S.mode; };
  api.ready = true;
}
