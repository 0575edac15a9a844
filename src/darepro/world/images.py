"""Occupancy images decoded as map_server decodes them: shades and opacity, 0..1.

``nav2_map_server`` reads an image through GraphicsMagick (``Magick::Image``) and takes,
for each pixel, the red, green and blue quanta of its *colour* (``pixelColor``), and its
opacity where the image has one (``matte``); ROS 1's map_server read images through
SDL_image in the same way for RGB and grey images. darepro follows Nav2:

* **Grey and RGB(A)** images: the channels as stored (8 or 16 bits).
* **Palette** images (PNG colour type 3, any bit depth): each index through its palette,
  to the colour it shows, with the palette's transparency (``tRNS``) as the opacity, as
  GraphicsMagick expands a palette image. (ROS 1's map_server took the raw *index* of an
  8-bit palette image as its grey value: a map drawn with a palette whose index order is
  not its brightness order read as nonsense there. The colour is what the image shows.)
* A grey or RGB image with a transparent colour key (``tRNS``): opaque everywhere but at
  that colour, as GraphicsMagick reads it.
* **CMYK** (a JPEG saved as ``.png``, say): converted to RGB as Pillow converts it
  (``R = 255 - C`` darkened by ``K``). GraphicsMagick keeps such an image in CMYK and
  map_server would average the raw cyan, magenta and yellow *ink* values as if they were
  light, which reads white paper as a wall; darepro reads the colour the image shows, and
  says so here.
* Other colour spaces Pillow decodes (YCbCr, LAB, HSV) are converted to RGB.

The shade is the mean of the colour channels scaled to 0..1 (for a grey image its grey
value); the opacity is the alpha channel scaled to 0..1, or None for an opaque image.
:func:`darepro.world.mapserver.occupancy_values` turns the two into map_server's values.

PGM files (``P5`` binary and ``P2`` plain) are read by darepro itself, following the
Netpbm format: comments (``#`` to the end of the line) anywhere in the header, even
straight after the magic number (``P5#comment``), fields of any width, any maxval up to
65535. Every header is checked against the grid budget, and against the address space a
memory limit leaves (:func:`darepro.address_space.room_left_mb`), before a pixel is
decoded.
"""

from __future__ import annotations

import errno
import math
import re
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from darepro.config import GridConfig
from darepro.errors import MapFileError, clip, short_repr
from darepro.inputs import check_regular

IMPORT_BYTES_PER_PIXEL = 48
"""Memory, bytes, that turning one pixel into walls takes at its peak
(:func:`darepro.world.raster.raster_walls`: labels, distance transform, masks; measured
47 on a 4096 x 4096 PGM), the figure an image is checked against under a memory limit."""

MAX_HEADER_BYTES = 1 << 20
"""A PGM header (with its comments) longer than this is refused."""

_ROWS_AT_ONCE = 256
"""Rows converted to floating point at a time, so a colour image costs no (H, W, 4) float
array."""


def os_reason(exc: OSError) -> str:
    """Say why a file could not be read."""
    if exc.errno == errno.ENAMETOOLONG:
        return "the file name is longer than the file system allows"
    return exc.strerror or type(exc).__name__


def read_image(
    image: Path, name: str, resolution_m: float, grid: GridConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Return the image's shade (mean of colour channels, 0..1) and its alpha (0..1) if any.

    Parameters
    ----------
    image : Path
        PGM or PNG (any format Pillow reads, by its content).
    name : str
        The map file named in messages (the YAML file, or the image itself).
    resolution_m : float
        Metres per pixel, for the budget.
    grid : GridConfig
        Its cell budget bounds the image before it is decoded.

    Returns
    -------
    shade : ndarray of shape (H, W), float64
    alpha : ndarray of shape (H, W), float64, or None

    """
    shown = clip(str(image), 120)
    where = name if str(image) == name else f"{name}: image {shown}"
    try:
        if not image.exists():
            raise MapFileError(where, None, "image file not found")
        if image.is_dir():
            raise MapFileError(where, None, "is a directory; expected an image file")
        check_regular(image)
        with image.open("rb") as f:
            head = f.read(64)
    except OSError as exc:
        raise MapFileError(where, None, f"cannot read the image: {os_reason(exc)}") from None
    if head[:2] in (b"P2", b"P5"):
        return read_pgm(image, where, resolution_m, grid), None
    return _read_with_pillow(image, where, resolution_m, grid)


def _read_with_pillow(
    image: Path, where: str, resolution_m: float, grid: GridConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    import warnings

    from PIL import Image, UnidentifiedImageError

    limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # the budget below rules
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(image) as im:  # reads the header only
                w, h = im.size
                check_budget(where, w, h, resolution_m, grid)
                im.load()
                arr = np.asarray(_as_colour(im))
    except MapFileError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, EOFError) as exc:
        raise MapFileError(where, None, f"cannot read the image: {clip(str(exc), 160)}") from None
    finally:
        Image.MAX_IMAGE_PIXELS = limit
    if arr.dtype == np.uint8:
        scale = 255.0
    elif arr.dtype == np.uint16 or (arr.dtype == np.int32 and arr.size and arr.max() <= 65535):
        scale = 65535.0  # 16-bit: Pillow spreads any maxval over 0..65535
    elif arr.dtype == np.bool_:
        scale = 1.0
    else:
        raise MapFileError(
            where, None, f"unsupported pixel type {arr.dtype}; expected 8- or 16-bit"
        )
    if arr.ndim == 3 and arr.shape[2] not in (1, 2, 3, 4):
        raise MapFileError(where, None, f"unsupported image shape {arr.shape}")
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise MapFileError(where, None, f"image of {arr.shape[:2]} pixels is too small")
    return shade_and_alpha(arr, scale)


def _as_colour(im: object) -> object:
    """Return a Pillow image whose pixels are the colours the image shows (module docstring).

    Palette images through their palette (``RGBA`` with their transparency), CMYK and other
    colour spaces as RGB, a transparent colour key as an alpha channel; grey, grey with
    alpha, RGB and RGBA images (8 or 16 bits) as they are.
    """
    mode = im.mode  # type: ignore[attr-defined]
    keyed = "transparency" in im.info  # type: ignore[attr-defined]
    if mode in ("P", "PA"):
        return im.convert("RGBA" if keyed or mode == "PA" else "RGB")  # type: ignore[attr-defined]
    if mode in ("L", "RGB") and keyed:
        return im.convert("LA" if mode == "L" else "RGBA")  # type: ignore[attr-defined]
    if mode in ("La", "RGBa"):  # premultiplied alpha
        return im.convert(mode[0] + "A" if mode == "La" else "RGBA")  # type: ignore[attr-defined]
    if mode in ("CMYK", "YCbCr", "LAB", "HSV"):
        return im.convert("RGB")  # type: ignore[attr-defined]
    return im


def shade_and_alpha(
    arr: NDArray[np.generic], scale: float
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Return the shade and the alpha (or None) of decoded pixels, a few rows at a time.

    Parameters
    ----------
    arr : ndarray of shape (H, W) or (H, W, C), C in 1..4
        Pixel values; with C 2 or 4 the last channel is alpha.
    scale : float
        The largest value (255, 65535, or 1 for a bilevel image).

    Examples
    --------
    >>> s, a = shade_and_alpha(np.array([[[0, 0, 0, 255], [255, 255, 255, 0]]], np.uint8), 255.0)
    >>> s.tolist(), a.tolist()
    ([[0.0, 1.0]], [[1.0, 0.0]])

    """
    if arr.ndim == 2:
        return arr.astype(np.float64) / scale, None
    h, w, n = arr.shape
    has_alpha = n in (2, 4)
    shade = np.empty((h, w), np.float64)
    alpha = np.empty((h, w), np.float64) if has_alpha else None
    for r in range(0, h, _ROWS_AT_ONCE):
        a = arr[r : r + _ROWS_AT_ONCE].astype(np.float64) / scale
        shade[r : r + _ROWS_AT_ONCE] = (a[:, :, : n - 1] if has_alpha else a).mean(axis=2)
        if alpha is not None:
            alpha[r : r + _ROWS_AT_ONCE] = a[:, :, n - 1]
    return shade, alpha


def check_budget(where: str, w: int, h: int, resolution_m: float, grid: GridConfig) -> None:
    """Refuse an image over the budget: its pixels, the cells over it, the memory left.

    Raises
    ------
    MapFileError
        With the numbers: the image's size and extent, the budget (``grid.max_cells``), or
        the memory the import takes (:data:`IMPORT_BYTES_PER_PIXEL`) against what the
        limit leaves (:func:`darepro.address_space.room_left_mb`).

    """
    from darepro.address_space import limit_text, room_left_mb

    if w < 2 or h < 2:
        raise MapFileError(where, None, f"image of {h} x {w} pixels is too small")
    cells = math.ceil(w * resolution_m / grid.cell_size_m + 2) * math.ceil(
        h * resolution_m / grid.cell_size_m + 2
    )
    if w * h > grid.max_cells or cells > grid.max_cells:
        raise MapFileError(
            where,
            None,
            f"the image header declares {w} x {h} pixels ({w * h:.3g}), {w * resolution_m:g} x "
            f"{h * resolution_m:g} m at {resolution_m:g} m per pixel, about {cells:.3g} cells of "
            f"{grid.cell_size_m:g} m; expected at most {grid.max_cells} of each (grid.max_cells)",
        )
    need = w * h * IMPORT_BYTES_PER_PIXEL / 2**20
    left = room_left_mb()
    if left is not None and need > left:
        most = max(0, int(left * 2**20 / IMPORT_BYTES_PER_PIXEL))
        raise MapFileError(
            where,
            None,
            f"the image is {w} x {h} pixels ({w * h / 1e6:.1f} M); turning it into walls takes "
            f"about {need:.0f} MB ({IMPORT_BYTES_PER_PIXEL} bytes a pixel), and the limit "
            f"{limit_text()} leaves {left:.0f} MB: at most {most / 1e6:.1f} M pixels; raise the "
            "limit, or crop or scale down the image (docs/workflow.md, Memory limits)",
        )


_PNM_SPACE = b" \t\n\v\f\r"


def _pnm_header(head: bytes, where: str) -> tuple[bytes, list[int], int]:
    r"""Return ``(magic, [width, height, maxval], raster offset)`` of a PGM header.

    Comments run from ``#`` to the end of the line and may stand anywhere before the
    maxval's one closing whitespace character, also straight after the magic number.

    >>> _pnm_header(b"P5#c\n 3 # w\n2\n255\nxyz", "m")
    (b'P5', [3, 2, 255], 18)
    """
    magic, pos = head[:2], 2
    fields: list[int] = []
    while len(fields) < 3:
        while pos < len(head) and (head[pos] in _PNM_SPACE or head[pos] == ord("#")):
            if head[pos] == ord("#"):
                end = re.compile(rb"[\n\r]").search(head, pos)
                if end is None:
                    raise MapFileError(where, None, "cannot read the image: a truncated PGM header")
                pos = end.start()
            pos += 1
        m = re.compile(rb"[^ \t\n\v\f\r#]+").match(head, pos)
        if m is None:
            raise MapFileError(where, None, "cannot read the image: a truncated PGM header")
        token = m.group()
        if not token.isdigit():
            raise MapFileError(
                where, None, f"cannot read the image: PGM header field {short_repr(token)}; "
                "expected a whole number"
            )  # fmt: skip
        fields.append(int(token))
        pos = m.end()
    if pos < len(head) and head[pos] == ord("#"):  # a comment closes the maxval's line
        end = re.compile(rb"[\n\r]").search(head, pos)
        if end is None:
            raise MapFileError(where, None, "cannot read the image: a truncated PGM header")
        pos = end.start()
    if pos >= len(head) or head[pos] not in _PNM_SPACE:
        raise MapFileError(where, None, "cannot read the image: a truncated PGM header")
    return magic, fields, pos + 1


def read_pgm(image: Path, where: str, resolution_m: float, grid: GridConfig) -> NDArray[np.float64]:
    """Read a PGM (``P5`` binary or ``P2`` text, any maxval up to 65535) as shades 0..1.

    A value ``v`` becomes ``floor(65535 v / maxval + 0.5) / 65535``: the 16-bit quantum of
    GraphicsMagick, through which map_server reads images, so that a 16-bit PGM (maxval
    65535, 1000, ...) reads as map_server reads it; for maxval 255 this is ``v / 255``.
    """
    try:
        with image.open("rb") as f:
            head = f.read(MAX_HEADER_BYTES)
            magic, (w, h, maxval), pos = _pnm_header(head, where)
            if not 0 < maxval <= 65535:
                raise MapFileError(where, None, f"PGM maxval {maxval}; expected 1 to 65535")
            check_budget(where, w, h, resolution_m, grid)
            f.seek(pos)
            if magic == b"P5":
                dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
                data = f.read(w * h * dtype.itemsize)
                if len(data) < w * h * dtype.itemsize:
                    raise MapFileError(
                        where, None, f"cannot read the image: {len(data)} bytes of pixel data "
                        f"for {w} x {h} pixels of {dtype.itemsize} byte(s)"
                    )  # fmt: skip
                values = np.frombuffer(data, dtype=dtype)
            else:
                values = _plain_values(f, w * h, where)
    except OSError as exc:
        raise MapFileError(where, None, f"cannot read the image: {os_reason(exc)}") from None
    if values.size and int(values.max()) > maxval:
        raise MapFileError(where, None, f"a pixel value exceeds the PGM maxval {maxval}")
    quantum = np.floor(values.astype(np.float64) * (65535.0 / maxval) + 0.5)
    return (quantum / 65535.0).reshape(h, w)


_PLAIN = re.compile(rb"[0-9 \t\n\v\f\r]*")


def _plain_values(f: object, n: int, where: str) -> NDArray[np.int64]:
    """Read ``n`` whitespace-separated decimal values of a ``P2`` raster, a chunk at a time.

    Fields may be of any width (``000255``, padded with spaces); values after the ``n``-th
    are ignored, as Netpbm readers do.
    """
    out = np.empty(n, np.int64)
    got, carry = 0, b""
    while got < n:
        chunk = f.read(1 << 22)  # type: ignore[attr-defined]
        text = carry + chunk
        if chunk:  # keep a field that may go on in the next chunk
            cut = max(text.rfind(c) for c in (b" ", b"\t", b"\n", b"\r", b"\v", b"\f"))
            text, carry = (text[: cut + 1], text[cut + 1 :]) if cut >= 0 else (b"", text)
        if not _PLAIN.fullmatch(text):
            raise MapFileError(where, None, "cannot read the image: a P2 value is not an integer")
        fields = text.split()
        if fields:
            try:
                vals = np.array(fields[: n - got], dtype=np.int64)
            except OverflowError:
                raise MapFileError(
                    where, None, "cannot read the image: a P2 value exceeds 65535"
                ) from None
            out[got : got + len(vals)] = vals
            got += len(vals)
        if not chunk:
            break
    if got < n:
        raise MapFileError(where, None, f"cannot read the image: {got} values for {n} pixels")
    return out
