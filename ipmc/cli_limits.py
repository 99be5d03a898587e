"""Limits of the ``ipmc`` command's input (issue 20): usage errors that never echo a long
argument in full (:class:`Parser`), and the UVLM run's estimated cost, refused above a cap
without ``--force`` (:func:`uvlm_cost_or_refuse`, the pipeline's cost model)."""

from __future__ import annotations

import argparse
import re

__all__ = ["UVLM_CAP_S", "Parser", "shorten_words", "uvlm_cost_or_refuse"]

UVLM_CAP_S = 600.0
"""Estimated CPU seconds above which ``--method uvlm`` refuses without ``--force``: ten minutes,
an interactive call's budget. The defaults are estimated at 1.64 s, 64 x 64 panels, 512 steps
and 20 cycles at 1.19e7 s (``python -c "from ipmc.study.cost import uvlm_run_seconds;
print(uvlm_run_seconds(3, 8, 32, 2, True), uvlm_run_seconds(64, 64, 512, 20, True))"``); many
runs belong in the fidelity stage, which the pipeline caps at ``execution.max_core_hours``."""


def uvlm_cost_or_refuse(settings: dict, force: bool) -> float:
    """The estimated CPU seconds of the run (:func:`ipmc.study.cost.uvlm_run_seconds`), or a
    ValueError naming the estimate, the cap and the options when it is above
    :data:`UVLM_CAP_S` and ``force`` is off."""
    # lazy: ipmc.study.cost (the config package, the designs) doubles the command's start-up
    from ipmc.study.cost import uvlm_run_seconds

    seconds = float(uvlm_run_seconds(**settings))
    if seconds > UVLM_CAP_S and not force:
        raise ValueError(
            f"this UVLM run is estimated at {seconds:.3g} CPU seconds ({seconds / 3600:.3g} h: "
            f"{settings['n_chordwise']} x {settings['n_spanwise']} panels per wing, "
            f"{settings['steps_per_cycle']} steps per cycle x {settings['n_cycles']} cycles"
            + (", time extrapolation" if settings["time_extrapolation"] else "")
            + f"), above the cap of {UVLM_CAP_S:g} s: coarsen --n-chordwise, --n-spanwise, "
            "--steps-per-cycle or --n-cycles, or add --force"
        )
    return seconds


class Parser(argparse.ArgumentParser):
    """argparse's parser, whose usage errors never echo a long argument in full (argparse
    repeats a bad choice or an unrecognized argument whole: a 100 kB argument was printed)."""

    def error(self, message: str):
        super().error(shorten_words(message))


def shorten_words(message: str, keep: int = 40) -> str:
    """``message`` with every word (or quoted value) longer than ``2 * keep`` characters cut to
    ``keep`` and its length (``'aaaa'... (100000 characters)``)."""

    def cut(match) -> str:
        quoted, word = match.group(1), match.group(2)
        if quoted is not None:
            return f"'{quoted[:keep]}'... ({len(quoted)} characters)"
        return f"{word[:keep]}... ({len(word)} characters)"

    n = 2 * keep + 1
    return re.sub(rf"'([^'\s]{{{n},}})'|(\S{{{n},}})", cut, message)
