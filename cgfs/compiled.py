"""The fast backend's compiled kernel: the listings of chapters 2 to 5 per pixel, in machine code.

The functions below are the listing's arithmetic again, scalar and
operation for operation, compiled by numba.  So they give the listing's bits:

* every ``+ - * /`` and ``sqrt`` is the listing's, in its order, on float64
  (IEEE 754 rounds each one exactly; without fast-math the compiler neither
  reorders them nor fuses them into FMAs);
* the specular power is ``math.pow``, which compiles to a call of C's ``pow``,
  the very function behind the listing's ``math.pow``;
* ``error_model="numpy"``: a division by zero gives ``inf`` or ``nan`` as in
  the numpy twin, instead of raising.

Listing 4.4's recursion becomes two loops per pixel: down the chain of
reflections, keeping each level's local colour and ``r``, then back up,
mixing ``local * (1 - r) + reflected * r`` from the deepest level first --
the order in which the recursion returns.

Start-up matters as much as speed: ``cgfs render`` is a process that renders
once.  Importing numba and loading its own cache costs 0.35-0.5 s, more than
the whole render, so numba runs only to *build* the kernel: the C-callable
entry point is compiled once (about 2 s), its machine code is saved in the
user's cache folder, and every later process loads that object file with
llvmlite (numba's code generator, 30 ms to import) and calls it through
ctypes, which releases the GIL, so rows of the canvas are split between
threads.  The object is keyed by this file's source, the llvmlite version and
the host CPU, so an edit or another machine builds afresh.

Numba and llvmlite are optional: where the kernel cannot run, :func:`render`
raises :class:`KernelUnavailable` and :mod:`cgfs.rendering` falls back to the
numpy twin.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import math
import os
import sys
import types as pytypes
from pathlib import Path

import numpy as np

from .errors import CgfsError
from .files import write_atomically
from .interval import Interval
from .model import modelled_scene, rotated
from .options import Lighting, RenderOptions
from .parallel import run_in_threads
from .scene import NO_SPECULAR, AmbientLight, PointLight, Scene

#: Light kinds as the kernel sees them.
AMBIENT, POINT, DIRECTIONAL = 0, 1, 2
#: Per sphere: centre (3), radius, colour (3), specular, reflective.
SPHERE_FIELDS = 9
#: Per light: kind, intensity, position or direction (3).
LIGHT_FIELDS = 5
#: The view: camera position (3), Vw, Vh, d, background colour (3), camera rotation by rows (9).
VIEW_FIELDS = 18
#: Rows per task handed to the thread pool: small enough to balance two
#: threads on a scene whose reflections sit in its lower half.
ROWS_PER_TASK = 16


def cache_dir() -> Path | None:
    """Where the built kernel is kept: ``$CGFS_CACHE_DIR``, else ``cgfs`` in the user's cache folder.

    ``None`` when there is no home folder: the kernel is then built in every process.
    """
    if os.environ.get("CGFS_CACHE_DIR"):
        return Path(os.environ["CGFS_CACHE_DIR"])
    try:
        return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cgfs"
    except RuntimeError:
        return None


class KernelUnavailable(RuntimeError):
    """The compiled kernel cannot be built or loaded here; the message says why."""


# ---- the listings, scalar (compiled with numba when the kernel is built) ----


def _contains(t, t_min, t_max, open_interval):
    """Interval.contains: the demos' strict test or the listing's closed one."""
    if open_interval:
        return t_min < t and t < t_max
    return t_min <= t and t <= t_max


def _closest_intersection(O0, O1, O2, D0, D1, D2, t_min, t_max, spheres, open_interval, any_hit):
    """ClosestIntersection (listing 4.1) with IntersectRaySphere inlined: ``(sphere index or -1, t)``.

    With ``any_hit`` it returns at the first sphere found, which is all a
    shadow ray needs to know.
    """
    closest_t = math.inf
    closest = -1
    a = D0 * D0 + D1 * D1 + D2 * D2
    for k in range(spheres.shape[0]):
        CO0 = O0 - spheres[k, 0]
        CO1 = O1 - spheres[k, 1]
        CO2 = O2 - spheres[k, 2]
        r = spheres[k, 3]
        b = 2 * (CO0 * D0 + CO1 * D1 + CO2 * D2)
        c = (CO0 * CO0 + CO1 * CO1 + CO2 * CO2) - r * r
        discriminant = b * b - 4 * a * c
        if discriminant < 0 or a == 0:
            continue
        root = math.sqrt(discriminant)
        t1 = (-b + root) / (2 * a)
        t2 = (-b - root) / (2 * a)
        if _contains(t1, t_min, t_max, open_interval) and t1 < closest_t:
            closest_t = t1
            closest = k
        if _contains(t2, t_min, t_max, open_interval) and t2 < closest_t:
            closest_t = t2
            closest = k
        if any_hit and closest >= 0:
            break
    return closest, closest_t


def _compute_lighting(P0, P1, P2, N0, N1, N2, V0, V1, V2, s, spheres, lights, open_interval, shadow_epsilon,
                      shadows):
    """ComputeLighting with the shadow check (listing 4.3), or without it (listing 3-2) when ``shadows`` is off.

    ``lights`` rows are ``(kind, intensity, x, y, z)``: a position for a
    point light, a direction for a directional one.
    """
    i = 0.0
    for light in range(lights.shape[0]):
        kind = lights[light, 0]
        intensity = lights[light, 1]
        if kind == AMBIENT:
            i += intensity
            continue
        if kind == POINT:
            L0 = lights[light, 2] - P0
            L1 = lights[light, 3] - P1
            L2 = lights[light, 4] - P2
            t_max = 1.0
        else:
            L0, L1, L2 = lights[light, 2], lights[light, 3], lights[light, 4]
            t_max = math.inf

        # Shadow check
        if shadows:
            blocker, _ = _closest_intersection(P0, P1, P2, L0, L1, L2, shadow_epsilon, t_max, spheres, open_interval,
                                               True)
            if blocker >= 0:
                continue

        # Diffuse
        n_dot_l = N0 * L0 + N1 * L1 + N2 * L2
        if n_dot_l > 0:
            length_N = math.sqrt(N0 * N0 + N1 * N1 + N2 * N2)
            length_L = math.sqrt(L0 * L0 + L1 * L1 + L2 * L2)
            i += intensity * n_dot_l / (length_N * length_L)

        # Specular
        if s != NO_SPECULAR:
            k = 2 * (N0 * L0 + N1 * L1 + N2 * L2)
            R0, R1, R2 = k * N0 - L0, k * N1 - L1, k * N2 - L2
            r_dot_v = R0 * V0 + R1 * V1 + R2 * V2
            if r_dot_v > 0:
                length_R = math.sqrt(R0 * R0 + R1 * R1 + R2 * R2)
                length_V = math.sqrt(V0 * V0 + V1 * V1 + V2 * V2)
                i += intensity * math.pow(r_dot_v / (length_R * length_V), s)
    return i


def _render_rows(first_row, last_row, canvas, view, spheres, lights, recursion_depth, shadow_epsilon,
                 reflection_epsilon, open_interval, lit, shadows, turned, local, mirror):
    """The main loop and TraceRay with reflections (listing 4.4) for screen rows ``first_row .. last_row - 1``.

    ``view`` is the camera position, ``(Vw, Vh, d)``, the background colour
    and the camera rotation; ``local`` ``(recursion_depth + 1, 3)`` and
    ``mirror`` ``(recursion_depth + 1,)`` are scratch space for one chain of
    reflections.  Without ``lit`` a hit is its sphere's colour (listing 2-4);
    with ``turned`` the primary ray's direction is rotated (listing 5-1).
    """
    height, width = canvas.shape[0], canvas.shape[1]
    for row in range(first_row, last_row):
        y = height / 2 - row - 1  # canvas y of this screen row (PutPixel inverted)
        for column in range(width):
            x = column - width / 2
            # CanvasToViewport
            O0, O1, O2 = view[0], view[1], view[2]
            D0 = x * view[3] / width
            D1 = y * view[4] / height
            D2 = view[5]
            if turned:  # the camera's rotation times D, row by row
                D0, D1, D2 = (view[9] * D0 + view[10] * D1 + view[11] * D2,
                              view[12] * D0 + view[13] * D1 + view[14] * D2,
                              view[15] * D0 + view[16] * D1 + view[17] * D2)
            t_min = 1.0

            # ---- Down the chain of reflections ----
            levels = 0
            while True:
                hit, t = _closest_intersection(O0, O1, O2, D0, D1, D2, t_min, math.inf, spheres, open_interval, False)
                if hit < 0:
                    color0, color1, color2 = view[6], view[7], view[8]
                    break
                if not lit:
                    color0, color1, color2 = spheres[hit, 4], spheres[hit, 5], spheres[hit, 6]
                    break
                P0, P1, P2 = O0 + t * D0, O1 + t * D1, O2 + t * D2
                N0, N1, N2 = P0 - spheres[hit, 0], P1 - spheres[hit, 1], P2 - spheres[hit, 2]
                scale = 1.0 / math.sqrt(N0 * N0 + N1 * N1 + N2 * N2)
                N0, N1, N2 = scale * N0, scale * N1, scale * N2
                V0, V1, V2 = -1.0 * D0, -1.0 * D1, -1.0 * D2
                i = _compute_lighting(P0, P1, P2, N0, N1, N2, V0, V1, V2, spheres[hit, 7], spheres, lights,
                                      open_interval, shadow_epsilon, shadows)
                color0, color1, color2 = i * spheres[hit, 4], i * spheres[hit, 5], i * spheres[hit, 6]
                r = spheres[hit, 8]
                if levels >= recursion_depth or r <= 0:
                    break
                local[levels, 0], local[levels, 1], local[levels, 2] = color0, color1, color2
                mirror[levels] = r
                levels += 1
                # ReflectRay(-D, N)
                k = 2 * (N0 * V0 + N1 * V1 + N2 * V2)
                D0, D1, D2 = k * N0 - V0, k * N1 - V1, k * N2 - V2
                O0, O1, O2 = P0, P1, P2
                t_min = reflection_epsilon

            # ---- Back up: local (1 - r) + reflected r, deepest first ----
            for level in range(levels - 1, -1, -1):
                r = mirror[level]
                color0 = (1 - r) * local[level, 0] + r * color0
                color1 = (1 - r) * local[level, 1] + r * color1
                color2 = (1 - r) * local[level, 2] + r * color2
            canvas[row, column, 0] = color0
            canvas[row, column, 1] = color1
            canvas[row, column, 2] = color2


# ---- the C entry point, its build with numba and its load with llvmlite ----

#: The entry point's C arguments, in order.
_C_ARGUMENTS = (
    ("first_row", "int64"), ("last_row", "int64"), ("height", "int64"), ("width", "int64"),
    ("canvas", "double*"), ("view", "double*"), ("n_spheres", "int64"), ("spheres", "double*"),
    ("n_lights", "int64"), ("lights", "double*"), ("recursion_depth", "int64"),
    ("shadow_epsilon", "double"), ("reflection_epsilon", "double"), ("open_interval", "int64"),
    ("lit", "int64"), ("shadows", "int64"), ("turned", "int64"), ("scratch", "double*"),
)
#: External functions the built code may call: C's pow and sqrt, and LLVM's own intrinsics.
_ALLOWED_EXTERNALS = ("pow", "sqrt")


def _build_object() -> tuple[str, bytes]:
    """Compile the entry point with numba: its symbol name and the native object code."""
    try:
        import llvmlite.binding as llvm
        import numba
        from numba import types
    except ImportError as exc:
        raise KernelUnavailable(f"building the compiled kernel needs numba ({exc})") from None

    # The listings above, compiled; each calls the others' compiled versions through `namespace`.
    namespace = dict(globals())
    for name in ("_contains", "_closest_intersection", "_compute_lighting", "_render_rows"):
        python = globals()[name]
        namespace[name] = numba.njit(error_model="numpy", inline="always")(
            pytypes.FunctionType(python.__code__, namespace, name, python.__defaults__)
        )
    rows = namespace["_render_rows"]
    carray = numba.carray

    def entry(first_row, last_row, height, width, canvas, view, n_spheres, spheres, n_lights, lights,
              recursion_depth, shadow_epsilon, reflection_epsilon, open_interval, lit, shadows, turned, scratch):
        levels = recursion_depth + 1
        scratch_levels = carray(scratch, (4 * levels,))
        rows(first_row, last_row, carray(canvas, (height, width, 3)), carray(view, (VIEW_FIELDS,)),
             carray(spheres, (n_spheres, SPHERE_FIELDS)), carray(lights, (n_lights, LIGHT_FIELDS)),
             recursion_depth, shadow_epsilon, reflection_epsilon, open_interval != 0, lit != 0, shadows != 0,
             turned != 0, carray(scratch, (levels, 3)), scratch_levels[3 * levels:])

    c_types = {"int64": types.int64, "double": types.float64, "double*": types.CPointer(types.float64)}
    signature = types.void(*(c_types[kind] for _, kind in _C_ARGUMENTS))
    compiled = numba.cfunc(signature, error_model="numpy")(entry)

    # Only the entry point stays visible.  Optimizing again then inlines the kernel into numba's C
    # wrapper, which finds that it never fails and drops its error reporting (the Python C API and
    # numba's helpers); unused helpers and declarations go too.
    module = llvm.parse_assembly(compiled.inspect_llvm())
    for function in module.functions:
        if not function.is_declaration and function.name != compiled.native_name:
            function.linkage = "internal"
    machine = _target_machine(llvm)
    builder = llvm.create_pass_builder(machine, llvm.create_pipeline_tuning_options(speed_level=3))
    builder.getModulePassManager().run(module, builder)
    cleanup = llvm.create_new_module_pass_manager()
    cleanup.add_global_dead_code_eliminate_pass()
    cleanup.add_strip_dead_prototype_pass()
    cleanup.run(module, builder)
    externals = sorted(f.name for f in module.functions if f.is_declaration and not f.name.startswith("llvm."))
    unexpected = [name for name in externals if name not in _ALLOWED_EXTERNALS]
    if unexpected:
        raise KernelUnavailable(f"the compiled kernel would call {', '.join(unexpected)}, which only numba provides")
    return compiled.native_name, machine.emit_object(module)


def _target_machine(llvm):
    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    target = llvm.Target.from_default_triple()
    return target.create_target_machine(cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(),
                                        opt=3, codemodel="jitdefault")


def _read_cached(path: Path) -> tuple[str, bytes | None]:
    """The entry point's name and object code kept at ``path``; no code if absent or damaged."""
    try:
        header, _, code = path.read_bytes().partition(b"\n")
        name, digest = header.decode().split(" ")
    except (OSError, ValueError):
        return "", None
    return (name, code) if hashlib.sha256(code).hexdigest() == digest else ("", None)


def _first_line(exc: Exception) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0] if lines else ''}"


def _keep(path: Path, name: str, code: bytes) -> None:
    """Write the built kernel to ``path`` (atomically, with a checksum), or say in one line why not."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, f"{name} {hashlib.sha256(code).hexdigest()}\n".encode() + code)
    except (OSError, CgfsError) as exc:  # e.g. a read-only home: built again next time
        print(f"cgfs: note: could not keep the compiled kernel in {path.parent} ({exc})", file=sys.stderr)


def _cache_key(llvm) -> str:
    source = Path(__file__).read_bytes()
    host = f"{llvm.get_process_triple()} {llvm.get_host_cpu_name()} {llvm.get_host_cpu_features().flatten()}"
    import llvmlite

    return hashlib.sha256(source + host.encode() + llvmlite.__version__.encode()).hexdigest()[:24]


def _kernel():
    """The entry point as a ctypes function, loaded from the cache or built (and cached) first.

    Either outcome is kept for the life of the process, so a platform where the
    build fails pays for trying once, not at every render.
    """
    function, why_not = _load_once()
    if function is None:
        raise KernelUnavailable(why_not)
    return function


@functools.cache
def _load_once():
    try:
        return _load(), ""
    except KernelUnavailable as exc:
        return None, str(exc)


def _load():
    try:
        import llvmlite.binding as llvm
    except ImportError as exc:
        raise KernelUnavailable(f"the compiled kernel needs llvmlite, which comes with numba ({exc})") from None

    folder = cache_dir()
    path = folder / f"kernel-{_cache_key(llvm)}.o" if folder else None
    name, code = _read_cached(path) if path else ("", None)
    if code is None:
        if sys.stderr is not None and sys.stderr.isatty():
            print("cgfs: building the compiled renderer (once, a few seconds)...", file=sys.stderr, flush=True)
        try:
            name, code = _build_object()
        except KernelUnavailable:
            raise
        except Exception as exc:  # numba or LLVM cannot compile it on this platform
            raise KernelUnavailable(f"numba could not build the compiled kernel ({_first_line(exc)})") from None
        if path:
            _keep(path, name, code)

    try:
        engine = llvm.create_mcjit_compiler(llvm.parse_assembly(""), _target_machine(llvm))
        engine.add_object_file(llvm.ObjectFileRef.from_data(code))
        engine.finalize_object()
    except RuntimeError as exc:
        raise KernelUnavailable(f"llvmlite could not load the compiled kernel ({_first_line(exc)})") from None
    address = engine.get_function_address(name)
    if not address:
        raise KernelUnavailable(f"{path}: no kernel entry point {name!r} in it; delete the file to build it again")
    c_types = {"int64": ctypes.c_int64, "double": ctypes.c_double, "double*": ctypes.c_void_p}
    function = ctypes.CFUNCTYPE(None, *(c_types[kind] for _, kind in _C_ARGUMENTS))(address)
    function.engine = engine  # the machine code lives as long as the function
    return function


# ---- rendering with the kernel ----


def _scene_arrays(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scene as the kernel reads it: view, spheres and lights, contiguous float64."""
    view = np.array([*scene.camera_position, scene.viewport_width, scene.viewport_height,
                     scene.projection_distance, *scene.background, *(c for row in scene.camera_rotation for c in row)],
                    dtype=np.float64)
    spheres = np.array([(*s.center, s.radius, *s.color, s.specular, s.reflective) for s in scene.spheres],
                       dtype=np.float64).reshape(-1, SPHERE_FIELDS)
    lights = []
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            lights.append((AMBIENT, light.intensity, 0.0, 0.0, 0.0))
        elif isinstance(light, PointLight):
            lights.append((POINT, light.intensity, *light.position))
        else:
            lights.append((DIRECTIONAL, light.intensity, *light.direction))
    return view, spheres, np.array(lights, dtype=np.float64).reshape(-1, LIGHT_FIELDS)


def render(scene: Scene, options: RenderOptions, threads: int | None = None) -> np.ndarray:
    """Render ``scene``: the float canvas ``(H, W, 3)``, as the listing backend (:func:`cgfs.model.render`) gives.

    Raises :class:`KernelUnavailable` where the kernel cannot run.
    """
    kernel = _kernel()
    scene = modelled_scene(scene, options)
    view, spheres, lights = _scene_arrays(scene)
    height, width, depth = options.height, options.width, options.recursion_depth
    canvas = np.empty((height, width, 3))
    fixed = (height, width, canvas.ctypes.data, view.ctypes.data, spheres.shape[0], spheres.ctypes.data,
             lights.shape[0], lights.ctypes.data, depth, options.shadow_epsilon, options.reflection_epsilon,
             int(options.interval is Interval.OPEN), int(options.lighting is not Lighting.NONE), int(options.shadows),
             int(rotated(scene)))

    def work(first_row: int) -> None:
        scratch = np.empty((depth + 1) * 4)
        kernel(first_row, min(first_row + ROWS_PER_TASK, height), *fixed, scratch.ctypes.data)

    run_in_threads(work, range(0, height, ROWS_PER_TASK), threads)
    return canvas
