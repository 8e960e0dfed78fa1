"""Long work shows progress as it goes: plain lines in a pipe (a log shows the run moving), a bar on a terminal."""

from __future__ import annotations

import io

from animkit.cli import main
from animkit.cli.progress import frames, steps


class Terminal(io.StringIO):
    """A text stream that says it is a terminal (progress draws a bar on it)."""

    def isatty(self) -> bool:
        return True


def test_steps_and_frames_in_a_pipe_are_plain_lines() -> None:
    out = io.StringIO()
    with steps("job", 2, stream=out) as step:
        step("first")
        step("second")
    lines = out.getvalue().splitlines()
    assert [line.split(" (")[0] for line in lines] == ["job: first", "job: second"]
    assert lines[1].split(" (")[1].startswith("2/2, ")
    out = io.StringIO()
    with frames("frames", 100, stream=out) as advance:
        for _ in range(100):
            advance()
    counts = [line.split()[1] for line in out.getvalue().splitlines()]
    assert counts == [f"{k}/100" for k in range(10, 101, 10)]  # a line every tenth, not one per frame


def test_a_terminal_gets_a_bar_and_quiet_gets_nothing() -> None:
    tty = Terminal()
    with steps("job", 3, stream=tty) as step:
        for name in "abc":
            step(name)
    assert "(1/3, " not in tty.getvalue()  # a bar (rich, transient, as the terminal allows), not the pipe's lines
    quiet = io.StringIO()
    with steps("job", 3, enabled=False, stream=quiet) as step, frames("f", 9, enabled=False, stream=quiet) as advance:
        step("a")
        advance()
    assert quiet.getvalue() == ""


def test_demo_reports_each_stage_as_it_ends(tmp_path, capsys) -> None:
    assert main(["demo", "--out", str(tmp_path / "d"), "--no-video"]) == 0
    err = [line.split(" (")[0] for line in capsys.readouterr().err.splitlines()]
    assert err == ["demo: built the character and its 'walk' clip", "demo: baked 31 frames at 30 fps",
                   "demo: compared the two methods' vertices", "demo: timed both methods", "demo: wrote the frames"]
    assert main(["demo", "--out", str(tmp_path / "e"), "--no-video", "--json"]) == 0
    assert capsys.readouterr().err == ""  # --json: only the JSON, nothing on stderr
