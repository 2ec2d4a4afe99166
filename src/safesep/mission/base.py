"""The base of every section of a mission file: unknown keys refused, values frozen, no
silent type conversion (a string where a number is expected is an error).

>>> class S(Section):
...     x: float = 1.0
>>> S(x=2.0).x
2.0
"""

from pydantic import BaseModel, ConfigDict, create_model

__all__ = ["Section", "fields_base", "BUILT"]


class Section(BaseModel):
    """A mission-file section (pydantic, strict, frozen, no extra keys)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class _Unbuilt(Section):
    model_config = ConfigDict(defer_build=True)


#: The ``model_config`` of a section that subclasses a :func:`fields_base`: built at its definition.
BUILT = ConfigDict(defer_build=False)


def fields_base(name, **fields):
    """A base class holding the generated ``fields`` (``create_model``'s (type, Field) pairs) of
    a section that subclasses it with ``model_config = BUILT``: the base itself is never
    validated, so pydantic does not build it (``defer_build``), only the section.

    >>> class T(fields_base("_Base", x=(float, 1.0))):
    ...     model_config = BUILT
    ...     y: float = 2.0
    >>> T(x=3.0), T.__bases__[0].__pydantic_complete__
    (T(x=3.0, y=2.0), False)
    """
    return create_model(name, __base__=_Unbuilt, **fields)
