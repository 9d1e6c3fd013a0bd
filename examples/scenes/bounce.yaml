# A bouncing ball with squash and stretch: a damped bounce,
#   y(t) = radius + height * |sin(omega t + theta0)| * exp(-k t),
# carried across the floor at a steady speed. Render it with
#   animkit render examples/scenes/bounce.yaml -o bounce.mp4
description: Bouncing ball with squash and stretch
fps: 24
frame_range: [0, 96]          # 4 seconds
camera: {position: [0, 1.6, 7.5], look_at: [0, 0.8, 0], fov: 40}

objects:
  - name: ball
    shape: sphere
    size: 0.25                # radius
    color: "#e0a030"
    channels:
      position.x:             # left to right, slowing down as the bounces die out
        interpolation: hermite
        keys:
          - {time: 0.0, value: -3.0, tangent: 2.0}
          - {time: 4.0, value: 3.0, tangent: 0.6}
      position.y:
        expression: "radius + height * abs(sin(omega*t + theta0)) * exp(-k*t)"
        params: {radius: 0.25, height: 1.8, omega: 3.2, theta0: 1.5707963, k: 0.45}
    modifiers:
      # volume-preserving: stretched along the motion at speed, squashed on contact
      - squash_stretch: {strength: 0.35}   # reference speed, ground and contact: from the motion

  - name: floor_mark           # a still object: a thin tile where the ball lands midway
    shape: box
    size: [0.05, 0.01, 0.6]
    color: [0.25, 0.25, 0.3]

render:
  size: [640, 360]
  background: {top: "#2b3038", horizon: "#8a939d"}
  ground: {kind: checker, tile: 0.5}
  onion_skin: {before: 3, step: 2, opacity: 0.35}
  output: bounce.mp4
