// Load a glTF file with three.js's GLTFLoader and sample node world positions with its
// AnimationMixer: window.sampleGLTF(url, nodeIndices, times) -> {positions, duration, tracks}.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

window.sampleGLTF = async (url, nodeIndices, times, animation = 0) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  const root = gltf.scene;
  const objects = await Promise.all(nodeIndices.map((i) => gltf.parser.getDependency("node", i)));
  const clip = gltf.animations[animation];
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  const v = new THREE.Vector3();
  const positions = [];
  for (const t of times) {
    action.reset(); // a finished LoopOnce action stops updating: start it afresh each time
    mixer.setTime(t);
    root.updateMatrixWorld(true);
    positions.push(objects.map((o) => o.getWorldPosition(v).toArray()));
  }
  let skinned = 0;
  root.traverse((o) => { if (o.isSkinnedMesh) skinned += 1; });
  return {
    positions,
    duration: clip.duration,
    skinnedMeshes: skinned,
    tracks: clip.tracks.map((t) => [t.name, t.getInterpolation(), t.times.length]),
  };
};

// World matrices (column-major, as three.js stores them) of nodes at times, and the
// file's cameras as three.js made them: window.sampleWorld(url, nodeIndices, times).
window.sampleWorld = async (url, nodeIndices, times, animation = 0) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  const root = gltf.scene;
  const objects = await Promise.all(nodeIndices.map((i) => gltf.parser.getDependency("node", i)));
  const clip = gltf.animations[animation];
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  const matrices = [];
  for (const t of times) {
    action.reset();
    mixer.setTime(t);
    root.updateMatrixWorld(true);
    matrices.push(objects.map((o) => Array.from(o.matrixWorld.elements)));
  }
  const cameras = gltf.cameras.map((c) => ({
    type: c.type, fov: c.fov, aspect: c.aspect, near: c.near, far: c.far,
  }));
  const parents = objects.map((o) => (o.parent ? o.parent.name : null));
  let meshes = 0;
  let vertices = 0;
  root.traverse((o) => {
    if (o.isMesh) {
      meshes += 1;
      vertices += o.geometry.attributes.position.count;
    }
  });
  return { matrices, cameras, parents, meshes, vertices, duration: clip.duration };
};
// The textured meshes three.js made of a file: window.sampleTextures(url) -> one entry per
// mesh with a colour map (its name, the map's pixels as RGBA rows, the material's alpha
// settings, the geometry's positions and uvs).
window.sampleTextures = async (url) => {
  const gltf = await new GLTFLoader().loadAsync(url);
  const out = [];
  gltf.scene.traverse((o) => {
    if (!o.isMesh || !o.material.map) return;
    const img = o.material.map.image;
    const canvas = document.createElement("canvas");
    canvas.width = img.width;
    canvas.height = img.height;
    const ctx = canvas.getContext("2d");
    ctx.drawImage(img, 0, 0);
    const data = ctx.getImageData(0, 0, img.width, img.height).data;
    out.push({
      name: o.name,
      width: img.width,
      height: img.height,
      pixels: Array.from(data),
      transparent: o.material.transparent,
      alphaTest: o.material.alphaTest,
      opacity: o.material.opacity,
      basic: o.material.isMeshBasicMaterial === true,
      side: o.material.side,
      positions: Array.from(o.geometry.attributes.position.array),
      uvs: Array.from(o.geometry.attributes.uv.array),
    });
  });
  return out;
};
window.samplerReady = true;
