"""``placelab.io.NoteLog``: the notes of a run, kept in order and passed on as they happen."""

from __future__ import annotations

from placelab.io import NoteLog


def test_notes_are_kept_in_order_and_passed_on_as_said() -> None:
    heard: list[str] = []
    log = NoteLog(heard.append)
    log.say("reading a.log")
    assert heard == ["reading a.log"]  # at once, not at the end
    log.say("")
    log.say("3 records left out")
    assert log.lines == heard == ["reading a.log", "3 records left out"]
    quiet = NoteLog()
    quiet.say("x")
    assert quiet.lines == ["x"]
