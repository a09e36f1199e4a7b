"""Which Mitsuba 3 variant the cross-check runs on, chosen safely.

Preference order: ``cuda_ad_rgb`` when a GPU answers, ``llvm_ad_rgb`` when
Dr.Jit's LLVM backend works, ``scalar_rgb`` otherwise.  The JIT variants are
tried in a *child process* first, with a tiny real kernel, because a broken
backend does not always fail politely: with libLLVM 15 the process aborts
inside LLVM's code generation, which no ``try`` can catch.  Only after the
child has evaluated the kernel and exited cleanly is the variant set in this
process.

Dr.Jit finds libLLVM through ``DRJIT_LIBLLVM_PATH``.  When that is unset,
:func:`find_libllvm` looks in the usual library folders for a libLLVM of
major version 16 or newer (older ones abort or are refused) and the probe
passes it on.

Environment variables (all optional):

``CGFS_MITSUBA_VARIANT``
    Force a variant (e.g. ``scalar_rgb``); it is still probed.
``CGFS_PROBE_FAIL``
    ``1`` makes every JIT probe fail, to exercise the fallback.
``DRJIT_LIBLLVM_PATH``
    The libLLVM to use, as Dr.Jit reads it.
"""

from __future__ import annotations

import glob
import importlib
import os
import re
import subprocess
import sys
from dataclasses import dataclass

#: Variants in the order they are preferred.
PREFERRED_VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb")
#: Oldest libLLVM major version Dr.Jit runs reliably with.
MIN_LLVM_MAJOR = 16
#: Where distributions put libLLVM (Debian multiarch first).
LIBRARY_DIRS = (
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
    "/opt/homebrew/opt/llvm/lib",
    "/usr/local/opt/llvm/lib",
)
#: Modules that define and register Mitsuba plugins when imported.
PLUGIN_MODULES = (
    "cgfs.reference.pixels",
    "cgfs.reference.matched.facts",
    "cgfs.reference.matched.integrator",
    "cgfs.reference.matched.render",
    "cgfs.reference.matched",
)
#: Seconds a probe may take (the first LLVM kernel compiles in well under one).
PROBE_TIMEOUT_S = 60

# The child's program: set the variant and render an 8 x 8 image of a lit
# sphere.  That compiles Mitsuba's real kernels (ray intersection, emitter
# sampling, BSDF evaluation); a plain arithmetic kernel is not enough, since
# libLLVM 15 compiles those fine and aborts only on instructions such as the
# vector ``fmaximum`` that the rendering kernels use.
_PROBE_PROGRAM = """
import sys
import mitsuba as mi
import drjit as dr
mi.set_variant(sys.argv[1])
scene = mi.load_dict({
    "type": "scene",
    "integrator": {"type": "direct"},
    "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8}},
    "ball": {"type": "sphere", "center": [0, 0, 3], "radius": 1.0},
    "lamp": {"type": "point", "position": [0, 2, 0], "intensity": 10.0},
})
image = mi.render(scene, spp=1)
value = float(dr.mean(dr.mean(dr.mean(image))).numpy().ravel()[0]) if dr.is_jit_v(mi.Float) else 1.0
sys.exit(0 if 0.0 < value < 1e3 else 3)
"""


@dataclass(frozen=True)
class VariantChoice:
    """The outcome of :func:`choose_variant`.

    Attributes
    ----------
    variant : str
        The Mitsuba variant to use.
    notice : str or None
        One line explaining a fallback, or ``None`` when the first working
        preferred JIT variant was taken.
    libllvm : str or None
        The libLLVM the LLVM probe used, if any.
    """

    variant: str
    notice: str | None
    libllvm: str | None


def llvm_major(path: str) -> int | None:
    """The LLVM major version encoded in a libLLVM file name, if any.

    ``libLLVM-15.so.1`` -> 15, ``libLLVM.so.19.1`` -> 19,
    ``libLLVM-14.0.6.so.1`` -> 14, ``libLLVM.dylib`` -> None.
    """
    name = os.path.basename(path)
    match = re.match(r"libLLVM[-.](?:so\.)?(\d+)", name)
    return int(match.group(1)) if match else None


def find_libllvm(dirs=LIBRARY_DIRS, min_major: int = MIN_LLVM_MAJOR) -> str | None:
    """The newest libLLVM with major version >= ``min_major`` in ``dirs``.

    Python wheels that ship libLLVM (found through the ``libllvm`` folder of
    an installed package) are not searched: point ``DRJIT_LIBLLVM_PATH`` at
    them.
    """
    candidates = []
    for directory in dirs:
        for path in glob.glob(os.path.join(directory, "libLLVM*")):
            major = llvm_major(path)
            if major is not None and major >= min_major and os.path.isfile(path):
                candidates.append((major, path))
    if not candidates:
        return None
    candidates.sort(key=lambda mp: (mp[0], -len(mp[1])))
    return candidates[-1][1]


def probe_variant(variant: str, libllvm: str | None = None, timeout_s: float = PROBE_TIMEOUT_S) -> tuple[bool, str]:
    """Run a tiny kernel on ``variant`` in a child process.

    Returns ``(works, reason)``; ``reason`` says briefly why not.  A child
    killed by a signal (LLVM 15's abort) is reported, not propagated.
    """
    if os.environ.get("CGFS_PROBE_FAIL") == "1" and variant != "scalar_rgb":
        return False, "probe disabled by CGFS_PROBE_FAIL=1"
    env = dict(os.environ)
    if libllvm:
        env["DRJIT_LIBLLVM_PATH"] = libllvm
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE_PROGRAM, variant],
            env=env,
            capture_output=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        return False, f"probe timed out after {timeout_s:g} s"
    if done.returncode == 0:
        return True, "ok"
    if done.returncode < 0:
        return False, f"probe process killed by signal {-done.returncode}"
    last = (done.stderr.decode(errors="replace").strip().splitlines() or [f"exit status {done.returncode}"])[-1]
    return False, last[:160]


def choose_variant(preferred=PREFERRED_VARIANTS, search_libllvm: bool = True) -> VariantChoice:
    """Pick the best variant that works here, without risking this process.

    ``CGFS_MITSUBA_VARIANT`` narrows the choice to one variant (then
    ``scalar_rgb`` is still the fallback).  The LLVM probe uses
    ``DRJIT_LIBLLVM_PATH`` when set, else (with ``search_libllvm``)
    :func:`find_libllvm`; without either it probes Dr.Jit's own search.
    """
    forced = os.environ.get("CGFS_MITSUBA_VARIANT")
    order = (forced,) if forced else tuple(preferred)
    libllvm = os.environ.get("DRJIT_LIBLLVM_PATH") or (find_libllvm() if search_libllvm else None)
    failures = []
    for variant in order:
        if variant == "scalar_rgb":
            break
        is_llvm = variant.startswith("llvm")
        if is_llvm and search_libllvm and not libllvm:
            failures.append(f"{variant}: no libLLVM >= {MIN_LLVM_MAJOR} found (set DRJIT_LIBLLVM_PATH)")
            continue
        if is_llvm and libllvm and (llvm_major(libllvm) or MIN_LLVM_MAJOR) < MIN_LLVM_MAJOR:
            failures.append(f"{variant}: {libllvm} is older than LLVM {MIN_LLVM_MAJOR}")
            continue
        works, reason = probe_variant(variant, libllvm if is_llvm else None)
        if works:
            return VariantChoice(variant, None, libllvm if is_llvm else None)
        failures.append(f"{variant}: {reason}")
    llvm_failure = next((f for f in failures if f.startswith("llvm")), failures[0] if failures else "")
    notice = f"cgfs reference: falling back to scalar_rgb (slow) because {llvm_failure}"
    return VariantChoice("scalar_rgb", notice, None)


def activate(choice: VariantChoice | None = None, announce=True) -> str:
    """Choose (unless given), set the Mitsuba variant in this process, return its name.

    Dr.Jit reads ``DRJIT_LIBLLVM_PATH`` once, when it is imported; so the
    choice is made, and the variable set, *before* Mitsuba is imported.  If
    Mitsuba is already loaded, the probe runs with the environment as it is
    (the child then loads the same libLLVM this process did) and a variant
    already set is kept.  The fallback notice goes to stderr as one line.
    """
    loaded = "drjit" in sys.modules
    if loaded:
        import mitsuba as mi

        if choice is None and mi.variant() is not None:
            return mi.variant()
    if choice is None:
        choice = choose_variant(search_libllvm=not loaded)
    if choice.libllvm and not loaded and not os.environ.get("DRJIT_LIBLLVM_PATH"):
        os.environ["DRJIT_LIBLLVM_PATH"] = choice.libllvm
    import mitsuba as mi

    if announce and choice.notice:
        print(choice.notice, file=sys.stderr)
    previous = mi.variant()
    mi.set_variant(choice.variant)
    if previous is not None and previous != choice.variant:
        # The modules that define Mitsuba plugins register them on import,
        # for the variant active then; as Mitsuba does with its own, import
        # them again for the new one.
        for name in PLUGIN_MODULES:
            if name in sys.modules:
                importlib.reload(sys.modules[name])
    if choice.variant.startswith("scalar"):
        # Mitsuba warns on every render that Python integrators are slow in
        # scalar variants; the fallback notice above has said so once.
        mi.set_log_level(mi.LogLevel.Error)
    return choice.variant
