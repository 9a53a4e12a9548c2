"""FMU export: the system ODE as a native FMI 2.0 / 3.0 FMU with an embedded stiff solver.

:func:`floatsys.fmu.export.export_fmu` builds it (also ``floatsys.export_fmu``);
:mod:`floatsys.fmu.validate` checks it with fmpy and fmutool.
"""
