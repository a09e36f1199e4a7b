"""How the similarity check scales: the time to find the similar pairs among N hand-ins of chapter 4.

The class is made from the hand-written corpus of tests/submissions/chapter4 (every right answer, and every
wrong function on top of a right answer), each hand-in with its names renamed at random so that no two are
the same text, and one renamed copy of a right answer planted in it; the figure printed is the time of
:func:`cgfs.teaching.grading.similarity.similar_pairs`, with the pairs it found.

    .venv/bin/python benchmarks/bench_similarity.py [--count 500]
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import io
import random
import sys
import time
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def renamed(source: str, rng: random.Random) -> str:
    """``source`` with each of its own local names (not the contract's, not a field) renamed at random."""
    keep = {"math", "scene", "options", "sphere", "light", "self", "True", "False", "None"}
    out, names = [], {}
    previous = ""
    for t in tokenize.generate_tokens(io.StringIO(source).readline):
        text = t.string
        if t.type == tokenize.NAME and previous != "." and text.islower() and len(text) <= 3 and text not in keep:
            text = names.setdefault(text, f"v{rng.randrange(10**6)}")
        out.append((t.type, text))
        previous = t.string
    return tokenize.untokenize(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=500)
    args = parser.parse_args(argv)
    from cgfs.teaching.grading.similarity import similar_pairs
    from cgfs.teaching.material.chapter import load_chapter

    chapter = load_chapter(4)
    folder = ROOT / "tests" / "submissions" / "chapter4"
    rights = [p.read_text() for p in sorted(folder.glob("right_*.py"))]
    wrongs = [p.read_text() for p in sorted(folder.glob("wrong_*.py"))]
    bases = rights + [r + "\n\n" + w for r in rights[:3] for w in wrongs]
    rng = random.Random(4)
    hand_ins = [(f"s{k:03d}.py", f"student {k}", renamed(bases[k % len(bases)], rng)) for k in range(args.count - 1)]
    hand_ins.append(("planted.py", "student planted", renamed(rights[0], rng)))
    shared = [inspect.getsource(importlib.import_module(m)) for m in chapter.contract.listings]
    shared.append((chapter.folder / "exercises" / "starter.py").read_text())
    start = time.perf_counter()
    pairs = similar_pairs(hand_ins, shared)
    seconds = time.perf_counter() - start
    print(f"{args.count} hand-ins: {len(pairs)} similar pairs in {seconds:.2f} s "
          f"({sum(p.similarity == 1 for p in pairs)} at similarity 1)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
