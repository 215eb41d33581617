// The viewer contract (scene_ir/viewer_contract.py): viewer.json and the baked glb's extras, checked against
// the JSON schema the site carries beside them before the page uses either. A mismatch is one ContractError
// whose message names the file, the key and what is wrong.
import { fetchOk } from "./state.js";

// The version this page reads: scene_ir.viewer_contract.VIEWER_CONTRACT_VERSION (tests check they agree).
export const CONTRACT_VERSION = 1;
export const SCHEMA_FILE = "viewer-contract.schema.json";

export class ContractError extends Error {}

const TYPES = {
  null: (v) => v === null,
  boolean: (v) => typeof v === "boolean",
  integer: (v) => Number.isInteger(v),
  number: (v) => typeof v === "number",
  string: (v) => typeof v === "string",
  array: (v) => Array.isArray(v),
  object: (v) => v !== null && typeof v === "object" && !Array.isArray(v),
};

function describe(v) {
  if (v === undefined) return "missing";
  if (v === null) return "null";
  if (Array.isArray(v)) return "an array";
  return typeof v === "object" ? "an object" : `${typeof v} ${JSON.stringify(v)}`;
}

const child = (path, key) => (typeof key === "number" ? `${path}[${key}]` : path ? `${path}.${key}` : key);
const at = (path) => (path ? `${path}: ` : "");

function resolve(root, ref) {
  return ref.replace(/^#\//, "").split("/").reduce((node, part) => node[part], root);
}

function objectProblem(value, schema, root, path) {
  for (const key of schema.required ?? []) if (!(key in value)) return `${at(path)}missing key '${key}'`;
  for (const [key, v] of Object.entries(value)) {
    const sub = schema.properties?.[key] ?? schema.additionalProperties;
    if (sub === false) return `${at(path)}unknown key '${key}'`;
    if (sub && sub !== true) {
      const p = problem(v, sub, root, child(path, key));
      if (p) return p;
    }
  }
  return null;
}

function arrayProblem(value, schema, root, path) {
  if (schema.minItems !== undefined && value.length < schema.minItems) return `${at(path)}has ${value.length} items, needs at least ${schema.minItems}`;
  if (schema.maxItems !== undefined && value.length > schema.maxItems) return `${at(path)}has ${value.length} items, at most ${schema.maxItems} allowed`;
  for (let i = 0; i < value.length; i++) {
    const sub = schema.prefixItems?.[i] ?? schema.items;
    const p = sub ? problem(value[i], sub, root, child(path, i)) : null;
    if (p) return p;
  }
  return null;
}

// The first way `value` breaks `schema` (the subset of JSON schema pydantic writes), or null.
function problem(value, schema, root, path) {
  if (schema.$ref) return problem(value, resolve(root, schema.$ref), root, path);
  if (schema.anyOf) {
    const found = schema.anyOf.map((s) => problem(value, s, root, path));
    if (found.includes(null)) return null;
    return found[schema.anyOf.findIndex((s) => s.type !== "null")] ?? found[0];
  }
  const what = path || "the document";
  if (schema.type && !TYPES[schema.type](value)) return `${what} should be ${schema.type === "integer" ? "an" : "a"} ${schema.type}, not ${describe(value)}`;
  if ("const" in schema && value !== schema.const) return `${what} is ${JSON.stringify(value)}, not ${JSON.stringify(schema.const)}`;
  if (schema.enum && !schema.enum.includes(value)) return `${what} is ${JSON.stringify(value)}, not one of ${schema.enum.join(", ")}`;
  if (schema.minimum !== undefined && value < schema.minimum) return `${what} is ${value}, below ${schema.minimum}`;
  if (schema.exclusiveMinimum !== undefined && !(value > schema.exclusiveMinimum)) return `${what} is ${value}, not above ${schema.exclusiveMinimum}`;
  if (Array.isArray(value)) return arrayProblem(value, schema, root, path);
  if (TYPES.object(value)) return objectProblem(value, schema, root, path);
  return null;
}

function versionProblem(found, where) {
  if (found === CONTRACT_VERSION) return null;
  const got = found === undefined ? "no contract version" : `contract version ${JSON.stringify(found)}`;
  return `${where} has ${got}, but this page reads version ${CONTRACT_VERSION} (write the site again with this scene-ir)`;
}

// viewer.json and the contract's schema, fetched and checked: the config, or a ContractError.
export async function loadConfig() {
  const config = await (await fetchOk("viewer.json")).json();
  const bad = versionProblem(TYPES.object(config) ? config.contract_version : undefined, "viewer.json");
  if (bad) throw new ContractError(`viewer contract: ${bad}`);
  const r = await fetch(SCHEMA_FILE);
  if (!r.ok) throw new ContractError(`viewer contract: ${SCHEMA_FILE}: HTTP ${r.status} (the site carries no schema)`);
  const schema = await r.json();
  const old = versionProblem(schema.contract_version, SCHEMA_FILE);
  if (old) throw new ContractError(`viewer contract: ${old}`);
  const p = problem(config, schema.properties.config, schema, "");
  if (p) throw new ContractError(`viewer contract: viewer.json: ${p}`);
  return { config, schema };
}

// A loaded baked glTF's document extras and every mesh node's extras.scene_ir, checked (or a ContractError).
export function checkBakedGltf(gltf, url, schema) {
  const doc = gltf.parser.json.extras?.scene_ir;
  const bad = versionProblem(doc?.viewer_contract, `${url} (extras.scene_ir.viewer_contract)`);
  if (bad) throw new ContractError(`viewer contract: ${bad}`);
  const p = problem(doc, schema.properties.document_extras, schema, "extras.scene_ir");
  if (p) throw new ContractError(`viewer contract: ${url}: ${p}`);
  gltf.scene.traverse((obj) => {
    if (!obj.isMesh) return;
    const q = problem(obj.userData?.scene_ir, schema.properties.face_extras, schema, `node '${obj.name}' extras.scene_ir`);
    if (q) throw new ContractError(`viewer contract: ${url}: ${q}`);
  });
}
