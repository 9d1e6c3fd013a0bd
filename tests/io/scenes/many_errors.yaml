# Every line marked "problem" is wrong; the loader must report all of them at once.
fps: fast                                  # problem: not a number
frame_range: [0, 48]
camera: {position: [4, 2, 6], look_at: [0, 1, 0], zoom: 2}     # problem: unknown field
objects:
  - name: ball
    shape: sphre                           # problem: unknown shape
  - name: box
    shape: box
    channels:
      position.y:
        interpolation: linear
        keys:
          - {time: 0, value: 0}
          - {time: 1.5, value: 1}
          - {time: 1.0, value: 2}          # problem: out of order
      scale.x:
        expression: "t.__class__"          # problem: attribute access
  - name: lamp
    shape: lamp
    colour: red                            # problem: unknown field
skeletons:
  - name: walker
    bvh: no_such_file.bvh                  # problem: missing file
