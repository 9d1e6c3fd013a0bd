// Validate glTF files with the Khronos glTF validator; print one JSON report per file.
//   node tests/web/validate.mjs a.glb b.gltf ...   ->   [{"uri": ..., "issues": {...}}, ...]
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const reports = [];
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 200,
    externalResourceFunction: async (uri) =>
      new Uint8Array(await readFile(path.join(path.dirname(file), decodeURIComponent(uri)))),
  });
  reports.push(report);
}
process.stdout.write(JSON.stringify(reports));
