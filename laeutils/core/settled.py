"""Result files that change only when their result does (issue 43 item 7).

    settled.same(old, new, ".csv")     # do two versions of a result file hold the same result?
    io.write_settled(path, data)       # write a result file unless it (or its committed copy) holds the same

Two CPU families (AVX-512 and AVX2) round float32 sums differently, so a rebuild on another machine computes every
number again up to its last digits: 2.4451 for 2.4452 dB² in a table, a pixel 2/255 lighter in a figure. Writing
those bytes would show a change where there is none. `io.write_settled` keeps what is there when the new content
equals it within float rounding, first the file on disk, then the committed copy (`git show HEAD:path`: DVC deletes
a stage's outputs before it runs the stage). Equal within float rounding means, by the file's kind:

- JSON (metrics, headline): the same keys, lists and strings; every float within `REL` (1e-4) relative, the
  tolerance `laeutils.pipeline.verify` applies to a deterministic result; integers and booleans exact;
- text (CSV, Markdown, LaTeX, HTML, notebook outputs): the same text around the numbers, and every decimal number
  within `REL` relative or one unit of its last printed digit (the most a rounding flip moves it); integers exact;
  a difference under `ABS` (1e-9) is always float noise;
- images (PNG, JPEG, and those inside notebooks): the same size, no channel of any pixel more than `PIXEL` (16 of
  255 levels) apart;
- a figure's PDF: kept with its PNG (`laeutils.reporting.files.save_figure`), drawn from the same figure: a PDF
  stores its images' samples before the viewer resamples them, where a rebuild moved 24 of 43,056 samples of
  03_recmae_example's by up to 119 levels while its PNG moved by at most 2.

A change larger than these is written; so is anything of a kind not listed (bytes compared exactly). Where the
committed copy is kept, the numbers in the file are those of a run of the same code on another CPU, within the
tolerance above. `LAE_SETTLE=0` writes every file as computed.
"""
from __future__ import annotations

import base64
import io as _io
import json
import re
import subprocess
from pathlib import Path

import numpy as np
from PIL import Image  # matplotlib's own dependency

REL = 1e-4   # relative tolerance of a float: verify's rule for a deterministic result (float32 rounding only)
ABS = 1e-9   # absolute floor: a difference of two equal quantities (2.87e-12 against 2.66e-12 dB) is noise
PIXEL = 16   # levels of 255 an image channel may move (a cross-family rebuild moves antialiasing by 1 to 4)
_NUM = re.compile(r"([-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)")
_IMAGE_KEYS = ("image/png", "image/jpeg")
TEXT = (".csv", ".md", ".tex", ".txt", ".html")


def committed(path: Path) -> bytes | None:
    """The file as git's HEAD holds it, or None (no git, not a repository, not committed)."""
    if not path.parent.is_dir():
        return None
    try:
        res = subprocess.run(["git", "-C", str(path.parent), "show", f"HEAD:./{path.name}"], capture_output=True,
                             timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return res.stdout if res.returncode == 0 else None


def same(old: bytes, new: bytes, suffix: str) -> bool:
    """Do `old` and `new`, the bytes of a file ending in `suffix`, hold the same result within float rounding?"""
    if old == new:
        return True
    try:
        if suffix in (".json", ".ipynb"):
            return same_json(json.loads(old), json.loads(new))
        if suffix in (".png", ".jpg", ".jpeg"):
            return same_image(old, new)
        if suffix in TEXT:
            return same_text(old.decode(), new.decode())
    except (ValueError, OSError):  # not the kind its suffix says (undecodable): compared exactly, above
        return False
    return False


def same_text(a: str, b: str) -> bool:
    """The same text around the numbers, each pair of numbers equal within float rounding (`close`)."""
    pa, pb = _NUM.split(a), _NUM.split(b)
    if len(pa) != len(pb) or pa[0::2] != pb[0::2]:
        return False
    return all(close(x, y) for x, y in zip(pa[1::2], pb[1::2]))


def close(x: str, y: str) -> bool:
    """Two printed numbers: equal, or decimals within REL relative or one unit of the last printed digit.
    close("2.4452", "2.4451") and close("0.000984999", "0.000984976") hold; close("120", "121") does not."""
    if x == y:
        return True
    ux, uy = _unit(x), _unit(y)
    if ux is None or uy is None:  # an integer: a count, an index, a seed
        return False
    a, b = float(x), float(y)
    return abs(a - b) <= max(REL * max(abs(a), abs(b)), ABS, ux, uy) * (1 + 1e-9)


def _unit(token: str) -> float | None:
    """One unit of the last printed digit of a decimal number ("2.4452" -> 1e-4, "9.8e-04" -> 1e-5), None for an
    integer."""
    mantissa, e, exponent = token.lower().partition("e")
    if "." not in mantissa and not e:
        return None
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 10.0 ** (int(exponent or 0) - decimals)


def same_json(a, b, key: str = "") -> bool:
    """Nested JSON values equal but for floats within REL and strings within `same_text` (images as images)."""
    if key in _IMAGE_KEYS:  # base64 as one string, or as nbformat's list of lines
        return same_image(base64.b64decode("".join(a)), base64.b64decode("".join(b)))
    if isinstance(a, dict) and isinstance(b, dict):
        return list(a) == list(b) and all(same_json(a[k], b[k], k) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_json(x, y, key) for x, y in zip(a, b))
    if isinstance(a, str) and isinstance(b, str):
        return same_text(a, b)
    if isinstance(a, bool) or isinstance(b, bool) or not all(isinstance(v, (int, float)) for v in (a, b)):
        return type(a) is type(b) and a == b
    if isinstance(a, int) and isinstance(b, int):
        return a == b
    return abs(a - b) <= max(REL * max(abs(a), abs(b)), ABS)


def same_image(a: bytes, b: bytes) -> bool:
    """Two encoded images (PNG, JPEG) of the same size whose channels differ by at most PIXEL levels."""
    x, y = _pixels(a), _pixels(b)
    return x.shape == y.shape and int(np.abs(x - y).max(initial=0)) <= PIXEL


def _pixels(data: bytes) -> np.ndarray:
    with Image.open(_io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGBA"), dtype=np.int16)
