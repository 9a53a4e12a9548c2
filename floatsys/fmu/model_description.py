"""``modelDescription.xml`` for FMI 2.0 and FMI 3.0 (Co-Simulation + Model Exchange), and the
FMI 3.0 ``sources/buildDescription.xml``."""

from __future__ import annotations

import datetime as _dt
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

from floatsys.fmu.units import BASE, parse_unit
from floatsys.fmu.variables import Layout, Variable

LOG_CATEGORIES = (
    ("logStatusWarning", "Warnings"),
    ("logStatusError", "Errors: misuse, invalid values, solver failures"),
    ("logSolver", "Solver statistics (debug logging)"),
)


@dataclass(frozen=True)
class Description:
    """What the modelDescription says about the FMU as a whole."""

    model_name: str
    model_identifier: str
    guid: str
    description: str
    generation_tool: str
    sources: Sequence[str]
    stop_time: float = 100.0
    step_size: float = 0.1
    tolerance: float = 1e-6


def _num(v: float | int) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def _units(parent: ET.Element, layout: Layout) -> None:
    used = sorted({v.unit for v in layout.variables if v.unit})
    if not used:
        return
    defs = ET.SubElement(parent, "UnitDefinitions")
    for name in used:
        unit = ET.SubElement(defs, "Unit", name=name)
        bu = parse_unit(name)
        if bu.exponents is not None:
            attrs = {k: str(bu.exponents[k]) for k in BASE if k in bu.exponents}
            if bu.factor != 1.0:
                attrs["factor"] = repr(bu.factor)
            ET.SubElement(unit, "BaseUnit", attrs)


def _log_categories(parent: ET.Element) -> None:
    cats = ET.SubElement(parent, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", name=name, description=text)


def _experiment(parent: ET.Element, d: Description) -> None:
    ET.SubElement(parent, "DefaultExperiment", startTime="0.0", stopTime=_num(float(d.stop_time)),
                  tolerance=_num(float(d.tolerance)), stepSize=_num(float(d.step_size)))


def _common_attrs(v: Variable) -> dict[str, str]:
    a = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
         "causality": v.causality, "variability": v.variability}
    if v.initial is not None:
        a["initial"] = v.initial
    return a


def _initial_unknowns(layout: Layout) -> list[Variable]:
    return [v for v in layout.variables
            if v.kind in ("output", "state", "derivative") and v.initial == "calculated"]


def _root(version: str, layout: Layout, d: Description) -> ET.Element:
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    attrs = {"fmiVersion": version, "modelName": d.model_name}
    attrs["guid" if version == "2.0" else "instantiationToken"] = d.guid
    attrs.update(description=d.description, generationTool=d.generation_tool,
                 generationDateAndTime=now, variableNamingConvention=layout.naming_convention)
    if version == "2.0":
        attrs["numberOfEventIndicators"] = "0"
    return ET.Element("fmiModelDescription", attrs)


def _finish(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def fmi2_model_description(layout: Layout, d: Description) -> str:
    """The FMI 2.0 modelDescription.xml text (CS and ME in one archive)."""
    root = _root("2.0", layout, d)
    for kind in ("ModelExchange", "CoSimulation"):
        attrs = {"modelIdentifier": d.model_identifier, "canGetAndSetFMUstate": "true",
                 "canSerializeFMUstate": "true", "canNotUseMemoryManagementFunctions": "false",
                 "providesDirectionalDerivative": "false"}
        if kind == "CoSimulation":
            attrs.update(canHandleVariableCommunicationStepSize="true",
                         canInterpolateInputs="false", maxOutputDerivativeOrder="0",
                         canRunAsynchronuously="false")
        else:
            attrs["completedIntegratorStepNotNeeded"] = "true"
        el = ET.SubElement(root, kind, attrs)
        files = ET.SubElement(el, "SourceFiles")
        for name in d.sources:
            if name.endswith(".c"):
                ET.SubElement(files, "File", name=name)
    _units(root, layout)
    _log_categories(root)
    _experiment(root, d)
    mv = ET.SubElement(root, "ModelVariables")
    index: dict[int, int] = {}
    # FMI 2.0 does not need the independent variable, and FMI Library (libcosim's parser)
    # wrongly asks for a start value on it: leave it out (value reference 0 still reads time)
    variables = [v for v in layout.variables if v.kind != "time"]
    for k, v in enumerate(variables, start=1):
        index[v.vr] = k
        el = ET.SubElement(mv, "ScalarVariable", _common_attrs(v))
        if v.type == "Integer":
            attrs = {"start": _num(int(v.start))}
            if v.min is not None:
                attrs["min"] = str(int(v.min))
            if v.max is not None:
                attrs["max"] = str(int(v.max))
            ET.SubElement(el, "Integer", attrs)
            continue
        attrs = {}
        if v.unit:
            attrs["unit"] = v.unit
        if v.min is not None:
            attrs["min"] = _num(v.min)
        if v.max is not None:
            attrs["max"] = _num(v.max)
        if v.derivative_of is not None:
            attrs["derivative"] = "PLACEHOLDER"
        if v.start is not None:
            attrs["start"] = _num(float(v.start))
        ET.SubElement(el, "Real", attrs)
    for el, v in zip(mv, variables, strict=True):
        if v.derivative_of is not None:
            el[0].set("derivative", str(index[v.derivative_of]))
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for v in variables:
        if v.causality == "output":
            ET.SubElement(outs, "Unknown", index=str(index[v.vr]))
    ders = ET.SubElement(ms, "Derivatives")
    for vr in layout.derivative_vr:
        ET.SubElement(ders, "Unknown", index=str(index[vr]))
    init = ET.SubElement(ms, "InitialUnknowns")
    for v in sorted(_initial_unknowns(layout), key=lambda v: index[v.vr]):
        ET.SubElement(init, "Unknown", index=str(index[v.vr]))
    return _finish(root)


def fmi3_model_description(layout: Layout, d: Description) -> str:
    """The FMI 3.0 modelDescription.xml text (CS and ME in one archive)."""
    root = _root("3.0", layout, d)
    common = {"modelIdentifier": d.model_identifier, "canGetAndSetFMUState": "true",
              "canSerializeFMUState": "true", "providesDirectionalDerivatives": "false"}
    ET.SubElement(root, "ModelExchange", {**common, "needsCompletedIntegratorStep": "false"})
    ET.SubElement(root, "CoSimulation", {**common,
                                         "canHandleVariableCommunicationStepSize": "true",
                                         "maxOutputDerivativeOrder": "0",
                                         "providesIntermediateUpdate": "false",
                                         "hasEventMode": "false"})
    _units(root, layout)
    _log_categories(root)
    _experiment(root, d)
    mv = ET.SubElement(root, "ModelVariables")
    for v in layout.variables:
        attrs = _common_attrs(v)
        if v.type == "Integer":
            attrs["start"] = str(int(v.start))
            if v.min is not None:
                attrs["min"] = str(int(v.min))
            if v.max is not None:
                attrs["max"] = str(int(v.max))
            ET.SubElement(mv, "Int32", attrs)
            continue
        if v.unit:
            attrs["unit"] = v.unit
        if v.min is not None:
            attrs["min"] = _num(v.min)
        if v.max is not None:
            attrs["max"] = _num(v.max)
        if v.derivative_of is not None:
            attrs["derivative"] = str(v.derivative_of)
        if v.start is not None:
            attrs["start"] = _num(float(v.start))
        ET.SubElement(mv, "Float64", attrs)
    ms = ET.SubElement(root, "ModelStructure")
    for v in layout.variables:
        if v.causality == "output":
            ET.SubElement(ms, "Output", valueReference=str(v.vr))
    for vr in layout.derivative_vr:
        ET.SubElement(ms, "ContinuousStateDerivative", valueReference=str(vr))
    for v in _initial_unknowns(layout):
        ET.SubElement(ms, "InitialUnknown", valueReference=str(v.vr))
    return _finish(root)


def fmi3_build_description(model_identifier: str, sources: Sequence[str]) -> str:
    """``sources/buildDescription.xml`` (FMI 3.0) listing the C files to compile."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    cfg = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    fs = ET.SubElement(cfg, "SourceFileSet", language="C99")
    for name in sources:
        if name.endswith(".c"):
            ET.SubElement(fs, "SourceFile", name=name)
    ET.SubElement(fs, "IncludeDirectory", name=".")
    return _finish(root)
