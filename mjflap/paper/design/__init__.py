"""Designing the thorax: a CMA-ES search over its parameters for the best passive hover (the
paper's future work, Sec. VI), ``mjflap design``.

Each candidate is the thorax flown to its periodic steady state and scored on that beat itself,
never on fitted kinematics. The modules, one concept each:

- ``space``: the searched parameters, their physical bounds and the scaled variable in [0, 1];
- ``candidate``: one candidate flown and scored (constraints, objective, fitness told to CMA-ES);
- ``flapper``: a beat's fitted Eq. 17-18 kinematics, and those flown on the virtual flapper;
- ``config``: the search's settings (``DesignConfig``) and search.json, which a resumed search is
  held to;
- ``search``: the CMA-ES loop, ``design()``;
- ``result``: the finished search and its files (design.json, history.csv, the folder);
- ``drawing``: its design.png (the progress bar and the recording are mjflap/present's).

The names below are the package's; each module's docstring states its contract.
"""
from mjflap.paper.design.candidate import (
    FH_TOLERANCE,
    INFEASIBLE_BASE,
    OBJECTIVE_UNITS,
    OBJECTIVES,
    THETA_F_MAX_DEG,
    W2_OVER_W1,
    CandidateRotation,
    EvaluationRecord,
    carry_over_error,
    eligible_as_best,
    evaluate_candidate,
    is_evaluation,
    objective_value,
)
from mjflap.paper.design.config import (
    BASELINE,
    CARRY_OVER_TOLERANCE,
    DESIGN_MAX_CYCLES,
    ELITIST,
    SEARCH_FILE,
    SIGMA0,
    VERIFY_WEIGHT,
    DesignConfig,
    SearchBound,
    SearchRecord,
    baseline_label,
)
from mjflap.paper.design.drawing import design_figure
from mjflap.paper.design.flapper import FIT_DELTA_T_MAX, FlapperCheck, ForceRatio, fitted_kinematics, flapper_check
from mjflap.paper.design.result import (
    EVALUATIONS,
    MARKER,
    METRIC_UNITS,
    DesignCandidate,
    DesignMetrics,
    DesignRecord,
    DesignResult,
    DesignVsOptimum,
    GapToExp4,
)
from mjflap.paper.design.search import Progress, design
from mjflap.paper.design.space import ALIASES, SEARCH_SPACE, Bound, decode, encode, parse_fix

__all__ = [
    # the search and its inputs
    "design", "DesignConfig", "Progress", "BASELINE", "SEARCH_SPACE", "Bound", "ALIASES", "parse_fix", "encode",
    "decode", "OBJECTIVES", "OBJECTIVE_UNITS", "CARRY_OVER_TOLERANCE", "VERIFY_WEIGHT", "ELITIST", "SIGMA0",
    "DESIGN_MAX_CYCLES",
    # a candidate
    "evaluate_candidate", "is_evaluation", "eligible_as_best", "objective_value", "carry_over_error",
    "W2_OVER_W1", "FH_TOLERANCE", "THETA_F_MAX_DEG", "INFEASIBLE_BASE",
    # the flapper check
    "fitted_kinematics", "flapper_check", "FIT_DELTA_T_MAX",
    # records and files
    "DesignResult", "DesignRecord", "DesignCandidate", "DesignMetrics", "DesignVsOptimum", "GapToExp4",
    "FlapperCheck", "ForceRatio", "EvaluationRecord", "CandidateRotation", "SearchRecord", "SearchBound",
    "METRIC_UNITS", "MARKER", "SEARCH_FILE", "EVALUATIONS", "baseline_label",
    # drawing
    "design_figure",
]
