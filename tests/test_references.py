"""validation/references/REFERENCES.md against the files beside it and the analytic solutions it quotes."""
import re
from pathlib import Path

import numpy as np
import pytest

from validation import analytic, references

NOTES = Path(references.__file__).resolve().parent / "references" / "REFERENCES.md"


def test_every_data_file_the_notes_name_is_here_or_said_not_to_be():
    """The notes listed martin_moyce_front_pysph_fig3.csv and poiseuille_morris1997_series.csv among "Files:"
    beside them; neither was in experimental/ (the shared notes have them, the copy did not)."""
    text = NOTES.read_text()
    away = re.search(r"Not copied here.*?(?=\n- |\n\n)", text, re.S)
    away = set(re.findall(r"`([\w.]+\.csv)`", away.group(0))) if away else set()
    named = set(re.findall(r"`(?:experimental/)?([\w.]+\.csv)`", text)) - away
    here = {p.name for p in references.EXPERIMENTAL.glob("*.csv")}
    assert named - here == set()
    assert away & here == set()


def test_the_notes_couette_mid_channel_figures_are_the_series():
    """[D] u(L/2, t)/v0 at Morris et al.'s times and steady, as the notes quote them (the line had lost its
    words: a bare "0.018, 0.096, 0.290, 0.431, 0.500.")."""
    m = re.search(r"Couette mid-channel speed u\(L/2, t\)/v0 at those times and steady: ([\d., ]+)", NOTES.read_text())
    quoted = [float(v) for v in m.group(1).rstrip(". ").split(",")]
    L, nu, u0 = 1e-3, 1e-6, 2.5e-5
    got = [analytic.couette_u([L / 2], t, u0, nu, L)[0] / u0 for t in (0.0225, 0.045, 0.1125, 0.225, np.inf)]
    assert got == pytest.approx(quoted, abs=6e-4)
