"""`uuv-dsmc`: every documented command as a subcommand (``uuv-dsmc export ...`` is ``python -m codegen.export ...``).

    uuv-dsmc [--version] [--help] COMMAND [ARGS ...]     (uuv-dsmc COMMAND --help: that command's own flags)

The console script of the distribution ([project.scripts] in pyproject.toml);
the ``python -m`` forms stay. Each subcommand runs the same ``main`` with the
same flags and exit codes (:class:`symbolic.cli.Exit`), only named
``uuv-dsmc COMMAND`` in its usage and errors. :data:`COMMANDS` is the one
list of the entry points (tests/test_commands.py checks it against every
``__main__`` in the packages); a command's module is imported only when it
runs, so ``uuv-dsmc --help`` is quick.
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass

from symbolic import cli

__all__ = ["Command", "COMMANDS", "main"]


@dataclass(frozen=True)
class Command:
    name: str  # uuv-dsmc NAME
    module: str  # python -m MODULE
    main: str  # "package.module:function", the main it runs
    summary: str  # one line for uuv-dsmc --help


#: Every entry point, in the order a user meets them (README, docs/commands.md).
COMMANDS: tuple[Command, ...] = (
    Command("validate", "validation", "validation.__main__:main", "the main job: export, compile, SIL, loop, PIL"),
    Command("export", "codegen.export", "codegen.export:main", "write the controller's C (generated/)"),
    Command("prove", "symbolic.prove", "symbolic.prove:main", "check Theorem 1's Lyapunov argument"),
    Command("config-doc", "symbolic.config_doc", "symbolic.config_doc:main", "docs/configuration.md from the config"),
    Command(
        "reproduce", "validation.reproduce", "validation.sim.reproduce:main", "the paper's Figs. 4-6, C in the loop"
    ),
    Command("pil", "validation.pil", "validation.target.pil:main", "float32 C on an emulated Cortex-M4F"),
    Command("trace", "validation.target.trace", "validation.target.trace:main", "M4F cycles of ctl_step from QEMU"),
    Command("fuzz", "validation.fuzz", "validation.target.fuzz:main", "the C API's fuzz loop under sanitizers"),
    Command("formal", "validation.formal", "validation.formal.__main__:main", "Frama-C/Eva proofs, then libFuzzer"),
    Command(
        "sincos-sweep",
        "validation.formal.sweep",
        "validation.formal.sweep:main",
        "every float32 psi through the sin/cos helper",
    ),
    Command("fmu", "codegen.fmu", "codegen.fmu:main", "the controller as an FMI Co-Simulation FMU"),
    Command("fmu-check", "validation.fmu", "validation.fmu.__main__:main", "check the FMU with fmpy"),
    Command(
        "vehicle-fmu", "validation.vehicle_fmu", "validation.sim.vehicles.build:main", "the test vehicle as a plant FMU"
    ),
    Command("campaign", "validation.campaign", "validation.campaign.cli:main", "a robustness campaign on Dask"),
    Command("campaign-bench", "validation.campaign.bench", "validation.campaign.bench:main", "campaign throughput"),
    Command("tune", "validation.tune", "validation.tune.cli:main", "tune the gains with CMA-ES"),
    Command("tune-floor", "validation.tune.floor", "validation.tune.floor:main", "what limits a tuning's median"),
    Command(
        "forward-study",
        "validation.forward",
        "validation.forward.__main__:main",
        "forward-tracking candidates on campaign draws",
    ),
    Command("delay-study", "validation.delay", "validation.delay.cli:main", "delay compensation on campaign draws"),
    Command("delay-cycles", "validation.delay.cycles", "validation.delay.cycles:main", "M4F cycles of the predictor"),
    Command("bench", "validation.bench", "validation.bench.cli:main", "speed and size of the step, and its peers"),
    Command("mutation", "validation.mutation", "validation.mutation.cli:main", "mutation score (dev: a git checkout)"),
)

PROG = "uuv-dsmc"


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("uuv-dsmc")
    except Exception:  # not installed (a checkout on sys.path): the version is informative only
        return "unknown (not installed)"


def _help() -> str:
    name = max(len(c.name) for c in COMMANDS)
    what = max(len(c.summary) for c in COMMANDS)
    lines = [
        f"usage: {PROG} [--version] [--help] COMMAND [ARGS ...]",
        "",
        "The controller of Xu, Wang & Qiao (2015) as proven, embeddable C.",
        "",
        f"  {'COMMAND':{name}s}  {'what it does':{what}s}  the same as",
        "",
    ]
    lines += [f"  {c.name:{name}s}  {c.summary:{what}s}  python -m {c.module}" for c in COMMANDS]
    lines += [
        "",
        f"{PROG} COMMAND --help: that command's flags. Exit status of every command:",
        "0 ok, 1 a check failed, 2 bad usage or input, 130 interrupted.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Run ``uuv-dsmc COMMAND ARGS``: the command's own main with ARGS, named ``uuv-dsmc COMMAND``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        (sys.stdout if argv else sys.stderr).write(_help())
        return cli.Exit.OK if argv else cli.Exit.USAGE
    if argv[0] == "--version":
        print(f"{PROG} {_version()}")
        return cli.Exit.OK
    by_name = {c.name: c for c in COMMANDS}
    if argv[0] not in by_name:
        print(
            f"{PROG}: error: unknown command {argv[0]!r}; one of {', '.join(by_name)} (see {PROG} --help)",
            file=sys.stderr,
        )
        return cli.Exit.USAGE
    command = by_name[argv[0]]
    module, _, function = command.main.partition(":")
    with cli.invoked_as(f"{PROG} {command.name}"):
        try:
            run = getattr(importlib.import_module(module), function)
            return run(argv[1:])
        except KeyboardInterrupt:  # while the command's modules are imported, before its own handler
            print("\ninterrupted", file=sys.stderr)
            return cli.Exit.INTERRUPTED
        except SystemExit as exc:  # argparse: --help (0) or a usage error (2, its line already printed)
            return cli.Exit.OK if exc.code is None else exc.code if isinstance(exc.code, int) else cli.Exit.USAGE


if __name__ == "__main__":
    sys.exit(main())
