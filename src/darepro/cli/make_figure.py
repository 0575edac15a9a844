"""``darepro make-figure``: Fig. 1, 2, 4 or 5 of the paper, as PNG and PDF."""

from __future__ import annotations

import argparse
from pathlib import Path

FIGURES = ("fig1", "fig2", "fig4", "fig5", "table1")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``make-figure`` subcommand."""
    p = sub.add_parser(
        "make-figure",
        help="draw Fig. 1, 2, 4 or 5, or the figure of Table I (PNG and PDF)",
        description="Draw a figure of the paper with our data and the paper's numbers where "
        "it gives them. fig1, fig4 and fig5 read an episode table (darepro aggregate; fig4 "
        "also reads the result files it names) and the workflow config; fig2 reads a state "
        "file (darepro snapshot); table1 reads Table I as make-table wrote it (--table "
        "tables/table1.csv), ours beside the paper's. The output is written as .png and .pdf.",
    )
    p.add_argument("figure", choices=FIGURES, help="which figure")
    p.add_argument("--episodes", type=Path, help="episode CSV (fig1, fig4, fig5)")
    p.add_argument("--config", type=Path, help="workflow config YAML (fig1, fig4, fig5)")
    p.add_argument("--state", type=Path, help="state .npz from darepro snapshot (fig2)")
    p.add_argument("--table", type=Path, help="table1.csv from darepro make-table (table1)")
    p.add_argument("--out", required=True, type=Path, help="output file; written as .png and .pdf")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Draw the figure."""
    from darepro.errors import ConfigError
    from darepro.output_paths import Output, check_outputs

    inputs = [p for p in (args.state, args.table, args.episodes, args.config) if p is not None]
    check_outputs([Output("--out", args.out.with_suffix(s)) for s in (".png", ".pdf")], inputs)
    if args.figure == "fig2":
        from darepro.analysis.fig_snapshot import fig2

        if args.state is None:
            raise ConfigError("make-figure fig2: --state is required (a darepro snapshot .npz)")
        written = fig2(args.state, args.out)
    elif args.figure == "table1":
        from darepro.analysis.fig_table1 import fig_table1

        if args.table is None:
            raise ConfigError("make-figure table1: --table is required (a table1.csv)")
        written = fig_table1(args.table, args.out)
    else:
        if args.episodes is None or args.config is None:
            raise ConfigError(f"make-figure {args.figure}: --episodes and --config are required")
        written = _from_episodes(args.figure, args.episodes, args.config, args.out)
    for path in written:
        print(path)
    return 0


def _from_episodes(figure: str, episodes: Path, config: Path, out: Path) -> list[Path]:
    from darepro.analysis.episodes import read_episodes
    from darepro.analysis.experiments import in_config, load_analysis_config
    from darepro.analysis.fig_coverage import fig4
    from darepro.analysis.fig_lambda import fig1
    from darepro.analysis.fig_prediction_range import fig5
    from darepro.analysis.paper import load_paper_values

    cfg = load_analysis_config(config)
    frame = in_config(read_episodes(episodes), cfg)
    if figure == "fig1":
        return fig1(frame, cfg, out)
    if figure == "fig4":
        return fig4(frame, cfg, out)
    return fig5(frame, cfg, load_paper_values(), out)
