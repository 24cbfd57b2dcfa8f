"""Exception types of pingrasp.

Every error raised on bad input derives from :class:`PingraspError`, so that a
caller (and the command line) can catch one type and print one readable line.
"""

__all__ = [
    "PingraspError",
    "URDFError",
    "InvalidGraspError",
    "SingularConfigurationError",
    "InfeasibleError",
    "GraspFileError",
    "GraspWarning",
    "URDFWarning",
]


class PingraspError(Exception):
    """Base class of all errors raised by pingrasp.

    Examples
    --------
    >>> import pingrasp as pg
    >>> try:
    ...     pg.Hand.load("no_such_hand")
    ... except pg.PingraspError as exc:
    ...     print(type(exc).__name__, str(exc)[:27])
    URDFError unknown hand 'no_such_hand'
    """


class URDFError(PingraspError):
    """A URDF file could not be read, or describes a hand pingrasp cannot model."""


class InvalidGraspError(PingraspError, ValueError):
    """A grasp, contact, stiffness or other input is malformed (shape, symmetry, sign, NaN, unknown name)."""


class SingularConfigurationError(PingraspError):
    """The configuration is singular: a loop does not close, or rigid contacts lock the fingers."""


class InfeasibleError(PingraspError):
    """A synthesis or identification problem has no admissible solution."""


class GraspFileError(InvalidGraspError):
    """A YAML/JSON grasp file is malformed; the message names the offending field."""


class GraspWarning(UserWarning):
    """A result is computable but physically doubtful (a force outside its friction cone, a near-singular
    configuration, a contact far from its link, ...)."""


class URDFWarning(GraspWarning):
    """A URDF is loadable but something in it is probably not what its author meant (a mimic tag naming a joint
    that does not exist, transmissions pingrasp does not use, ...)."""
