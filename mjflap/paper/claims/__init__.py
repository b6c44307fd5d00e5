"""The paper's claims, checked against a replay's results: each a small function that computes
its evidence from the tables and returns a verdict (reproduced / partly / not reproduced, or n/a
with the reason where the evidence could not fail: e.g. the rig's air is the analysis model itself).

The experiment files list which claims they provide evidence for; a claim whose experiments did
not run is left out. Measured metrics (the simulated sensor) are the evidence, as the lab's
were; the analysis model's numbers appear only where the paper compares against the model.
"""
from mjflap.paper.claims import analyses, sweeps  # noqa: F401 - each registers its claims
from mjflap.paper.claims.base import CLAIMS, NA, NOT, PARTLY, REPRODUCED, Verdict, evaluate
from mjflap.paper.claims.report import compare_verdicts, comparison_markdown, report_markdown

__all__ = ["CLAIMS", "NA", "NOT", "PARTLY", "REPRODUCED", "Verdict", "compare_verdicts", "comparison_markdown",
           "evaluate", "report_markdown"]
