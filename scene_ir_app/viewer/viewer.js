// scene-ir viewer: the scene's light bake (a glTF with per-vertex linear radiance) drawn in three.js,
// plus the plastic spheres' Fresnel mirror reflections from cube maps rendered over the baked room.
// Everything is linear until the last step: each view (the camera, or each eye of a stereo rig) is drawn
// into a float render target (what the read-out and the snapshot read), the display mode composes those
// into a float target (one view, two side by side, or a red-cyan anaglyph), and that is copied to the
// canvas with sRGB encoding, no tone mapping.
// A scene with reflected lighting loads a second baked room: its objects are drawn from that room, and
// their cube maps see that room alone (three.js layers); everything else draws the scene's own room.
//
// Modules: contract.js (viewer.json and the glb extras checked against the contract's schema), state.js
// (the shared state, errors, fetching), shaders.js, passes.js (rooms, cameras, render passes, read-back),
// ui.js (read-out, controls, keys, panel), testapi.js (window.sceneIR).
import { ContractError, loadConfig } from "./contract.js";
import { draw, loadRooms, resetPose, setMode, setupCameras, setupComposition, setupRenderer } from "./passes.js";
import { api, fail, loadReferences, newState } from "./state.js";
import { installTestApi } from "./testapi.js";
import { installControls, installInput, readout, showApproximations } from "./ui.js";

window.addEventListener("error", (e) => fail(`viewer error: ${e.message}`));
window.addEventListener("unhandledrejection", (e) => fail(`viewer error: ${e.reason?.message ?? e.reason}`));

async function main() {
  const t0 = performance.now();
  const { config, schema } = await loadConfig();
  const S = newState(config);
  if (!S.modes.includes(S.mode)) {
    fail(`unknown mode '${S.mode}': this scene offers ${S.modes.join(", ")}` + (S.modes.length === 1 ? " (its camera has no stereo rig)" : ""));
    return;
  }
  if (!setupRenderer(S)) return;
  const { gltf, world, glCam, spheres } = await loadRooms(S.renderer, config, schema);
  Object.assign(S, { scene: world, spheres });
  showApproximations(config.approximations ?? gltf.parser.json.extras?.scene_ir?.approximations ?? []);
  setupCameras(S, glCam);
  setupComposition(S);
  await loadReferences(S);
  installControls(S);
  S.onFrame = () => readout(S);
  installInput(S);
  setMode(S, S.mode);
  resetPose(S);
  draw(S);
  installTestApi(S, t0);
}

main().catch((e) => {
  if (!(e instanceof ContractError)) return fail(`viewer error: ${e.message ?? e}`);
  console.error(e.message); // one line, the same as the page's message and api.error
  api.contract_error = e.message;
  fail(e.message);
});
