"""Scene files, phase by phase: what a loaded scene holds, and how it is built.

- :mod:`~animkit.io.scenefile.settings`: the plain data of a loaded scene (camera, objects,
  skeletons, render settings) and :class:`SceneProblem` / :class:`SceneError`;
- :mod:`~animkit.io.scenefile.model`: the immutable :class:`~animkit.io.scene.Scene`;
- :mod:`~animkit.io.scenefile.paths`: the scene's clip path names (``objects/<name>/...``),
  registered with :mod:`animkit.channels.clip`;
- :mod:`~animkit.io.scenefile.build`: validation and building, one builder per section
  (:mod:`.channels`, :mod:`.modifiers`, :mod:`.objects`, :mod:`.skeletons`,
  :mod:`.camera`), sharing one :class:`~animkit.io.scenefile.context.Context` that
  collects every problem; then :mod:`.physics` (bodies, simulation, secondary motion) and
  :mod:`.spacetime` (the spacetime problem) once the frame range is known.

The public face is :mod:`animkit.io.scene` (``load_scene``, ``parse_scene``,
``save_scene``); nothing is imported here, so that importing :mod:`.paths` stays cheap.
"""
