// Play a .glb with three.js in Node (no DOM): GLTFLoader.parse + AnimationMixer, then the
// vertex positions three.js itself computes on the CPU (Mesh.getVertexPosition: morph targets,
// then SkinnedMesh.applyBoneTransform), in world space.
// usage: node play.mjs FILE.glb TIMES_JSON
//   TIMES_JSON: '[[t, ...], ...]' clip times in seconds, one list per glTF animation (in file
//   order); '[]' evaluates the rest pose only.
// Prints one JSON object: {animations: [{index, name, duration, frames: [{time, meshes: [...]}]}]}
// where each mesh is {node, mesh, extras, positions: [x0, y0, z0, x1, ...]}, and nodes is
// {glTF node index: world matrix, 16 numbers column-major} for every node.
// Textures are never loaded (a plugin answers every texture with an empty THREE.Texture).
import { readFile } from 'node:fs/promises';
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

globalThis.self ??= globalThis; // GLTFLoader reads self.URL for images (never reached here)

class NoTextures {
  constructor() { this.name = 'animkit_no_textures'; }
  loadTexture() { return Promise.resolve(new THREE.Texture()); }
}

function parse(buffer) {
  const loader = new GLTFLoader();
  loader.register(() => new NoTextures());
  return new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
}

// Extra influence sets (JOINTS_1 / WEIGHTS_1 ... become attributes joints_1 / weights_1):
// three.js skins with the first four only, so blend every set here with the same formula.
// GLTFLoader also rescales WEIGHTS_0 alone to sum 1 (normalizeSkinWeights), which is only right
// with one set: skip that for meshes with more sets (glTF already makes all sets sum to 1).
const normalizeSkinWeights = THREE.SkinnedMesh.prototype.normalizeSkinWeights;
THREE.SkinnedMesh.prototype.normalizeSkinWeights = function () {
  if (!this.geometry.attributes.joints_1) normalizeSkinWeights.call(this);
};
function skinAllSets(mesh, index, target) {
  const g = mesh.geometry;
  const sets = [[g.attributes.skinIndex, g.attributes.skinWeight]];
  for (let s = 1; g.attributes[`joints_${s}`]; s++) sets.push([g.attributes[`joints_${s}`], g.attributes[`weights_${s}`]]);
  const base = new THREE.Vector4(target.x, target.y, target.z, 1).applyMatrix4(mesh.bindMatrix);
  const sum = new THREE.Vector3();
  const m = new THREE.Matrix4();
  const v = new THREE.Vector4();
  for (const [ji, wi] of sets) {
    for (let k = 0; k < 4; k++) {
      const w = wi.getComponent(index, k);
      if (w === 0) continue;
      const b = ji.getComponent(index, k);
      m.multiplyMatrices(mesh.skeleton.bones[b].matrixWorld, mesh.skeleton.boneInverses[b]);
      v.copy(base).applyMatrix4(m);
      sum.x += w * v.x; sum.y += w * v.y; sum.z += w * v.z;
    }
  }
  return target.copy(sum).applyMatrix4(mesh.bindMatrixInverse);
}

function nodeMatrices(gltf) {
  const out = {};
  gltf.scene.traverse((obj) => {
    const assoc = gltf.parser.associations.get(obj);
    if (assoc && assoc.nodes !== undefined) out[assoc.nodes] = obj.matrixWorld.toArray();
  });
  return out;
}

function meshPositions(gltf) {
  const out = [];
  const p = new THREE.Vector3();
  gltf.scene.traverse((obj) => {
    if (!obj.isMesh) return;
    const assoc = gltf.parser.associations.get(obj) || {};
    const count = obj.geometry.attributes.position.count;
    const extraSets = obj.isSkinnedMesh && obj.geometry.attributes.joints_1;
    const positions = new Array(count * 3);
    for (let i = 0; i < count; i++) {
      if (extraSets) {
        THREE.Mesh.prototype.getVertexPosition.call(obj, i, p);
        skinAllSets(obj, i, p);
      } else {
        obj.getVertexPosition(i, p);
      }
      p.applyMatrix4(obj.matrixWorld);
      positions[3 * i] = p.x; positions[3 * i + 1] = p.y; positions[3 * i + 2] = p.z;
    }
    out.push({ node: assoc.nodes ?? null, mesh: assoc.meshes ?? null, extras: obj.userData ?? {}, positions });
  });
  return out;
}

const [file, timesJson] = process.argv.slice(2);
if (!file) {
  console.error('usage: node play.mjs FILE.glb TIMES_JSON');
  process.exit(2);
}
const data = await readFile(file);
const gltf = await parse(data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength));
const times = JSON.parse(timesJson || '[]');
const result = { animations: [] };
if (!times.length) {
  gltf.scene.updateMatrixWorld(true);
  result.animations.push({ index: null, name: 'rest', duration: 0, frames: [{ time: 0, meshes: meshPositions(gltf), nodes: nodeMatrices(gltf) }] });
}
const mixer = new THREE.AnimationMixer(gltf.scene);
times.forEach((clipTimes, a) => {
  const clip = gltf.animations[a];
  mixer.stopAllAction();
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.reset().play();
  const frames = [];
  for (const t of clipTimes) {
    mixer.setTime(t);
    gltf.scene.updateMatrixWorld(true);
    frames.push({ time: t, meshes: meshPositions(gltf), nodes: nodeMatrices(gltf) });
  }
  result.animations.push({ index: a, name: clip.name, duration: clip.duration, frames });
  mixer.uncacheAction(clip);
});
process.stdout.write(JSON.stringify(result) + '\n');
