"""AMT synchronizer: the sleeve engaging the clutch gear (Chen & Tian 2016), 15 modes, 48 guards.

Source: H. Chen, G. Tian, "Modeling and analysis of engaging process of automated
mechanical transmissions", Multibody Syst Dyn 37:345-369 (2016), doi:10.1007/s11044-015-9490-7:
the hybrid automaton of Fig. 10 with the invariants and guards of Tables 1-2, the impact
model of Sect. 3.3 and the dynamics of Appendix B.

Variants: ``corrected`` (the default) resolves the contradictions of the printed tables;
``as_published`` transcribes them as printed. docs/amt-synchronizer.md lists every
deviation, the parameters with their sources, the calibration and the case rules.

Parameters (name, unit): see :data:`models.amt_synchronizer.parameters.PARAMETERS`, which
gives each value with its unit, meaning and source; ``hybrid show amt_synchronizer`` prints
them.
"""
from .model import declare
from .parameters import PARAMETERS

__all__ = ["build", "VARIANTS", "PARAMETERS"]

VARIANTS = ("corrected", "as_published")


def build(variant=None):
    """The automaton of ``variant`` (``corrected`` by default, or ``as_published``)."""
    return declare(variant or "corrected").build()
