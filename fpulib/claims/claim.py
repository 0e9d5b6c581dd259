"""One claim as data (:class:`Claim`: quote, source, inputs, statistic, verdict rule) and its :class:`Evaluation`."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from numbers import Real

from ..ensembles.ensemble import Setting
from .rules import VERDICTS

__all__ = [
    "CHAPTERS",
    "Claim",
    "Evaluation",
]


#: An upper-case name in a rule's docstring, which :attr:`Claim.rule` replaces by its value.
_CONSTANT = re.compile(r"\b[A-Z][A-Z0-9]*(?:_[A-Z0-9]+)+\b|\b[A-Z]{2,}\b")

#: The chapters whose verdict tables are views of the ledger (:func:`fpulib.viz.claims.verdict_table`).
CHAPTERS = ("01", "02", "03", "04", "05", "07", "08", "09", "10")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: its words, where they are, the evidence behind it, a statistic and a verdict rule.

    The statistic reads a mapping of named inputs: one :class:`~fpulib.ensembles.ensemble.EnsembleResult` per
    ``settings`` key (measured at the ledger's :class:`Thresholds`) and one value per ``evidence`` name,
    ``loader()`` called once per ledger (a cached fpulib computation, not re-measured at other thresholds).
    ``chapter`` is the chapter whose verdict table shows the claim (:data:`~fpulib.claims.claim.CHAPTERS`).

    ``paper`` is False for a hypothesis the book adds (an "(Implicit)" reading, or a statement of another paper):
    its ``quote`` is the paper's sentence it bears on, not a sentence that states it; the ledger's headline counts
    only the paper's claims.  ``replicate``: the :class:`~fpulib.claims.Ledger` reruns the statistic on the
    settings' ensembles of a second master seed (:data:`fpulib.claims.thresholds.SECOND_SEED`) and shows it beside
    the first.  ``basis`` says what the statistic rests on when the settings do not (draws, seed, interval kind);
    ``intervals`` names the kind of interval of a settings-based statistic.
    """

    id: str
    claim: str  # a short paraphrase for the table
    quote: str  # the paper's words, verbatim
    source: str  # section / figure
    settings: tuple[tuple[str, Setting], ...]  # (key, setting) pairs the statistic reads
    statistic: Callable[[Mapping[str, object]], dict]
    verdict: Callable[[dict], str]
    chapter: str = ""
    evidence: tuple[tuple[str, Callable[[], object]], ...] = ()
    paper: bool = True
    replicate: bool = False
    basis: str = ""
    intervals: str = "95 % Clopper–Pearson intervals"

    def __post_init__(self):
        if self.chapter not in CHAPTERS:
            raise ValueError(f"chapter of claim {self.id!r} must be one of {CHAPTERS}, got {self.chapter!r}")
        if not self.settings and not self.evidence:
            raise ValueError(f"claim {self.id!r} needs settings or evidence to rest on")
        if not self.settings and not self.basis:
            raise ValueError(f"claim {self.id!r} rests on evidence alone, so it must state its basis")
        if self.replicate and not self.settings:
            raise ValueError(f"claim {self.id!r} can be replicated only on settings")

    @property
    def inputs(self) -> list[str]:
        """The names the statistic reads — the settings' keys, then the evidence names."""
        return [k for k, _ in self.settings] + [k for k, _ in self.evidence]

    @property
    def rule(self) -> str:
        """The verdict rule in words, as the verdict function's docstring states it.

        Each named threshold it cites (an upper-case constant of the rule's module, such as
        ``SIGNIFICANCE``) is replaced by its value."""
        text = " ".join((self.verdict.__doc__ or "").split())
        text = text.replace(" (:func:`all_some_none`)", "")
        constants = self.verdict.__globals__

        def value(match: re.Match) -> str:
            v = constants.get(match.group(0))
            return f"{v:g}" if isinstance(v, Real) and not isinstance(v, bool) else match.group(0)

        return _CONSTANT.sub(value, text)

    def evaluate(self, inputs: Mapping[str, object]) -> Evaluation:
        """Statistic and verdict on given inputs (measured ensembles and evidence), keyed as in :attr:`inputs`."""
        missing = [k for k in self.inputs if k not in inputs]
        if missing:
            raise ValueError(f"inputs must contain the keys {self.inputs}; missing {missing}")
        values = self.statistic(inputs)
        verdict = self.verdict(values)
        if verdict not in VERDICTS:
            raise ValueError(f"verdict rule of claim {self.id!r} returned {verdict!r}, not one of {VERDICTS}")
        return Evaluation(self, values, values["text"], verdict, self.basis_of(inputs))

    def basis_of(self, inputs: Mapping[str, object]) -> str:
        """What the statistic rests on: the draw counts and master seeds of its ensembles and the kind of interval
        (:attr:`intervals`), then :attr:`basis`."""
        runs = sorted({(e.draws, e.seed) for k, e in inputs.items() if k in dict(self.settings)})
        parts = []
        if runs:
            draws = sorted({d for d, _ in runs})
            seeds = sorted({s for _, s in runs})
            parts.append(f"{'/'.join(map(str, draws))} draws, seed {', '.join(map(str, seeds))}; {self.intervals}")
        if self.basis:
            parts.append(self.basis)
        return "; ".join(parts)


@dataclass(frozen=True)
class Evaluation:
    """A claim's statistic (``values``, ``text``), its verdict, and what it rests on (``basis``: draws, seed,
    interval kind).  ``replication``: the statistic on the second seed's ensembles (:attr:`Claim.replicate`), or
    ``""``; ``dependence``: how the verdict moves on the sensitivity grid (:meth:`fpulib.claims.Ledger.dependence`),
    or ``""``; ``by_initial``: the statistic and verdict with R measured as R₀, the share of E(0), where that
    verdict differs (:meth:`fpulib.claims.Ledger.evaluate`), or ``""``."""

    claim: Claim
    values: dict
    text: str
    verdict: str
    basis: str = ""
    replication: str = ""
    dependence: str = ""
    by_initial: str = ""

    @property
    def detail(self) -> str:
        """How the ledger's table shows the statistic — the text and what it rests on, then the second seed's
        statistic, the statistic by R₀ and the threshold dependence, where there are any."""
        parts = [self.text + (f" ({self.basis})" if self.basis else "")]
        parts += [f"**{self.replication}**"] if self.replication else []
        parts += [f"*{self.by_initial}*"] if self.by_initial else []
        parts += [f"*{self.dependence}*"] if self.dependence else []
        return " — ".join(parts)
