"""The paper's 1-DoF case study (Section IV): parameters, runs, stability and figures.

Figures live in :mod:`unified_ic.casestudy.figures` (imports matplotlib).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from unified_ic._lazy import lazy_attributes

if TYPE_CHECKING:
    from unified_ic.casestudy.controllers import build_controller
    from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
    from unified_ic.casestudy.profiles import ENVIRONMENTS, varying_stiffness
    from unified_ic.casestudy.runs import (
        CaseStudyRun,
        build_plant,
        ideal_response,
        run_step_response,
    )
    from unified_ic.casestudy.stability import (
        PAPER_TRIPLE,
        analysed_system,
        case_study_borders,
        case_study_map,
        case_study_system,
        sampled_case_study_system,
        time_domain_decay,
    )

# Imported on first use: the command line reads the parameters without loading the runs'
# controllers and SciPy.
_LAZY = {
    "NOMINAL": "unified_ic.casestudy.parameters",
    "CaseStudyParameters": "unified_ic.casestudy.parameters",
    "ENVIRONMENTS": "unified_ic.casestudy.profiles",
    "varying_stiffness": "unified_ic.casestudy.profiles",
    "CaseStudyRun": "unified_ic.casestudy.runs",
    "build_controller": "unified_ic.casestudy.controllers",
    "build_plant": "unified_ic.casestudy.runs",
    "ideal_response": "unified_ic.casestudy.runs",
    "run_step_response": "unified_ic.casestudy.runs",
    "PAPER_TRIPLE": "unified_ic.casestudy.stability",
    "analysed_system": "unified_ic.casestudy.stability",
    "case_study_borders": "unified_ic.casestudy.stability",
    "case_study_map": "unified_ic.casestudy.stability",
    "case_study_system": "unified_ic.casestudy.stability",
    "sampled_case_study_system": "unified_ic.casestudy.stability",
    "time_domain_decay": "unified_ic.casestudy.stability",
}

__all__ = [
    "ENVIRONMENTS",
    "NOMINAL",
    "PAPER_TRIPLE",
    "CaseStudyParameters",
    "CaseStudyRun",
    "analysed_system",
    "build_controller",
    "build_plant",
    "case_study_borders",
    "case_study_map",
    "case_study_system",
    "ideal_response",
    "run_step_response",
    "sampled_case_study_system",
    "time_domain_decay",
    "varying_stiffness",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
