"""make mutate: mutation testing of the safety-critical modules (mutation/modules.toml).

C modules: the operator-level mutants of mutation/c_mutants.py. Each mutant is one file
of the firmware core or the protocol library changed once; only that file is recompiled
and the module's test programs relinked and run, each with a timeout (10 x its baseline,
at least 5 s). A test that fails, crashes or times out kills the mutant; a mutant that
does not compile is "invalid" and not counted.

Python modules: cosmic-ray (pinned in uv.lock), with the operators listed in PY_OPERATORS
(the Python counterparts of the C operators); the others are reported as filtered. The
module is mutated in a private copy of the package tree (build/mutation/py/<id>/, every
other file a symbolic link), found first on PYTHONPATH, so the work tree never changes.

Every mutant not killed is printed with its key; the keys listed in
mutation/equivalents.txt (with the reason) are the reviewed equivalent mutants, excluded
from the score and printed as such. Scores: killed / (total - equivalent - invalid).

    python mutation/run.py [--module ID ...] [--fast] [--doc docs/mutation.md]

--fast runs only the mutants of mutation/fast.txt and fails if any survives (make test).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import importlib.util
import os
from pathlib import Path
import re
import shlex
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, str(Path(__file__).resolve().parent))
import c_mutants  # noqa: E402
import py_fork  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
# host/docblock.py by its path: this runner does not import the cinegen package it mutates
_spec = importlib.util.spec_from_file_location("docblock", ROOT / "host" / "docblock.py")
docblock = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(docblock)

BUILD = Path(os.environ.get("CINEGEN_MUTATION_BUILD", ROOT / "build" / "mutation"))
C_LIBRARY = sorted(
    [*(ROOT / "firmware/core").glob("*.c"), ROOT / "firmware/ports/host/cg_host_port.c",
     ROOT / "protocol/c/cg_frame.c", *(ROOT / "protocol/c/generated").glob("*.c")]
)
C_INCLUDES = ["firmware/core", "firmware/ports/host", "firmware/tests", "protocol/c",
              "protocol/c/generated", "protocol/tests/c"]
C_FLAGS = ["-std=c11", "-DNDEBUG", "-DCG_HAVE_PROTOCOL=1", "-w"]
PACKAGE_DIRS = {"host": "cinegen", "protocol": "cinegen/protocol", "raff": "cinegen/raff",
                "sim": "cinegen/sim"}
# cosmic-ray operators used (regular expressions on its operator names)
PY_OPERATORS = [
    r"core/ReplaceComparisonOperator_(Lt_LtE|LtE_Lt|Gt_GtE|GtE_Gt|Lt_GtE|Gt_LtE|LtE_Gt|GtE_Lt"
    r"|Eq_NotEq|NotEq_Eq|Is_IsNot|IsNot_Is|In_NotIn|NotIn_In)",
    r"core/ReplaceBinaryOperator_(Add_Sub|Sub_Add|Mul_Div|Div_Mul)",
    r"core/NumberReplacer", r"core/AddNot", r"core/ReplaceAndWithOr", r"core/ReplaceOrWithAnd",
    r"core/ReplaceTrueWithFalse", r"core/ReplaceFalseWithTrue", r"core/ZeroIterationForLoop",
    r"core/ExceptionReplacer", r"core/ReplaceContinueWithBreak", r"core/ReplaceBreakWithContinue",
]


# a line that compares (not an annotation's `->`): where NumberReplacer is kept
PY_COMPARES = re.compile(r"(?<![-=])[<>]=?|==|!=")


@dataclass
class Result:
    key: str
    line: int
    outcome: str  # killed | survived | equivalent | invalid | not-run | filtered


@dataclass
class ModuleRun:
    id: str
    title: str
    goal: float
    results: list[Result] = field(default_factory=list)
    seconds: float = 0.0

    def count(self, outcome: str) -> int:
        return sum(r.outcome == outcome for r in self.results)

    @property
    def scored(self) -> int:
        return self.count("killed") + self.count("survived") + self.count("not-run")

    @property
    def score(self) -> float:
        return 100.0 * self.count("killed") / self.scored if self.scored else 100.0


def read_key_file(path: Path) -> dict[str, str]:
    """Keys (and the text after ' :: ', the reason) from a reviewed list; # comments."""
    keys = {}
    if path.exists():
        for line in path.read_text().splitlines():
            if line.strip() and not line.lstrip().startswith("#"):
                key, _, reason = line.partition(" :: ")  # C and Python keys never hold " :: "
                keys[key.strip()] = reason.strip()
    return keys


def log(msg: str) -> None:
    print(msg, flush=True)


# --- C ---------------------------------------------------------------------------------

def _cc(src: Path, obj: Path, quiet: bool = False, opt: str = "-O1") -> bool:
    obj.parent.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", *C_FLAGS, opt, *(f"-I{ROOT / i}" for i in C_INCLUDES), "-c", str(src), "-o", str(obj)]
    return subprocess.run(cmd, capture_output=quiet, check=not quiet).returncode == 0


def _obj(src: Path) -> Path:
    return BUILD / "c" / "obj" / src.relative_to(ROOT).with_suffix(".o")


def _link(objs: list[Path], out: Path) -> bool:
    out.parent.mkdir(parents=True, exist_ok=True)
    return subprocess.run(["gcc", *map(str, objs), "-lm", "-o", str(out)],
                          capture_output=True).returncode == 0


def _run_test(exe: Path, args: list[str], timeout: float) -> bool:
    """True if the test passes."""
    try:
        p = subprocess.run([str(exe), *args], cwd=ROOT, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False
    return p.returncode == 0


def run_c(mod: dict, equivalents: dict[str, str], only: set[str] | None) -> ModuleRun:
    run = ModuleRun(mod["id"], mod["title"], mod["goal"])
    t0 = time.monotonic()
    source = ROOT / mod["source"]
    tests = [[ROOT / s for s in t.split("+")] for t in mod["tests"]]
    args = mod.get("args", [])
    for src in {*C_LIBRARY, *(s for t in tests for s in t)}:
        obj = _obj(src)
        if not obj.exists() or obj.stat().st_mtime < src.stat().st_mtime or \
                any(obj.stat().st_mtime < h.stat().st_mtime for i in C_INCLUDES for h in (ROOT / i).glob("*.h")):
            _cc(src, obj)
    library = [_obj(s) for s in C_LIBRARY]
    # the baseline: every test passes on the unmutated code; its time sets the timeout
    timeouts = []
    for k, t in enumerate(tests):
        exe = BUILD / "c" / mod["id"] / f"base{k}"
        if not _link(library + [_obj(s) for s in t], exe):
            raise SystemExit(f"mutate: {mod['id']}: the test {t[0].name} does not link")
        s = time.monotonic()
        if not _run_test(exe, args, 600):
            raise SystemExit(f"mutate: {mod['id']}: {t[0].name} fails without any mutant: fix it first")
        timeouts.append(max(5.0, 10 * (time.monotonic() - s)))
    mutants = c_mutants.generate(mod["source"], source.read_text())
    mut_src = BUILD / "c" / mod["id"] / "mutant" / source.name
    mut_obj = mut_src.with_suffix(".o")
    mut_src.parent.mkdir(parents=True, exist_ok=True)
    others = [o for o in library if o != _obj(source)]
    order = list(range(len(tests)))
    for n, m in enumerate(mutants):
        if n and n % 50 == 0 and only is None:
            log(f"  {n} of {len(mutants)} mutants, {time.monotonic() - t0:.0f} s")
        if only is not None and m.key not in only:
            continue
        if m.key in equivalents:
            run.results.append(Result(m.key, m.line, "equivalent"))
            continue
        if time.monotonic() - t0 > mod["budget_s"]:
            run.results.append(Result(m.key, m.line, "not-run"))
            continue
        mut_src.write_text(f'#line 1 "{source}"\n' + m.source)
        if not _cc(mut_src, mut_obj, quiet=True, opt="-O0"):  # -O0: a third of the compile time
            run.results.append(Result(m.key, m.line, "invalid"))
            continue
        killed = False
        for k in order:
            exe = BUILD / "c" / mod["id"] / f"mut{k}"
            if not _link(others + [mut_obj] + [_obj(s) for s in tests[k]], exe):
                killed = True  # cannot even link: not a program the tests accept
            elif not _run_test(exe, args, timeouts[k]):
                killed = True
            if killed:
                order.remove(k)  # the test that killed this mutant goes first for the next:
                order.insert(0, k)  # neighbouring mutants tend to die by the same test
                break
        run.results.append(Result(m.key, m.line, "killed" if killed else "survived"))
        if not killed and only is None:
            log(f"  survived l.{m.line}: {m.key}")
    run.seconds = time.monotonic() - t0
    return run


# --- Python (cosmic-ray) ---------------------------------------------------------------

def _package_tree(mod_id: str, source: str) -> tuple[Path, str]:
    """A copy of the cinegen package tree of links, with `source` a real copy. Returns
    the tree and the module's path inside it."""
    tree = BUILD / "py" / mod_id
    if tree.exists():
        shutil.rmtree(tree)
    for part, pkg in PACKAGE_DIRS.items():
        for path in (ROOT / part).rglob("*"):
            rel = path.relative_to(ROOT / part)
            if "__pycache__" in rel.parts or (rel.parts and rel.parts[0] == "tests") or path.is_dir():
                continue
            dst = tree / pkg / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.symlink_to(path)
    top, _, rest = source.partition("/")
    inside = f"{PACKAGE_DIRS[top]}/{rest}"
    (tree / inside).unlink()
    shutil.copyfile(ROOT / source, tree / inside)
    return tree, inside


def _py_key(source: str, lines: list[str], row: int, op: str) -> str:
    text = " ".join(lines[row - 1].split()) if 0 < row <= len(lines) else "?"
    return f"{source} | {text} | {op}"


def run_py(mod: dict, equivalents: dict[str, str], only: set[str] | None) -> ModuleRun:
    run = ModuleRun(mod["id"], mod["title"], mod["goal"])
    t0 = time.monotonic()
    tree, inside = _package_tree(mod["id"], mod["source"])
    venv = ROOT / ".venv" / "bin"
    test_args = [t if t.startswith("-") or mod["tests"][k - 1:k] == ["-k"] else str(ROOT / t)
                 for k, t in enumerate(mod["tests"])]
    tests = " ".join(shlex.quote(t) for t in test_args)
    cfg = tree / "cosmic-ray.toml"
    cfg.write_text(
        "[cosmic-ray]\n"
        f'module-path = "{inside}"\n'
        "timeout = 120.0\n"
        "excluded-modules = []\n"
        f'test-command = "{venv}/python -m pytest -x -q -p no:cacheprovider -p no:randomly '
        f'--rootdir {ROOT} {tests}"\n'
        '[cosmic-ray.distributor]\nname = "local"\n'
    )
    db = tree / "session.sqlite"
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    subprocess.run([str(venv / "cosmic-ray"), "init", str(cfg), str(db)], cwd=tree, env=env, check=True)
    # the baseline (the tests pass on the unmutated copy) is py_fork's traced run
    lines = (ROOT / mod["source"]).read_text().splitlines()
    keep = re.compile("|".join(f"(?:{o})$" for o in PY_OPERATORS))
    con = sqlite3.connect(db)
    specs = con.execute("select job_id, operator_name, start_pos_row, definition_name from mutation_specs "
                        "order by start_pos_row, start_pos_col, operator_name, occurrence").fetchall()
    functions = set(mod.get("functions", []))
    seen: dict[str, int] = {}
    keys, skip = {}, []
    outside = set()
    for job, op, row, definition in specs:
        if functions and definition not in functions:
            outside.add(job)  # not one of the module's functions under test
        k = _py_key(mod["source"], lines, row, op)
        n = seen.get(k, 0)
        seen[k] = n + 1
        k = f"{k} #{n}" if n else k
        keys[job] = (k, row)
        if op == "core/NumberReplacer" and not PY_COMPARES.search(" ".join(lines[row - 1].split())):
            outside.add(job)  # like the C `const` operator: numbers on comparing lines only
        if not keep.match(op) or job in outside or k in equivalents or (only is not None and k not in only):
            skip.append(job)
    con.close()
    _mark_skipped(db, skip)
    budget = mod["budget_s"] - (time.monotonic() - t0)
    py_fork.run_session(db, tree, ROOT, test_args, budget, set(skip), log)
    con = sqlite3.connect(db)
    outcomes = dict(con.execute("select job_id, coalesce(test_outcome, worker_outcome) from work_results"))
    con.close()
    for job, (k, row) in keys.items():
        op = k.split(" | ")[-1]
        if job in outside:
            continue
        if k in equivalents:
            outcome = "equivalent"
        elif only is not None and k not in only:
            continue
        elif not keep.match(op.split(" #")[0]):
            outcome = "filtered"
        else:
            o = outcomes.get(job)
            o = o.lower() if o else None  # the session stores KILLED, SURVIVED, ...
            outcome = {"killed": "killed", "survived": "survived", "incompetent": "invalid",
                       None: "not-run"}.get(o, "killed" if o in ("exception", "abnormal") else "not-run")
        run.results.append(Result(k, row, outcome))
    run.seconds = time.monotonic() - t0
    return run


def _mark_skipped(db: Path, jobs: list[str]) -> None:
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(db), WorkDB.Mode.open) as work_db:
        work_db.set_multiple_results(jobs, WorkResult(worker_outcome=WorkerOutcome.SKIPPED))


# --- report ----------------------------------------------------------------------------

def report(runs: list[ModuleRun], equivalents: dict[str, str]) -> bool:
    ok = True
    for r in runs:
        log(f"\n== {r.id}: {r.title}")
        for res in sorted(r.results, key=lambda x: x.line):
            if res.outcome == "survived":
                log(f"  SURVIVED  l.{res.line}: {res.key}")
            elif res.outcome == "not-run":
                log(f"  NOT RUN   l.{res.line}: {res.key} (module budget spent)")
            elif res.outcome == "equivalent":
                log(f"  equivalent l.{res.line}: {res.key} :: {equivalents[res.key]}")
        met = r.score >= r.goal
        ok = ok and met and r.count("not-run") == 0
        log(f"  {r.id}: {r.count('killed')} of {r.scored} killed = {r.score:.1f} % (goal {r.goal:.0f} %"
            f"{'' if met else ', NOT MET'}); {r.count('equivalent')} equivalent, {r.count('invalid')} "
            f"invalid, {r.count('filtered')} filtered, {r.count('not-run')} not run; {r.seconds:.0f} s")
    return ok


def table(runs: list[ModuleRun]) -> str:
    rows = ["| module | mutants | equivalent | invalid | killed | survived | not run | score | goal | time (s) |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in runs:
        total = len(r.results) - r.count("filtered")
        rows.append(f"| {r.title} | {total} | {r.count('equivalent')} | {r.count('invalid')} | "
                    f"{r.count('killed')} | {r.count('survived')} | {r.count('not-run')} | "
                    f"{r.score:.1f} % | {r.goal:.0f} % | {r.seconds:.0f} |")
    return "\n".join(rows)


def write_doc(doc: Path, runs: list[ModuleRun], survivors: list[str], total_s: float, whole: bool,
              sources: list[str], order: list[str]) -> None:
    """The score table between the markers: the rows (and survivors) of the modules run
    now replace theirs, the other modules' stay as the last run left them."""
    begin, end = "<!-- mutate:begin -->", "<!-- mutate:end -->"
    old = docblock.read_block(doc, begin, end, "mutate").splitlines()
    old_rows = [ln for ln in old if ln.startswith("| ") and not ln.startswith(("| module", "| ---"))]
    old_surv = [ln for ln in old if ln.startswith("- `")]
    old_when = [ln for ln in old if ln.startswith("Whole run")]
    new_rows = table(runs).splitlines()
    titles = {r.title for r in runs}
    body = [ln for ln in old_rows if ln.split(" | ")[0][2:] not in titles] + new_rows[2:]
    rank = {t: k for k, t in enumerate(order)}
    body.sort(key=lambda ln: rank.get(ln.split(" | ")[0][2:], len(rank)))  # modules.toml order
    rows = new_rows[:2] + body
    surv = [ln for ln in old_surv if not any(ln[3:].startswith(s + " | ") for s in sources)]
    surv += [f"- `{s}`" for s in survivors]
    when = (f"Whole run: {total_s / 60:.1f} min (`make mutate`, `nice -n 15`, on the shared 2-core "
            f"machine).") if whole else (old_when[0] if old_when else "")
    inner = ("\n" + "\n".join(rows) + f"\n\n{when}\n\nSurvivors:\n\n" +
             ("\n".join(surv) if surv else "- none") + "\n")
    docblock.write_block(doc, begin, end, inner, "mutate")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--module", action="append", help="only these module ids")
    ap.add_argument("--fast", action="store_true", help="only the mutants of mutation/fast.txt")
    ap.add_argument("--keys", type=Path, help="like --fast, with the mutant keys of this file")
    ap.add_argument("--doc", type=Path, help="write the score table into this Markdown file")
    ap.add_argument("--budget", type=float, help="seconds per module instead of modules.toml's budget_s")
    a = ap.parse_args(argv)
    modules = tomllib.loads((ROOT / "mutation/modules.toml").read_text())["module"]
    known = {m["id"] for m in modules}
    for m in a.module or []:
        if m not in known:
            print(f"mutate: no module {m!r}; the modules are {', '.join(sorted(known))}", file=sys.stderr)
            return 2
    equivalents = read_key_file(ROOT / "mutation/equivalents.txt")
    if a.keys is not None:
        a.fast = True
    only = set(read_key_file(a.keys or ROOT / "mutation/fast.txt")) if a.fast else None
    runs = []
    t0 = time.monotonic()
    for mod in modules:
        if a.module and mod["id"] not in a.module:
            continue
        if a.budget is not None:
            mod["budget_s"] = a.budget
        if only is not None and not any(k.startswith(mod["source"] + " | ") for k in only):
            continue
        log(f"mutate: {mod['id']} ...")
        runs.append((run_c if mod["kind"] == "c" else run_py)(mod, equivalents, only))
    total = time.monotonic() - t0
    if a.fast:
        ran = {res.key for r in runs for res in r.results}
        missing = sorted(only - ran)
        bad = [res.key for r in runs for res in r.results if res.outcome not in ("killed",)]
        for k in missing:
            log(f"  FAST MUTANT NOT FOUND (the code changed: update mutation/fast.txt): {k}")
        for k in bad:
            log(f"  FAST MUTANT NOT KILLED: {k}")
        n = sum(len(r.results) for r in runs)
        log(f"mutate-fast: {total:.0f} s")
        log(f"mutate-fast: {n - len(bad)} passed, {len(bad) + len(missing)} failed")
        return 0 if not bad and not missing else 1
    ok = report(runs, equivalents)
    log(f"\nmutate: {total / 60:.1f} min")
    if a.doc:
        survivors = [res.key for r in runs for res in r.results if res.outcome == "survived"]
        write_doc(a.doc, runs, survivors, total, whole=not a.module and a.budget is None,
                  sources=[m["source"] for m in modules if not a.module or m["id"] in a.module],
                  order=[m["title"] for m in modules])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
