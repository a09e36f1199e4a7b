"""Similar hand-ins: identical files, and the same code after renaming, reordering and re-commenting.

MOSS's winnowing, as Schleimer, Wilkerson and Aiken describe it, over
normalised tokens (JPlag and Dolos work alike):

1. Each top-level function of a hand-in is read with Python's own
   :mod:`tokenize`: comments, docstrings, blank lines and layout go; every
   name a file chooses (variables, parameters, its own helpers) becomes
   ``N``; keywords, operators, numbers and the names of Python's builtins and
   of the libraries it uses stay.  So renaming, reordering the functions and
   changing comments or whitespace change nothing.
2. The hashes of every ``K`` consecutive tokens of a function are winnowed:
   of each window of ``W`` hashes, the smallest is kept.  A hand-in's
   fingerprints are those of all its functions.
3. What everyone shares is not evidence: fingerprints of the chapter's
   starter and of its reference listings, and any held by more than
   :data:`COMMON_SHARE` of the class, are left out, so that everyone's
   ``canvas_to_viewport`` flags no one.
4. Two hand-ins are similar when the fingerprints they share are at least
   :data:`THRESHOLD` of those of the smaller one (and at least
   :data:`MIN_SHARED`).  Identical files (the same SHA-256) always are.

Pairs are found through an index from each fingerprint to the hand-ins that
hold it, so only hand-ins that share something are compared: 500 hand-ins,
made of 81 texts renamed at random (so 2,520 pairs are copies), took 3.4 s on
the 2-core development machine (benchmarks/bench_similarity.py), 100 took
0.5 s; the time grows with the pairs that share fingerprints, which copies
make many of.  Two hand-ins of one student (a resubmission) are not a pair.
"""

from __future__ import annotations

import builtins
import hashlib
import io
import keyword
import tokenize
from collections import defaultdict
from dataclasses import dataclass

#: Tokens per k-gram, and k-grams per winnowing window.
K, W = 10, 6
#: Shared fingerprints, as a share of the smaller hand-in's, from which a pair is reported.
THRESHOLD = 0.7
#: Fewest shared fingerprints for a pair (two tiny files share little that means anything).
MIN_SHARED = 8
#: A fingerprint held by more than this share of the class (and by 3 hand-ins or more) is common code.
COMMON_SHARE = 0.3
#: Names kept as they are: Python's keywords and builtins, and the names of the student API and numpy.
_KEPT = set(keyword.kwlist) | set(dir(builtins)) | {"math", "numpy", "np", "cgfs", "self"}
_SKIPPED = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENCODING,
            tokenize.ENDMARKER}  # fmt: skip


@dataclass(frozen=True)
class Token:
    text: str
    line: int


@dataclass(frozen=True)
class Prints:
    """A hand-in's fingerprints: hash -> the lines of its text they cover."""

    key: str
    lines: dict  #: fingerprint -> (first line, last line)
    digest: str
    normal: str  #: every function's tokens, normalised and sorted: equal for a renamed, reordered copy


@dataclass(frozen=True)
class Pair:
    a: str
    b: str
    similarity: float
    reason: str
    lines_a: tuple = ()  #: the (first, last) lines of a's text that the shared fingerprints cover
    lines_b: tuple = ()


def tokens(source: str) -> list[list[Token]]:
    """The normalised tokens of each top-level block of ``source`` (a function, a class, the rest), or []."""
    blocks: list[list[Token]] = [[]]
    try:
        stream = list(tokenize.generate_tokens(io.StringIO(source).readline))
    except (tokenize.TokenError, SyntaxError, IndentationError, ValueError):
        return []
    previous = None
    for t in stream:
        if t.type in _SKIPPED:
            if t.type in (tokenize.NEWLINE, tokenize.NL):
                previous = t
            continue
        if t.type == tokenize.STRING and (previous is None or previous.type in (tokenize.NEWLINE, tokenize.NL,
                                                                                tokenize.INDENT)):  # fmt: skip
            previous = t
            continue  # a docstring, or a string standing alone
        if t.start[1] == 0 and t.string in ("def", "class", "async", "@") and blocks[-1]:
            blocks.append([])
        if t.type == tokenize.NAME and t.string not in _KEPT:
            text = "N"
        elif t.type == tokenize.STRING:
            text = "S"
        else:
            text = t.string
        blocks[-1].append(Token(text, t.start[0]))
        previous = t
    return [b for b in blocks if b]


def _hash(texts) -> int:
    return int.from_bytes(hashlib.blake2b("\x00".join(texts).encode(), digest_size=8).digest(), "big")


def fingerprints(key: str, source: str) -> Prints:
    """Winnowed fingerprints of ``source`` (see the module docstring), each with the lines it covers."""
    found: dict[int, tuple[int, int]] = {}
    blocks = tokens(source)
    for block in blocks:
        grams = [(_hash(t.text for t in block[k : k + K]), block[k].line, block[k + K - 1].line)
                 for k in range(len(block) - K + 1)]  # fmt: skip
        if not grams:
            continue
        for start in range(max(1, len(grams) - W + 1)):
            h, first, last = min(grams[start : start + W], key=lambda g: g[0])
            old = found.get(h)
            found[h] = (first, last) if old is None else (min(old[0], first), max(old[1], last))
    normal = "\n".join(sorted(" ".join(t.text for t in block) for block in blocks))
    return Prints(key, found, hashlib.sha256(source.encode("utf-8", "surrogatepass")).hexdigest(), normal)


def similar_pairs(hand_ins: list[tuple[str, str, str]], shared_code: list[str] = ()) -> list[Pair]:
    """The similar pairs among ``hand_ins`` (``(key, student, source)``), most similar first.

    ``shared_code`` is text everyone may hold (the starter, the listings): its fingerprints count for no one.
    Two hand-ins of one student (the same non-empty ``student``) are not compared.
    """
    common = set()
    for text in shared_code:
        common |= set(fingerprints("", text).lines)
    prints = {key: fingerprints(key, source) for key, _, source in hand_ins}
    student = {key: who for key, who, _ in hand_ins}
    holders: dict[int, list[str]] = defaultdict(list)
    for key, p in prints.items():
        for h in p.lines:
            holders[h].append(key)
    crowd = max(3, COMMON_SHARE * len(hand_ins))
    common |= {h for h, keys in holders.items() if len(keys) > crowd}
    kept = {key: set(p.lines) - common for key, p in prints.items()}
    shared: dict[tuple[str, str], int] = defaultdict(int)
    for h, keys in holders.items():
        if h in common:
            continue
        for i, a in enumerate(keys):
            for b in keys[i + 1 :]:
                shared[(a, b) if a < b else (b, a)] += 1
    by_digest: dict[str, list[str]] = defaultdict(list)
    for key, p in prints.items():
        by_digest[p.digest].append(key)
    pairs = {}
    for keys in by_digest.values():
        for i, a in enumerate(sorted(keys)):
            for b in sorted(keys)[i + 1 :]:
                if not (student[a] and student[a] == student[b]):
                    pairs[(a, b)] = Pair(a, b, 1.0, "identical files (the same SHA-256)")
    for (a, b), n in shared.items():
        if (a, b) in pairs or (student[a] and student[a] == student[b]):
            continue
        smaller = min(len(kept[a]), len(kept[b]))
        if n < MIN_SHARED or not smaller or n / smaller < THRESHOLD:
            continue
        same = prints[a].normal == prints[b].normal
        reason = ("the same code after renaming, reordering functions and changing comments and layout" if same
                  else f"{n} of the smaller hand-in's {smaller} fingerprints shared")  # fmt: skip
        both = kept[a] & kept[b]
        pairs[(a, b)] = Pair(a, b, round(min(1.0, n / smaller), 3), reason,
                             tuple(sorted(prints[a].lines[h] for h in both)),
                             tuple(sorted(prints[b].lines[h] for h in both)))  # fmt: skip
    return sorted(pairs.values(), key=lambda p: (-p.similarity, p.a, p.b))


__all__ = ["COMMON_SHARE", "MIN_SHARED", "THRESHOLD", "Pair", "fingerprints", "similar_pairs", "tokens"]
