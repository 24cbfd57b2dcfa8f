"""Friction and the onset of slip (thesis ch. 4, SPEC §6)."""

# ---- slip measures, load limits, strategies, grasp quality (friction-slip) ----
from .slip import FRICTION_MODELS, SlipAnalysis, contact_maps, slip_analysis

__all__ = ["slip_analysis", "SlipAnalysis", "contact_maps", "FRICTION_MODELS"]
from .limits import (CriticalConfigurations, LoadLimit, contact_limits, critical_configurations, load_plane, max_load,
                     safe_region)

__all__ += ["max_load", "safe_region", "LoadLimit", "contact_limits", "critical_configurations",
            "CriticalConfigurations", "load_plane"]
