"""One run of the proof check, shared by the proof tests (it takes a few seconds)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def proof_run():
    from symbolic.config import Config
    from symbolic.proof.runner import run_proof

    return run_proof(Config(), samples=100_000)
