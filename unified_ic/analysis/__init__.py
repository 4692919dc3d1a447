"""Stability analysis of the switched impedance/admittance system (Section III-C)."""

from unified_ic.analysis.borders import StabilityBorders, stability_borders
from unified_ic.analysis.hybrid_system import LinearHybridSystem
from unified_ic.analysis.period_maps import sampled_stability_map
from unified_ic.analysis.sampled_system import SampledHybridSystem
from unified_ic.analysis.stability_map import (
    StabilityMap,
    monodromy_batch,
    spectral_radius_batch,
    stability_map,
)

__all__ = [
    "LinearHybridSystem",
    "SampledHybridSystem",
    "StabilityBorders",
    "StabilityMap",
    "monodromy_batch",
    "sampled_stability_map",
    "spectral_radius_batch",
    "stability_borders",
    "stability_map",
]
