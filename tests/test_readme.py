"""The README opens with exactly the two commands, and CI runs the second."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _commands():
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```")
    return [b.split("\n", 1)[1].strip() for b in blocks[1:4:2]]


def test_readme_starts_with_two_commands():
    text = (ROOT / "README.md").read_text()
    first_block = text.index("```")
    assert text[:first_block].count("\n") < 6, "the commands must come first"
    main_job, tests = _commands()
    assert "workbench compare" in main_job and "workbench report" in main_job and "pip install" in main_job
    assert "pytest" in tests and "pip install" in tests


def test_ci_runs_the_readme_test_command():
    _, tests = _commands()
    assert tests in (ROOT / ".ci" / "run").read_text()
