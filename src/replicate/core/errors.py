"""The package's typed exceptions (standard library only).

Every exception the package raises on purpose is defined here, each subclassing the builtin
whose meaning it narrows (as python-control's ``control/exception.py`` does):

* :class:`ConfigError` (``ValueError``) - a bad configuration or input value; the message
  names the key, the value and the rule it breaks;
* :class:`SynthesisError` (``RuntimeError``) - solver trouble (infeasible, inaccurate, not
  converged): a synthesis could not produce a trustworthy gain;
* :class:`LMIInaccurateError` (``SynthesisError``) - the solver returned
  ``optimal_inaccurate`` and the certificate fails its check.

Examples
--------
>>> str(ConfigError("simulation.Ts", -1, "Ts > 0"))
"config key 'simulation.Ts' = -1: rule 'Ts > 0'"
>>> str(ConfigError("markov.transition", 0.9, "each row sums to 1", where="row 2"))
"config key 'markov.transition' row 2 = 0.9: rule 'each row sums to 1'"
"""

from __future__ import annotations

__all__ = ["ConfigError", "SynthesisError", "LMIInaccurateError"]


class ConfigError(ValueError):
    """A configuration value breaks a rule: the message names key, value and rule.

    Parameters
    ----------
    key : str
        Dotted configuration key (``quasi_lpv.AAA.box_deg[1]``).
    value : object
        The offending value.
    rule : str
        The rule it breaks.
    why : str, optional
        Extra detail, appended in parentheses.
    where : str, optional
        Position inside the value (``row 2``, ``row 3, column 2``).
    """

    def __init__(self, key: str, value, rule: str, why: str | None = None,
                 where: str | None = None):
        self.key, self.value, self.rule = key, value, rule
        place = f" {where}" if where else ""
        msg = f"config key {key!r}{place} = {value!r}: rule {rule!r}"
        super().__init__(f"{msg} ({why})" if why else msg)


class SynthesisError(RuntimeError):
    """A synthesis could not produce a trustworthy gain (status, gamma, settings)."""


class LMIInaccurateError(SynthesisError):
    """The solver returned ``optimal_inaccurate`` and the certificate fails the check."""
