"""The answers kept by request id (strongarm.serve.answers): final ones only, bounded."""

from __future__ import annotations

from strongarm.serve.answers import Answers, fingerprint


def test_final_answers_are_kept_and_others_not():
    a = Answers(size=10)
    p = fingerprint("plan", {"request": {"x": 1}, "id": "a"})
    assert p == fingerprint("plan", {"request": {"x": 1}, "id": "b"})  # the id left out
    a.running("a", p, job="J")
    assert a.get("a", p) == ("running", "J")
    assert a.get("a", "other") == ("conflict",)
    a.finish("a", p, 200, b"{}")
    assert a.get("a", p) == ("done", 200, b"{}")
    a.finish("t", p, 504, "time limit")  # nothing was answered: a retry may run again
    assert a.get("t", p) is None


def test_the_least_recently_used_go_first_by_count_and_bytes():
    a = Answers(size=2, max_bytes=10)
    for rid in ("a", "b", "c"):
        a.finish(rid, "p", 200, b"1234")
    assert a.get("a", "p") is None and a.get("c", "p") is not None
    a.finish("big", "p", 200, b"x" * 9)  # 4 + 9 > 10: only the newest stays
    assert a.get("c", "p") is None and a.get("big", "p") == ("done", 200, b"x" * 9)
