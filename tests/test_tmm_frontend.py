"""The memos of Taichi's front end (tmm_taichi/frontend.py) change nothing but its speed: every
source excerpt they give is the one Taichi itself formats, and a key that forgets what the
excerpt depends on is caught."""

import taichi as ti

from tmm_taichi import frontend


@ti.func
def _twice(a):
    b = a
    if a > 0.0:
        b = 2.0 * a
    return b


def _checked_kernel():
    # defined anew per call: Taichi compiles a fresh kernel (no offline-cached front end to skip)
    @ti.kernel
    def k(x: ti.f64) -> ti.f64:
        s = 0.0
        for i in ti.static(range(3)):  # the same ti.func body, inlined three times
            s += _twice(x + i)
        for _ in range(2):
            s += _twice(s)
        return s
    return k


def _compare_with_taichi(monkeypatch, key=None):
    """Compile a kernel with every excerpt the memo gives compared with Taichi's own: (calls,
    distinct excerpts remembered, mismatches)."""
    from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext

    assert frontend.install(), "this Taichi lacks the functions frontend.py wraps"
    original = frontend._installed["pos_info"]
    memo = ASTTransformerContext.get_pos_info
    if key is not None:
        monkeypatch.setattr(frontend, "pos_info_key", key)
    frontend._installed["pos_memo"].clear()  # emptied again at the end: no wrong key's entry stays
    seen = {"calls": 0, "wrong": 0}

    def checked(self, node):
        text = memo(self, node)
        seen["calls"] += 1
        seen["wrong"] += text != original(self, node)
        return text

    monkeypatch.setattr(ASTTransformerContext, "get_pos_info", checked)
    try:
        assert _checked_kernel()(1.5) == _plain(1.5)
        distinct = len(frontend._installed["pos_memo"])
    finally:
        frontend._installed["pos_memo"].clear()
    return seen["calls"], distinct, seen["wrong"]


def _plain(x):
    def twice(a):
        return 2.0 * a if a > 0.0 else a
    s = 0.0
    for i in range(3):
        s += twice(x + i)
    for _ in range(2):
        s += twice(s)
    return s


def test_memo_gives_taichis_own_excerpts(tmm, monkeypatch):
    calls, distinct, wrong = _compare_with_taichi(monkeypatch)
    assert calls > 50 and distinct < calls  # the inlined copies of _twice are answered from the memo
    assert wrong == 0


def test_a_key_without_the_line_is_caught(tmm, monkeypatch):
    """The deliberately wrong model: a key that leaves out the node's lines hands one excerpt to
    nodes on different lines, and the comparison sees it."""
    def no_lines(ctx, node):
        return (ctx.file, ctx.func.func.__name__, type(node).__name__)

    _, _, wrong = _compare_with_taichi(monkeypatch, key=no_lines)
    assert wrong > 0


def test_source_lookup_is_remembered_per_function(tmm):
    from taichi.lang import kernel_impl

    def looked_up():  # a function nobody has looked up yet in this process
        return None

    assert frontend.install()
    before = frontend.memo_sizes()["source"]
    lines, start = kernel_impl.getsourcelines(looked_up)
    assert frontend.memo_sizes()["source"] == before + 1  # remembered ...
    again, start_again = kernel_impl.getsourcelines(looked_up)
    assert frontend.memo_sizes()["source"] == before + 1  # ... and answered from the memo
    assert (again, start_again) == (lines, start)
    assert again is not lines  # a copy: Taichi may not change the remembered lines
    assert lines[0].strip() == "def looked_up():  # a function nobody has looked up yet in this process"
