"""Units as SSP 1.0 (ssc:Unit) and FMI define them: the exponents of the SI base units kg, m, s,
A, K, mol, cd and rad, a factor and an offset, so that a value v in the unit is factor * v +
offset in SI. A value converts between two units of one dimension and never between two
dimensions; a unit is known by its definition (the FMU's UnitDefinitions, the SSD's or an SSV's
ssc:Units), never by its name alone.

Where a system gives a unit: a parameter value (ssv:Real unit="km") is converted to its FMU
variable's unit before it is set; a connector's unit (<ssc:Real unit="deg"/>) stands for its
variable where the FMU declares none, and must agree with it where it does; a connection converts
from its source's unit to its target's. A unit the system uses but does not define, or units of
two dimensions, refuse the system, naming them.
"""

from dataclasses import dataclass

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
SSC = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"


@dataclass(frozen=True)
class Unit:
    name: str
    exponents: tuple  # of BASE_UNITS
    factor: float = 1.0
    offset: float = 0.0

    def dimension(self):
        named = [f"{base}^{e}" if e != 1 else base for base, e in zip(BASE_UNITS, self.exponents) if e]
        return ".".join(named) or "1"


@dataclass(frozen=True)
class Conversion:
    """target = factor * value + offset."""

    factor: float = 1.0
    offset: float = 0.0

    def __call__(self, value):
        return self.factor * value + self.offset


IDENTITY = Conversion()


def from_ssc(element, error):
    """The Unit of an ssc:Unit element (lxml)."""
    base = element.find(f"{SSC}BaseUnit")
    attributes = base.attrib if base is not None else {}
    name = element.get("name")
    try:
        return Unit(name, tuple(int(attributes.get(b, 0)) for b in BASE_UNITS), float(attributes.get("factor", 1.0)),
                    float(attributes.get("offset", 0.0)))
    except ValueError:
        raise error(f"unit {name!r}: its BaseUnit holds a value that is not a number") from None


def units_in(root, path, error):
    """{name: Unit} of the ssc:Unit elements under root's Units (an SSD's or an SSV's)."""
    units = {}
    for element in root.iterfind(f"./{{*}}Units/{SSC}Unit"):
        unit = from_ssc(element, error)
        if unit.name in units and units[unit.name] != unit:
            raise error(f"{path}: unit {unit.name!r} is defined twice, differently")
        units[unit.name] = unit
    return units


def of_model(model):
    """{name: Unit} of an fmpy ModelDescription's UnitDefinitions."""
    units = {}
    for unit in model.unitDefinitions:
        base = unit.baseUnit
        units[unit.name] = Unit(unit.name, tuple(int(getattr(base, b, 0) or 0) for b in BASE_UNITS) if base else
                                (0,) * len(BASE_UNITS), float(base.factor) if base else 1.0,
                                float(base.offset) if base else 0.0)
    return units


def variable_unit(variable):
    """The unit name of an fmpy variable, its own or its declared type's; None for none."""
    return variable.unit or getattr(variable.declaredType, "unit", None) or None


def conversion(source, target, where, error):
    """The Conversion from values in `source` to values in `target` (Units, or None: no unit
    declared, nothing to convert); `error` naming `where` for two dimensions."""
    if source is None or target is None or source == target:
        return IDENTITY
    if source.exponents != target.exponents:
        raise error(f"{where}: {source.name} ({source.dimension()}) and {target.name} ({target.dimension()}) are "
                    "not of one dimension")
    return Conversion(source.factor / target.factor, (source.offset - target.offset) / target.factor)


def lookup(name, known, where, error):
    """The Unit named `name` in `known` ({name: Unit}); None for no name; `error` if undefined."""
    if not name:
        return None
    if name not in known:
        raise error(f"{where}: unit {name!r} is not defined (define it in the SSD's or the SSV's ssc:Units, "
                    "with its base units)")
    return known[name]
