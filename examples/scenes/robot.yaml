# A URDF robot arm in a scene: the file is Z-up in metres, the scene Y-up, and the arm
# stands up where its transform puts it. Its tool follows the ball by IK, the target
# naming the ball (so the ball is keyed once). Render it with
#   animkit render examples/scenes/robot.yaml          # to robot.mp4, beside this file
description: A robot arm whose tool follows a ball
fps: 24
frame_range: [0, 48]          # 2 seconds
camera: {position: [1.3, 0.9, 1.5], look_at: [0.1, 0.4, 0], fov: 40}

objects:
  - name: ball
    shape: sphere
    size: 0.035
    color: "#e05050"
    channels:
      position:
        interpolation: catmull_rom
        extrapolation: cycle
        keys:
          - {time: 0.0, value: [0.35, 0.45, 0.1]}
          - {time: 0.7, value: [0.15, 0.6, -0.3]}
          - {time: 1.4, value: [0.3, 0.3, 0.3]}
          - {time: 2.0, value: [0.35, 0.45, 0.1]}

skeletons:
  - name: arm
    urdf: ../robots/arm.urdf
    transform: {position: [0, 0, 0], rotation: {euler: [0, 15, 0], degrees: true}}
    channels:
      lift: {value: 0.3}      # the first frame's pose; IK moves on from there
      elbow: {value: 0.6}
    ik: [{position: {joint: tool, target: objects/ball}}]
    ik_method: sqp

render:
  size: [480, 360]
  output: robot.mp4
