# A small stage built as an animator builds one: a ball keyed once with an additive
# layer of bounce on top, a moon parented to it, a lamp aiming at it, a cup held in a
# waving arm's hand (parented to a skeleton joint), a kite following a path at constant
# speed, a painted backdrop (an image plane), and a camera that keeps the ball in view.
#   animkit info examples/scenes/stage.yaml     # parents, constraints, layers
#   animkit render examples/scenes/stage.yaml   # to stage.mp4, beside this file
description: Layers, parents and constraints on one stage
fps: 24
frame_range: [0, 72]          # 3 seconds

camera:
  position: [0, 2.2, 9]
  fov: 45
  constraints:
    - look_at: {target: ball, influence: 0.6}

objects:
  - name: backdrop
    shape: image
    image: backdrop.png
    size: [16, 5.33]
    transform: {position: [0, 2.4, -4]}
    shadow: false
  - name: ball
    shape: sphere
    size: 0.35
    color: "#e05050"
    channels:
      position:
        interpolation: linear
        keys: [{time: 0, value: [-3, 0.35, 0]}, {time: 3, value: [3, 0.35, 0]}]
  - name: moon
    shape: sphere
    size: 0.12
    color: "#e0e0c0"
    parent: ball
    transform: {position: [0.7, 0.3, 0]}
  - name: lamp
    shape: lamp
    transform: {position: [-2, 0, -1.5]}
    constraints:
      - aim: {target: ball, axis: [0, 1, 0], up: [0, 0, 1], world_up: [0, 0, 1]}
  - name: cup
    shape: cylinder
    size: [0.1, 0.2]
    color: "#5080e0"
    parent: arm/hand
    transform: {position: [0, 0.12, 0]}
  - name: kite
    shape: box
    size: [0.3, 0.05, 0.5]
    color: "#e0a030"
    constraints:
      - follow_path:
          path:
            interpolation: catmull_rom
            keys:
              - {time: 0, value: [-4, 3, -2]}
              - {time: 1, value: [-1, 3.8, -1]}
              - {time: 2, value: [2, 3.2, -2]}
              - {time: 3, value: [4, 3.6, -1]}
          banking: true

skeletons:
  - name: arm
    transform: {position: [2, 0, 1]}
    joints:
      - {name: shoulder, type: revolute, axis: [0, 0, 1], offset: [0, 1.2, 0], rest: 0.3}
      - {name: elbow, parent: shoulder, type: revolute, axis: [0, 0, 1], offset: [0, 0.6, 0]}
      - {name: hand, parent: elbow, type: fixed, offset: [0, 0.5, 0]}
    layers:
      - name: wave
        mode: additive
        channels:
          elbow.rz: {expression: "0.6*sin(5*t)"}

layers:
  - name: bounce
    mode: additive
    weight: {interpolation: linear, keys: [{time: 0, value: 1}, {time: 3, value: 0.4}]}
    channels:
      objects/ball/position.y: {expression: "1.5*abs(sin(3*t))"}
  - name: wobble
    mode: additive
    mute: true
    channels:
      objects/ball/position.z: {expression: "0.3*sin(9*t)"}

render:
  size: [480, 270]
  output: stage.mp4
