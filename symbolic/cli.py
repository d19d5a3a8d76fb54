"""The one shape of every command: exit codes, argument errors, --config/--variant, --generated, Ctrl-C, whole files.

Every entry point (``python -m codegen.export``, ..., and ``uuv-dsmc SUBCOMMAND``)
is built from these pieces, so that they all answer alike:

- :class:`Exit`, the exit-code table (below), defined here and nowhere else;
- :func:`parser`, an ``argparse.ArgumentParser`` whose usage errors are one
  line on stderr and exit 2 (argparse's own print the usage first);
- :func:`command`, the decorator of a command's ``main(argv) -> int``: a
  :class:`UsageError` raised anywhere below it is ``error: <message>`` and
  exit 2, Ctrl-C (``KeyboardInterrupt``) is exit 130, never a traceback;
- :func:`add_config_arguments` with :func:`configuration` /
  :func:`configurations`: ``--config FILE.toml`` (repeatable where a command
  compares configurations) and ``--variant paper|corrected``;
- :func:`add_generated_argument` with :func:`generated_folder`:
  ``--generated DIR``, the folder of exported C a command reads (a folder a
  command *writes* is ``--out``, as for ``python -m codegen.export``);
- :func:`write_text`, :func:`write_bytes`, :func:`replacing` and
  :func:`write_files`: an output file is whole or absent, even under Ctrl-C
  (written next to its place and renamed into it).

Exit status of every command:

====  ============================================================================
0     ok: the work is done and every check passed
1     a check failed (the output says which)
2     bad usage or input: a flag, a file, a configuration, a missing tool (one line)
130   interrupted (Ctrl-C): what finished is kept whole, nothing is half-written
====  ============================================================================

A command looks like::

    from symbolic import cli

    @cli.command
    def main(argv: list[str] | None = None) -> int:
        ap = cli.parser("python -m pkg.mod", __doc__.splitlines()[0])
        cli.add_config_arguments(ap)
        args = ap.parse_args(argv)
        cfg = cli.configuration(args)          # a bad file: UsageError, exit 2
        ...
        cli.write_text(out / "table.md", text)  # whole or absent
        return cli.Exit.OK if ok else cli.Exit.FAILED

In the symbolic layer because every layer's commands use it; it imports
nothing but :mod:`symbolic.config`.
"""

from __future__ import annotations

import argparse
import contextlib
import contextvars
import enum
import errno
import functools
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from .config import VARIANTS, Config, ConfigError, load_config

__all__ = [
    "Exit",
    "UsageError",
    "parser",
    "command",
    "invoked_as",
    "INTERRUPTED",
    "interrupt_handler",
    "stop_if_interrupted",
    "spawned_children_ignore_sigint",
    "add_config_arguments",
    "configuration",
    "configurations",
    "config_from_args",
    "load_config_argument",
    "GENERATED_FLAG",
    "add_generated_argument",
    "generated_folder",
    "replacing",
    "write_text",
    "write_bytes",
    "write_files",
    "interrupts_deferred",
]


class Exit(enum.IntEnum):
    """The exit status of every command (the table in the module docstring)."""

    OK = 0
    FAILED = 1
    USAGE = 2
    INTERRUPTED = 130


class UsageError(Exception):
    """Bad usage or input, found anywhere below a command's ``main``: ``error: <message>`` on stderr, exit 2.

    The message names the flag or the file and what is allowed, in one line.
    """


# --- the parser and the decorator -------------------------------------------------------------------------------

_invoked_as: contextvars.ContextVar[str | None] = contextvars.ContextVar("uuv_dsmc_invoked_as", default=None)


@contextlib.contextmanager
def invoked_as(prog: str) -> Iterator[None]:
    """Within the block, :func:`parser` names the command ``prog`` (``uuv-dsmc export``) in usage and errors."""
    token = _invoked_as.set(prog)
    try:
        yield
    finally:
        _invoked_as.reset(token)


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error in one line (argparse prints the whole usage first)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        line = " ".join(message.split())
        self.exit(Exit.USAGE, f"{self.prog}: error: {line} (see {self.prog} --help)\n")


def parser(prog: str, description: str | None = None, **kwargs: Any) -> argparse.ArgumentParser:
    """The argument parser of a command called ``prog`` (``python -m pkg.mod``); errors are one line and exit 2."""
    return _Parser(prog=_invoked_as.get() or prog, description=description, **kwargs)


def command(main: Callable[..., int]) -> Callable[..., int]:
    """Decorate a command's ``main(argv) -> int``: UsageError -> exit 2 with one line, Ctrl-C -> exit 130.

    argparse's own exit (``SystemExit``, 2 for a bad flag, 0 for --help) passes
    through. A command with more to say on Ctrl-C (what it kept, how to resume)
    catches ``KeyboardInterrupt`` itself and returns ``Exit.INTERRUPTED``.
    """

    @functools.wraps(main)
    def run(*args: Any, **kwargs: Any) -> int:
        INTERRUPTED.clear()
        ours = threading.current_thread() is threading.main_thread() and (
            signal.getsignal(signal.SIGINT) is signal.default_int_handler
        )
        previous = signal.signal(signal.SIGINT, interrupt_handler) if ours else None
        try:
            code = int(main(*args, **kwargs))
            if INTERRUPTED.is_set() and code != Exit.INTERRUPTED:
                # a Ctrl-C whose KeyboardInterrupt was swallowed on the way (by an extension module's signal
                # check, a __del__ or a callback) still ends the command as interrupted
                raise KeyboardInterrupt
            return code
        except UsageError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return Exit.USAGE
        except KeyboardInterrupt:
            sys.stdout.flush()
            print("\ninterrupted", file=sys.stderr)
            return Exit.INTERRUPTED
        finally:
            if ours:
                signal.signal(signal.SIGINT, previous)

    return run


#: Set by every Ctrl-C a command receives (:func:`command`'s handler, :func:`interrupts_deferred`). Python swallows
#: a KeyboardInterrupt raised while it runs a ``__del__``, a weakref or a gc callback (it prints "Exception ignored"):
#: a long loop that checks this flag stops all the same (validation.campaign.engine's batch loop does).
INTERRUPTED = threading.Event()


def interrupt_handler(signum: int, frame: Any) -> None:
    """Python's own Ctrl-C handler, which also sets :data:`INTERRUPTED`."""
    INTERRUPTED.set()
    raise KeyboardInterrupt


def stop_if_interrupted() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C was received (:data:`INTERRUPTED`), for a command between its stages."""
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt


@contextlib.contextmanager
def spawned_children_ignore_sigint(prelude: str = "") -> Iterator[None]:
    """Children multiprocessing spawns in the block (restarted ones too) ignore SIGINT; this process keeps its own.

    Ctrl-C reaches the whole foreground process group: worker processes (a
    campaign's Dask workers, the mutation tool's) would each die with a
    KeyboardInterrupt traceback while the command is still stopping them.
    Ignored there, the interrupt is left to the command, which stops its
    workers itself. Only SIG_IGN survives an exec, and this process must not
    ignore it itself (a Ctrl-C while the workers start would be lost), so the
    children's interpreter is started through a short shell wrapper that
    ignores SIGINT before it execs Python, which keeps an inherited SIG_IGN;
    ``prelude`` is a shell line the wrapper runs first (an ``export``).
    """
    import multiprocessing.spawn as spawn
    import shlex
    import tempfile

    exe = spawn.get_executable()
    with tempfile.TemporaryDirectory(prefix="uuv_dsmc_spawn_") as folder:
        wrapper = Path(folder) / "python"
        wrapper.write_text(f"#!/bin/sh\ntrap '' INT\n{prelude}\nexec {shlex.quote(os.fsdecode(exe))} \"$@\"\n")
        wrapper.chmod(0o700)
        spawn.set_executable(str(wrapper))
        try:
            yield
        finally:
            spawn.set_executable(exe)


# --- --config / --variant -----------------------------------------------------------------------------------------


def add_config_arguments(
    ap: argparse.ArgumentParser,
    *,
    repeatable: bool = False,
    variant: bool = True,
    help: str = "TOML configuration (default: the paper's values)",
) -> None:
    """``--config FILE.toml`` (``repeatable``: given once per configuration) and ``--variant paper|corrected``.

    The variant, where given, overrides every file's ``options.variant``;
    ``variant=False`` leaves it out (a command that runs both variants anyway).
    """
    if repeatable:
        ap.add_argument(
            "--config",
            type=Path,
            action="append",
            default=None,
            metavar="FILE",
            help=help + "; repeat it for several configurations, in order",
        )
    else:
        ap.add_argument("--config", type=Path, default=None, metavar="FILE", help=help)
    if variant:
        ap.add_argument("--variant", choices=VARIANTS, default=None, help="F2 adaptive law (overrides the config)")


def load_config_argument(flag: str, path: Path | None, variant: str | None = None) -> Config:
    """``load_config(path, variant)``; a bad file is a :class:`UsageError` naming ``flag`` and the file's problem.

    What the file says that model (1) neglects (the off-diagonal terms of [vehicle] M, D) is printed on
    stderr, one ``warning:`` line each: the configuration is used, the user told what it leaves out.
    """
    notes: list[str] = []
    try:
        cfg = load_config(path, variant=variant, notes=notes)
    except ConfigError as exc:
        raise UsageError(f"{flag} {path}: {exc}") from None
    for note in notes:
        print(f"warning: {flag} {note}", file=sys.stderr)
    return cfg


def configurations(args: argparse.Namespace) -> list[Config]:
    """The configurations ``--config`` names (the paper's one without it), ``--variant`` applied; UsageError if bad."""
    paths = args.config if isinstance(args.config, list) else [args.config]
    variant = getattr(args, "variant", None)
    return [load_config_argument("--config", p, variant) for p in paths]


def configuration(args: argparse.Namespace) -> Config:
    """The one configuration ``--config``/``--variant`` name; UsageError for a bad file or more than one --config."""
    cfgs = configurations(args)
    if len(cfgs) != 1:
        raise UsageError(f"--config: given {len(cfgs)} times; this command takes one configuration")
    return cfgs[0]


def config_from_args(args: argparse.Namespace) -> Config | None:
    """:func:`configuration`, for a caller that returns the status itself: None after one line on stderr."""
    try:
        return configuration(args)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None


# --- --generated ---------------------------------------------------------------------------------------------------

#: The one name of the flag for the folder of exported C a command reads.
GENERATED_FLAG = "--generated"


def add_generated_argument(ap: argparse.ArgumentParser, default: Path, what: str = "the exported C to read") -> None:
    """``--generated DIR``: the folder of C written by ``python -m codegen.export`` (default: ``default``)."""
    ap.add_argument(
        GENERATED_FLAG,
        type=Path,
        default=default,
        metavar="DIR",
        help=f"folder of {what} (default: {default}; write one with python -m codegen.export --out DIR)",
    )


def generated_folder(folder: Path, required: Sequence[str], ap: argparse.ArgumentParser | None = None) -> Path:
    """``folder`` if it holds every file of ``required``; else one line naming what is missing, through ``ap.error``
    (checked with the other arguments) or, without ``ap``, as a :class:`UsageError`."""
    hint = "write them with `python -m codegen.export --out DIR`"
    if not Path(folder).is_dir():
        why = f"no such folder; it must hold the exported C sources ({', '.join(required)}); {hint}"
    elif missing := [name for name in required if not (Path(folder) / name).is_file()]:
        why = f"lacks {', '.join(missing)} (of the exported C sources this command reads); {hint}"
    else:
        return Path(folder)
    if ap is not None:
        ap.error(f"{GENERATED_FLAG} {folder}: {why}")
    raise UsageError(f"{GENERATED_FLAG} {folder}: {why}")


# --- whole files ----------------------------------------------------------------------------------------------------


def _part(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place: same folder, hidden, the suffix kept
    (savefig reads it)."""
    return path.with_name(f".{path.stem}.{os.getpid()}.part{path.suffix}")


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """Yield a path to write ``path``'s new content to; renamed onto ``path`` when the block ends without exception.

    On an exception (Ctrl-C included) the partial file is removed and
    ``path`` is left as it was: whole (old or new) or absent, never half-written.
    """
    path = Path(path)
    tmp = _part(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if exc.filename in (str(tmp), tmp):  # name the file the user asked for, not the partial one
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | Path, text: str, newline: str | None = None) -> Path:
    """``Path(path).write_text(text)``, whole or not at all (see :func:`replacing`)."""
    with replacing(path) as tmp:
        with open(tmp, "w", newline=newline) as fh:
            fh.write(text)
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """``Path(path).write_bytes(data)``, whole or not at all (see :func:`replacing`)."""
    with replacing(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block ends, then raise the KeyboardInterrupt (main thread; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum: int, frame: Any) -> None:
        caught.append(signum)
        INTERRUPTED.set()

    previous = signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def write_files(folder: str | Path, files: Mapping[str, str], newline: str | None = None) -> list[Path]:
    """Write ``files`` (name -> text) into ``folder``, all or none: every file is written beside its place first,
    then all are renamed with Ctrl-C held, so the folder never mixes old and new files.

    An OSError names the file it concerns; the files written beside their place are removed.
    """
    folder = Path(folder)
    parts: dict[Path, Path] = {}
    try:
        for name, text in files.items():
            path = folder / name
            parts[path] = _part(path)
            with open(parts[path], "w", newline=newline) as fh:
                fh.write(text)
        for path in parts:  # what would stop a rename half-way, found before the first
            if path.is_dir():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
        with interrupts_deferred():
            for path, tmp in parts.items():
                try:
                    os.replace(tmp, path)
                except OSError as exc:
                    raise OSError(exc.errno, exc.strerror, str(path)) from exc
    except BaseException:
        for tmp in parts.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    return list(parts)
