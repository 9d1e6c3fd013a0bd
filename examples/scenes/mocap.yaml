# Motion capture read from a BVH file (2 s of CMU subject 94, trial 1, resampled to
# 24 fps), with one channel replaced: the head turns towards the camera halfway through.
# The frame range is taken from the file's motion. Paths are relative to this file.
description: Motion capture from a BVH file, one joint re-keyed
fps: 24
camera: {position: [-6, 14, 62], look_at: [-6, 11, 4], fov: 40}

skeletons:
  - name: dancer
    bvh: mocap.bvh                 # the file's motion plays on every other parameter
    channels:
      Head.y:                      # the head's turn about its own y axis
        unit: degrees
        interpolation: bezier      # the default of every key: Blender's auto-clamped Bezier
        keys:
          - {frame: 0, value: 0}
          - {frame: 18, value: 0, interpolation: sine, easing: in_out}   # this segment eases
          - {frame: 30, value: 35}
          - {frame: 48, value: 35}

render:
  size: [640, 480]
  ground: {kind: grid, tile: 5}
  output: mocap.mp4
