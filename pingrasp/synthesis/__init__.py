"""Reverse stiffness synthesis: joint servo stiffness K_θ for a desired grasp stiffness (thesis §3.5, SPEC §3).

Problem (SPEC §3): find a symmetric K_θ over ``grasp.joint_names`` minimising

    F(K_θ) = ‖W ⊙ (S (K_e(K_θ) − K_e^d) Sᵀ)‖_F² + ρ ‖K_θ‖_F²

subject to the coupling pattern (entries outside it are zero), bounds on diag(K_θ) and λ_min(K_θ) ≥ ε, with the
same exact K_e(K_θ) as the forward procedure (K_J included). ``docs/synthesis.md`` describes the algorithm.

Modules, along the phases of a run:

* :mod:`~pingrasp.synthesis.pattern`: coupling masks and the parametrisation of K_θ by its free entries;
* :mod:`~pingrasp.synthesis.objective`: the scaled, weighted fit, its Jacobian and second-order term;
* :mod:`~pingrasp.synthesis.cut_qp`: QPs with PD cutting planes (shared with :mod:`pingrasp.identification`);
* :mod:`~pingrasp.synthesis.subproblem`: the synthesis's QP subproblems over the cut pool, within a time limit;
* :mod:`~pingrasp.synthesis.gauss_newton`: the trust-region (Gauss–)Newton fit;
* :mod:`~pingrasp.synthesis.least_effort`: the least-effort tie-break among exact fits;
* :mod:`~pingrasp.synthesis.face_refinement`: Newton in K_θ = L Lᵀ + ε′I on a curved PD face;
* :mod:`~pingrasp.synthesis.sdp`, :mod:`~pingrasp.synthesis.interior_point`: rigid square grasps (K_e affine in
  K_θ) as an SDP, solved by a primal–dual interior-point method;
* :mod:`~pingrasp.synthesis.problem`, :mod:`~pingrasp.synthesis.arguments`: checked arguments, start point, scales;
* :mod:`~pingrasp.synthesis.driver`: :func:`synthesize` and the run object;
* :mod:`~pingrasp.synthesis.result`: :class:`SynthesisResult`, :class:`ClosedFormResult`;
* :mod:`~pingrasp.synthesis.closed_form`: the thesis's closed form (eqs. 3.49, 3.53, 3.56, A.8);
* :mod:`~pingrasp.synthesis.controllability`: the count of Table 3.3;
* :mod:`~pingrasp.synthesis.tolerances`: every threshold, documented.

Debug output of the iterations goes to the ``logging`` logger ``"pingrasp.synthesis"`` (level DEBUG).

Examples
--------
>>> import numpy as np
>>> import pingrasp as pg
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> r = synthesize(g, 2.0 * pg.grasp_stiffness(g).K_e, coupling="full")
>>> r.status, bool(r.min_eigenvalue >= 1e-3 * np.mean(np.diag(g.joint_stiffness)))
('exact', True)
"""

from .closed_form import closed_form_synthesis, minimum_norm_contact_stiffness
from .controllability import TABLE_3_3, TABLE_3_3_MEASURED, controllable_dimension, generic_grasp, minimum_fingers
from .driver import synthesize
from .objective import synthesis_objective
from .pattern import coupling_mask
from .result import ClosedFormResult, SynthesisResult
from .tolerances import EXACT_TOL, TOLERANCES, SynthesisTolerances

__all__ = ["SynthesisResult", "ClosedFormResult", "synthesize", "closed_form_synthesis",
           "minimum_norm_contact_stiffness", "controllable_dimension", "coupling_mask", "minimum_fingers",
           "generic_grasp", "TABLE_3_3", "TABLE_3_3_MEASURED", "synthesis_objective", "SynthesisTolerances",
           "TOLERANCES", "EXACT_TOL"]
