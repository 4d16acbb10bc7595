"""The master's algorithms, as libcosim names them: the order of one communication step's
reads and sets. Both step every FMU from t_i once its inputs of t_i are set.

Gauss-Seidel (default): the inputs are resolved in dependency order, following the outputs'
direct feedthrough declared in each modelDescription (an output that depends on an input of its
own FMU at the same instant). This reproduces the papers' discrete-time equations (plant
outputs -> controller -> power model, then all advance). An algebraic loop is refused.

Jacobi: every output is read before any input of t_i is set, so an output with direct
feedthrough reaches its consumer one step late. This is what libcosim's fixed-step algorithm
and fmpy's simulate_ssp do.
"""

from seacosim.orchestration.system import SystemFileError

GAUSS_SEIDEL, JACOBI = "gauss-seidel", "jacobi"


def feedthrough(model):
    """{output name: set of input names it depends on directly} from ModelStructure/Outputs."""
    result = {}
    for unknown in model.outputs:
        deps = unknown.dependencies
        inputs = {v.name for v in model.modelVariables if v.causality == "input"}
        result[unknown.variable.name] = inputs if deps is None else {d.name for d in deps if d.name in inputs}
    return result


def resolution_order(system):
    """Components in an order where every feedthrough output is final before it is read."""
    feeds = {name: feedthrough(c.model) for name, c in system.components.items()}
    before = {name: set() for name in system.components}
    for c in system.connections:
        if feeds[c.source].get(c.output):
            before[c.target].add(c.source)
    order, done, visiting = [], set(), []

    def visit(name):
        if name in done:
            return
        if name in visiting:
            loop = visiting[visiting.index(name):] + [name]
            raise SystemFileError("algebraic loop under Gauss-Seidel: " + " -> ".join(reversed(loop)))
        visiting.append(name)
        for other in sorted(before[name]):
            visit(other)
        visiting.pop()
        done.add(name)
        order.append(name)

    for name in system.components:
        visit(name)
    return order


class GaussSeidel:
    def __init__(self, system):
        self.order = resolution_order(system)
        feeds = {name: feedthrough(c.model) for name, c in system.components.items()}
        # outputs without feedthrough are final at t_i before any input is set: read those first
        # where a component set before this one's read after its own inputs takes them
        self._read_after = {name for name in self.order if any(feeds[name].values())}
        position = {name: k for k, name in enumerate(self.order)}
        consumers = {name: set() for name in self.order}
        for c in system.connections:
            consumers[c.source].add(c.target)
        self._read_first = [name for name in self.order if not all(feeds[name].values()) and (
            name not in self._read_after or any(position[c] <= position[name] for c in consumers[name]))]

    def exchange(self, read, write):
        """One step's reads and sets: read(name) the outputs of a component, write(name) its inputs."""
        for name in self._read_first:
            read(name)
        for name in self.order:
            write(name)
            if name in self._read_after:
                read(name)


class Jacobi:
    def __init__(self, system):
        self.order = list(system.components)

    def exchange(self, read, write):
        for name in self.order:
            read(name)
        for name in self.order:
            write(name)


ALGORITHMS = {GAUSS_SEIDEL: GaussSeidel, JACOBI: Jacobi}


def algorithm(name, system):
    """The algorithm `name` (GAUSS_SEIDEL or JACOBI) for `system`."""
    if name not in ALGORITHMS:
        raise SystemFileError(f"algorithm must be {GAUSS_SEIDEL} or {JACOBI}, got {name!r}")
    return ALGORITHMS[name](system)
