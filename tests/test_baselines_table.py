"""The baselines table and the open question "is DA shorter than TSP?" on a synthetic run."""

import copy

import pandas as pd

from darepro.analysis.claims import Run, open_questions_markdown
from darepro.analysis.episodes import episode_row
from darepro.analysis.experiments import analysis_config
from darepro.analysis.paper import load_paper_values
from darepro.analysis.table_text import baselines_latex, baselines_markdown
from darepro.analysis.tables import baselines
from test_analysis_synthetic import CONFIG, doc

D_T = {"nf": [1000.0, 1010.0, 990.0], "da": [900.0, 905.0, 880.0], "tsp": [950.0, 940.0, 930.0]}


def _run(planners, d_t=D_T):
    docs = []
    for planner, values in d_t.items():
        for k, d in enumerate(values):
            x = doc("maze", "nf" if planner == "tsp" else planner, k, d)
            x["config"]["planner"]["name"] = planner
            if planner == "nf":
                x["config"]["prediction"]["c_p_cells"] = "inf"
            docs.append(x)
    frame = pd.DataFrame([episode_row(x, f"r{i}.json") for i, x in enumerate(docs)])
    config = copy.deepcopy(CONFIG)
    config["starts"] = 3
    config["baselines"] = {"envs": ["maze"], "planners": planners}
    return Run(frame, analysis_config(config, "t.yaml"), load_paper_values())


def test_the_baselines_table_pairs_every_planner_with_nf():
    run = _run(["nf", "da", "tsp"])
    t = baselines(run.frame, run.cfg, run.paper)
    assert list(t["label"]) == ["NF", "DA (c_p=inf)", "TSP"]
    tsp = t[t["method"] == "tsp"].iloc[0]
    assert tsp["delta_nf_mean_m"] == (950 + 940 + 930 - 3000) / 3
    assert tsp["n_paired"] == 3
    md = baselines_markdown(t, run.cfg)
    assert md.startswith("**Baselines.**") and "| TSP " in md
    assert "Frontier TSP" in baselines_latex(t, run.cfg)  # the spec's title


def test_da_shorter_than_tsp_is_reported_not_asserted():
    text = "\n".join(open_questions_markdown(_run(["nf", "da", "tsp"])))
    assert "| `da_shorter_than_tsp` |" in text and "| yes |" in text
    assert "DA − TSP = -45.0 m (n = 3" in text
    longer = {**D_T, "da": [990.0, 995.0, 990.0], "tsp": [900.0, 905.0, 880.0]}
    assert "| no |" in "\n".join(open_questions_markdown(_run(["nf", "da", "tsp"], longer)))
    absent = "\n".join(open_questions_markdown(_run(["nf", "da"], {"nf": D_T["nf"]})))
    assert "not in this run" in absent
