"""Parameter sets with their metadata in one place: each field of a component's parameter
NamedTuple carries its unit, description and range next to its default, and the FMU ports of
those parameters are derived from it (`fmi_slave.parameter_ports`).

    class MedusaParams(NamedTuple):
        X_u: param("kg/s", "linear surge damping coefficient X_u (Table 2)", max=0.0) = -0.2

The tuples stay plain NamedTuples of floats: numba, numpy and the FMUs see only the values.
"""

from typing import Annotated, NamedTuple, Optional, get_type_hints


class Meta(NamedTuple):
    unit: str
    description: str
    min: Optional[float] = None
    max: Optional[float] = None


def param(unit, description, min=None, max=None):
    """The annotation of one float parameter."""
    return Annotated[float, Meta(unit, description, min, max)]


def metadata(params_type):
    """{field: Meta} of an annotated parameter NamedTuple."""
    hints = get_type_hints(params_type, include_extras=True)
    return {name: next(m for m in hints[name].__metadata__ if isinstance(m, Meta)) for name in params_type._fields}
