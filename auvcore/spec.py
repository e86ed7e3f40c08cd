"""Typed, self-describing model parameters (standard library only).

Every parameter of the plant and of the controller is a field of a frozen
dataclass declared with :func:`param`.  The field carries its unit, a
one-sentence description, its physical bounds and the equation (or table) of
the paper it belongs to.  From these fields are generated:

* the FMU variables (name, start value, unit, description, min/max),
* the python-control ``params`` dictionaries,
* the checks of :func:`check`, which raise :class:`ParameterError` naming the
  parameter, its value and the violated bound.

This module is bundled into both FMUs, so it imports nothing but the standard
library.
"""
import dataclasses
import math

__all__ = ["ParameterError", "param", "describe", "check", "as_dict", "replace_checked", "input_problem"]


class ParameterError(ValueError):
    """A parameter value outside its documented bounds.

    Attributes
    ----------
    name : str
        Parameter name (the FMU variable name).
    value : object
        The offending value.
    bound : str
        Human-readable bound, e.g. ``"> 0"``.
    """

    def __init__(self, name, value, bound, owner=""):
        self.name = name
        self.value = value
        self.bound = bound
        self.owner = owner
        where = f"{owner}." if owner else ""
        super().__init__(f"parameter {where}{name} = {value!r} violates bound {bound}")


def param(default, unit, desc, eq="", min=None, max=None, min_exclusive=False,
          max_exclusive=False, kind="real"):
    """Declare a dataclass field with unit, description, bounds and equation.

    Parameters
    ----------
    default : float or int or str
        Default value (the slope scenario's value where one exists).
    unit : str
        SI unit string as written in the FMU (``"m"``, ``"N.m"``, ``"1"``...).
    desc : str
        One-sentence description.
    eq : str
        Equation number or table of the paper / entry of docs/EQUATIONS.md.
    min, max : float, optional
        Physical bounds (inclusive unless ``*_exclusive``).
    kind : {"real", "integer", "string", "boolean"}
        FMI type of the generated variable.
    """
    meta = dict(unit=unit, desc=desc, eq=eq, min=min, max=max,
                min_exclusive=min_exclusive, max_exclusive=max_exclusive, kind=kind)
    return dataclasses.field(default=default, metadata=meta)


def describe(cls_or_obj):
    """Return ``[(name, default_or_value, metadata_dict), ...]`` in field order."""
    out = []
    for f in dataclasses.fields(cls_or_obj):
        value = getattr(cls_or_obj, f.name) if not isinstance(cls_or_obj, type) else f.default
        out.append((f.name, value, dict(f.metadata)))
    return out


def _bound_text(meta):
    parts = []
    if meta.get("min") is not None:
        parts.append((">" if meta["min_exclusive"] else ">=") + " " + repr(meta["min"]))
    if meta.get("max") is not None:
        parts.append(("<" if meta["max_exclusive"] else "<=") + " " + repr(meta["max"]))
    return " and ".join(parts) if parts else "finite"


def check_value(name, value, meta, owner=""):
    """Check one value against the bounds in ``meta``; raise ParameterError."""
    kind = meta.get("kind", "real")
    if kind == "string":
        if not isinstance(value, str):
            raise ParameterError(name, value, "a string", owner)
        return
    if kind == "boolean":
        if value not in (True, False, 0, 1):
            raise ParameterError(name, value, "a boolean", owner)
        return
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a number", owner) from None
    if not math.isfinite(v):
        raise ParameterError(name, value, "finite", owner)
    lo, hi = meta.get("min"), meta.get("max")
    if lo is not None and (v < lo or (meta.get("min_exclusive") and v == lo)):
        raise ParameterError(name, value, _bound_text(meta), owner)
    if hi is not None and (v > hi or (meta.get("max_exclusive") and v == hi)):
        raise ParameterError(name, value, _bound_text(meta), owner)


def check(obj, owner=None):
    """Check every field of a parameter dataclass instance against its bounds.

    Also calls ``obj.check_relations(owner)`` when the class defines it (bounds
    between parameters, e.g. ``u_d > u_min``).  Returns ``obj``.
    """
    owner = owner if owner is not None else type(obj).__name__
    for name, value, meta in describe(obj):
        check_value(name, value, meta, owner)
    rel = getattr(obj, "check_relations", None)
    if rel is not None:
        rel(owner)
    return obj


def as_dict(obj):
    """``{name: value}`` of a parameter dataclass instance (python-control params)."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def replace_checked(obj, **changes):
    """``dataclasses.replace`` followed by :func:`check`; unknown names raise KeyError."""
    names = {f.name for f in dataclasses.fields(obj)}
    unknown = sorted(set(changes) - names)
    if unknown:
        raise KeyError(f"{type(obj).__name__} has no parameter(s) {unknown}; known: {sorted(names)}")
    return check(dataclasses.replace(obj, **changes))


def input_problem(name, value, limit):
    """Why ``value`` is not acceptable on input port ``name`` (None when it is).

    Used by every FMU's ``do_step``: a value must be a finite float with
    ``|value| <= limit`` (docs/EQUATIONS.md section 7).
    """
    if not isinstance(value, float) or not math.isfinite(value):
        return f"input {name} = {value!r} is not finite"
    if abs(value) > limit:
        return f"input {name} = {value!r} exceeds the limit |{name}| <= {limit:g}"
    return None
