"""Quasistatic sliding (thesis ch. 5–6).

One contact (ch. 5): ``slide`` (prediction: the contact's motion under a frame motion), ``plan_slide``
(planning: the frame motion for a desired contact path), ``slide_under_force`` (applied force),
``plan_sphere_slide`` (a soft finger on a sphere, Ex. 5.5), and the thesis figures in ``plots``.
"""

from .problems import (ForceSlide, SlidePlan, SpherePlan, plan_slide, plan_sphere_slide, rotate_about_normal,
                       slide_under_force)
from .single import SlideEvent, SlideResult, slide

__all__ = ["slide", "SlideResult", "SlideEvent", "plan_slide", "SlidePlan", "slide_under_force", "ForceSlide",
           "plan_sphere_slide", "SpherePlan", "rotate_about_normal"]
