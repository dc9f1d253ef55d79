"""Looking up a name a user typed (a case, a tracker) in a table, with a "did you mean" hint."""
from __future__ import annotations

import difflib


def lookup(table, name: str, what: str):
    """``table[name]``, or a KeyError naming the ``what``, the closest names and every name in ``table``."""
    try:
        return table[name]
    except KeyError:
        close = difflib.get_close_matches(name, table, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise KeyError(f"unknown {what} {name!r}{hint} (known: {', '.join(sorted(table)) or 'none'})") from None
