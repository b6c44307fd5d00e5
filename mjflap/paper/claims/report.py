"""The verdicts as text: report.md's claims, conclusions and timings, and the comparison of two
replays' verdicts claim by claim."""
from __future__ import annotations

from mjflap.paper.claims.base import NA, NOT, PARTLY, REPRODUCED


def compare_verdicts(mine: list, other: list) -> list:
    """Claim by claim, this replay's verdict beside another replay's (summary.json ``claims`` lists).

    Returns [{id, verdict, other_verdict (None where the other replay has no such claim), differs,
    evidence, other_evidence}], in this replay's order."""
    theirs = {c["id"]: c for c in other}
    rows = []
    for c in mine:
        o = theirs.get(c["id"])
        rows.append({"id": c["id"], "verdict": c["verdict"], "other_verdict": None if o is None else o["verdict"],
                     "differs": o is None or o["verdict"] != c["verdict"], "evidence": c["evidence"],
                     "other_evidence": None if o is None else o["evidence"]})
    return rows


def comparison_markdown(rows: list, label: str, other_label: str) -> str:
    """report.md's section of ``compare_verdicts``: the claims whose verdict differs, with both evidences."""
    differ = [r for r in rows if r["differs"]]
    lines = [f"## Against {other_label}", "",
             f"{len(differ)} of {len(rows)} verdicts differ between {label} and {other_label}"
             + (":" if differ else "."), ""]
    for r in differ:
        lines += [f"- `{r['id']}`: **{r['verdict']}** here, **{r['other_verdict'] or 'absent'}** there",
                  f"  - here: {r['evidence']}"]
        if r["other_evidence"] is not None:
            lines.append(f"  - there: {r['other_evidence']}")
    lines.append("")
    return "\n".join(lines)


def report_markdown(verdicts, exps, timings, physics, model, quick) -> str:
    """report.md: every claim with its evidence and verdict, then the time each experiment took."""
    lines = ["# mjflap replay: the paper's claims against the virtual flapper", "",
             f"Physics (the rig's air): `{physics}`; analysis model: `{model}`" + ("; quick mode (coarse grids, "
             "few beats: a regression check, not the replay)" if quick else "") + ".", "",
             "Verdicts are computed from this replay's tables (`summary.json` holds the same).", ""]
    counts = {v: sum(x.verdict == v for x in verdicts) for v in (REPRODUCED, PARTLY, NOT, NA)}
    lines += [f"**{counts[REPRODUCED]} reproduced, {counts[PARTLY]} partly, {counts[NOT]} not reproduced** "
              f"out of {len(verdicts)} claims" + (f"; {counts[NA]} n/a (the evidence cannot test them: see each)"
                                                 if counts[NA] else "") + ".", ""]
    by_id = {v.id: v for v in verdicts}
    for exp in exps:
        mine = [by_id[c] for c in exp.claims if c in by_id and not c.startswith("conclusion-")]
        if not mine:
            continue
        lines += [f"## {exp.title} (Sec. {exp.section})", "", exp.description, ""]
        for v in mine:
            lines += [f"- **{v.verdict}**: {v.text} ({v.source})", f"  - {v.evidence}"]
        lines.append("")
    concl = sorted((v for v in verdicts if v.id.startswith("conclusion-")), key=lambda v: int(v.id.split("-")[1]))
    if concl:
        lines += ["## Conclusions of Sec. VI", ""]
        for v in concl:
            lines += [f"- **{v.verdict}**: ({v.id.split('-')[1]}) {v.text}", f"  - {v.evidence}"]
        lines.append("")
    lines += ["## Time per experiment", "", "| experiment | wall time, s |", "| --- | --- |"]
    lines += [f"| {k} | {v:.1f} |" for k, v in timings.items()]
    lines += [f"| total | {sum(timings.values()):.1f} |", ""]
    return "\n".join(lines)
