"""Progress of long commands: a bar redrawn in place on a terminal, a line per tenth
otherwise. Catches a log flooded with one line per update, or bars written into a file."""
import io

from space_docking.progress import Progress, parse_progress


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_plain_lines_one_per_tenth():
    out = io.StringIO()
    p = Progress(60.0, "run", "s", stream=out)
    for i in range(0, 601):
        p.update(i * 0.1)
    p.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 12  # 0 %, 10 %, ..., 100 %, done
    assert lines[1] == "run: 10 % (6.0 / 60.0 s)"
    assert lines[-1] == "run: done" and "\r" not in out.getvalue()


def test_bar_on_a_terminal():
    out = Tty()
    p = Progress(10.0, "run", stream=out, min_interval=0.0)
    p.update(5.0)
    p.update(10.0)
    p.close()
    text = out.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n")
    assert "[" + "#" * 15 + "." * 15 + "]  50 %" in text


def test_parse_the_plants_progress_line():
    assert parse_progress("t = 48.0 / 60.0 s") == (48.0, 60.0)
    assert parse_progress("started (lockstep)") is None
