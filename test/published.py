"""A computed number against the same number as a page prints it: equal to the digits
shown (``0.0010`` has 2 significant digits, ``37.3`` has 3). The runs behind the pages'
tables are deterministic, so the run-to-run spread is zero and the printed digits are
the tightest honest band."""


def significant(text: str) -> int:
    """Significant digits of a number as printed."""
    return len(text.lstrip("+-").replace(".", "").lstrip("0"))


def as_printed(value: float, text: str) -> bool:
    """Whether ``value`` rounds to ``text`` at ``text``'s significant digits."""
    return float(f"{value:.{significant(text)}g}") == float(text)


def readme_row(first_cell: str) -> list[str]:
    """The cells of the README table row whose first cell starts with ``first_cell``."""
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    for line in readme.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0].startswith(first_cell):
            return cells
    raise AssertionError(f"no README table row starting with {first_cell!r}")


def number_in(cell: str) -> str:
    """The first number printed in a cell (``+0.03 mm`` -> ``+0.03``, ``−8.9`` -> ``-8.9``)."""
    import re
    m = re.search(r"[+\-−]?\d+(?:\.\d+)?(?:e[+-]?\d+)?", cell)
    assert m, f"no number in {cell!r}"
    return m.group(0).replace("−", "-")
