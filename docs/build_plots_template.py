"""Build docs/plots_offline.html: DVC's plots page with vega, vega-lite and vega-embed inlined, so that
`dvc plots show` draws every plot without a network (DVC's own page loads them from a CDN).

    python docs/build_plots_template.py [--from DIR]   # DIR: the three npm tarballs, else fetched from the npm registry

A maintainer's tool, run once when the versions change (the network is needed only here, never at run time).
The versions are those DVC's renderer names (dvc_render/vega.py); each tarball is checked against its sha256.
`.dvc/config` points `plots.html_template` at the result; `tests/test_plots_offline.py` checks it.
"""
from __future__ import annotations

import argparse
import hashlib
import io
import tarfile
import urllib.request
from pathlib import Path

PACKAGES = {  # name: (version, file in the tarball, sha256 of the tarball)
    "vega": ("5.20.2", "package/build/vega.min.js", "d77deab01d6104b1239228720721f93003e60797d2faced7ffdd759fa70f989d"),
    "vega-lite": ("5.2.0", "package/build/vega-lite.min.js",
                  "f64ca4745f043447ac86b67dc9e9592ec2b85ac8b8dafc35faf970f142463e4b"),
    "vega-embed": ("6.18.2", "package/build/vega-embed.min.js",
                   "93aeee312e92077b0252ef026c0fe0ec8fa430c19825aeada6cd3a6804e68e1b"),
}
OUT = Path(__file__).with_name("plots_offline.html")
PAGE = """<!DOCTYPE html>
<html>
<head>
    {{refresh_tag}}
    <title>DVC Plot (offline: vega, vega-lite and vega-embed inlined; BSD-3-Clause, the Vega project)</title>
{scripts}
    <style>
        table {{ border-spacing: 15px; }}
    </style>
</head>
<body>
    {{plot_divs}}
</body>
</html>
"""


def tarball(name: str, source: Path | None) -> bytes:
    version, _, sha = PACKAGES[name]
    fname = f"{name}-{version}.tgz"
    data = (source / fname).read_bytes() if source else urllib.request.urlopen(
        f"https://registry.npmjs.org/{name}/-/{fname}", timeout=60).read()
    if hashlib.sha256(data).hexdigest() != sha:
        raise ValueError(f"{fname}: sha256 {hashlib.sha256(data).hexdigest()} is not the pinned {sha}")
    return data


def script(name: str, source: Path | None) -> str:
    version, member, _ = PACKAGES[name]
    with tarfile.open(fileobj=io.BytesIO(tarball(name, source)), mode="r:gz") as tar:
        js = tar.extractfile(member).read().decode()
    for bad in ("</script", "{plot_divs}", "{scripts}", "{refresh_tag}"):
        if bad in js:
            raise ValueError(f"{name} {version} contains {bad!r}: it cannot be inlined as is")
    return f'    <script type="text/javascript">/* {name} {version} */\n{js}\n    </script>'


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="source", type=Path, help="a folder holding the three .tgz files")
    a = ap.parse_args(argv)
    OUT.write_text(PAGE.format(scripts="\n".join(script(n, a.source) for n in PACKAGES)))
    print(f"wrote {OUT.name} ({OUT.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
