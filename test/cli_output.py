"""What the tests expect of a command's output (a helper module, not a test file)."""
from __future__ import annotations


def one_line(capsys, prefix: str = "space-docking: error: ") -> str:
    """The one non-empty line a refused command printed (stdout and stderr together),
    which starts with ``prefix``; no traceback."""
    cap = capsys.readouterr()
    lines = [ln for ln in (cap.err + cap.out).splitlines() if ln.strip()]
    assert "Traceback" not in cap.err
    assert len(lines) == 1, lines
    assert lines[0].startswith(prefix), lines[0]
    return lines[0]
