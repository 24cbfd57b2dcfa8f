"""pingrasp: grasp stiffness with compliance and friction (Kao 1990) on any URDF hand, built on Pinocchio.

Conventions (frames, ordering, signs, contact types) are those of docs/conventions.md: twists and wrenches
are ``[linear; angular]``, contact normals point into the object, compression is positive, and joint order is
always by name.

Layers, bottom up: ``hand/`` (URDF hands, loop closures), ``kinematics`` (J, ∂J/∂θ, placements), ``contacts``
and ``compliance``, ``grasp`` (read-only grasps), ``stiffness`` (K_p, K_b, K_J, K_e), ``analysis``,
``variation`` and ``finite_motion``, ``synthesis`` (reverse procedure), ``maps``, ``io`` (grasp files),
``cli``.
"""

from .analysis import StiffnessAnalysis, analyze, center_of_compliance, scaled, unscaled
from .batch import BatchStiffness, batch_stiffness
from .batch_analysis import BatchAnalysis, batch_analyze
from .compliance import StructuralCompliance, beam_compliance, transform_compliance
from .contacts import CONTACT_KINDS, Contact, selection_matrix
from .errors import (GraspFileError, GraspWarning, InfeasibleError, InvalidGraspError, PingraspError,
                     SingularConfigurationError, URDFError)
from .finite_motion import NominalConfiguration, nominal_configuration
from .grasp import ContactState, Grasp, MatrixGrasp
from .hand import Hand, LoopClosure, bundled_hands, example_robot_data_hands
from .identification import IdentificationResult, identify_joint_stiffness
from .io import GraspFile, Target, load_grasp, read_grasp_file
from .kinematics import Kinematics
from .maps import StiffnessMap, stiffness_map, write_map
from .results import Result
from .stiffness import GraspStiffness, StiffnessTerms, batch_grasp_stiffness, grasp_stiffness, stiffness_terms
from .threads import blas_threads, single_threaded_blas
from .synthesis import (ClosedFormResult, SynthesisResult, closed_form_synthesis, controllable_dimension,
                        synthesize)
from .variation import StiffnessVariation, stiffness_variation

__version__ = "0.2.0.dev0"

__all__ = [
    "Hand", "LoopClosure", "Kinematics", "Contact", "ContactState", "Grasp", "MatrixGrasp", "CONTACT_KINDS",
    "selection_matrix", "StructuralCompliance", "beam_compliance", "transform_compliance",
    "grasp_stiffness", "batch_grasp_stiffness", "stiffness_terms", "GraspStiffness", "StiffnessTerms",
    "stiffness_variation", "StiffnessVariation", "nominal_configuration", "NominalConfiguration",
    "stiffness_map", "StiffnessMap", "write_map", "load_grasp", "read_grasp_file", "GraspFile", "Target",
    "synthesize", "SynthesisResult", "closed_form_synthesis", "ClosedFormResult", "controllable_dimension",
    "identify_joint_stiffness", "IdentificationResult",
    "analyze", "StiffnessAnalysis", "center_of_compliance", "scaled", "unscaled",
    "batch_stiffness", "BatchStiffness", "batch_analyze", "BatchAnalysis", "blas_threads", "single_threaded_blas",
    "bundled_hands", "example_robot_data_hands", "Result",
    "PingraspError", "URDFError", "InvalidGraspError", "SingularConfigurationError", "InfeasibleError",
    "GraspFileError", "GraspWarning",
]
