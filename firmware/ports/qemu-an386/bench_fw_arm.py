"""make bench-fw-arm: instruction counts, stack depth and memory of the ARM images.

1. Builds the presets qemu-an386 (firmware + bench image) and stm32g474.
2. Runs the bench image (an386_bench.c) twice under QEMU -icount shift=0,sleep=off, where
   virtual time advances 1 ns per instruction: per-call instruction counts of the 1 kHz
   tick, the six-motor current update, their framing parts, and the empty-call baseline
   measured in the same run; the two runs must agree (determinism).
3. Worst-case stack depth of both images (firmware/cmake/cg_stack_depth.py, from GCC's
   -fcallgraph-info=su graphs), next to the peak the bench measured by stack painting.
4. Flash and RAM of both images against their regions.
Writes a Markdown table between the bench markers of docs/firmware.md's
"Microcontroller ports" section and prints it.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "firmware" / "cmake"))
import cg_stack_depth  # noqa: E402

# host/docblock.py by its path: the firmware's scripts do not import the cinegen package
_spec = importlib.util.spec_from_file_location("docblock", REPO / "host" / "docblock.py")
docblock = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(docblock)

BEGIN, END = "<!-- bench-fw-arm:begin -->", "<!-- bench-fw-arm:end -->"
TICK_BUDGET, CURRENT_BUDGET = 5000, 1000
# the local contact model's own line (issue 20): 4 slots x (age, depth, law ~100) +
# the port observer (~60) + one contact frame's decode every 5th tick; 1,000 is
# 5.9 us of a 170 MHz core per 1 ms tick (0.6 %), before flash wait states
CONTACT_BUDGET = 1000
CPU_HZ = 170e6  # STM32G474

# Preemption levels, highest first (an386_regs.h, g474_regs.h priorities).
LEVELS = {
    "qemu-an386": [["cm4_fault_handler", "DUALTIMER_IRQHandler"], ["TIMER1_IRQHandler"],
                   ["UART0RX_IRQHandler", "UART0TX_IRQHandler", "UARTOVF_IRQHandler"],
                   ["TIMER0_IRQHandler"]],
    "stm32g474": [["cm4_fault_handler", "NMI_Handler"], ["ADC1_2_IRQHandler"],
                  ["FDCAN1_IT0_IRQHandler", "LPUART1_IRQHandler"], ["TIM6_DAC_IRQHandler"]],
}
IMAGES = {  # preset -> (image target, flash region bytes, RAM region bytes, stack reserved)
    "qemu-an386": ("cinegen_an386", 0x3F0000, 0x400000),
    "stm32g474": ("cinegen_stm32g474", 224 * 1024, 128 * 1024),
}
LIBS = ["firmware/CMakeFiles/cinegen_fw_core.dir", "protocol/CMakeFiles/cinegen_protocol.dir",
        "sim/CMakeFiles/cinegen_plant.dir"]


def run(cmd, **kw) -> str:
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"bench-fw-arm: {' '.join(map(str, cmd))} failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    return r.stdout


def build(preset: str, targets: list[str]) -> Path:
    bdir = REPO / "build" / preset
    if not (bdir / "CMakeCache.txt").exists():
        run(["cmake", "--preset", preset])
    run(["cmake", "--build", str(bdir), "--parallel", "2", "--target", *targets])
    return bdir


def bench(elf: Path) -> dict[str, int]:
    out = run(["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
               "-serial", "stdio", "-icount", "shift=0,sleep=off",
               "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)],
              timeout=300, stdin=subprocess.DEVNULL)
    vals = {m.group(1): int(m.group(2)) for m in re.finditer(r"BENCH (\w+)=(\d+)", out)}
    if vals.get("done") != 1:
        sys.exit(f"bench-fw-arm: the bench image did not finish:\n{out[-2000:]}")
    return vals


def symbols(elf: Path, *names: str) -> list[int]:
    from elftools.elf.elffile import ELFFile

    with open(elf, "rb") as f:
        tab = ELFFile(f).get_section_by_name(".symtab")
        return [tab.get_symbol_by_name(n)[0]["st_value"] for n in names]


def memory(elf: Path, flash_region: int, ram_region: int) -> dict:
    vec, eflash, ram0, eram, stack = symbols(elf, "cm4_vectors", "_eflash_image", "_sdata",
                                             "_end_of_static_ram", "CG_STACK_SIZE")
    return {"flash": eflash - vec, "flash_region": flash_region, "ram": eram - ram0,
            "stack": stack, "ram_region": ram_region}


def table(b: dict, stacks: dict, mem: dict) -> str:
    def ins(key):
        return b[key] / 100.0

    base = ins("baseline_x100")
    tick, cur = ins("tick_x100") - base, ins("current_x100") - base
    enc, dec = ins("frame_encode_x100") - base, ins("deframe_x100") - base
    model = ins("tick_model_x100") - base
    ok = lambda v, budget: "yes" if v <= budget else "**no**"  # noqa: E731
    lines = [
        "Instructions per call on the Cortex-M4F build (QEMU `-icount shift=0`: 1 ns of",
        "virtual time per instruction, counted by the 25 MHz dual timer, 1000 ticks and",
        "10 000 current updates in state forces_enabled, baseline = empty call through the",
        "same timing code, subtracted; two runs gave identical counts). One count = 40",
        "instructions, so a single call is known to +-40; the means are over calls of",
        "varying length. Cycles on the STM32G474 are higher than instructions (flash wait",
        "states, FPU and load latencies).",
        "",
        "| workload | mean instructions | max (+-40) | budget | within | share of a 170 MHz core |",
        "| --- | ---: | ---: | ---: | :---: | ---: |",
        f"| baseline (empty call + timer reads) | {base:.1f} | {b['baseline_max']} | - | - | - |",
        f"| 1 kHz haptic tick (`cg_device_tick`) | {tick:.0f} | {b['tick_max']} | {TICK_BUDGET} | "
        f"{ok(tick, TICK_BUDGET)} | {100 * tick * 1e3 / CPU_HZ:.2f} % at 1 kHz |",
        f"| 1 kHz haptic tick with a local contact model (issue 20): {b['model_slots']} planes in contact, "
        f"a `host_contact_fd` received every 5th tick | {model:.0f} | {b['tick_model_max']} | {TICK_BUDGET} | "
        f"{ok(model, TICK_BUDGET)} | {100 * model * 1e3 / CPU_HZ:.2f} % at 1 kHz |",
        f"| part of it: what the contact model adds (tick with model - tick; max - max) | {model - tick:.0f} | "
        f"{b['tick_model_max'] - b['tick_max']} | {CONTACT_BUDGET} | {ok(model - tick, CONTACT_BUDGET)} | "
        f"{100 * (model - tick) * 1e3 / CPU_HZ:.2f} % at 1 kHz |",
        f"| six-motor current update (`cg_device_current_step`) | {cur:.0f} | {b['current_max']} | "
        f"{CURRENT_BUDGET} | {ok(cur, CURRENT_BUDGET)} | {100 * cur * 1e4 / CPU_HZ:.2f} % at 10 kHz |",
        f"| part of the tick: COBS+CRC framing of the 48-byte `dev_state_fd` | {enc:.0f} | - | - | - | - |",
        f"| part of the tick: deframing one {b['deframe_bytes']}-byte `host_wrench_fd` | {dec:.0f} | - | - | - | - |",
    ]
    if "plant_step_x100" in b:
        plant = ins("plant_step_x100") - base
        lines.append(f"| not firmware: one 100 us step of the sim/plant model (QEMU image only) | "
                     f"{plant:.0f} | - | - | - | {100 * plant * 1e4 / 125e6:.0f} % of QEMU's 125 MHz core at 10 kHz |")
    lines += [
        "",
        "| image | flash used / region | static RAM / region | stack reserved | worst-case stack (call graph) | measured peak (bench) |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for preset, m in mem.items():
        s = stacks[preset]
        peak = f"{b['stack_peak_bytes']} B (tick + current paths)" if preset == "qemu-an386" else "-"
        lines.append(
            f"| {IMAGES[preset][0]}.elf | {m['flash']} B / {m['flash_region'] // 1024} KiB "
            f"({100 * m['flash'] / m['flash_region']:.1f} %) | {m['ram']} B / "
            f"{m['ram_region'] // 1024} KiB ({100 * m['ram'] / m['ram_region']:.1f} %) | "
            f"{m['stack']} B | {s['total']} B | {peak} |")
    lines.append("")
    lines.append("Worst-case stack = main path + per preemption level the deepest handler "
                 "+ a 108-byte FP exception frame:")
    for preset, s in stacks.items():
        parts = " + ".join(f"{lv['worst']} {lv['bytes']}" for lv in s["levels"])
        lines.append(f"- {preset}: Reset_Handler/main {s['main']} + {parts} "
                     f"+ {len(s['levels'])} x 108 = **{s['total']} B**")
    return "\n".join(lines) + "\n"


def write_doc(doc: Path, text: str) -> None:
    docblock.write_block(doc, BEGIN, END, f"\n{text}", "bench-fw-arm")  # text ends in its newline


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "firmware.md")
    ap.add_argument("--no-doc", action="store_true")
    a = ap.parse_args(argv)
    qb = build("qemu-an386", ["cinegen_an386", "cinegen_an386_bench"])
    sb = build("stm32g474", ["cinegen_stm32g474"])
    bench_elf = qb / "firmware" / "ports" / "qemu-an386" / "cinegen_an386_bench.elf"
    first, second = bench(bench_elf), bench(bench_elf)
    if first != second:
        sys.exit(f"bench-fw-arm: two runs differ (not deterministic): {first} vs {second}")
    if first.get("q16_mismatch", 1) != 0:
        sys.exit(f"bench-fw-arm: cg_q16 on the M4F differs from the portable form ({first})")
    if first.get("model_slots") != 4 or first.get("model_rendered") != 0xF:
        sys.exit(f"bench-fw-arm: the contact-model workload did not render its 4 planes ({first})")
    if first["state_during"] != 4:
        sys.exit(f"bench-fw-arm: device not in forces_enabled during the bench ({first})")
    stacks, mem = {}, {}
    for preset, bdir in (("qemu-an386", qb), ("stm32g474", sb)):
        target, flash_region, ram_region = IMAGES[preset]
        elf = bdir / "firmware" / "ports" / preset / f"{target}.elf"
        dirs = [bdir / "firmware" / "ports" / preset / "CMakeFiles" / f"{target}.dir"]
        dirs += [bdir / d for d in LIBS if (bdir / d).exists()]
        stacks[preset] = cg_stack_depth.analyse(dirs, elf, LEVELS[preset])
        mem[preset] = memory(elf, flash_region, ram_region)
    text = table(first, stacks, mem)
    print(text)
    if not a.no_doc:
        write_doc(a.doc, text)
        print(f"bench-fw-arm: table written to {a.doc.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
