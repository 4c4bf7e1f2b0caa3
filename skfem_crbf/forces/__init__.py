"""Forces and mass in ANCF coordinates: quadrature, material (GCM/ECM), the Gram-form and
point-by-point elastic kernels, and external loads. Imports: kinematics, elements.
"""
