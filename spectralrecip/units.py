"""Unit names of derived quantities, simplified: force/length^2 with force = "E0*R^2" and
length = "R" is "E0", length/time with time = "1/omega" is "R*omega".

The user's unit names (``[units]``) are only recorded, never converted; a name is
read as a product of symbols with integer powers (``E0*R^2``, ``1/omega``,
``kg m/s^2``). A name that is not of that form (parentheses, say) is kept
verbatim, bracketed where needed.

>>> combine(("E0*R^2", 1), ("R", -2))
'E0'
>>> combine(("R", 1), ("1/omega", -1))
'R*omega'
>>> combine(("N", 1), ("mm", -2))
'N/mm^2'
"""

from __future__ import annotations

import re

_FACTOR = re.compile(r"^([^\W\d]\w*)(?:\^(-?\d+))?$")


def parse(name: str) -> dict[str, int] | None:
    """Symbol -> integer power of a unit name ({} for "1"); None if not a plain product of powers.

    Read left to right: "a/b*c" is a c / b, "a/b/c" is a / (b c), "kg m" is kg*m.
    """
    powers: dict[str, int] = {}
    sign, want_factor = 1, True
    for tok in re.findall(r"[*/]|[^\s*/]+", name.replace("**", "^").replace("\u00b7", "*")):
        if tok in ("*", "/"):
            if want_factor:  # a leading or doubled operator
                return None
            sign, want_factor = (1 if tok == "*" else -1), True
            continue
        if not want_factor:  # juxtaposition is a product
            sign = 1
        if tok != "1":
            m = _FACTOR.match(tok)
            if m is None:
                return None
            powers[m[1]] = powers.get(m[1], 0) + sign * int(m[2] or 1)
        want_factor = False
    return None if want_factor else powers


def _power(sym: str, p: int) -> str:
    return sym if p == 1 else f"{sym}^{p}"


def _format(powers: dict[str, int]) -> str:
    num = [_power(s, p) for s, p in powers.items() if p > 0]
    den = [_power(s, -p) for s, p in powers.items() if p < 0]
    top = "*".join(num) or "1"
    if not den:
        return top
    return f"{top}/{den[0]}" if len(den) == 1 else f"{top}/({'*'.join(den)})"


def combine(*terms: tuple[str, int]) -> str:
    """The unit name of a product of unit names raised to integer powers, simplified.

    ``terms`` are (unit name, power) pairs; powers of the same symbol add up and
    zero powers vanish ("1" when nothing is left).
    """
    total: dict[str, int] = {}
    for name, p in terms:
        powers = parse(name)
        if powers is None:
            return _verbatim(terms)
        for s, q in powers.items():
            total[s] = total.get(s, 0) + p * q
    return _format({s: p for s, p in total.items() if p != 0})


def _verbatim(terms: tuple[tuple[str, int], ...]) -> str:
    """Names that cannot be parsed, joined as they are (bracketed unless a single symbol)."""

    def one(name: str, p: int) -> str:
        base = name if _FACTOR.match(name) and "^" not in name else f"({name})"
        return base if p == 1 else f"{base}^{p}"

    top = "*".join(one(n, p) for n, p in terms if p > 0) or "1"
    return top + "".join(f"/{one(n, -p)}" for n, p in terms if p < 0)
