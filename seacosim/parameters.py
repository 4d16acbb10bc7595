"""Parameter sets with their metadata in one place: each field of a component's parameter
NamedTuple carries its unit, description and range next to its default, and the FMU ports of
those parameters are derived from it (`fmi_slave.parameter_ports`).

    class MedusaParams(NamedTuple):
        X_u: param("kg/s", "linear surge damping coefficient X_u (Table 2)", max=0.0) = -0.2

The tuples stay plain NamedTuples of numbers: numba, numpy and the FMUs see only the values.
"""

import math
from typing import Annotated, NamedTuple, Optional, get_type_hints


class Meta(NamedTuple):
    unit: str
    description: str
    min: Optional[float] = None
    max: Optional[float] = None
    integer: bool = False  # an FMI Integer (a count, a code)
    tunable: bool = False  # may change between steps (a scenario's events)


def param(unit, description, min=None, max=None, *, integer=False, tunable=False):
    """The annotation of one parameter (a float unless `integer`)."""
    return Annotated[int if integer else float, Meta(unit, description, min, max, integer, tunable)]


def metadata(params_type):
    """{field: Meta} of the annotated fields of a parameter NamedTuple."""
    hints = get_type_hints(params_type, include_extras=True)
    return {name: meta for name in params_type._fields
            for meta in getattr(hints[name], "__metadata__", ()) if isinstance(meta, Meta)}


def range_error(name, value, low, high, unit=""):
    """The sentence saying that `value` of `name` is not finite or lies outside [low, high]
    (None: unbounded), or None where it is fine."""
    if not math.isfinite(value):
        return f"{name} = {value} is not a finite number"
    if (low is not None and value < low) or (high is not None and value > high):
        low, high = ("-inf" if low is None else low), ("inf" if high is None else high)
        return f"{name} = {value} is outside [{low}, {high}]" + (f" {unit}" if unit else "")
    return None


def checked(params, options=None):
    """`params` (an annotated NamedTuple) if every field lies in its declared range; ValueError
    for the first that does not, prefixed with the command-line option `options` maps it to."""
    for name, meta in metadata(type(params)).items():
        reason = range_error(name, getattr(params, name), meta.min, meta.max, meta.unit)
        if reason:
            option = (options or {}).get(name)
            raise ValueError(f"{option}: {reason}" if option else reason)
    return params
