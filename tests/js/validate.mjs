// Validate glTF / GLB files with the Khronos glTF-Validator (npm gltf-validator).
// usage: node validate.mjs FILE [FILE ...]
// Prints one JSON array: per file {file, errors, warnings, infos, hints, messages[]} where
// messages lists every error and warning (code, pointer, message). Exit 0 even with issues.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

async function validateFile(file) {
  const bytes = new Uint8Array(await readFile(file));
  const folder = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: async (uri) => {
      const target = path.resolve(folder, decodeURIComponent(uri));
      if (!target.startsWith(folder + path.sep)) throw new Error(`refusing ${uri}: outside the folder`);
      return new Uint8Array(await readFile(target));
    },
  });
  const issues = report.issues;
  return {
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages: issues.messages
      .filter((m) => m.severity <= 1)
      .slice(0, 50)
      .map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer, message: m.message })),
    info: report.info ? { animationCount: report.info.animationCount, totalVertexCount: report.info.totalVertexCount } : null,
  };
}

const files = process.argv.slice(2);
if (!files.length) {
  console.error('usage: node validate.mjs FILE [FILE ...]');
  process.exit(2);
}
const out = [];
for (const f of files) out.push(await validateFile(f));
process.stdout.write(JSON.stringify(out) + '\n');
