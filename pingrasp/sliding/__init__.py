"""Quasistatic sliding (thesis ch. 5–6): several contacts on one planar object (this branch's part)."""

from .planar import PlanarLoadResult, PlanarSlidingResult, planar_applied_load, planar_sliding
from .rbnrb import (GMinimization, RBNRBDecomposition, contact_jacobian, minimize_g, rbnrb_decomposition,
                    weighted_pseudo_inverse, weighting_matrix)

__all__ = ["planar_sliding", "PlanarSlidingResult", "planar_applied_load", "PlanarLoadResult",
           "weighting_matrix", "contact_jacobian", "weighted_pseudo_inverse", "rbnrb_decomposition",
           "RBNRBDecomposition", "minimize_g", "GMinimization"]
