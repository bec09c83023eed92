# planar dataset: top-down depth images of one object on the table, labelled by Bullet grasp
# trials, and the simulated grasp trials (SGT) that score planar predictions (docs/planar.md).
