"""The closed loop of a scenario as one FMU, built with fmpy's container FMU.

A tool that takes a single FMU then runs the whole system.  The container (fmpy 0.3.32's
``container_fmu`` binary, written in Rust) holds the component FMUs unzipped under
``resources/<model identifier>/``, instantiates each, and steps them with its own scheme:

- every ``doStep`` of the container is cut into steps of its fixed step (the scenario's
  step); each fixed step calls ``doStep`` on every component at the same time point, then
  copies every connection's output to its input (Jacobi: no component sees another's output
  of the same step);
- ``parallelDoStep`` is off: the components run one after another in the host's thread.
  Python FMUs would serialise on the GIL anyway, and every cross-thread call costs far more
  than the ~10 µs step of a component;
- initialisation: the start values (the container's parameters and inputs) are set right
  after instantiation, the connections are copied once in initialisation mode (before the
  components' ``exitInitializationMode``), and not again until after the first step.

Container variables, named ``component.variable``:

- every parameter of every component, with the scenario's value (or the FMU's default) as
  start value, so a host can change it;
- every input that no connection feeds (for the arm: ``plant.payload_mass``, the brakes
  when the controller does not drive them) with the scenario's start value.  A container
  cannot fire timed events; a host applies the scenario's events through these inputs
  (fmpy: ``simulate_fmu(..., input=...)``, see :func:`event_input`);
- every output of every component.

The default experiment is the scenario's (start 0, stop time, step).  Components that step
at a multiple of the base step (``step_multiple`` != 1) cannot be expressed: the container
steps everything at one fixed step, so the export refuses them.
"""

from __future__ import annotations

import shutil
import tempfile
import uuid
from pathlib import Path

import attrs
import numpy as np
from fmpy import read_model_description
from fmpy.container_fmu import Configuration
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Connection
from fmpy.model_description import (CoSimulation, DefaultExperiment, ModelDescription,
                                    ModelVariable, Unknown)

from passive_arm.engine.results import whole_file
from passive_arm.interop.ssp import (component_fmus, component_values, parse_connection,
                               scenario_dict)

# The container's connection and variable types are FMI 3 names.
_CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean",
                    "String": "String"}


def _literal(value, kind: str) -> str:
    if kind == "Real":
        return repr(float(value))
    if kind == "Integer":
        return str(int(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def _unit(variable: ModelVariable) -> str | None:
    if variable.unit:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def container_configuration(scenario, fmu_paths: dict[str, Path],
                            name: str = "ClosedLoop") -> Configuration:
    """The fmpy container configuration of a scenario (see the module docstring)."""
    resolved = scenario_dict(scenario)
    experiment = resolved["experiment"]
    step = float(experiment["step"])
    fmus = component_fmus(resolved, fmu_paths)
    for component_name, component in resolved["components"].items():
        if int(component.get("step_multiple", 1)) != 1:
            raise ValueError(f"component {component_name}: step_multiple = "
                             f"{component['step_multiple']!r}; the container FMU steps every "
                             "component at one fixed step")
    descriptions = {c: read_model_description(str(p)) for c, p in fmus.items()}
    components = {c: Component(name=c, filename=fmus[c], modelDescription=md)
                  for c, md in descriptions.items()}
    by_name = {c: {v.name: v for v in md.modelVariables} for c, md in descriptions.items()}

    connections, fed = [], set()
    for text in resolved.get("connections", []):
        (source, output), (target, input_) = parse_connection(text)
        for component_name, variable in ((source, output), (target, input_)):
            if variable not in by_name.get(component_name, {}):
                raise ValueError(f"connection {text!r}: {component_name}.{variable} does not "
                                 "exist")
        src, dst = by_name[source][output], by_name[target][input_]
        if src.type != dst.type:
            raise ValueError(f"connection {text!r}: {src.type} output to {dst.type} input")
        kind = _CONTAINER_TYPES[src.type]
        connections.append(Connection(components[source], [attrs.evolve(src, type=kind)],
                                      components[target], [attrs.evolve(dst, type=kind)]))
        fed.add((target, input_))

    container_variables = [ModelVariable(name="time", type="Real", causality="independent",
                                         variability="continuous",
                                         description="simulation time")]
    mappings = {}
    units = {}
    for component_name, md in descriptions.items():
        values = component_values(resolved["components"][component_name],
                                  by_name[component_name], component_name)
        for unit in md.unitDefinitions:
            units.setdefault(unit.name, unit)
        for variable in md.modelVariables:
            exposed = (variable.causality in ("parameter", "output")
                       or (variable.causality == "input" and
                           (component_name, variable.name) not in fed))
            if not exposed:
                continue
            start = None
            initial = None
            if variable.causality in ("parameter", "input"):
                start = _literal(values.get(variable.name, variable.start), variable.type)
            else:
                initial = "calculated"
            outer = ModelVariable(name=f"{component_name}.{variable.name}",
                                  type=variable.type, causality=variable.causality,
                                  variability=variable.variability, initial=initial,
                                  description=variable.description, start=start)
            outer.unit = _unit(variable)
            container_variables.append(outer)
            mappings[outer] = [(components[component_name], variable)]

    outputs = [v for v in container_variables if v.causality == "output"]
    token = str(uuid.uuid4())
    description = ModelDescription(
        fmiVersion="2.0", modelName=name, instantiationToken=token,
        description=f"closed loop of {', '.join(descriptions)} (fmpy container FMU)",
        generationTool="passive-arm export-fmu (fmpy.container_fmu)",
        variableNamingConvention="structured",
        defaultExperiment=DefaultExperiment(startTime="0.0",
                                            stopTime=repr(float(experiment["stop_time"])),
                                            stepSize=repr(step)),
        # Python inside a component needs the host's interpreter; native ones need nothing.
        coSimulation=CoSimulation(modelIdentifier="container_fmu",
                                  needsExecutionTool=any(
                                      md.coSimulation.needsExecutionTool
                                      for md in descriptions.values()),
                                  canHandleVariableCommunicationStepSize=True,
                                  fixedInternalStepSize=step),
        unitDefinitions=[units[u] for u in sorted(units)],
        modelVariables=container_variables,
        outputs=[Unknown(variable=v) for v in outputs],
        initialUnknowns=[Unknown(variable=v) for v in outputs])
    return Configuration(parallelDoStep=False, modelDescription=description,
                         components=list(components.values()), connections=connections,
                         variableMappings=mappings)


def export_closed_loop_fmu(scenario, fmu_paths: dict[str, Path], out_file: Path) -> Path:
    """Write the scenario's closed loop as one FMU (fmpy container).

    Parameters
    ----------
    scenario : Scenario or dict
    fmu_paths : dict
        Model identifier -> FMU path, as returned by ``fmus.build.build_all``.
    out_file : path
        The ``.fmu`` to write (written whole, then renamed).

    Returns
    -------
    Path
        ``out_file``.
    """
    out_file = Path(out_file)
    configuration = container_configuration(scenario, fmu_paths, name=out_file.stem)
    with tempfile.TemporaryDirectory(prefix="passive_arm_container_") as scratch, \
            whole_file(out_file) as partial:
        staging = Path(scratch) / "container"
        staging.mkdir()
        built = Path(scratch) / "Container.fmu"
        create_container_fmu(configuration, staging, built)
        shutil.copyfile(built, partial)
    return out_file


def event_input(scenario, container_fmu: Path) -> np.ndarray | None:
    """The scenario's events as an fmpy input table for the container's free inputs.

    fmpy interpolates Real inputs linearly between rows and takes the later of two rows at
    the same time, applied before the step that starts there; so every event is a pair of
    rows at its time (old value, new value), and the step that starts at the event time
    sees the new value, as in the master and in libcosim.

    Returns
    -------
    numpy structured array or None
        ``time`` and one column per free input of the container (every one, so fmpy sets
        them all), from t = 0 at the container's start values; ``None`` when there are no
        events.
    """
    resolved = scenario_dict(scenario)
    events = sorted(resolved.get("events", []), key=lambda e: float(e["time"]))
    if not events:
        return None
    free_inputs = {v.name: v for v in read_model_description(str(container_fmu)).modelVariables
                   if v.causality == "input"}
    current = {name: float(v.start) for name, v in free_inputs.items()}
    rows = [(0.0, *current.values())]
    for event in events:
        time = float(event["time"])
        rows.append((time, *current.values()))
        for name, value in event["set"].items():
            if name not in free_inputs:
                raise ValueError(f"event at t={time} sets {name}, which is not a free input "
                                 f"of the container (free inputs: {sorted(free_inputs)})")
            current[name] = float(value)
        rows.append((time, *current.values()))
    return np.array(rows, dtype=[("time", "f8")] + [(c, "f8") for c in current])
