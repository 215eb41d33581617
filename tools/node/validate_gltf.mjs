// Validate glTF/GLB files with the Khronos glTF-Validator; prints one JSON report per file (a JSON array).
// Usage: node validate_gltf.mjs FILE [FILE ...]
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const reports = [];
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 200,
    externalResourceFunction: async (uri) => new Uint8Array(await readFile(path.join(path.dirname(file), decodeURIComponent(uri)))),
  });
  reports.push({ file, issues: report.issues, info: report.info });
}
process.stdout.write(JSON.stringify(reports));
