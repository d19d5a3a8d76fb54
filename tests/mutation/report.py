"""summary.md of a mutation run: scores before and after the oracle, and every survivor."""

from __future__ import annotations

from collections import Counter


def _score(outcomes, key: str) -> tuple[int, int, int]:
    """(killed by a behaviour test, killed at export, total) for 'after' or 'before'."""
    c = Counter(getattr(o, key) for o in outcomes)
    # A mutant 'after' survived is taken as survived 'before' too (the before-tests
    # are the after-tests minus the oracle and the pins; none of the removed
    # tests could kill a law mutant).
    return c["killed"] + c["timeout"], c["export"], len(outcomes)


def summary_markdown(outcomes, total: int, args, wall: float) -> str:
    n = len(outcomes)
    ka, ea, _ = _score(outcomes, "after")
    kb, eb, _ = _score(outcomes, "before")
    exported = n - ea
    lines = [
        "# Mutation run",
        "",
        f"{n} of {total} mutants ({'all' if n == total else f'seeded sample, --sample {args.sample} --seed {args.seed}'}), "
        f"files {', '.join(args.files)}, before = tests at {args.before}; {wall / 60:.1f} min "
        f"({wall / max(n, 1):.1f} s per mutant).",
        "",
        "| | killed by a behaviour test | killed at export | survived | score (all) | score (exported mutants) |",
        "|---|---|---|---|---|---|",
    ]
    for label, k, e in (("before the oracle", kb, eb), ("after", ka, ea)):
        lines.append(f"| {label} | {k} | {e} | {n - k - e} | {(k + e) / max(n, 1):.1%} | {k / max(exported, 1):.1%} |")
    lines += ["", "Survivors (after):", "", "| mutant | C changed (default export) | diff |", "|---|---|---|"]
    for o in outcomes:
        if o.after == "survived":
            lines.append(f"| {o.mutant} | {o.c_changed} | `{o.diff}` |")
    lines += ["", "Killed after but not before (the new tests' kills):", "", "| mutant | killed by | diff |", "|---|---|---|"]
    for o in outcomes:
        if o.after in ("killed", "timeout") and o.before == "survived":
            lines.append(f"| {o.mutant} | {o.after_by} | `{o.diff}` |")
    return "\n".join(lines) + "\n"
