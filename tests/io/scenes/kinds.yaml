# One channel per interpolation kind, used by tests/io/test_scene.py to compare every
# keyed channel with the curve built directly (and with SciPy where it has the curve).
fps: 30
frame_range: [-15, 75]
objects:
  - name: a
    shape: box
    channels:
      position.x: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 0.5, value: 2}, {time: 2, value: -1}]}
      position.y: {interpolation: step, keys: [{time: 0, value: 0}, {time: 1, value: 3}]}
      position.z:
        interpolation: cubic_spline
        bc: clamped
        extrapolation: linear
        keys: [{time: 0, value: 0}, {time: 0.4, value: 1}, {time: 1.1, value: -0.5}, {time: 2, value: 0.25}]
      scale.x: {interpolation: catmull_rom, keys: [{time: 0, value: 1}, {time: 1, value: 2}, {time: 1.5, value: 1.2}, {time: 2.5, value: 1}]}
      scale.y:
        interpolation: cardinal
        tension: 0.3
        keys: [{time: 0, value: 1}, {time: 1, value: 2}, {time: 1.5, value: 1.2}, {time: 2.5, value: 1}]
      scale.z:
        interpolation: kochanek_bartels
        tension: 0.2
        continuity: -0.4
        bias: 0.5
        keys: [{time: 0, value: 1}, {time: 1, value: 2}, {time: 1.5, value: 1.2}, {time: 2.5, value: 1}]
      color.r: {interpolation: monotone, keys: [{time: 0, value: 0}, {time: 1, value: 0.8}, {time: 1.2, value: 0.8}, {time: 2, value: 0.1}]}
      color.g: {interpolation: lagrange, keys: [{time: 0, value: 0.2}, {time: 1, value: 0.9}, {time: 2, value: 0.4}]}
      color.b: {interpolation: bezier, extrapolation: cycle, keys: [{frame: 0, value: 0.1}, {frame: 15, value: 0.9}, {frame: 45, value: 0.5}]}
      rotation:
        interpolation: squad
        keys:
          - {time: 0, value: [1, 0, 0, 0]}
          - {time: 1, value: [0.8, 0.6, 0, 0]}
          - {time: 2, value: [0.6, 0, 0.8, 0]}
  - name: b
    shape: sphere
    channels:
      position:                      # the design's example: broken tangents
        interpolation: hermite
        keys:
          - {time: 0.0, value: [0, 1, 0], out_tangent: [1, 0, 0]}
          - {time: 0.5, value: [1, 0, 0], in_tangent: [1, -4, 0], out_tangent: [1, 4, 0]}
          - {time: 1.0, value: [2, 1, 0], tangent: [1, 0, 0]}
      rotation:
        interpolation: slerp
        keys: [{time: 0, value: [1, 0, 0, 0]}, {time: 2, value: [0, 0, 1, 0]}]
      scale.y:                       # hermite without tangents: Catmull-Rom slopes
        interpolation: hermite
        keys: [{time: 0, value: 1}, {time: 1, value: 1.5}, {time: 1.5, value: 0.5}, {time: 2, value: 1}]
  - name: mixed
    shape: capsule
    channels:
      position.x:                    # per-key kinds: hermite, then linear, then bezier
        interpolation: hermite
        keys:
          - {time: 0, value: 0, tangent: 2}
          - {time: 1, value: 1, tangent: -1}
          - {time: 1.5, value: 3, interpolation: linear}
          - {time: 2, value: 2, interpolation: bezier, handle_right: [2.4, 4], handle_right_type: free}
          - {time: 3, value: 0}
      position.y:                    # Blender keys: easing, back, elastic
        keys:
          - {time: 0, value: 0, interpolation: back, easing: out, back: 2.5}
          - {time: 1, value: 2, interpolation: elastic, amplitude: 0.5, period: 0.2}
          - {time: 2, value: -1, interpolation: bounce}
          - {time: 3, value: 1}
      position.z:                    # an angle in degrees
        unit: degrees
        interpolation: linear
        keys: [{time: 0, value: 0}, {time: 2, value: 90}]
