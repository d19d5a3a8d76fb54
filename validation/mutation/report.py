"""summary.md of a mutation run: every mutant's fate, the score before and after the oracle, each survivor."""

from __future__ import annotations

from collections import Counter

from .equivalent import EQUIVALENT

#: Every mutant ends as one of these (runner.Outcome.after).
FATES = ("killed", "timeout", "export", "incompetent", "survived")


def scores(outcomes, key: str = "after") -> dict:
    """Counts and scores for 'after' (the current tests) or 'before' (the tests at --before).

    ``killed`` counts a behaviour test's failure, a timeout and a crash of the
    test process; ``export``: the mutated project cannot export its C (it
    cannot ship); ``incompetent`` mutants (the module does not import) are out
    of every denominator. The target's score is killed / (exported and not
    equivalent): what the behaviour tests see, export failures left out.
    """
    c = Counter(getattr(o, key) for o in outcomes)
    # A mutant the current tests let survive is taken as survived before too
    # (not rerun); so is a timeout or crash (not rerun before): both listed.
    killed = c["killed"] + c["timeout"]
    survived = [o for o in outcomes if getattr(o, key) in ("survived", "not run")]
    equivalent = [o for o in survived if o.mutant in EQUIVALENT]
    exported = killed + len(survived)
    return {
        "killed": killed,
        "export": c["export"],
        "incompetent": c["incompetent"],
        "survived": len(survived),
        "equivalent": len(equivalent),
        "competent": exported + c["export"],
        "exported": exported,
        "score_exported": killed / max(exported, 1),
        "score_target": killed / max(exported - len(equivalent), 1),
        "score_all": (killed + c["export"]) / max(exported + c["export"] - len(equivalent), 1),
    }


def _selection(args, n: int, total: int) -> str:
    if getattr(args, "only", None):
        return f"those named in {args.only}"
    return "all" if n == total else f"seeded sample, --sample {args.sample} --seed {args.seed}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def summary_markdown(outcomes, total: int, args, wall: float, baseline: float = 0.0, load: tuple = (), stale=()) -> str:
    n = len(outcomes)
    lines = [
        "# Mutation run",
        "",
        f"`python -m validation.mutation {' '.join(getattr(args, 'argv', []))}`".replace(" `", "`"),
        "",
        f"{n} of {total} mutants ({_selection(args, n, total)}), "
        f"files {', '.join(args.files)}; {args.workers} workers; "
        f"mutants {wall / 60:.1f} min ({wall / max(n, 1):.2f} s of wall time per mutant) "
        f"after a {baseline:.0f} s baseline"
        + (f"; load average {load[0]:.1f} at the start, {load[1]:.1f} at the end" if load else "")
        + ".",
        "",
        "| fate (current tests) | mutants | mean s per mutant (in its worker) |",
        "|---|---|---|",
    ]
    for fate in FATES:
        sel = [o for o in outcomes if o.after == fate]
        lines.append(f"| {fate} | {len(sel)} | {sum(o.seconds for o in sel) / max(len(sel), 1):.2f} |")
    lines += [
        "",
        "`killed`: a behaviour test failed (or the test process crashed); `timeout`: no answer in "
        f"{args.timeout:g} s (counted as killed); `export`: `codegen.export` fails on the mutated project "
        "(it cannot ship its C); `incompetent`: the mutated module does not import.",
        "",
        "| tests | killed | killed at export | survived | of them equivalent "
        "| score: killed / (exported - equivalent) | score: exported mutants | score: all competent |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = [("current", "after")] + (
        [] if args.no_before else [(f"before the oracle (tests at {args.before})", "before")]
    )
    for label, key in rows:
        s = scores(outcomes, key)
        lines.append(
            f"| {label} | {s['killed']} | {s['export']} | {s['survived']} | {s['equivalent']} | "
            f"{s['score_target']:.1%} | {s['score_exported']:.1%} | {s['score_all']:.1%} |"
        )
    if not args.no_before:
        lines += [
            "",
            "Before-tests deselected (they fail on the unmutated project: an API contract changed since):",
            "",
        ]
        lines += [f"- `{t}`" for t in stale] or ["- none"]
    kills = Counter(o.after_by.split("[")[0].split(" (")[0] for o in outcomes if o.after == "killed")
    lines += ["", "Killing tests (the first failure of each killed mutant):", "", "| test | mutants |", "|---|---|"]
    lines += [f"| `{t}` | {k} |" for t, k in kills.most_common()]
    lines += [
        "",
        "Survivors (current tests):",
        "",
        "| mutant | default C changed | C the tests built changed | diff | why it survives |",
        "|---|---|---|---|---|",
    ]
    for o in outcomes:
        if o.after == "survived":
            why = EQUIVALENT.get(o.mutant, "**not explained**")
            lines.append(f"| {o.mutant} | {o.c_changed} | {not o.c_same} | `{_cell(o.diff)}` | {why} |")
    if not args.no_before:
        lines += [
            "",
            "Killed now but not before (the new tests' kills):",
            "",
            "| mutant | killed by | diff |",
            "|---|---|---|",
        ]
        for o in outcomes:
            if o.after in ("killed", "timeout") and o.before in ("survived", "not run"):
                lines.append(f"| {o.mutant} | {o.after_by} | `{_cell(o.diff)}` |")
    lines += ["", "Incompetent mutants:", "", "| mutant | why | diff |", "|---|---|---|"]
    lines += [f"| {o.mutant} | {o.after_by} | `{_cell(o.diff)}` |" for o in outcomes if o.after == "incompetent"]
    return "\n".join(lines) + "\n"
