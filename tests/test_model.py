"""The chapters' listing modules and how cgfs.model composes them: the rules a chapter's reference keeps."""

import ast
import sys
import types
from importlib import import_module
from pathlib import Path

import pytest

import cgfs
from cgfs import listing, model
from cgfs.options import Lighting
from cgfs.teaching.isolation.child_runtime import STUDENT_API as STUDENT_API_NAMES

from .paths import EVERY_SHIPPED_SCENE, ROOT

LISTING_MODULES = list(model.CHAPTER_MODULES.values())
STUDENT_API = tuple(f"cgfs.{name}" for name in STUDENT_API_NAMES)
#: What a listing module may import besides the student API and the other listing modules: the standard
#: library's math and typing helpers, and numpy for annotations only (under ``if TYPE_CHECKING:``; the
#: grading sandbox runs the listings without numpy).
LISTING_MAY_ALSO_IMPORT = ("__future__", "math", "collections.abc", "typing", "numpy")


def source_tree(module_name: str) -> ast.Module:
    module = import_module(module_name)
    return ast.parse(Path(module.__file__).read_text())


def imported_modules(module_name: str) -> set[str]:
    """Absolute names of every module ``module_name`` imports (relative imports resolved within cgfs)."""
    found = set()
    for node in ast.walk(source_tree(module_name)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.add(f"cgfs.{node.module}" if node.level == 1 else node.module)
    return found


@pytest.mark.parametrize("module_name", LISTING_MODULES)
def test_a_listing_module_imports_only_math_the_student_api_and_the_other_listings(module_name):
    allowed = set(STUDENT_API) | set(LISTING_MODULES) | set(LISTING_MAY_ALSO_IMPORT)
    assert imported_modules(module_name) <= allowed, imported_modules(module_name) - allowed


@pytest.mark.parametrize("module_name", STUDENT_API)
def test_the_student_api_imports_nothing_but_itself_and_the_standard_library(module_name):
    # numpy only inside a function (cgfs.pixels.new_canvas): the grading sandbox loads these modules without it
    inside_functions = {
        alias.name
        for f in ast.walk(source_tree(module_name))
        if isinstance(f, ast.FunctionDef)
        for node in ast.walk(f)
        if isinstance(node, ast.Import)
        for alias in node.names
    }
    for name in imported_modules(module_name):
        if name == "numpy" and name in inside_functions:
            continue
        assert name in STUDENT_API or name.split(".")[0] in sys.stdlib_module_names, name


@pytest.mark.parametrize("module_name", LISTING_MODULES)
def test_a_listing_module_holds_functions_and_constants_only_each_defined_once(module_name):
    names = []
    for node in source_tree(module_name).body:
        if isinstance(node, ast.FunctionDef):
            names.append(node.name)
            assert ast.get_docstring(node), f"{node.name} names no listing"
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            value = node.value
            assert isinstance(value, (ast.Constant, ast.Attribute, ast.List, ast.Tuple)), ast.dump(node)
            if isinstance(value, ast.List):  # __all__: a list of names
                assert all(isinstance(e, ast.Constant) for e in value.elts)
        elif isinstance(node, ast.If):  # if TYPE_CHECKING: imports for annotations alone
            assert isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING", ast.dump(node)
            assert all(isinstance(n, (ast.Import, ast.ImportFrom)) for n in node.body) and not node.orelse
        else:
            assert isinstance(node, (ast.Import, ast.ImportFrom, ast.Expr)), ast.dump(node)
    assert len(names) == len(set(names))


@pytest.mark.parametrize("module_name", LISTING_MODULES)
def test_numpy_is_imported_for_annotations_only(module_name):
    top = [n for n in source_tree(module_name).body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert not any(a.name == "numpy" for n in top if isinstance(n, ast.Import) for a in n.names)


def test_each_function_of_a_chapter_is_defined_in_one_module_of_it():
    """Within one chapter's modules a name is defined once; a later chapter's module replaces it."""
    owners = {}
    for chapter, module_name in model.CHAPTER_MODULES.items():
        for name in model.defined_functions(import_module(module_name)):
            owners.setdefault(name, []).append(chapter)
    assert owners["canvas_to_viewport"] == owners["intersect_ray_sphere"] == [2]
    assert owners["trace_ray"] == [2, 3, 4] and owners["compute_lighting"] == [3, 4]
    assert owners["camera_ray"] == [2, 5] and owners["closest_intersection"] == [4]


def test_chapter_4_s_namespace_is_what_cgfs_listing_holds():
    namespace = model.chapter_namespace(4)
    for name in listing.__all__:
        assert namespace[name].__code__ is getattr(listing, name).__code__, name
    assert "multiply_mv" not in namespace and "closest_intersection" not in model.chapter_namespace(3)
    assert model.chapter_namespace(5)["camera_ray"].__module__ == "cgfs.camera"
    with pytest.raises(ValueError, match="no listings for chapter 6"):
        model.chapter_namespace(6)


def test_a_namespace_s_functions_call_each_other_there_and_leave_the_modules_alone():
    namespace = model.chapter_namespace(3)
    trace_ray = namespace["trace_ray"]
    assert trace_ray.__globals__ is namespace and trace_ray is not cgfs.light.trace_ray
    assert namespace["render"].__module__ == "cgfs.basic_raytracing"
    assert namespace["render"].__globals__["trace_ray"] is trace_ray  # chapter 2's loop calls chapter 3's TraceRay
    assert cgfs.basic_raytracing.render.__globals__["trace_ray"] is cgfs.basic_raytracing.trace_ray


def layer_names(scene, **options):
    layers = model.listing_layers(scene, cgfs.resolve_options(scene, **options))
    return [layer.__name__ if isinstance(layer, types.ModuleType) else (layer[0].__name__, layer[1])
            for layer in layers]


def test_the_listings_of_a_render_are_the_chapters_its_features_need():
    scene = cgfs.load_scene(ROOT / "chapters/04-shadows-and-reflections/scenes/official-reflections-demo.toml")
    ch2, ch3, ch4, ch5 = LISTING_MODULES
    assert layer_names(scene) == [ch2, ch3, ch4]
    assert layer_names(scene, lighting="none") == [ch2]
    assert layer_names(scene, shadows=False, recursion_depth=0) == [ch2, ch3]
    assert layer_names(scene, shadows=False) == [ch2, ch3, ch4, (ch3, ("compute_lighting",))]
    from dataclasses import replace

    turned = replace(scene, camera_rotation=((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)))
    assert layer_names(turned) == [ch2, ch3, ch4, ch5]
    assert layer_names(turned, lighting="none") == [ch2, ch5]


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
def test_each_shipped_scene_uses_the_model_of_its_chapter(path):
    scene = cgfs.load_scene(path)
    chapter = int(path.parent.parent.name[:2])
    assert model.model_chapter(scene, cgfs.resolve_options(scene)) == chapter


def test_diffuse_lighting_is_the_scene_without_highlights():
    scene = cgfs.load_scene(ROOT / "chapters/03-light/scenes/official-specular-demo.toml")
    options = cgfs.resolve_options(scene, lighting="diffuse")
    assert {s.specular for s in model.modelled_scene(scene, options).spheres} == {-1.0}
    assert model.modelled_scene(scene, cgfs.resolve_options(scene)) is scene
    assert options.lighting is Lighting.DIFFUSE
