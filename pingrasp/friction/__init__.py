"""Friction at the contacts (thesis ch. 4–5, SPEC §6): limit surfaces and the onset of slip."""

from .limit_errors import ModelError, fitted_ellipse, model_error
from .limit_surface import LIMIT_SURFACE_MODELS, PRESSURE_MODELS, LimitSurface, NormalCone, limit_surface

__all__ = ["LimitSurface", "NormalCone", "limit_surface", "LIMIT_SURFACE_MODELS", "PRESSURE_MODELS",
           "ModelError", "model_error", "fitted_ellipse"]

# ---- slip measures, load limits, strategies, grasp quality (friction-slip) ----
from .slip import FRICTION_MODELS, SlipAnalysis, contact_maps, slip_analysis  # noqa: E402
from .limits import (CriticalConfigurations, LoadLimit, contact_limits, critical_configurations,  # noqa: E402
                     load_plane, max_load, safe_region)

__all__ += ["slip_analysis", "SlipAnalysis", "contact_maps", "FRICTION_MODELS",
            "max_load", "safe_region", "LoadLimit", "contact_limits", "critical_configurations",
            "CriticalConfigurations", "load_plane"]
from .strategies import (Recommendations, SlipSensitivity, grasp_map, internal_force_basis,  # noqa: E402
                         slip_sensitivity)

__all__ += ["slip_sensitivity", "SlipSensitivity", "Recommendations", "grasp_map", "internal_force_basis"]
from .internal_forces import InternalForces, optimize_internal_forces  # noqa: E402

__all__ += ["optimize_internal_forces", "InternalForces"]
from .quality import GraspQuality, contact_wrench_sets, grasp_quality  # noqa: E402

__all__ += ["grasp_quality", "GraspQuality", "contact_wrench_sets"]
