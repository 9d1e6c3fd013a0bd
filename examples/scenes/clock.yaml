# A procedural clock: three hands driven by one "seconds" parameter, so they always
# agree (the minute hand turns 12 times as fast as the hour hand, the second hand 60
# times as fast as the minute hand). Here the clock starts at 10:08:00 and runs 120 times
# faster than real time. Angles are clockwise from 12 o'clock, turning about -z (the face
# looks towards +z, the camera).
description: A clock whose hands are driven by one seconds parameter
fps: 24
frame_range: [0, 120]
camera: {position: [0, 0, 4], look_at: [0, 0, 0], fov: 45}

objects:
  - name: face
    shape: cylinder
    size: [1.1, 0.05]                          # radius, thickness
    color: white
    transform: {rotation: [0.70710678, 0.70710678, 0, 0]}   # the disc's axis along z

  - name: hour
    shape: box
    size: [0.08, 0.55, 0.03]
    color: "#303030"
    transform: {position: [0, 0, 0.05], offset: [0, 0.25, 0]}
    channels:
      rotation:
        axis: [0, 0, -1]
        angle: {clock: {hand: hour, seconds: {expression: "36480 + 120*t"}}}

  - name: minute
    shape: box
    size: [0.05, 0.85, 0.03]
    color: "#303030"
    transform: {position: [0, 0, 0.08], offset: [0, 0.4, 0]}
    channels:
      rotation:
        axis: [0, 0, -1]
        angle: {clock: {hand: minute, seconds: {expression: "36480 + 120*t"}}}

  - name: second
    shape: box
    size: [0.02, 0.95, 0.02]
    color: "#c03020"
    transform: {position: [0, 0, 0.11], offset: [0, 0.42, 0]}
    channels:
      rotation:
        axis: [0, 0, -1]
        angle: {clock: {hand: second, seconds: {expression: "36480 + 120*t"}}}

render:
  size: [480, 480]
  ground: false
  background: "#5a6470"
  output: clock.gif
