"""The commands of one run and one result: ``cool``, ``steady``, ``viscosity``, ``transport``, ``shear`` and ``heat``
(settings, the run, the JSON written, then the report printed)."""

from __future__ import annotations

from jaxdsmc import _io, distributed, experiments
from jaxdsmc._exit import INTERRUPTED
from jaxdsmc.commands import heat as heat_command
from jaxdsmc.commands import sensitivity
from jaxdsmc.commands import shear as shear_command
from jaxdsmc.commands._common import check_out_file, join_run, report_to, scene_of, settings_of, strict, warn
from jaxdsmc.reports import (
    report_cool,
    report_heat,
    report_sensitivity,
    report_shear,
    report_steady,
    report_transport,
    report_viscosity,
)


def _viscosity(scene, **settings):
    return experiments.viscosity(scene, **settings)[0]


def _transport(scene, **settings):
    return experiments.transport(scene, **settings)[0]


COMMANDS = {
    "cool": (experiments.cool, report_cool),
    "steady": (experiments.steady, report_steady),
    "viscosity": (_viscosity, report_viscosity),
    "transport": (_transport, report_transport),
}


def run(args) -> int:
    """Run one of the one-result commands (``COMMANDS`` or ``shear``): settings, run, JSON, then the report."""
    points, execute = 1, None
    if args.command == "shear":
        execute, points = shear_command.setup(args)
    elif args.command == "heat":
        execute, points = heat_command.setup(args)
    scene = scene_of(args)
    settings = settings_of(args)
    join_run(args, scene.replicas * points)
    if args.json and distributed.is_main():
        check_out_file("json", args.json)
    method = sensitivity.method_of(args)
    if args.command == "steady" and args.sensitivity:
        args.sensitivity_method = method
        sensitivity.check_steady(args, settings)
    if execute is None:
        execute, report = COMMANDS[args.command]
    else:
        report = report_heat if args.command == "heat" else report_shear
    result = execute(scene, progress=not args.quiet, **settings)
    if getattr(args, "sensitivity", False):
        result = result.replace(
            sensitivity=sensitivity.run(args.command, scene, result, settings, not args.quiet, method)
        )
    if not distributed.is_main():
        return 0
    data = strict(result)
    if args.json:  # first: what the report says is on disk when it is printed
        _io.write_json(args.json, _io.stamped(data))
    with report_to(args.json):  # with --json -, stdout holds the JSON alone
        print(report(result))
        if getattr(result, "sensitivity", None) is not None:
            print(report_sensitivity(result["sensitivity"]))
    warn([result])
    sens = getattr(result, "sensitivity", None)
    return INTERRUPTED if result.interrupted or (sens is not None and sens.interrupted) else 0
