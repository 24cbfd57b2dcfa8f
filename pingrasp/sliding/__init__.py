"""Quasistatic sliding (thesis ch. 5–6): one contact driven through a stiffness (``slide``)."""

from .single import SlideEvent, SlideResult, slide

__all__ = ["slide", "SlideResult", "SlideEvent"]
