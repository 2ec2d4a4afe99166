"""safesep: safe satellite release from a small carrier, after Wermuth, Gaias and D'Amico
(J. Spacecraft and Rockets 52(5), 2015). The public API is :mod:`safesep.api`."""

from .api import *  # noqa: F401,F403
from .api import __all__  # noqa: F401

__version__ = "0.1.0"
