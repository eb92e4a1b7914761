"""The words and numbers of every report: a claim's verdict, a number or "–", a Markdown table, a share of the room."""
from __future__ import annotations


def verdict(ok: bool) -> str:
    """A claim checked from our numbers: "holds" or "does not hold"."""
    return "holds" if ok else "does not hold"


def num(v, spec: str = ".2f", unit: str = "") -> str:
    """A number as a report shows it, "–" where it is missing (None)."""
    return "–" if v is None else f"{v:{spec}}{unit}"


def minutes(s: float) -> str:
    """A wall time: seconds below 90 s, else minutes ("42 s", "3.5 min")."""
    return f"{s:.0f} s" if s < 90 else f"{s / 60:.1f} min"


def cell(v, floatfmt: str = ".3f") -> str:
    """One table cell: a float formatted with `floatfmt`, anything else as str()."""
    return format(v, floatfmt) if isinstance(v, float) else str(v)


def md_table(rows: list[dict], cols: dict | None = None, floatfmt: str = ".3f") -> list[str]:
    """The lines of a Markdown table of `rows`: columns {header: function(row) -> text}, or (cols None) every key
    of the first row (none when `rows` is empty: an empty table), each a `cell` with `floatfmt`."""
    if cols is None:
        cols = {c: (lambda r, c=c: cell(r[c], floatfmt)) for c in (rows[0] if rows else {})}
    return (["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
            + ["| " + " | ".join(f(r) for f in cols.values()) + " |" for r in rows])


def room_text(share) -> str:
    """A share of the room as a table shows it: "–" (no room), "not a bound here" (over 100 %), else "83%"."""
    if share is None:
        return "–"
    return "not a bound here" if share > 1 else f"{share:.0%}"
