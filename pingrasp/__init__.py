"""pingrasp: grasp stiffness with compliance and friction (Kao 1990) on any URDF hand, built on Pinocchio.

Conventions (frames, ordering, signs, contact types) are those of SPEC.md: twists and wrenches
are ``[linear; angular]``, contact normals point into the object, compression is positive, and
joint order is always by name.
"""

from .analysis import StiffnessAnalysis, analyze, center_of_compliance, scaled, unscaled
from .compliance import StructuralCompliance, beam_compliance, transform_compliance
from .contacts import CONTACT_KINDS, Contact, selection_matrix
from .errors import (GraspFileError, InfeasibleError, InvalidGraspError, PingraspError, SingularConfigurationError,
                     URDFError)
from .grasp import Grasp, GraspWarning, MatrixGrasp
from .hand import Hand, bundled_hands, example_robot_data_hands
from .gfile import GraspFile, load_grasp, read_grasp_file
from .friction import LimitSurface, ModelError, NormalCone, fitted_ellipse, limit_surface, model_error
from .finite_motion import NominalConfiguration, nominal_configuration
from .maps import StiffnessMap, stiffness_map, write_map
from .identification import IdentificationResult, identify_joint_stiffness
from .synthesis import (ClosedFormResult, SynthesisResult, closed_form_synthesis, controllable_dimension,
                        synthesize)
from .stiffness import GraspStiffness, batch_grasp_stiffness, grasp_stiffness, stiffness_terms
from .variation import StiffnessVariation, stiffness_variation
from .sliding import (ForceSlide, SlideEvent, SlidePlan, SlideResult, SpherePlan, plan_slide, plan_sphere_slide,
                      slide, slide_under_force)

__version__ = "0.1.0"

__all__ = [
    "Hand", "Contact", "Grasp", "MatrixGrasp", "CONTACT_KINDS", "selection_matrix",
    "StructuralCompliance", "beam_compliance", "transform_compliance",
    "grasp_stiffness", "batch_grasp_stiffness", "stiffness_terms", "GraspStiffness",
    "stiffness_variation", "StiffnessVariation", "nominal_configuration", "NominalConfiguration",
    "stiffness_map", "StiffnessMap", "write_map", "load_grasp", "read_grasp_file", "GraspFile",
    "synthesize", "SynthesisResult", "closed_form_synthesis", "ClosedFormResult", "controllable_dimension",
    "identify_joint_stiffness", "IdentificationResult",
    "analyze", "StiffnessAnalysis", "center_of_compliance", "scaled", "unscaled",
    "bundled_hands", "example_robot_data_hands",
    "PingraspError", "URDFError", "InvalidGraspError", "SingularConfigurationError", "InfeasibleError",
    "GraspFileError", "GraspWarning",
    "limit_surface", "LimitSurface", "NormalCone", "model_error", "ModelError", "fitted_ellipse",
    "slide", "SlideResult", "SlideEvent", "plan_slide", "SlidePlan", "slide_under_force", "ForceSlide",
    "plan_sphere_slide", "SpherePlan",
]
