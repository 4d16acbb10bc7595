"""Parameter sets with their metadata in one place: each field of a component's parameter
NamedTuple carries its unit, description and range next to its default, and the FMU ports of
those parameters are derived from it (`fmi_slave.parameter_ports`).

    class MedusaParams(NamedTuple):
        X_u: param("kg/s", "linear surge damping coefficient X_u (Table 2)", max=0.0) = -0.2

The tuples stay plain NamedTuples of numbers: numba, numpy and the FMUs see only the values.
"""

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
