# The YCB development meshes and the built-in primitives in one set (docs/simulation.md,
# "Object sets"): a scene draws from all of them. Run with --object-root pointing at the folder
# that holds ycb_dev/, e.g. the shared data folder.
objects:
  - folder: ycb_dev
  - primitives: builtin
