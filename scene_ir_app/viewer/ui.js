// The page's user interface: the read-out under the cursor, the orbit controls and keys (R, F, M), the
// view drop-down, and the approximations panel.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { MODES, draw, liveAt, resetPose, setMode } from "./passes.js";
import { $ } from "./state.js";

// Which view, and which of its pixels, lies under canvas pixel (x, y): one per view the mode shows there.
function under(S, x, y) {
  const { views, layout } = MODES[S.mode];
  if (layout === 1) return [[views[x < S.W ? 0 : 1], x % S.W, y]];
  return [...new Set(views)].map((v) => [v, x, y]);
}

function refLine(S, v, x, y) {
  const { ref } = S;
  if (!ref) return "reference: none loaded (view --ref PREFIX)";
  if (!ref[v]) return `reference: none for the ${v} view (the reference has ${Object.keys(ref).join(" and ")})`;
  if (!S.atPose) return "reference: shown only at the scene's camera (press R)";
  const i = y * S.W + x;
  const what = S.config.colour ? "Y " : "";
  return `reference: ${what}${ref[v].lum[i].toPrecision(5)} ± ${ref[v].se[i].toPrecision(2)} (1 SE)`;
}

// The read-out of one live value: luminance (grey), or linear Rec. 709 R, G, B and their Y (colour: `yRow`,
// viewer.json's colour.luminance).
function liveText(value, yRow) {
  if (!Array.isArray(value)) return `${value.toPrecision(5)} (linear luminance)`;
  const y = value.reduce((s, c, i) => s + c * yRow[i], 0);
  return `R ${value[0].toPrecision(5)} G ${value[1].toPrecision(5)} B ${value[2].toPrecision(5)} (linear Rec. 709), Y ${y.toPrecision(5)}`;
}

export function readout(S) {
  $("mode").textContent = S.showRef && S.ref ? "reference" : "live";
  if (!S.cursor) {
    const what = S.mode === "mono" ? "" : ` · ${S.mode}`;
    const value = S.config.colour ? "R, G, B and Y" : "luminance";
    $("hud").textContent = `${S.W}×${S.H}${what} · ${S.atPose ? "at the scene's camera" : "camera moved (R resets)"} · hover for ${value}`;
    return;
  }
  const lines = [];
  for (const [v, x, y] of under(S, ...S.cursor)) {
    const who = v === "mono" ? "" : `${v} eye, `;
    lines.push(`${who}pixel (${x}, ${y})  viewer: ${liveText(liveAt(S, v, x, y), S.config.colour?.luminance)}`);
    lines.push(refLine(S, v, x, y));
  }
  $("hud").textContent = lines.join("\n");
}

// The orbit controls on the head camera (S.controls). Moving away keeps the whole room inside the far plane
// (the IR pose keeps the scene's own planes); a quick frame while moving, the full one once the camera rests.
export function installControls(S) {
  S.controls = new OrbitControls(S.camera, S.canvas);
  const bounds = new THREE.Box3().setFromObject(S.scene).getBoundingSphere(new THREE.Sphere());
  S.controls.addEventListener("change", () => {
    S.atPose = false;
    S.camera.far = Math.max(S.glCam.far, 1.01 * (S.camera.position.distanceTo(bounds.center) + bounds.radius));
    S.camera.updateProjectionMatrix();
    draw(S, 1);
    clearTimeout(S.refine);
    S.refine = setTimeout(() => draw(S), 150);
  });
}

// Mouse read-out, the R / F / M keys and the view drop-down (for a stereo rig).
export function installInput(S) {
  const { canvas, modes } = S;
  canvas.addEventListener("mousemove", (e) => {
    const w = MODES[S.mode].layout === 1 ? 2 * S.W : S.W;
    S.cursor = [Math.min(w - 1, Math.max(0, Math.floor(e.offsetX))), Math.min(S.H - 1, Math.max(0, Math.floor(e.offsetY)))];
    readout(S);
  });
  canvas.addEventListener("mouseleave", () => { S.cursor = null; readout(S); });
  window.addEventListener("keydown", (e) => {
    if (e.key === "r" || e.key === "R") { resetPose(S); draw(S); }
    if ((e.key === "f" || e.key === "F") && S.ref) { S.showRef = !S.showRef; draw(S); }
    if ((e.key === "m" || e.key === "M") && modes.length > 1) { setMode(S, modes[(modes.indexOf(S.mode) + 1) % modes.length]); draw(S); }
  });
  if (modes.length > 1) {
    const sel = $("views");
    for (const m of modes) sel.add(new Option(m, m));
    sel.addEventListener("change", () => { setMode(S, sel.value); draw(S); });
    $("viewsbox").style.display = "";
  }
}

export function showApproximations(items) {
  const table = document.querySelector("#approx table");
  for (const a of items) {
    const tr = table.insertRow();
    for (const k of ["item", "approximation", "error"]) tr.insertCell().textContent = a[k] ?? "";
  }
}
