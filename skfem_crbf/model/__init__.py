"""The model the solvers see: a beam model (residual, tangent, mass mapped through B) and the
equations of motion of a system; assembly and banded linear algebra. Imports: the layers below (kinematics, elements, forces).
"""
