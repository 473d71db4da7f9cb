"""Comma-separated option values (`--format png,pdf`, `--schedule chatter,random`), checked
against the known names; pure."""

from __future__ import annotations

from collections.abc import Sequence


def comma_list(
    text: str, option: str, noun: str, known: Sequence[str], *, lower: bool = False,
    every: str | None = None,
) -> tuple[str, ...]:  # fmt: skip
    """'a, b,a' -> ('a', 'b'); `every` (e.g. 'all') alone stands for all of `known`;
    ValueError naming the unknown names and the known ones."""
    names = tuple(
        dict.fromkeys(
            n.strip().lower() if lower else n.strip() for n in text.split(",") if n.strip()
        )
    )
    if every is not None and names == (every,):
        return tuple(known)
    bad = [n for n in names if n not in known]
    if bad or not names:
        use = f"'{every}' or a comma-separated list" if every else "a comma-separated list"
        raise ValueError(
            f"{option}: unknown {noun} {', '.join(map(repr, bad)) or repr(text)} "
            f"(use {use} of {', '.join(known)})"
        )
    return names
