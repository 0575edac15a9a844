"""``darepro export-map``: write a segment map as a ROS map_server map (YAML and PGM/PNG)."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.errors import ConfigError
from darepro.world import load_map
from darepro.world.raster import walls_to_image, write_map_server


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export-map`` subcommand."""
    p = sub.add_parser(
        "export-map",
        help="write a segment map as a map_server YAML with its PGM/PNG image",
        description=(
            "Rasterise a wall-segment map at a resolution: pixels that touch a wall are "
            "occupied (0), the interior free (254), the rest unknown (205), as map_saver "
            "writes them; the YAML's origin places the image on the map's coordinates. "
            "A start-location file beside the input is copied beside the output."
        ),
    )
    p.add_argument("map", metavar="IN", type=Path, help="wall-segment CSV map")
    p.add_argument("--resolution", type=float, required=True, metavar="M", help="metres per pixel")
    p.add_argument(
        "--out", required=True, type=Path, help="map_server YAML to write (image beside it)"
    )
    p.add_argument("--png", action="store_true", help="write the image as PNG (default PGM)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Rasterise and write."""
    import shutil

    from darepro.world.starts import starts_path_for

    if args.out.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"--out: {str(args.out)!r}; expected a .yaml file")
    if not (args.resolution > 0 and args.resolution <= 1.0):
        raise ConfigError(f"--resolution: {args.resolution!r}; expected 0 < M <= 1 metres")
    walls = load_map(args.map)
    img, origin = walls_to_image(walls, args.resolution)
    name = args.out.stem + (".png" if args.png else ".pgm")
    write_map_server(args.out, img, args.resolution, origin, image_name=name)
    starts = starts_path_for(args.map)
    if starts.exists():
        shutil.copyfile(starts, starts_path_for(args.out))
    h, w = img.shape
    print(f"{args.map} -> {args.out} ({w} x {h} pixels of {args.resolution:g} m, {name})")
    return 0
