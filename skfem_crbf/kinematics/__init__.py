"""Kinematics: beam geometry, rotation parametrisations, nodal coordinate maps e = f(p)
with B = de/dp, and the nodal layout of a mesh. Lowest layer: imports no other layer.
"""
