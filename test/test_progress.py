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


def test_sweep_prints_plain_lines_off_a_terminal():
    """The batched sweep's progress through a non-terminal stream: a line at 0 %, 10 %, ...,
    100 % of the sim time and 'done' (12 lines, no carriage return; 500 steps at dt = 1 ms,
    progress every 5 steps). Catches a sweep that
    reports once per step (a flood) or never reaches 100 %."""
    from space_docking.analysis.sweep import run_sweep
    out = io.StringIO()
    bar = Progress(0.5, "sweep", "s", stream=out)
    run_sweep((0.5,), controllers=("pd_controller",), models=("matched",), duration=0.5,
              steady_after=0.1, progress=bar.update)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 12, lines
    assert lines[0] == "sweep: 0 % (0.0 / 0.5 s)"
    assert [ln.split(" %")[0] for ln in lines[:-1]] == [f"sweep: {10 * i}" for i in range(11)]
    assert lines[-2] == "sweep: 100 % (0.5 / 0.5 s)" and lines[-1] == "sweep: done"
    assert "\r" not in out.getvalue()


def test_bench_counts_sections_and_log_lines_keep_the_bar():
    """Whole counts (bench's sections) and a log line written while the bar is up: on a
    terminal the bar is cleared, the line printed, the bar redrawn (the last line is the
    bar again); off a terminal the line is plain. Catches a log line glued to the bar."""
    tty = Tty()
    bar = Progress(16, "bench", "sections", stream=tty, min_interval=0.0, integer=True)
    bar.update(4, "lockstep3d")
    bar.write("[bench] lockstep3d ...")
    text = tty.getvalue()
    assert "\r\033[K[bench] lockstep3d ...\n" in text
    assert text.endswith("bench [" + "#" * 8 + "." * 22 + "]  25 %  4 / 16 sections  lockstep3d")
    plain = io.StringIO()
    bar = Progress(16, "bench", "sections", stream=plain, integer=True)
    bar.update(4, "lockstep3d")
    bar.write("[bench] lockstep3d ...")
    assert plain.getvalue() == ("bench: 25 % (4 / 16 sections) lockstep3d\n"
                                "[bench] lockstep3d ...\n")

