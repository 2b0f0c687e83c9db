"""The MCU image report (tools/target/report.py): call graph, stack depth, double helpers."""
from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tools" / "target"))

import report  # noqa: E402

DIS = """
08000100 <tick>:
 8000100:	b510      	push	{r4, lr}
 8000102:	ed2d 8b02 	vpush	{d8}
 8000106:	b082      	sub	sp, #8
 8000108:	f000 f800 	bl	8000200 <step>
 800010c:	4798      	blx	r3
 800010e:	bd10      	pop	{r4, pc}

08000200 <step>:
 8000200:	e92d 4ff0 	stmdb	sp!, {r4, r5, r6, r7, r8, r9, sl, fp, lr}
 8000204:	2800      	cmp	r0, #0
 8000206:	d001      	beq.n	800020c <step+0xc>
 8000208:	f000 b800 	b.w	8000300 <leaf>
 800020c:	f000 f800 	bl	8000400 <__aeabi_dmul>
 8000210:	e8bd 8ff0 	ldmia.w	sp!, {r4, r5, r6, r7, r8, r9, sl, fp, pc}

08000300 <leaf>:
 8000300:	f2ad 4d04 	subw	sp, sp, #1028	@ 0x404
 8000304:	4770      	bx	lr

08000400 <__aeabi_dmul>:
 8000400:	4770      	bx	lr

08000500 <loop_a>:
 8000500:	f000 f800 	bl	8000600 <loop_b>
08000600 <loop_b>:
 8000600:	f000 f800 	bl	8000500 <loop_a>
"""


def test_disassembly_calls_tail_calls_indirect_and_prologue() -> None:
    f = report.parse_disassembly(DIS)
    assert f["tick"].calls == {"step"}
    assert f["tick"].indirect                       # blx r3
    assert f["tick"].frame_bytes == 8 + 8 + 8    # push 2 regs, vpush d8, sub sp #8
    assert f["step"].calls == {"leaf", "__aeabi_dmul"}  # b.w to another function = tail call
    assert "step" not in f["step"].calls            # beq inside itself is no call
    assert f["step"].frame_bytes == 36
    assert f["leaf"].frame_bytes == 1028
    assert not f["leaf"].indirect                   # bx lr is a return


def test_su_frames_win_over_prologue_and_the_deepest_path_is_found() -> None:
    f = report.parse_disassembly(DIS)
    su = report.parse_su("a.c:1:1:tick\t40\tstatic\nb.c:2:1:step\t48\tstatic\n"
                         "c.c:3:1:helper\t8\tdynamic,bounded\n")
    r = report.worst_stack("tick", f, su, {"tick": ["step"]})
    assert [p[0] for p in r.path] == ["tick", "step", "leaf"]
    assert r.bytes == 40 + 48 + 1028
    assert r.path[2][2] == "disassembly" and r.path[0][2] == "su"
    assert r.problems == []


def test_unresolved_indirect_call_and_recursion_are_problems() -> None:
    f = report.parse_disassembly(DIS)
    r = report.worst_stack("tick", f, {}, {})
    assert any("indirect call not resolved" in p for p in r.problems)
    loop = report.worst_stack("loop_a", f, {}, {})
    assert any(p.startswith("recursion: loop_a > loop_b > loop_a") for p in loop.problems)
    su = report.parse_su("c.c:3:1:step\t8\tdynamic,bounded\n")
    dyn = report.worst_stack("step", f, su, {})
    assert any("dynamic" in p for p in dyn.problems)


def test_double_helpers_are_found_where_they_are_called() -> None:
    f = report.parse_disassembly(DIS)
    names = report.reachable("tick", f, {})
    assert names == {"tick", "step", "leaf", "__aeabi_dmul"}
    assert report.double_callers(names, f) == [("step", "__aeabi_dmul")]
    for helper in ("__aeabi_dadd", "__aeabi_f2d", "__aeabi_ul2d", "__adddf3", "__truncdfsf2",
                   "__extendsfdf2", "__aeabi_cdcmple", "__floatsidf"):
        assert report.DOUBLE_HELPER.match(helper), helper
    for single in ("__aeabi_fadd", "__aeabi_ul2f", "__aeabi_uldivmod", "__aeabi_idiv",
                   "__udivmoddi4", "__ieee754_expf", "memcpy"):
        assert not report.DOUBLE_HELPER.match(single), single
