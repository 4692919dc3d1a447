"""The paper's 1-DoF case study (Section IV): parameters, runs, stability and figures.

Figures live in :mod:`unified_ic.casestudy.figures` (imports matplotlib).
"""

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.casestudy.profiles import ENVIRONMENTS, varying_stiffness
from unified_ic.casestudy.runs import (
    CONTROLLER_KINDS,
    CaseStudyRun,
    build_controller,
    build_plant,
    ideal_response,
    run_step_response,
)
from unified_ic.casestudy.stability import (
    PAPER_TRIPLE,
    case_study_map,
    case_study_system,
    sampled_case_study_system,
    time_domain_decay,
)

__all__ = [
    "CONTROLLER_KINDS",
    "ENVIRONMENTS",
    "NOMINAL",
    "PAPER_TRIPLE",
    "CaseStudyParameters",
    "CaseStudyRun",
    "build_controller",
    "build_plant",
    "case_study_map",
    "case_study_system",
    "ideal_response",
    "run_step_response",
    "sampled_case_study_system",
    "time_domain_decay",
    "varying_stiffness",
]
