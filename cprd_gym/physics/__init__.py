"""The physics layer: frozen parameters, kinematics, the numpy reference dynamics, trajectories,
disturbances, the compiled kernel (``kernel``, which imports nothing from the package) and the plain
simulator. Imports nothing from the other layers.
"""
