"""Trajectories of poses and their errors: TUM files, association by stamp, alignment, APE and RPE.

Pure numpy, no ROS and no bag: quad_tools/export and ``quadsim eval`` read the bag and hand
their series to this package. The definitions are evo's (docs/localisation.md), and
test/quad_tools/trajectory checks the numbers against evo itself.
"""
