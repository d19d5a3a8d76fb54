"""The start classes of a campaign's runs: facing along the path or away from it, ahead of the reference or behind.

A run starts at ``along`` ahead of the reference point and ``heading`` =
psi(0) - psi_d(0) off its course (:class:`~validation.campaign.spec.RunSpec`).
Reversal (tracking stern first) is decided mostly by these two
(docs/campaign.md), so the reports and the paired comparison break their
figures down by them.
"""

from __future__ import annotations

import math

import pandas as pd

__all__ = ["START_CLASSES", "START_CLASS_DEFINITION", "start_masks", "starts_vary"]

#: (label, facing along, ahead): the four classes, in the order the reports list them.
START_CLASSES = (
    ("facing along, ahead", True, True),
    ("facing along, behind", True, False),
    ("facing away, ahead", False, True),
    ("facing away, behind", False, False),
)
#: What the labels mean, for the reports' text.
START_CLASS_DEFINITION = (
    "facing along: |psi_e(0)| <= pi/2, away: > pi/2; ahead: along > 0 (the start is ahead of "
    "the reference point), behind: along <= 0"
)


def start_masks(df: pd.DataFrame) -> list[tuple[str, pd.Series]]:
    """(label, boolean mask over ``df``'s rows) per start class, :data:`START_CLASSES` order."""
    facing = df["heading"].abs() <= math.pi / 2
    ahead = df["along"] > 0
    return [(label, (facing == f) & (ahead == a)) for label, f, a in START_CLASSES]


def starts_vary(df: pd.DataFrame) -> bool:
    """Whether the runs' starts vary in both along and heading (else the classes say nothing)."""
    return df["along"].nunique() > 1 and df["heading"].nunique() > 1
