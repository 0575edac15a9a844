"""The comparisons' Note column appears only when a comparison has a note."""

from pathlib import Path

import pandas as pd

from darepro.analysis.experiments import load_analysis_config
from darepro.analysis.table_text import comparisons_markdown

ROOT = Path(__file__).resolve().parent.parent


def _committed():
    c = pd.read_csv(ROOT / "results" / "tables" / "comparisons.csv", keep_default_na=False)
    for col in ("mean_diff_m", "std_diff_m", "ci_low_m", "ci_high_m", "wilcoxon_p"):
        c[col] = c[col].astype(float)
    return c, load_analysis_config(ROOT / "workflow" / "config.yaml")


def test_no_note_no_column():
    c, cfg = _committed()
    assert not c["note"].any()
    md = comparisons_markdown(c, cfg)
    assert "| Note |" not in md
    assert md.splitlines()[2].endswith("| Wilcoxon p |")


def test_a_note_brings_the_column():
    c, cfg = _committed()
    c.loc[0, "note"] = "1 of 10 starts unfinished"
    md = comparisons_markdown(c, cfg)
    assert "| Note |" in md and "| 1 of 10 starts unfinished |" in md
