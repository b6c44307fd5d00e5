"""What every claim shares: the verdicts, the registry of claims (``claim``) and the helpers that
read a replay's points (measured metrics, parameters, groups)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REPRODUCED, PARTLY, NOT, NA = "reproduced", "partly", "not reproduced", "n/a"


@dataclass(frozen=True)
class Verdict:
    """One claim's outcome.

    Attributes:
        id: claim id.  text: the paper's claim.  verdict: REPRODUCED, PARTLY, NOT or NA (the evidence
            cannot test the claim; the evidence says why).
        evidence: what the replay measured, in words and numbers.  source: where the paper says it.
    """
    id: str
    text: str
    verdict: str
    evidence: str
    source: str


CLAIMS = {}


def claim(cid, text, source, needs):
    def deco(fn):
        CLAIMS[cid] = (text, source, tuple(needs), fn)
        return fn
    return deco


def score(n_ok, n):
    return REPRODUCED if n_ok == n else (PARTLY if n_ok > 0 else NOT)


def points_of(results, name):
    return results[name]["points"]


def metric(points, key, side="measured"):
    return np.array([np.nan if p[side][key] is None else p[side][key] for p in points], dtype=float)


def param(points, key):
    return np.array([p["params"][key] for p in points], dtype=float)


def groups(points, keys):
    out = {}
    for p in points:
        out.setdefault(tuple(p["params"][k] for k in keys), []).append(p)
    return out


def fmt(xs, nd=3):
    return ", ".join(f"{x:.{nd}g}" for x in xs)


def evaluate(results: dict, ids) -> list:
    """Verdicts for the claim ids whose experiments are in ``results`` (in the given order, unique)."""
    out, seen = [], set()
    for cid in ids:
        if cid in seen or cid not in CLAIMS:
            continue
        seen.add(cid)
        text, source, needs, fn = CLAIMS[cid]
        if not all(n in results for n in needs):
            continue
        verdict, evidence = fn(results)
        out.append(Verdict(id=cid, text=text, verdict=verdict, evidence=evidence, source=source))
    return out
