"""``darepro export-map``: write a segment map as a ROS map_server map (YAML and PGM/PNG)."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export-map`` subcommand."""
    p = sub.add_parser(
        "export-map",
        help="write a segment map as a map_server YAML with its PGM/PNG image",
        description=(
            "Rasterise a wall-segment map at a resolution: pixels that touch a wall are "
            "occupied (0), the interior free (254), the rest unknown (205), as map_saver "
            "writes them; the YAML's origin places the image on the map's coordinates. "
            "--out names the YAML (the image is written beside it) or the image (.pgm, .png; "
            "the YAML is written beside it). A start-location file beside the input is "
            "copied beside the output."
        ),
    )
    p.add_argument("map", metavar="IN", type=Path, help="wall-segment CSV map")
    p.add_argument("--resolution", type=float, required=True, metavar="M", help="metres per pixel")
    p.add_argument(
        "--out",
        required=True,
        type=Path,
        help="map_server YAML to write (image beside it), or the image .pgm/.png (YAML beside it)",
    )
    p.add_argument("--png", action="store_true", help="write the image as PNG (default PGM)")
    p.set_defaults(func=run)


def output_paths(out: Path, png: bool) -> tuple[Path, str]:
    """Return the YAML path and the image's file name (beside it) for ``--out``.

    >>> output_paths(Path("m/office.pgm"), False)
    (PosixPath('m/office.yaml'), 'office.pgm')
    >>> output_paths(Path("m/office.yaml"), True)
    (PosixPath('m/office.yaml'), 'office.png')
    """
    suffix = out.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return out, out.stem + (".png" if png else ".pgm")
    if suffix in (".pgm", ".png"):
        if png and suffix == ".pgm":
            raise ConfigError(f"--out: {str(out)!r} is a PGM image, which contradicts --png")
        return out.with_suffix(".yaml"), out.name
    raise ConfigError(
        f"--out: {str(out)!r}; expected a .yaml file, or the image (.pgm or .png) with the "
        "YAML written beside it"
    )


def run(args: argparse.Namespace) -> int:
    """Rasterise and write."""
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_files
    from darepro.world import load_map
    from darepro.world.mapserver import check_resolution, map_server_files
    from darepro.world.raster import walls_to_image
    from darepro.world.starts import starts_path_for

    yaml_path, image_name = output_paths(args.out, args.png)
    res = check_resolution(args.resolution, "--resolution")
    starts = starts_path_for(args.map)
    outputs = [
        Output("--out (the YAML)", yaml_path),
        Output("--out (the image)", yaml_path.parent / image_name),
    ]
    if starts.exists():
        outputs.append(Output("--out (its start locations)", starts_path_for(yaml_path)))
    check_outputs(outputs, [args.map, starts])
    walls = load_map(args.map)
    img, origin = walls_to_image(walls, res)
    try:
        starts_text = starts.read_bytes() if starts.exists() else None
    except OSError as exc:
        raise ConfigError(f"{starts}: cannot read the start locations: {exc.strerror}") from None
    files = map_server_files(yaml_path, img, res, origin, image_name=image_name)
    if starts_text is not None:
        files.append((starts_path_for(yaml_path), starts_text))
    write_files(files)  # the image, the YAML and the start locations: all, or none
    h, w = img.shape
    print(
        f"{args.map} -> {yaml_path} ({w} x {h} pixels of {res:g} m, {image_name}, origin "
        f"[{origin[0]!r}, {origin[1]!r}, {origin[2]!r}])"
    )
    return 0
