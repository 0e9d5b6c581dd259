"""The ledger: evaluates the catalogue's claims on the book's ensembles at any :class:`~fpulib.claims.Thresholds`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from .._validate import check_bool
from ..ensembles.ensemble import EnsembleResult, Setting
from ..ensembles.paper import BOOK_DRAWS, paper_ensemble
from ..ensembles.recurrence import WEAK_THRESHOLD, WINDOW
from ..ensembles.store import cached_arrays
from .catalogue import (
    CLAIMS,
)
from .claim import (
    CHAPTERS,
    Claim,
    Evaluation,
)
from .rules import VERDICTS
from .thresholds import (
    SECOND_SEED,
    SENSITIVITY_RECURRENCES,
    Thresholds,
    grid_thresholds,
    remeasured,
)

__all__ = [
    "Ledger",
    "headline",
]


def headline(evaluations) -> dict:
    """The ledger's headline: the verdict counts of the paper's claims only (:attr:`Claim.paper`), and the ids of
    the hypotheses the book adds, which it leaves out.  Returns ``{"claims": n, "agrees": n, "partly": n,
    "disagrees": n, "hypotheses": [ids]}``."""
    evaluations = list(evaluations)
    paper = [e for e in evaluations if e.claim.paper]
    out = {"claims": len(paper)} | {v: sum(e.verdict == v for e in paper) for v in VERDICTS}
    out["hypotheses"] = [e.claim.id for e in evaluations if not e.claim.paper]
    return out


class Ledger:
    """Evaluate claims on the book's ensembles at any :class:`Thresholds`.

    ``loader(setting) -> EnsembleResult`` defaults to :func:`fpulib.ensembles.paper.paper_ensemble` (the
    cache the chapters fill); tests pass their own.  With the default loader, R re-measured in
    another window goes through :func:`fpulib.ensembles.store.cached_arrays` (``cache=True``), so a rebuild
    costs no re-measurement; a threshold-only change just re-classifies the stored R.  Everything
    is also kept in memory, so a slider that revisits a threshold costs nothing.

    ``replicate_loader(setting) -> EnsembleResult`` loads the second seed's ensemble of a setting for the claims
    marked :attr:`Claim.replicate`; with the default loader it is the book's draws at
    :data:`~fpulib.claims.thresholds.SECOND_SEED` through the results cache, with another loader it defaults to
    none (no replication).
    """

    def __init__(self, claims=CLAIMS, loader=None, *, cache: bool | None = None, replicate_loader=None):
        self.claims = tuple(claims)
        if not self.claims or not all(isinstance(c, Claim) for c in self.claims):
            raise ValueError("claims must be a non-empty sequence of fpulib.claims.Claim")
        if cache is None:
            cache = loader is None
        if loader is None:
            loader = paper_ensemble
            if replicate_loader is None:

                def replicate_loader(setting):
                    from ..ensembles.cache import cached_ensemble

                    return cached_ensemble(setting, BOOK_DRAWS, SECOND_SEED, progress=False)

        self._loader = loader
        self._replicate_loader = replicate_loader
        self._cache = bool(cache)
        self._raw: dict[Setting, EnsembleResult] = {}
        self._windowed: dict[tuple[Setting, float], EnsembleResult] = {}
        self._measured: dict[tuple[Setting, Thresholds], EnsembleResult] = {}
        self._evidence: dict[tuple[str, Callable], object] = {}

    def subset(self, claim_ids) -> Ledger:
        """A ledger of the claims ``claim_ids`` (in that order) sharing this one's loader and memory."""
        sub = Ledger(
            [self.claim(i) for i in claim_ids], self._loader, cache=self._cache, replicate_loader=self._replicate_loader
        )
        sub._raw, sub._windowed, sub._measured, sub._evidence = (
            self._raw,
            self._windowed,
            self._measured,
            self._evidence,
        )
        return sub

    def chapter(self, chapter: str) -> list[Claim]:
        """The claims whose verdicts chapter ``chapter`` ("02" … "09") shows, in ledger order."""
        if chapter not in CHAPTERS:
            raise ValueError(f"chapter must be one of {CHAPTERS}, got {chapter!r}")
        return [c for c in self.claims if c.chapter == chapter]

    def _at_window(self, setting: Setting, window: float, replica: bool = False) -> EnsembleResult:
        if (setting, replica) not in self._raw:
            self._raw[setting, replica] = (self._replicate_loader if replica else self._loader)(setting)
        raw = self._raw[setting, replica]
        if window == raw.window:
            return raw
        key = (setting, window, replica)
        if key not in self._windowed:
            if self._cache:

                def compute():
                    e = remeasured(raw, Thresholds(window=window))
                    return {"R": e.R, "t_peak": e.t_peak, "depth": e.depth, "labels": e.labels.astype("U16")}

                params = {"setting": setting.as_dict(), "draws": raw.draws, "seed": raw.seed, "window": window}
                arr = cached_arrays(
                    "claims_window", params, compute, modules=("claims/thresholds.py", "ensembles/paper.py"), blas=False
                )
                ens = replace(
                    raw,
                    R=arr["R"],
                    t_peak=arr["t_peak"],
                    depth=arr["depth"],
                    labels=arr["labels"].astype(str),
                    window=window,
                )
            else:
                ens = remeasured(raw, Thresholds(window=window))
            self._windowed[key] = ens
        return self._windowed[key]

    def _by_initial(self, setting: Setting, thresholds: Thresholds) -> EnsembleResult:
        """The ensemble of ``setting`` at ``thresholds`` with R measured as R₀, the share of E(0) (not of the
        current harmonic energy): :meth:`~fpulib.ensembles.ensemble.EnsembleResult.remeasure` ``(relative_to=
        "initial")``."""
        key = (setting, thresholds, "R0")
        if key not in self._measured:
            raw = self._at_window(setting, thresholds.window)
            options = {"window": thresholds.window, "recurrence": thresholds.recurrence, "weak": thresholds.weak}

            def compute():
                R, t_peak, depth, labels = raw.remeasure(relative_to="initial", **options)
                return {"R": R, "t_peak": t_peak, "depth": depth, "labels": labels.astype("U16")}

            if self._cache:
                params = {"setting": setting.as_dict(), "draws": raw.draws, "seed": raw.seed, **options}
                arr = cached_arrays(
                    "claims_initial",
                    params,
                    compute,
                    modules=("claims/thresholds.py", "ensembles/paper.py"),
                    blas=False,
                )
            else:
                arr = compute()
            self._measured[key] = replace(
                raw, R=arr["R"], t_peak=arr["t_peak"], depth=arr["depth"], labels=arr["labels"].astype(str)
            )
        return self._measured[key]

    def claim(self, claim_id: str) -> Claim:
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise ValueError(f"claim_id must be one of {[c.id for c in self.claims]}, got {claim_id!r}")

    @property
    def settings(self) -> list[Setting]:
        """Every distinct setting the claims rest on, in order of first use."""
        return list(dict.fromkeys(s for c in self.claims for _, s in c.settings))

    def ensemble(
        self, setting: Setting, thresholds: Thresholds | None = None, *, replica: bool = False
    ) -> EnsembleResult:
        """The ensemble of ``setting`` measured at ``thresholds`` (default: the book's); ``replica``: the second seed's."""
        thresholds = Thresholds() if thresholds is None else thresholds
        key = (setting, thresholds, replica)
        if key not in self._measured:
            self._measured[key] = remeasured(self._at_window(setting, thresholds.window, replica), thresholds)
        return self._measured[key]

    def ensembles(
        self, claim: Claim, thresholds: Thresholds | None = None, *, replica: bool = False
    ) -> dict[str, EnsembleResult]:
        return {k: self.ensemble(s, thresholds, replica=replica) for k, s in claim.settings}

    def evidence(self, claim: Claim) -> dict[str, object]:
        """The claim's evidence by name, each ``loader()`` called once per ledger (thresholds do not apply)."""
        out = {}
        for name, loader in claim.evidence:
            if (name, loader) not in self._evidence:
                self._evidence[name, loader] = loader()
            out[name] = self._evidence[name, loader]
        return out

    def evaluate(
        self,
        claim: Claim | str,
        thresholds: Thresholds | None = None,
        *,
        replicate: bool = True,
        by_initial: bool = False,
        **fields,
    ) -> Evaluation:
        """One claim's statistic and verdict; ``fields`` (recurrence, weak, window) build the :class:`Thresholds`.

        ``replicate``: for a claim marked :attr:`Claim.replicate`, also evaluate it on the second seed's ensembles
        (when the ledger has a ``replicate_loader``) and give its statistic and verdict as ``replication``.
        ``by_initial``: for a claim that rests on settings, also evaluate it with every ensemble measured by R₀ (the
        share of E(0)); where that verdict differs, give its statistic and verdict as
        ``by_initial``, so that a verdict that depends on the choice of R shows both."""
        if fields:
            if thresholds is not None:
                raise ValueError("give either thresholds or its fields, not both")
            thresholds = Thresholds(**fields)
        claim = self.claim(claim) if isinstance(claim, str) else claim
        ev = claim.evaluate(self.ensembles(claim, thresholds) | self.evidence(claim))
        if replicate and claim.replicate and self._replicate_loader is not None:
            rep = claim.evaluate(self.ensembles(claim, thresholds, replica=True) | self.evidence(claim))
            short = rep.values.get("short", rep.text)
            ev = replace(ev, replication=f"seed {SECOND_SEED}: {short} ({rep.verdict})")
        if by_initial and claim.settings:
            th = Thresholds() if thresholds is None else thresholds
            ens = {k: self._by_initial(s, th) for k, s in claim.settings}
            other = claim.evaluate(ens | self.evidence(claim))
            if other.verdict != ev.verdict:
                short = other.values.get("short", other.text)
                ev = replace(ev, by_initial=f"by $R_0$ (share of E(0)): {short} ({other.verdict})")
        return ev

    def evaluate_all(
        self,
        thresholds: Thresholds | None = None,
        *,
        replicate: bool = True,
        dependence: bool = False,
        by_initial: bool | None = None,
        **fields,
    ) -> list[Evaluation]:
        """Every claim's :meth:`evaluate`; ``dependence``: with its :meth:`dependence` on the sensitivity grid;
        ``by_initial`` (default: as ``dependence``, so that the ledger shows both kinds of dependence): with its
        statistic by R₀ where that verdict differs (:meth:`evaluate`)."""
        if fields:
            if thresholds is not None:
                raise ValueError("give either thresholds or its fields, not both")
            thresholds = Thresholds(**fields)
        by_initial = dependence if by_initial is None else check_bool("by_initial", by_initial)
        out = [self.evaluate(c, thresholds, replicate=replicate, by_initial=by_initial) for c in self.claims]
        if dependence:
            out = [replace(e, dependence=self.dependence(e.claim)) for e in out]
        return out

    def dependence(self, claim: Claim | str, recurrences=SENSITIVITY_RECURRENCES, window: float = WINDOW) -> str:
        """How a claim's verdict moves with the recurrence threshold on ``recurrences`` (:func:`grid_thresholds`):
        ``""`` if it does not, else ``"threshold-dependent: agrees at R ≥ 0.5, disagrees at R ≥ 0.6–0.9"``."""
        claim = self.claim(claim) if isinstance(claim, str) else claim
        verdicts = [self.evaluate(claim, grid_thresholds(r, window), replicate=False).verdict for r in recurrences]
        if len(set(verdicts)) < 2:
            return ""
        runs = []  # [verdict, first threshold, last threshold]
        for r, v in zip(recurrences, verdicts, strict=True):
            if runs and runs[-1][0] == v:
                runs[-1][2] = r
            else:
                runs.append([v, r, r])
        return "threshold-dependent: " + ", ".join(
            f"{v} at R ≥ {a:g}" if a == b else f"{v} at R ≥ {a:g}–{b:g}" for v, a, b in runs
        )

    def verdict(self, claim_id: str) -> str:
        """The verdict of one claim at the book's thresholds (for prose: ``glue(f"{id}_verdict", ...)``)."""
        return self.evaluate(claim_id).verdict

    def sensitivity(
        self, recurrences=SENSITIVITY_RECURRENCES, windows=(0.15, 0.25, 0.35), weak: float = WEAK_THRESHOLD
    ):
        """Verdict of every claim on the grid ``recurrences × windows`` (:func:`grid_thresholds`: a recurrence
        threshold at or below ``weak`` moves the weak one 0.1 below it).

        Returns ``(columns, verdicts)``: ``columns`` the :class:`Thresholds` (windows vary fastest),
        ``verdicts`` a ``(claims, columns)`` array of verdict strings.
        """
        columns = [grid_thresholds(r, w, weak) for r in recurrences for w in windows]
        if not columns:
            raise ValueError("recurrences and windows must each give at least one value")
        verdicts = np.array([[e.verdict for e in self.evaluate_all(t, replicate=False)] for t in columns], dtype="U9").T
        return columns, verdicts
