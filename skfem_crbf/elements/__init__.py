"""Elements: the two parent ANCF bases (scikit-fem Elements on MeshLine1) and the element
registry (an element = a parent basis + a nodal map). Imports: kinematics.
"""
from .base import ElementLineBeam
from .ancf24 import ElementLineANCF24
from .linbeam18 import ElementLineLINBEAM18

PARENTS = {"ancf24": ElementLineANCF24, "linbeam18": ElementLineLINBEAM18}

__all__ = ["ElementLineBeam", "ElementLineANCF24", "ElementLineLINBEAM18",
           "PARENTS"]
