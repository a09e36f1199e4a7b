"""The walkthrough notebook runs from top to bottom and says what it promises."""

from .teaching import chapter, run_walkthrough


def test_the_walkthrough_runs_and_finds_then_clears_the_acne_mistake(tmp_path):
    text = run_walkthrough(chapter().exercises_dir, tmp_path)
    assert "of the pixels change at shadow_epsilon = 0" in text[1]
    assert "pixel (" in text[2] and "ClosestIntersection" in text[2]  # the step-through's HTML
    assert "mistakes found: ['cl-shadow-t-min-zero']" in text[4]
    assert "compute_lighting called closest_intersection with t_min = 0" in text[5]
    assert "all passed: True" in text[6]
    assert (tmp_path / "my_lighting.py").is_file()
