"""A user's own experiment (docs, "Your own experiment"), apart from the paper's.

Active only when the config has a ``user_experiment`` section (``--configfile my.yaml``),
validated against schemas/user.schema.yaml. Target: ``user_all``. Under
RESULTS/user/NAME/: maps/MAP.csv (the imported map), episodes/MAP/LABEL/sK/result.json,
config.yaml (the effective config), and table.csv, table.md, curves_MAP.png, REPORT.md.
"""

if "user_experiment" in config:
    validate(config["user_experiment"], "../schemas/user.schema.yaml")

    from darepro.analysis import user_experiment as user_plan
    from darepro.errors import DareproError
    from darepro.workflow_config import check_user_experiment

    UX = config["user_experiment"]
    UDIR = f"{RESULTS}/user/{UX['name']}"
    USTARTS = list(range(UX["starts"]))
    try:  # maps that exist, planners, parameters and settings as the jobs will use them
        check_user_experiment(UX, files=_files)
    except DareproError as _exc:
        config_error(_exc)
    if UX.get("baseline", next(iter(UX["planners"]))) not in UX["planners"]:
        config_error(
            f"user_experiment.baseline: {UX['baseline']!r} is not one of the planner labels "
            f"{', '.join(UX['planners'])}"
        )

    rule user_import_map:
        conda:
            "../envs/darepro.yaml"
        input:
            lambda wc: str(Path(UX["maps"][wc.umap]["path"])),
        output:
            f"{UDIR}/maps/{{umap}}.csv",
        log:
            f"{UDIR}/logs/maps/{{umap}}.log",
        wildcard_constraints:
            umap="|".join(UX["maps"]),
        params:
            darepro=DAREPRO,
            args=lambda wc: user_plan.import_map_args(UX["maps"][wc.umap]),
            csv=lambda wc: Path(UX["maps"][wc.umap]["path"]).suffix.lower() == ".csv",
        run:
            if params.csv:  # a segment map is used as it is, with its starts file
                import shutil
                from darepro.world.starts import starts_path_for

                shutil.copyfile(input[0], output[0])
                if starts_path_for(input[0]).exists():
                    shutil.copyfile(starts_path_for(input[0]), starts_path_for(output[0]))
            else:
                try:
                    shell(
                        "{params.darepro} import-map {input:q} --out {output:q} "
                        "{params.args} > {log:q} 2>&1"
                    )
                finally:  # the map's notes (or its error), on Snakemake's own stderr, once
                    said = Path(log[0])
                    text = said.read_text(errors="replace") if said.exists() else ""
                    for line in text.splitlines():
                        if line.startswith(("darepro: note:", "darepro: error:")):
                            print(line, file=sys.stderr, flush=True)

    rule user_episodes:
        conda:
            "../envs/darepro.yaml"
        input:
            f"{UDIR}/maps/{{umap}}.csv",
        output:
            [f"{UDIR}/episodes/{{umap}}/{{label}}/s{k}/result.json" for k in USTARTS],
        log:
            f"{UDIR}/logs/episodes/{{umap}}/{{label}}.log",
        wildcard_constraints:
            umap="|".join(UX["maps"]),
            label="|".join(UX["planners"]),
        params:
            darepro=DAREPRO,
            args=lambda wc: user_plan.episode_args(UX, wc.umap, wc.label, f"{UDIR}/episodes"),
        resources:
            mem_mb=EPISODE_MEM_MB,
            runtime=30 * len(USTARTS),
        shell:
            "{params.darepro} episode --map {input:q} {params.args} --quiet > {log:q} 2>&1"

    rule user_config:
        conda:
            "../envs/darepro.yaml"
        output:
            f"{UDIR}/config.yaml",
        log:
            f"{UDIR}/logs/config.log",
        run:
            # the section in the user's order (write-config would sort the labels)
            import yaml
            from darepro.world.mapfile import write_text_atomic

            doc = {"user_experiment": UX, "stats": config["stats"]}
            write_text_atomic(output[0], yaml.safe_dump(doc, sort_keys=False))

    rule user_report:
        conda:
            "../envs/darepro.yaml"
        input:
            results=user_plan.result_paths(UX, f"{UDIR}/episodes"),
            config=f"{UDIR}/config.yaml",
        output:
            table=f"{UDIR}/table.csv",
            markdown=f"{UDIR}/table.md",
            curves=[f"{UDIR}/curves_{m}.png" for m in UX["maps"]],
            report=f"{UDIR}/REPORT.md",
        log:
            f"{UDIR}/logs/report.log",
        params:
            darepro=DAREPRO,
            episodes=f"{UDIR}/episodes",
            out=UDIR,
        shell:
            "{params.darepro} user-report --config {input.config:q} --episodes "
            "{params.episodes:q} --out {params.out:q} > {log:q} 2>&1"

    rule user_all:
        input:
            f"{UDIR}/REPORT.md",
