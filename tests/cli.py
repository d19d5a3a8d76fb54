"""Helpers for the command-line tests: bad arguments stop a command early, with exit 2 and a message."""

from __future__ import annotations

from typing import Any, Callable

import pytest


def forbid(monkeypatch: pytest.MonkeyPatch, module: Any, *names: str) -> None:
    """Replace ``module.name`` by a function that fails the test: the command must not get that far."""

    def refuse(*_a: Any, **_k: Any) -> None:
        raise AssertionError(f"{module.__name__}: heavy work started although the arguments are bad")

    for name in names:
        monkeypatch.setattr(module, name, refuse)


def refused(main: Callable[[list[str]], int], argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """stderr of ``main(argv)``, which must stop through argparse with exit status 2."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err
