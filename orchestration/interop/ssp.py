"""A scenario as an SSP 1.0 archive, and libcosim as a second engine that runs it.

:func:`export_ssp` writes ``SystemStructure.ssd`` (components, their connectors with units,
connections, every scenario parameter and input start value as an inline
``ssd:ParameterBinding``) with the FMUs under ``resources/``.  The default experiment carries
the Open Simulation Platform annotation ``osp:FixedStepAlgorithm`` with the scenario's step
and ``numWorkerThreads="0"``: libcosim then steps the Python FMUs in the calling thread
instead of handing every call to a worker thread that has to take the GIL (30-100x slower).
A component's ``step_multiple`` goes out as ``osp:StepSizeHint``.

Scenario events (``{time, set: {"component.variable": value}}``) go out as a libcosim
scenario file (``resources/libcosim-scenario.json``, one ``override`` action per variable,
``end`` = stop time so that libcosim keeps the overrides to the end instead of resetting them
once the last event has fired).  libcosim fires an event at the first communication point
``t >= time`` and applies it to the input before that step, i.e. the step that starts at
``time`` already sees the new value.

libcosim's parser reads the element names literally, so the prefixes ``ssd:``, ``ssc:``,
``ssv:`` and ``osp:`` are not a matter of taste here.

:func:`run_libcosim` loads such an archive with libcosimpy, applies the scenario file, steps
to the stop time and returns the recorded variables, recorded at every step by a time-series
observer (sample k is the value at t = k step, after the
exchange that ends step k; sample 0 is the value after initialisation).
"""

from __future__ import annotations

import json
import math
import tempfile
import zipfile
from time import perf_counter
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
from fmpy import read_model_description

from passive_arm.engine.results import whole_file

NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
OSP_ANNOTATION = "com.opensimulationplatform"
SCENARIO_RESOURCE = "resources/libcosim-scenario.json"
SSD_NAME = "SystemStructure.ssd"
_TYPE_TAGS = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String"}

for _prefix, _uri in NAMESPACES.items():
    ET.register_namespace(_prefix, _uri)


def _tag(qualified: str) -> str:
    prefix, name = qualified.split(":")
    return f"{{{NAMESPACES[prefix]}}}{name}"


def _sub(parent: ET.Element, qualified: str, **attributes) -> ET.Element:
    return ET.SubElement(parent, _tag(qualified), {k: str(v) for k, v in attributes.items()})


def scenario_dict(scenario) -> dict:
    """The resolved scenario as a plain dict (a ``Scenario`` or an already resolved dict)."""
    return scenario.to_dict() if hasattr(scenario, "to_dict") else dict(scenario)


def _split(endpoint: str) -> tuple[str, str]:
    component, _, variable = endpoint.strip().partition(".")
    if not variable:
        raise ValueError(f"endpoint {endpoint!r} is not of the form component.variable")
    return component, variable


def parse_connection(text: str) -> tuple[tuple[str, str], tuple[str, str]]:
    """``"a.x -> b.y"`` as ``(("a", "x"), ("b", "y"))``."""
    source, arrow, target = text.partition("->")
    if not arrow:
        raise ValueError(f"connection {text!r} is not of the form 'a.x -> b.y'")
    return _split(source), _split(target)


def component_fmus(scenario: dict, fmu_paths: dict[str, Path]) -> dict[str, Path]:
    """Component name -> FMU path; a component's ``fmu`` is a model identifier among
    ``fmu_paths`` or a path to a ``.fmu`` file."""
    resolved = {}
    for name, component in scenario["components"].items():
        fmu = str(component["fmu"])
        if fmu.endswith(".fmu") and Path(fmu).is_file():
            resolved[name] = Path(fmu)
        elif fmu in fmu_paths:
            resolved[name] = Path(fmu_paths[fmu])
        else:
            raise ValueError(f"component {name}: fmu {fmu!r} is neither a built FMU "
                             f"{sorted(fmu_paths)} nor an .fmu file")
    return resolved


def _format(value, kind: str) -> str:
    if kind == "Real":
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"value {value!r} is not finite")
        return repr(value)
    if kind == "Integer":
        return str(int(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def component_values(component: dict, variables: dict, name: str) -> dict:
    """Parameter and input start values of one component, checked against its FMU."""
    values = {**component.get("parameters", {}), **component.get("start", {})}
    for variable, value in values.items():
        if variable not in variables:
            raise ValueError(f"component {name}: unknown variable {variable!r} = {value!r}")
        if variables[variable].causality not in ("parameter", "input"):
            raise ValueError(f"component {name}: {variable} is a "
                             f"{variables[variable].causality}, not a parameter or input")
    return values


def system_structure(scenario: dict, fmus: dict[str, Path], sources: dict[str, str],
                     name: str = "passive_arm") -> ET.ElementTree:
    """The SSD document of a scenario.

    Parameters
    ----------
    scenario : dict
        Resolved scenario (see :func:`scenario_dict`).
    fmus : dict
        Component name -> FMU path (read for variables and units).
    sources : dict
        Component name -> the FMU's path inside the archive.
    """
    experiment = scenario["experiment"]
    step = float(experiment["step"])
    root = ET.Element(_tag("ssd:SystemStructureDescription"), name=name, version="1.0")
    system = _sub(root, "ssd:System", name=name,
                  description="passive-arm closed loop exported by passive-arm export-ssp")
    elements = _sub(system, "ssd:Elements")
    descriptions = {c: read_model_description(str(p)) for c, p in fmus.items()}
    units = {}
    for component_name, component in scenario["components"].items():
        md = descriptions[component_name]
        variables = {v.name: v for v in md.modelVariables}
        element = _sub(elements, "ssd:Component", name=component_name,
                       type="application/x-fmu-sharedlibrary",
                       source=sources[component_name])
        connectors = _sub(element, "ssd:Connectors")
        for variable in md.modelVariables:
            if variable.causality not in ("input", "output", "parameter"):
                continue
            connector = _sub(connectors, "ssd:Connector", name=variable.name,
                             kind=variable.causality)
            type_element = _sub(connector, "ssc:" + _TYPE_TAGS[variable.type])
            unit = variable.unit or (variable.declaredType.unit if variable.declaredType
                                     else None)
            if variable.type == "Real" and unit:
                type_element.set("unit", unit)
        for unit in md.unitDefinitions:
            units.setdefault(unit.name, unit)
        values = component_values(component, variables, component_name)
        if values:
            bindings = _sub(element, "ssd:ParameterBindings")
            binding = _sub(bindings, "ssd:ParameterBinding",
                           type="application/x-ssp-parameter-set")
            parameter_set = _sub(_sub(binding, "ssd:ParameterValues"), "ssv:ParameterSet",
                                 version="1.0", name=component_name)
            parameters = _sub(parameter_set, "ssv:Parameters")
            for variable_name, value in values.items():
                kind = variables[variable_name].type
                parameter = _sub(parameters, "ssv:Parameter", name=variable_name)
                _sub(parameter, "ssv:" + _TYPE_TAGS[kind], value=_format(value, kind))
        multiple = int(component.get("step_multiple", 1))
        if multiple != 1:
            annotation = _sub(_sub(element, "ssd:Annotations"), "ssc:Annotation",
                              type=OSP_ANNOTATION)
            _sub(annotation, "osp:StepSizeHint", value=repr(step * multiple))
    connections = _sub(system, "ssd:Connections")
    for text in scenario.get("connections", []):
        (start_element, start_connector), (end_element, end_connector) = parse_connection(text)
        for component_name, variable in ((start_element, start_connector),
                                         (end_element, end_connector)):
            if component_name not in descriptions:
                raise ValueError(f"connection {text!r}: unknown component {component_name!r}")
            if variable not in {v.name for v in descriptions[component_name].modelVariables}:
                raise ValueError(f"connection {text!r}: {component_name} has no variable "
                                 f"{variable!r}")
        _sub(connections, "ssd:Connection", startElement=start_element,
             startConnector=start_connector, endElement=end_element,
             endConnector=end_connector)
    if units:
        units_element = _sub(root, "ssd:Units")
        for unit_name in sorted(units):
            base = units[unit_name].baseUnit
            exponents = {} if base is None else {
                k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                if getattr(base, k)}
            _sub(_sub(units_element, "ssc:Unit", name=unit_name), "ssc:BaseUnit",
                 **exponents)
    default = _sub(root, "ssd:DefaultExperiment", startTime="0.0",
                   stopTime=repr(float(experiment["stop_time"])))
    annotation = _sub(_sub(default, "ssd:Annotations"), "ssc:Annotation", type=OSP_ANNOTATION)
    _sub(_sub(annotation, "osp:Algorithm"), "osp:FixedStepAlgorithm",
         baseStepSize=repr(step), numWorkerThreads="0")
    ET.indent(root)
    return ET.ElementTree(root)


def libcosim_scenario(scenario: dict) -> dict | None:
    """The scenario's timed events as a libcosim scenario (``None`` when it has none)."""
    events = []
    for event in scenario.get("events", []):
        time = float(event["time"])
        for endpoint, value in event["set"].items():
            component, variable = _split(endpoint)
            if component not in scenario["components"]:
                raise ValueError(f"event at t={time}: unknown component {component!r}")
            events.append({"time": time, "model": component, "variable": variable,
                           "action": "override", "value": value})
    if not events:
        return None
    return {"description": "passive-arm scenario events", "events": events,
            "end": float(scenario["experiment"]["stop_time"])}


def export_ssp(scenario, fmu_paths: dict[str, Path], out_file: Path) -> Path:
    """Write a scenario as an SSP 1.0 archive.

    Parameters
    ----------
    scenario : Scenario or dict
        The scenario (its resolved dict is used).
    fmu_paths : dict
        Model identifier -> FMU path, as returned by ``fmus.build.build_all``.
    out_file : path
        The ``.ssp`` file to write (written whole, then renamed).

    Returns
    -------
    Path
        ``out_file``.
    """
    resolved = scenario_dict(scenario)
    fmus = component_fmus(resolved, fmu_paths)
    sources = {c: f"resources/{p.name}" for c, p in fmus.items()}
    document = system_structure(resolved, fmus, sources)
    out_file = Path(out_file)
    with whole_file(out_file) as partial, \
            zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(SSD_NAME, ET.tostring(document.getroot(), encoding="UTF-8",
                                               xml_declaration=True))
        for path in sorted(set(fmus.values())):
            archive.write(path, f"resources/{path.name}")
        events = libcosim_scenario(resolved)
        if events is not None:
            archive.writestr(SCENARIO_RESOURCE, json.dumps(events, indent=1))
    return out_file


def run_libcosim(ssp_file: Path, stop_time: float, step: float,
                 record: list[str], timing: dict | None = None) -> dict[str, np.ndarray]:
    """Run an SSP archive written by :func:`export_ssp` in libcosim.

    Parameters
    ----------
    ssp_file : path
        The ``.ssp`` archive (its scenario file, if any, is applied).
    stop_time, step : float
        Stop time and communication step, s; the step must equal the archive's base step.
    record : list of str
        ``"component.variable"`` names to record.
    timing : dict, optional
        Filled with ``load_s`` (reading the SSP, loading and instantiating the FMUs, the
        observer and scenario set-up) and ``step_s`` (the co-simulation), wall seconds.

    Returns
    -------
    dict
        ``"time"`` and every recorded name -> array, one sample per communication point
        including t = 0 (after initialisation).
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ssp_file = Path(ssp_file).resolve()
    steps = round(stop_time / step)
    if not math.isclose(steps * step, stop_time, rel_tol=1e-9):
        raise ValueError(f"stop_time = {stop_time!r} is not a multiple of step = {step!r}")
    started = perf_counter()
    execution = CosimExecution.from_ssp_file(str(ssp_file))
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    references = {}
    for name in record:
        component, variable = _split(name)
        if component not in slaves:
            raise ValueError(f"record: unknown component {component!r} in {name!r}")
        by_name = {v.name.decode(): v for v in execution.slave_variables(slaves[component])}
        if variable not in by_name:
            raise ValueError(f"record: {component} has no variable {variable!r}")
        kind = CosimVariableType(by_name[variable].type)
        if kind not in (CosimVariableType.REAL, CosimVariableType.INTEGER):
            raise ValueError(f"record: {name} is a {kind.name} variable; only Real and "
                             "Integer ones can be recorded")
        references[name] = (slaves[component], by_name[variable].reference, kind)
    observer = CosimObserver.create_time_series(buffer_size=steps + 1)
    execution.add_observer(observer)
    for slave, reference, kind in references.values():
        observer.start_time_series(slave, reference, kind)
    manager = CosimManipulator.create_scenario_manager()
    execution.add_manipulator(manager)
    with tempfile.TemporaryDirectory(prefix="passive_arm_libcosim_") as scratch:
        with zipfile.ZipFile(ssp_file) as archive:
            if SCENARIO_RESOURCE in archive.namelist():
                scenario_path = archive.extract(SCENARIO_RESOURCE, scratch)
                if not execution.load_scenario(manager, scenario_path):
                    raise RuntimeError(f"libcosim could not load the scenario file of "
                                       f"{ssp_file}")
        stepping = perf_counter()
        if not execution.step(steps):
            raise RuntimeError(f"libcosim failed before t = {stop_time} s: "
                               f"{execution.status()}")
        if timing is not None:
            timing["load_s"] = stepping - started
            timing["step_s"] = perf_counter() - stepping
    samples = {}
    for name, (slave, reference, kind) in references.items():
        samples_of = (observer.time_series_real_samples if kind == CosimVariableType.REAL
                      else observer.time_series_integer_samples)
        # libcosimpy trims as many samples off the end as there are step numbers equal to
        # 0 (the unfilled slots and step 0 itself), so step 0 is the first sample of one
        # call and steps 1..n come from another.
        _, first_numbers, first_values = samples_of(slave, reference, 0, steps + 1)
        _, numbers, values = samples_of(slave, reference, 1, steps)
        if not first_numbers or first_numbers[0] != 0 or not numbers or numbers[-1] != steps:
            raise RuntimeError(f"libcosim did not record {name} at t = 0 and t = stop_time")
        initial = first_values[:1]
        # A component stepping every n base steps is sampled when its step ends; between
        # those points its values hold, as in the master's table.
        held = np.full(steps + 1, np.nan)
        held[0] = initial[0]
        held[np.asarray(numbers, dtype=int)] = values
        filled = np.maximum.accumulate(np.where(np.isnan(held), 0, np.arange(steps + 1)))
        samples[name] = held[filled]
    time = np.arange(steps + 1) * round(step * 1e9) * 1e-9  # integer ns, as libcosim
    return {"time": time, **samples}
