"""Friction at the contacts (thesis ch. 4–5, SPEC §6): limit surfaces and the onset of slip."""

from .limit_errors import ModelError, fitted_ellipse, model_error
from .limit_surface import LIMIT_SURFACE_MODELS, PRESSURE_MODELS, LimitSurface, NormalCone, limit_surface

__all__ = ["LimitSurface", "NormalCone", "limit_surface", "LIMIT_SURFACE_MODELS", "PRESSURE_MODELS",
           "ModelError", "model_error", "fitted_ellipse"]
