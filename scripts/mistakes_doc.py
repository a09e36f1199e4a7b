"""Write the catalogue part of docs/mistakes.md from every chapter's mistakes.toml.

    .venv/bin/python scripts/mistakes_doc.py          # rewrite docs/mistakes.md below its marker
    .venv/bin/python scripts/mistakes_doc.py --check  # exit 1 if the file is not what it would write

Everything above the marker line is prose written by hand; everything below it
is made here, chapter by chapter and function by function, so the documented
catalogue cannot drift from the one the checker uses (a test runs --check).
"""

from __future__ import annotations

import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "mistakes.md"
MARKER = "<!-- Below: written by scripts/mistakes_doc.py from each chapter's mistakes.toml. -->"


def catalogue() -> str:
    from cgfs.teaching.material.chapter import load_chapters

    out = [MARKER, ""]
    for chapter in load_chapters():
        out += [f"## Chapter {chapter.number}: {chapter.title}", ""]
        out += [f"From `chapters/{chapter.name}/mistakes.toml`.", ""]
        for function in chapter.functions:
            mistakes = chapter.mistakes_of(function)
            if not mistakes:
                continue
            out += [f"### `{function}`", "", "| id | mistake | what it does to the image | hint | made by |"]
            out.append("|---|---|---|---|---|")
            for m in mistakes:
                rewrite = f"rewrite `{m.rewrite.__name__}`" if m.rewrite is not None else ""
                how = " and ".join(w for w in ("text edits" if m.replace else "", rewrite) if w)
                cells = [f"`{m.id}`", m.title, m.symptom, m.hint, how]
                out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
            out.append("")
        out += _inputs(chapter)
    return "\n".join(out)


def _inputs(chapter) -> list[str]:
    """What the chapter's probes vary and hold fixed, function by function (cgfs.chapters.raytracer.probe_inputs)."""
    from cgfs.chapters.raytracer.probe_inputs import variation

    rows = variation(chapter)
    if not rows:
        return []
    out = [f"### What chapter {chapter.number}'s probes vary", "", "| function | varied | always | never |",
           "|---|---|---|---|"]  # fmt: skip
    for function, answer in rows.items():
        cells = [f"`{function}`", *("; ".join(answer[k]) or "-" for k in ("varied", "always", "never"))]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return [*out, ""]


def written() -> str:
    """docs/mistakes.md as this script writes it: the hand-written prose, then the catalogue."""
    text = DOC.read_text(encoding="utf-8")
    if MARKER not in text:
        raise SystemExit(f"{DOC}: the marker line is missing: {MARKER}")
    return text.split(MARKER, 1)[0] + catalogue()


def main(argv: list[str]) -> int:
    new = written()
    if "--check" in argv:
        if DOC.read_text(encoding="utf-8") != new:
            print(f"{DOC}: out of date; run python scripts/mistakes_doc.py", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new, encoding="utf-8")
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
