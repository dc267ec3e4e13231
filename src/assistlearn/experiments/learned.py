"""What a study learned, as its report needs it: the CART, its cross-validation, and every
personalization run (the paper learner's main run and the variants beside it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..lfd import CARTPolicy
from ..lfd.evaluation import CVReport
from .personalization import PersonalizationResult
from .records import Curve, CurveKey, PersonalizationRecord, curves_to_dict
from .summary import Speedup, SummaryRow, speedups_to_dict


@dataclass(frozen=True)
class VariantRun:
    """One personalization run of a study beside the main one (LfD+RL and RL-only)."""

    personalization: list[PersonalizationRecord]
    """Its records, one per (method, user, compliance)."""
    summary: list[SummaryRow]
    """One row per (method, compliance) (:func:`~.summary.summarize`)."""
    speedup: dict[float, Speedup]
    """RL-only's convergence over LfD+RL's per compliance (:func:`~.summary.speedups`)."""
    curves: dict[CurveKey, Curve]
    """Mean returns and steps per episode (written to ``curves.json``, not ``results.json``)."""
    name: str | None = None
    """The learner's name where the variant is named by its learner (the headline)."""

    def to_dict(self) -> dict[str, Any]:
        """Its entry of ``results.json``: everything but the curves."""
        named = {} if self.name is None else {"name": self.name}
        return {**named, "personalization": [r.to_dict() for r in self.personalization],
                "summary": [s.to_dict() for s in self.summary], "speedup": speedups_to_dict(self.speedup)}


@dataclass(frozen=True)
class Learned:
    """The learning stages' output: what ``results.json``, ``curves.json`` and the report are made from."""

    results: dict[str, Any]
    """The record of ``results.json`` so far; its keys are an interface (figures and the report read them)."""
    main: PersonalizationResult
    """The paper learner's run on the repository's labeled behaviors."""
    policy: CARTPolicy
    """The CART fitted on every usable demonstration."""
    cv: CVReport
    """Its 10-fold cross-validation."""
    variants: dict[str, VariantRun]
    """The runs beside the main one, by their key in ``results.json``."""

    @property
    def variant_curves(self) -> dict[str, dict]:
        """Each variant's curves, by its key, as ``curves.json``'s ``variants`` holds them."""
        return {key: curves_to_dict(run.curves) for key, run in self.variants.items()}
