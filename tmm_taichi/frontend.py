"""Memos for Taichi's Python front end, which re-reads the same source for every call of a
@ti.func: the first kernel launch of a process took 2.5 s (planar kernel), most of it in
Python, before this.

Taichi 1.7 inlines each ti.func at every call site and unrolls the lanes' static loops, so it
transforms about 31000 AST nodes to compile the planar kernel, only 8600 of them distinct. For
each it formats a source excerpt with textwrap (`ASTTransformerContext.get_pos_info`, the text
of its error messages), and for each of the 257 function bodies it looks the source up again
with `inspect` (which scans sys.modules). Both give the same text for the same input, so here
they are looked up once per distinct input and remembered: the same strings, the same kernel,
the same error messages, only sooner (docs/TMM.md, "The first launch").

Installed by runtime.init(); `install()` is idempotent, and `ENABLED = False` before it keeps
Taichi as shipped (benchmarks/bench_first_launch.py compares the two). Where Taichi no longer has
these functions, nothing is patched.
"""

from __future__ import annotations

import logging

log = logging.getLogger(__name__)

ENABLED = True
_installed: dict = {}


def pos_info_key(ctx, node) -> tuple:
    """Everything `get_pos_info(ctx, node)` reads (Taichi 1.7.4's ast_transformer_utils): the
    file, the function's name and offsets, the node's type and span, the first line of its body
    (for loops, ifs and defs) and the source lines it quotes."""
    body = getattr(node, "body", None)
    first_body_line = body[0].lineno if isinstance(body, list) and body else None
    return (ctx.file, ctx.func.func.__name__, ctx.lineno_offset, ctx.indent, type(node).__name__,
            node.lineno, node.end_lineno, node.col_offset, node.end_col_offset, first_body_line,
            tuple(ctx.src[node.lineno - 1:max(node.end_lineno, node.lineno)]))


def install() -> bool:
    """Put the memos in place (once per process); False where disabled or where this Taichi lacks
    the functions they wrap."""
    if _installed:
        return True
    if not ENABLED:
        return False
    try:
        from taichi.lang import kernel_impl
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
        original_pos_info = ASTTransformerContext.get_pos_info
        original_lines, original_file = kernel_impl.getsourcelines, kernel_impl.getsourcefile
    except (ImportError, AttributeError) as exc:
        log.debug("Taichi front-end memos not installed: %s", exc)
        return False

    pos_memo: dict = {}
    source_memo: dict = {}  # (which lookup, the function's code object) -> its answer

    def get_pos_info(self, node):
        key = pos_info_key(self, node)
        text = pos_memo.get(key)
        if text is None:
            text = pos_memo[key] = original_pos_info(self, node)
        return text

    def remembered(original, name):
        # a function's code object stands for its source (file, first line) for the process's life
        def lookup(func):
            code = getattr(func, "__code__", None)
            if code is None:
                return original(func)
            if (name, code) not in source_memo:
                source_memo[name, code] = original(func)
            return source_memo[name, code]
        return lookup

    lines = remembered(original_lines, "lines")

    def source_lines(func):
        text, start = lines(func)
        return list(text), start  # a list of its own, so Taichi cannot change what is remembered

    ASTTransformerContext.get_pos_info = get_pos_info
    kernel_impl.getsourcelines = source_lines
    kernel_impl.getsourcefile = remembered(original_file, "file")
    _installed.update(pos_info=original_pos_info, pos_memo=pos_memo, source_memo=source_memo)
    return True


def memo_sizes() -> dict[str, int]:
    """Entries remembered so far (for tests and benchmarks)."""
    return {"pos_info": len(_installed.get("pos_memo", {})), "source": len(_installed.get("source_memo", {}))}
