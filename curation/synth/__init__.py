"""Procedural synthetic scenes for trying the whole pipeline without real data (``maction synth``).

Each scene is a first-person robot camera view of a walkway or corridor drawn from known geometry, so its
protocol answer — judgements, ranking, scene attributes and both conversation texts — is computed, not guessed.
"""

from curation.synth.writer import SynthOptionError, SynthSummary, synthesize

__all__ = ["SynthOptionError", "SynthSummary", "synthesize"]
