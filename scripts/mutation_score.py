"""How strong each chapter's probes are: the mutation score of every graded function.

Each mutant (:mod:`cgfs.teaching.material.mutants`) is the reference's function
with one operator, comparison, constant or argument changed, written out as a
student's file that defines only that function.  It is checked, in the sandbox
as any file is, on the checks of its function's exercises.  A mutant is
*killed* when some check fails.  A mutant that survives is either
*equivalent* (it computes the same values as the book on every input the
chapter can give it, so no probe could tell them apart; each such mutant is
listed with its reason in the chapter's ``equivalent_mutants.toml``) or a
gap in the probes.  The score is killed / (mutants - equivalent).

    .venv/bin/python scripts/mutation_score.py              # every chapter; prints the table
    .venv/bin/python scripts/mutation_score.py --chapter 3 --function trace_ray --survivors
    .venv/bin/python scripts/mutation_score.py --write-doc  # the table into docs/mistakes.md

It takes a few minutes (one sandboxed check per mutant, two at a time).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cgfs.teaching.checking.checker import Checker  # noqa: E402
from cgfs.teaching.material.chapter import load_chapter  # noqa: E402
from cgfs.teaching.material.mutants import equivalent_mutants, mutants  # noqa: E402

DOC = ROOT / "docs" / "mistakes.md"
BEGIN, END = "<!-- mutation-score:begin -->", "<!-- mutation-score:end -->"


@dataclass
class Row:
    chapter: int
    function: str
    total: int = 0
    killed: int = 0
    equivalent: int = 0
    survivors: list | None = None  #: names of the mutants alive that are not listed as equivalent
    alive_equivalent: list | None = None  #: (name, why) of the listed ones

    @property
    def score(self) -> float:
        counted = self.total - self.equivalent
        return self.killed / counted if counted else 1.0


def score(number: int, functions: list[str] | None, jobs: int) -> list[Row]:
    chapter = load_chapter(number)
    checker = Checker(chapter, task_seconds=2.0)
    listed = equivalent_mutants(chapter.contract)
    rows = []
    for function in chapter.functions:
        if functions and function not in functions:
            continue
        exercises = [replace(e, checks=tuple(c for c in e.checks if c.function == function)) for e in chapter.exercises]
        exercises = [e for e in exercises if e.checks]
        made = mutants(chapter.contract, function)

        def killed(m, exercises=exercises):
            report = checker.check(m.source, exercises, name=m.name, integrated=False, earlier=False)
            if report.status == "grader-error":
                raise RuntimeError(f"{m.name}: the grader could not run its checks ({report.grader_error})")
            if not report.loaded or any(r.not_implemented for r in report.results):  # a mutant that never ran
                raise RuntimeError(f"{m.name}: the mutant's file did not load: {report.load_error}")
            return not report.passed

        with ThreadPoolExecutor(jobs) as pool:
            verdicts = list(pool.map(killed, made))
        row = Row(number, function, len(made), sum(verdicts), survivors=[], alive_equivalent=[])
        for m, dead in zip(made, verdicts):
            if dead and m.name in listed:
                raise SystemExit(f"{m.name} is listed as equivalent in chapter {number}, but a check kills it")
            if not dead:
                if m.name in listed:
                    row.equivalent += 1
                    row.alive_equivalent.append((m.name, listed[m.name]))
                else:
                    row.survivors.append(m.name)
        rows.append(row)
    return rows


def table(rows: list[Row]) -> str:
    out = [
        "| chapter | function | mutants | killed | equivalent | alive, not equivalent | score |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(f"| {r.chapter} | `{r.function}` | {r.total} | {r.killed} | {r.equivalent} | "
                   f"{len(r.survivors)} | {100 * r.score:.0f} % |")  # fmt: skip
    total = sum(r.total for r in rows)
    killed = sum(r.killed for r in rows)
    equivalent = sum(r.equivalent for r in rows)
    alive = sum(len(r.survivors) for r in rows)
    out.append(f"| all | | {total} | {killed} | {equivalent} | {alive} | "
               f"{100 * killed / max(1, total - equivalent):.0f} % |")  # fmt: skip
    lines = ["\n".join(out), ""]
    equivalents = [(r.chapter, name, why) for r in rows for name, why in r.alive_equivalent]
    if equivalents:
        lines.append("The mutants alive that are equivalent, and why no probe can kill them:")
        lines.append("")
        lines += [f"- chapter {c}, `{name}`: {why}" for c, name, why in equivalents]
        lines.append("")
    gaps = [(r.chapter, name) for r in rows for name in r.survivors]
    if gaps:
        lines.append("The mutants alive that are not equivalent (gaps in the probes):")
        lines.append("")
        lines += [f"- chapter {c}, `{name}`" for c, name in gaps]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="scripts/mutation_score.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--chapter", type=int, action="append", help="a chapter number (default: 2 to 5)")
    parser.add_argument("--function", action="append", help="only this graded function")
    parser.add_argument("--jobs", type=int, default=2, help="checks run at once (default 2)")
    parser.add_argument("--survivors", action="store_true", help="list every mutant alive")
    parser.add_argument("--write-doc", action="store_true", help=f"write the table into {DOC.relative_to(ROOT)}")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    rows = [row for n in args.chapter or (2, 3, 4, 5) for row in score(n, args.function, args.jobs)]
    text = table(rows)
    print(text)
    if args.survivors:
        for r in rows:
            for name in r.survivors:
                print(f"alive: chapter {r.chapter} {name}")
    count = sum(r.total for r in rows)
    print(f"{count} mutants in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    if args.write_doc:
        doc = DOC.read_text()
        if BEGIN not in doc or END not in doc:
            raise SystemExit(f"{DOC}: no {BEGIN} ... {END} block to write the table into")
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        DOC.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
