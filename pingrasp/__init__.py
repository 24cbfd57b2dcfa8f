"""pingrasp: grasp stiffness with compliance and friction (Kao 1990) on any URDF hand, built on Pinocchio.

Conventions (frames, ordering, signs, contact types) are those of docs/conventions.md: twists and wrenches
are ``[linear; angular]``, contact normals point into the object, compression is positive, and joint order is
always by name.

Layers, bottom up: ``hand/`` (URDF hands, loop closures), ``kinematics`` (J, ∂J/∂θ, placements), ``contacts``
and ``compliance``, ``grasp`` (read-only grasps), ``stiffness`` (K_p, K_b, K_J, K_e), ``analysis``,
``variation`` and ``finite_motion``, ``synthesis`` (reverse procedure), ``friction`` (limit surfaces, slip),
``sliding``, ``maps``, ``io`` (grasp files), ``cli``.

The public names below are imported on first use (PEP 562): ``import pingrasp`` is cheap, and the command
line's heavy imports happen inside its error handling (so that Ctrl-C while starting up exits with one line).
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0.dev0"

#: public name -> the module that defines it
_EXPORTS = {
    ".actuation": ("Actuation", "ActuatedGrasp", "synthesize_actuators"),
    ".analysis": ("StiffnessAnalysis", "analyze", "center_of_compliance", "scaled", "unscaled"),
    ".batch": ("BatchStiffness", "batch_stiffness"),
    ".batch_analysis": ("BatchAnalysis", "batch_analyze"),
    ".compliance": ("StructuralCompliance", "beam_compliance", "transform_compliance"),
    ".contacts": ("CONTACT_KINDS", "Contact", "selection_matrix"),
    ".errors": ("GraspFileError", "GraspWarning", "InfeasibleError", "InvalidGraspError", "PingraspError",
                "SingularConfigurationError", "URDFError", "URDFWarning"),
    ".finite_motion": ("NominalConfiguration", "nominal_configuration"),
    ".friction": ("LimitSurface", "ModelError", "NormalCone", "fitted_ellipse", "limit_surface", "model_error",
                  "SlipAnalysis", "slip_analysis", "CriticalConfigurations", "LoadLimit", "critical_configurations",
                  "max_load", "safe_region", "Recommendations", "SlipSensitivity", "slip_sensitivity",
                  "InternalForces", "optimize_internal_forces", "GraspQuality", "grasp_quality"),
    ".grasp": ("ContactState", "Grasp", "MatrixGrasp"),
    ".hand": ("Hand", "LoopClosure", "bundled_hands", "example_robot_data_hands"),
    ".hand.detect": ("FoundHand", "find_hands"),
    ".identification": ("IdentificationResult", "identify_joint_stiffness"),
    ".io": ("GraspFile", "Target", "load_grasp", "read_grasp_file"),
    ".kinematics": ("Kinematics",),
    ".maps": ("StiffnessMap", "stiffness_map", "write_map"),
    ".placement": ("Box", "BalancedForces", "Sphere", "balanced_forces", "fingertip_grasp", "fingertip_pose",
                   "fingertip_poses", "mid_configuration"),
    ".results": ("Result",),
    ".sliding": ("slide", "SlideResult", "SlideEvent", "plan_slide", "SlidePlan", "slide_under_force", "ForceSlide",
                 "plan_sphere_slide", "SpherePlan", "planar_sliding", "PlanarSlidingResult", "planar_applied_load", "PlanarLoadResult",
                 "rbnrb_decomposition", "RBNRBDecomposition", "minimize_g", "GMinimization",
                 "slide_finger", "FingerSlide", "slide_on_surface", "SurfaceSlide", "grasp_sliding", "GraspSliding"),
    ".stiffness": ("GraspStiffness", "StiffnessTerms", "batch_grasp_stiffness", "grasp_stiffness", "stiffness_terms"),
    ".synthesis": ("ClosedFormResult", "SynthesisResult", "closed_form_synthesis", "controllable_dimension",
                   "synthesize"),
    ".threads": ("blas_threads", "single_threaded_blas"),
    ".variation": ("StiffnessVariation", "stiffness_variation"),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = [name for names in _EXPORTS.values() for name in names]


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module, __name__), name)
    else:
        try:   # a submodule, e.g. pingrasp.analysis
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError:
            raise AttributeError(f"module 'pingrasp' has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

