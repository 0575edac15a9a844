"""The front door: the README, the documentation's API reference, the package metadata.

The README is a page, not a notebook: under 300 lines, its set-up commands exactly those
CI runs, no internal process named, every relative link resolving, and its result table
the committed Table I. The API reference names every public module. The metadata carries
a PEP 639 licence, URLs, and a citation of the paper with its identifiers.
"""

import csv
import re
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
INTERNAL = re.compile(r"issue [0-9]|session", re.I)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _pages():
    return [README, ROOT / "results" / "REPORT.md", *sorted((ROOT / "docs").rglob("*.md"))]


def test_the_readme_is_a_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) < 300
    headings = [line for line in lines if line.startswith("## ")]
    wanted = ["Install", "one episode", "recording", "Reproduce", "Results", "Cite"]
    for word in wanted:
        assert any(word in h for h in headings[:7]), (word, headings)


def test_the_readme_runs_the_commands_ci_runs():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    readme = README.read_text(encoding="utf-8").splitlines()
    install = next(line for line in ci if line.startswith("python3 -m venv"))
    test = next(line for line in ci if line.startswith(".venv/bin/python -m pytest"))
    assert install in readme and test in readme


def test_no_page_names_internal_process():
    for page in _pages():
        for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            assert not INTERNAL.search(line), f"{page.relative_to(ROOT)}:{n}: {line}"


def test_every_relative_link_of_the_readme_and_the_report_resolves():
    for page in (README, ROOT / "results" / "REPORT.md"):
        for target in LINK.findall(page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = (page.parent / target.split("#")[0]).resolve()
            assert path.exists(), f"{page.relative_to(ROOT)}: {target}"


def _num(x, digits):
    return f"{float(x):.{digits}f}"


def test_the_readme_result_table_is_the_committed_table_one():
    with open(ROOT / "results" / "tables" / "table1.csv", newline="") as fh:
        want = [
            [
                r["method"].upper(),
                r["env"],
                f"{_num(r['d_T_mean_m'], 1)} ({_num(r['d_T_std_m'], 1)})",
                f"{_num(r['paper_d_T_mean_m'], 1)} ({_num(r['paper_d_T_std_m'], 1)})",
                _num(r["ratio_nf"], 3),
                _num(r["paper_ratio_nf"], 3),
            ]
            for r in csv.DictReader(fh)
        ]
    text = README.read_text(encoding="utf-8")
    block = text.split("<!-- table1:")[1].split("\n\n")[0].splitlines()[3:]
    got = [[c.strip() for c in row.strip("|").split("|")] for row in block]
    assert sorted(got) == sorted(want)


def test_the_readme_quotes_the_committed_study():
    answer = (ROOT / "results" / "study" / "STUDY.md").read_text(encoding="utf-8")
    first = answer.split("\n\n")[1].split(";")[0]  # the paper protocol's DA sentence
    readme = " ".join(README.read_text(encoding="utf-8").split())
    assert f'"{first}"' in readme
    design = yaml.safe_load((ROOT / "results" / "study" / "design.yaml").read_text())["study"]
    maps = sum(f["maps"] for f in design["families"].values())
    assert f"committed run of {maps} maps, {design['starts']} starts each" in readme
    assert "within no family does its gain rise with the maps' loops per 100 m²" in readme
    with open(ROOT / "results" / "study" / "tables" / "connectivity.csv", newline="") as fh:
        rows = [
            r
            for r in csv.DictReader(fh)
            if r["planner"] == "da"
            and r["measure"] == "loops_per_100m2"
            and r["family"] != "(pooled)"
        ]
    assert rows and not [r for r in rows if float(r["rho_ci_low"]) > 0]  # none rises


def test_the_readme_speed_table_is_the_benchmarks_pages_measurement():
    """The README's public-code timings are the per-planner lines the benchmarks page quotes
    (bench_conformance.py's output), rounded, so the two pages cannot drift apart."""
    page = (ROOT / "docs" / "benchmarks.md").read_text(encoding="utf-8")
    section = page.split("## The public code's traces")[1].split("\n## ")[0]
    summary = section.split("planner traces")[1].split("```")[0].strip().splitlines()[1:]
    want = []
    for line in summary:
        planner, n, ref, ours, _cpu, together, smallest = line.split()
        want.append(
            [
                planner.upper(),
                n,
                f"{float(ref):.1f}",
                f"{float(ours):.1f}",
                f"{float(together.rstrip('x')):.0f}x",
                smallest,
            ]
        )
    readme = README.read_text(encoding="utf-8")
    block = readme.split("| planner | traces |")[1].split("\n\n")[0].splitlines()[2:]
    got = [[c.strip() for c in row.strip("|").split("|")] for row in block]
    assert len(want) == 4
    assert sorted(got) == sorted(want)


def public_modules():
    """Every importable module of the package but the command line's and private ones."""
    src = ROOT / "src"
    out = []
    for p in sorted(src.rglob("*.py")):
        parts = list(p.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts[-1] == "__main__" or any(x.startswith("_") for x in parts):
            continue
        if parts[:2] != ["darepro", "cli"]:
            out.append(".".join(parts))
    return out


def test_the_api_reference_lists_every_public_module():
    documented = set()
    for page in (ROOT / "docs" / "api").glob("*.md"):
        documented |= set(re.findall(r"^::: ([\w.]+)$", page.read_text(), re.M))
    missing = [m for m in public_modules() if m not in documented]
    assert not missing, f"add '::: MODULE' to a page of docs/api/ for {missing}"


def test_package_metadata_and_citation():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["license"] == "MIT" and meta["license-files"] == ["LICENSE"]
    assert meta["authors"] and meta["keywords"] and meta["classifiers"]
    assert all(url.startswith("https://") for url in meta["urls"].values())
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["version"] == meta["version"] and cff["date-released"]
    paper = cff["references"][0]
    assert paper["doi"] == "10.48550/arXiv.2504.01980"
    assert paper["url"] == "https://arxiv.org/abs/2504.01980"


def test_the_readme_episode_prints_what_the_command_prints(tmp_path, capsys):
    """The README's first command, run: its summary line is the one the README shows."""
    from darepro.cli import main

    block = README.read_text(encoding="utf-8").split("## Run one episode")[1]
    block = block.split("```console\n")[1].split("```")[0].splitlines()
    command = block[0].removeprefix("$ .venv/bin/darepro ").split()
    shown = next(line for line in block if line.startswith("da on "))
    at = {flag: command.index(flag) + 1 for flag in ("--out", "--record")}
    command[at["--out"]] = str(tmp_path / "da0")
    command[at["--record"]] = str(tmp_path / "da0.rrd")
    assert main([*command, "--quiet"]) == 0
    assert shown in capsys.readouterr().out.splitlines()
