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
