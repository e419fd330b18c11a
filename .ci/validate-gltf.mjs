// Validates a glTF/GLB file with the Khronos glTF validator (npm package `gltf-validator`).
// Usage: NODE_PATH=<folder>/node_modules node .ci/validate-gltf.mjs assets/car.glb
// Exits 1 on any error or warning (infos and hints pass), 2 on bad usage or an unreadable file.
import { readFileSync } from "node:fs";
import { basename } from "node:path";
import { createRequire } from "node:module";

// ES imports ignore NODE_PATH; require() honours it, so CI can install the validator anywhere.
const validator = createRequire(import.meta.url)("gltf-validator");

const path = process.argv[2];
if (!path) {
  console.error("usage: node .ci/validate-gltf.mjs FILE.glb");
  process.exit(2);
}

let bytes;
try {
  bytes = new Uint8Array(readFileSync(path));
} catch (error) {
  console.error(`${path}: ${error.message}`);
  process.exit(2);
}

const report = await validator.validateBytes(bytes, {
  uri: basename(path),
  // A GLB file carries everything; an external reference would be a mistake worth reporting.
  externalResourceFunction: (uri) => Promise.reject(`external resource ${uri} not allowed`),
});
const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
console.log(`glTF validator ${report.validatorVersion}: ${path}`);
console.log(`  errors ${numErrors}, warnings ${numWarnings}, infos ${numInfos}, hints ${numHints}`);
const severities = ["error", "warning", "info", "hint"];
// Errors first, so a long list of infos cannot bury them.
for (const message of [...messages].sort((a, b) => a.severity - b.severity)) {
  const where = message.pointer ?? (message.offset !== undefined ? `byte ${message.offset}` : "");
  console.log(`  ${severities[message.severity]} ${message.code}: ${message.message} ${where}`.trimEnd());
}
if (report.info) {
  const { drawCallCount, totalTriangleCount, totalVertexCount, materialCount } = report.info;
  console.log(
    `  draw calls ${drawCallCount}, triangles ${totalTriangleCount}, vertices ${totalVertexCount}, materials ${materialCount}`,
  );
}
process.exit(numErrors + numWarnings > 0 ? 1 : 0);
