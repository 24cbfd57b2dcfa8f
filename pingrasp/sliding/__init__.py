"""Quasistatic sliding (thesis ch. 5–6).

One contact (ch. 5): ``slide`` (prediction: the contact's motion under a frame motion), ``plan_slide``
(planning: the frame motion for a desired contact path), ``slide_under_force`` (applied force),
``plan_sphere_slide`` (a soft finger on a sphere, Ex. 5.5), ``slide_on_surface`` (prediction on a sphere or a
plane with a 3-D stiffness, point or soft finger), ``slide_finger`` (a URDF finger under joint-space or Cartesian
stiffness control, App. C.2), and the thesis figures in ``plots``.

Several contacts on one planar object (ch. 6): ``planar_sliding`` (the object's twist from least dissipation),
``planar_applied_load`` (the onset under an external load), the RB/NRB decomposition (``rbnrb_decomposition``,
``weighting_matrix``, ``weighted_pseudo_inverse``, ``contact_jacobian``, D.1–D.2) and the minimisation of g
(``minimize_g``, eq. 6.24); Fig. 6.7 in ``multi_plot``.

A grasp on a URDF hand (ch. 4 onset + ch. 6 motion): ``grasp_sliding`` (which contacts slide and how the object
moves under a load path, a prescribed or supported object motion, or moving finger references; exact stiffness).
"""

from .planar import PlanarLoadResult, PlanarSlidingResult, planar_applied_load, planar_sliding
from .problems import (ForceSlide, SlidePlan, SpherePlan, plan_slide, plan_sphere_slide, rotate_about_normal,
                       slide_under_force)
from .rbnrb import (GMinimization, RBNRBDecomposition, contact_jacobian, minimize_g, rbnrb_decomposition,
                    weighted_pseudo_inverse, weighting_matrix)
from .single import SlideEvent, SlideResult, slide
from .finger import FingerSlide, slide_finger
from .sphere import SurfaceSlide, slide_on_surface
from .surface_flow import Plane
from .grasp_sliding import GraspSlideEvent, GraspSliding, grasp_sliding

__all__ = ["slide", "SlideResult", "SlideEvent", "plan_slide", "SlidePlan", "slide_under_force", "ForceSlide",
           "plan_sphere_slide", "SpherePlan", "rotate_about_normal",
           "planar_sliding", "PlanarSlidingResult", "planar_applied_load", "PlanarLoadResult",
           "weighting_matrix", "contact_jacobian", "weighted_pseudo_inverse", "rbnrb_decomposition",
           "RBNRBDecomposition", "minimize_g", "GMinimization",
           "slide_finger", "FingerSlide", "slide_on_surface", "SurfaceSlide", "Plane",
           "grasp_sliding", "GraspSliding", "GraspSlideEvent"]
