# A URDF robot as a scene skeleton, its joints keyed, and a pose target for IK. The
# robot's file is Z-up; the scene is Y-up, and its targets are in the scene's frame.
fps: 10
frame_range: [0, 20]
skeletons:
  - name: robot
    urdf: arm.urdf
    channels:
      shoulder: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 2, value: 1}]}
      elbow: {expression: "0.5*sin(pi*t)"}
    ik:
      - pose:
          joint: tool
          position: [0.3, 0.7, 0]
          orientation: {axis: [0, 0, -1], angle: {keys: [{time: 0, value: 0.3}, {time: 2, value: 0.9}]}}
