"""``darepro study-report``: the map study's tables, figures and ``STUDY.md``.

Reads the study's config (``config.yaml`` in the study directory, written by the
workflow), every episode's ``result.json`` and every map's ``info.json`` it names, and
writes under ``--out``: ``tables/episodes.csv``, ``maps.csv``, ``map_info.csv``,
``ratios.csv``, ``connectivity.csv``; ``figures/ratios.{png,pdf}``,
``figures/connectivity.{png,pdf}``; ``STUDY.md`` (darepro.analysis.study_report).
With ``--cost``, instead writes the study's throughput from its jobs' cost files
(``cost.csv``, ``cost.md``; darepro.analysis.study_cost).
"""

from __future__ import annotations

import argparse
from pathlib import Path

REPORT_FILES = (
    "design.yaml",
    *(f"tables/{t}.csv" for t in ("episodes", "maps", "map_info", "ratios", "connectivity")),
    *(f"figures/{f}.{s}" for f in ("ratios", "connectivity") for s in ("png", "pdf")),
    "STUDY.md",
)
"""What ``study-report`` writes under ``--out`` (without ``--cost``)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study-report`` subcommand."""
    p = sub.add_parser(
        "study-report",
        help="tables, figures and STUDY.md of the map study (workflow/rules/study.smk)",
        description="Write the map study's tables, figures and STUDY.md from its results.",
    )
    p.add_argument("--config", required=True, type=Path, help="the study's config.yaml")
    p.add_argument(
        "--study-dir", required=True, type=Path, help="the study directory (RESULTS/study)"
    )
    p.add_argument("--out", required=True, type=Path, help="directory receiving the outputs")
    p.add_argument(
        "--cost",
        action="store_true",
        help="write the throughput tables cost.csv and cost.md instead (from jobs/*.json)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Read, compute, write."""
    from darepro.analysis import study as st
    from darepro.analysis.study_cost import cost_markdown, cost_table
    from darepro.analysis.study_figures import write_figures
    from darepro.analysis.study_report import study_markdown
    from darepro.analysis.table_text import frame_csv
    from darepro.experiments import DA
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_text_atomic

    study, samples, seed = st.read_study_config(args.config)
    out = Path(args.out)
    names = ["cost.csv", "cost.md"] if args.cost else [*REPORT_FILES]
    check_outputs([Output("--out", out / n) for n in names], [args.config])
    if args.cost:
        cost = cost_table(args.study_dir, study)
        write_text_atomic(out / "cost.csv", frame_csv(cost))
        write_text_atomic(out / "cost.md", cost_markdown(cost, study))
        print(f"wrote {out / 'cost.csv'}, {out / 'cost.md'}")
        return 0
    episodes = st.episodes_table(args.study_dir, study)
    info = st.map_info_table(args.study_dir, study)
    maps = st.maps_table(episodes, study)
    ratios = st.ratios_table(maps, study, samples, seed)
    conn = st.connectivity_table(maps, info, study, samples, seed)
    tables = {
        "episodes": episodes,
        "maps": maps,
        "map_info": info,
        "ratios": ratios,
        "connectivity": conn,
    }
    for name, frame in tables.items():
        write_text_atomic(out / "tables" / f"{name}.csv", frame_csv(frame))
    # the design beside the report it produced (config.yaml itself is not committed)
    write_text_atomic(out / "design.yaml", Path(args.config).read_text(encoding="utf-8"))
    # the report is written from the tables as read back, as a test regenerates it
    ratios = st.read_table(out / "tables" / "ratios.csv")
    conn = st.read_table(out / "tables" / "connectivity.csv")
    figures = write_figures(out / "figures", maps, info, ratios, conn, study, DA)
    write_text_atomic(out / "STUDY.md", study_markdown(study, ratios, conn, samples, seed))
    print(
        f"{len(episodes)} episodes on {len(info)} maps -> {out / 'tables'}, "
        f"{', '.join(str(f) for f in figures)}, {out / 'STUDY.md'}"
    )
    return 0
