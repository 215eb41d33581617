// The viewer's GLSL: the baked room (FLAT_*), the plastic spheres' coat (PLASTIC_FS), and the display
// passes (BLIT_VS with COMPOSE_FS for the display mode, BLIT_FS for the sRGB copy to the canvas).
// A colour scene compiles them with COLOUR defined (colourDefines): the baked radiance, the lamps and the
// cube maps are then linear Rec. 709 R, G, B, shaded channel by channel; VAL is the type of one radiance
// (float grey, vec3 colour) and CH the texture channels it reads (r, rgb). A grey scene's shaders do the
// operations they always did.
export const colourDefines = (colour) => (colour ? { COLOUR: 1, VAL: "vec3", CH: "rgb" } : { VAL: "float", CH: "r" });
// One vertex shader for every mesh: the baked radiance and the world position, per vertex.
// Alpha carries 1/distance from the camera (0 where nothing is hit: the clear value), so that a
// cube map rendered from a sphere's centre also knows where each texel's surface lies.
export const FLAT_VS = `
attribute VAL _radiance;
varying VAL vL;
varying vec3 vWorld;
void main() {
  vL = _radiance;
  vec4 w = modelMatrix * vec4(position, 1.0);
  vWorld = w.xyz;
  gl_Position = projectionMatrix * viewMatrix * w;
}`;
export const FLAT_FS = `
varying VAL vL;
varying vec3 vWorld;
void main() { gl_FragColor = vec4(vec3(vL), 1.0 / length(vWorld - cameraPosition)); }`;

// Smooth plastic as the scene-ir preview shades it: F(θ)·L(reflected ray) + (1 − F(θ))·base, with the
// eye ray intersected with the true sphere (the tessellation only bounds it) and F the unpolarized
// dielectric Fresnel reflectance for the IR's relative index.
export const PLASTIC_FS = `
uniform samplerCube env;
uniform float useEnv;
uniform float eta;
uniform vec3 center;
uniform float radius;
uniform int sub;  // eye rays per pixel edge: 1 while the camera moves, STILL_SUB at rest
// The room's sphere lights, traced exactly (the cube maps leave them out): centre and radius (world), radiance.
uniform vec4 lamps[N_LAMPS > 0 ? N_LAMPS : 1];
uniform VAL lampRadiance[N_LAMPS > 0 ? N_LAMPS : 1];
varying VAL vL;  // the base under the coat (FLAT_VS)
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
bool shadeRay(vec3 d, out VAL value, out vec3 p) {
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
  VAL seen = textureCube(env, x).CH;
  // A sphere light in front of that surface is seen instead; from inside one (a light overlapping this
  // sphere) the ray meets its inside, which emits nothing.
  for (int i = 0; i < N_LAMPS; i++) {
    vec3 lc = lamps[i].xyz - p;
    float bl = dot(lc, r);
    float cl = dot(lc, lc) - lamps[i].w * lamps[i].w;
    if (cl < 0.0) { seen = VAL(0.0); break; }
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
  VAL sum = VAL(0.0), value;
  float hits = 0.0;
  vec3 p, p0;
  shadeRay(d0, value, p0);
  VAL fallback = value;
  for (int i = 0; i < (sub > 1 ? sub : 0); i++)
    for (int j = 0; j < sub; j++) {
      vec2 o = (vec2(float(i), float(j)) + 0.5) / float(sub) - 0.5;
      if (shadeRay(normalize(d0 + o.x * ddx + o.y * ddy), value, p)) { sum += value; hits += 1.0; }
    }
  gl_FragColor = vec4(vec3(hits > 0.0 ? sum / hits : fallback), 1.0 / length(p0 - cameraPosition));
}`;

export const BLIT_VS = `
varying vec2 vUv;
void main() { vUv = uv; gl_Position = vec4(position.xy, 0.0, 1.0); }`;
// The display mode, in linear units: one view (layout 0), two views side by side (1: a on the left half,
// b on the right; the target is twice as wide), or the anaglyph (2: red = a, green = blue = b, each view's
// luminance: in colour Y of its linear Rec. 709 RGB). Views are sampled at texel centres with nearest
// filtering, so every value is copied exactly.
export const COMPOSE_FS = `
uniform sampler2D a;
uniform sampler2D b;
uniform int arrangement;
varying vec2 vUv;
#ifdef COLOUR
uniform vec3 yRow;  // Y per unit R, G, B (viewer.json's colour.luminance)
float lum(vec4 t) { return dot(t.rgb, yRow); }
#else
float lum(vec4 t) { return t.r; }
#endif
void main() {
  vec3 c;
  if (arrangement == 1) {
    float u = 2.0 * vUv.x;
    c = vec3(u < 1.0 ? texture2D(a, vec2(u, vUv.y)).CH : texture2D(b, vec2(u - 1.0, vUv.y)).CH);
  } else if (arrangement == 2) {
    c = vec3(lum(texture2D(a, vUv)), lum(texture2D(b, vUv)), lum(texture2D(b, vUv)));
  } else {
    c = vec3(texture2D(a, vUv).CH);
  }
  gl_FragColor = vec4(c, 1.0);
}`;
export const BLIT_FS = `
uniform sampler2D image;
varying vec2 vUv;
void main() {
  gl_FragColor = vec4(texture2D(image, vUv).rgb, 1.0);
  #include <colorspace_fragment>
}`;
