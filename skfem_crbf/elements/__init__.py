"""The two parent ANCF bases, as scikit-fem elements on ``MeshLine1``."""
from .base import ElementLineBeam
from .ancf24 import ElementLineANCF24
from .linbeam18 import ElementLineLINBEAM18

PARENTS = {"ancf24": ElementLineANCF24, "linbeam18": ElementLineLINBEAM18}

__all__ = ["ElementLineBeam", "ElementLineANCF24", "ElementLineLINBEAM18",
           "PARENTS"]
