"""README.md stays a map: at most 6,000 bytes, and every path it names exists.

Paths are read from the README itself: markdown link targets and backticked names that look
like paths (a ``/``, a file suffix, ``Snakefile``). A name that does not start at the top of
the checkout (``base.py``, ``linsolve/``) is taken inside a folder named before it in the same
list item (``solver/methods/``), the latest one it exists in; ``<name>`` stands for a file to
add, so its folder must exist; a ``*`` must match something.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_BYTES = 6000
#: folders and files the README names that only runs create (ignored by git)
GENERATED = {"results/", "reports/study.pdf", "reports/study.html", "reports/data/"}
SUFFIXES = (".py", ".yaml", ".yml", ".md", ".smk", ".toml", ".txt", ".csv")


def _items(text: str) -> list[str]:
    """The README as list items and paragraphs (a wrapped item is one string), fences left out."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    items: list[str] = []
    for line in text.splitlines():
        if line.startswith("  ") and items:
            items[-1] += " " + line.strip()
        else:
            items.append(line)
    return items


def _looks_like_path(token: str) -> bool:
    if not token or re.search(r"[\s=]", token) or token.startswith("-"):
        return False
    return "/" in token or token.endswith(SUFFIXES) or token == "Snakefile"


def named_paths(text: str) -> list[str]:
    """Every path the README names, relative to the checkout, in order."""
    top = {path.name for path in ROOT.iterdir()} | {name.rstrip("/") for name in GENERATED}
    paths = []
    for item in _items(text):
        folders: list[str] = []  # the item's folders so far, the latest first
        tokens = re.findall(r"`([^`]+)`|\]\(([^)]+)\)", item)
        for token in (a or b for a, b in tokens):
            token = token.split("#", 1)[0]
            if not _looks_like_path(token):
                continue
            if token.split("/", 1)[0] in top:
                path = token
            elif folders:
                candidates = [folder + token for folder in folders]
                path = next((c for c in candidates if _exists(c)), candidates[0])
            else:
                continue
            paths.append(path)
            if path.endswith("/"):
                folders.insert(0, path)
    return paths


def _exists(path: str) -> bool:
    if path in GENERATED:
        return True
    if "<" in path:  # a file to add: its folder must exist
        return (ROOT / path.split("<", 1)[0]).is_dir()
    if "*" in path:
        return any(ROOT.glob(path))
    return (ROOT / path).exists()


def test_readme_is_at_most_6000_bytes():
    size = len(README.read_bytes())
    assert size <= MAX_BYTES, f"README.md has {size} bytes, at most {MAX_BYTES}: move text to docs/"


def test_every_path_the_readme_names_exists():
    paths = named_paths(README.read_text(encoding="utf-8"))
    assert len(paths) > 20, paths
    missing = [path for path in paths if not _exists(path)]
    assert not missing, f"README.md names paths that do not exist: {missing}"


def test_relative_names_are_read_inside_the_folder_of_their_item():
    text = "- `solver/pressure/`: `poisson.py`; `linsolve/`: `base.py`\n  and `cg.py`\n- `x.py`"
    assert named_paths(text) == [
        "solver/pressure/",
        "solver/pressure/poisson.py",
        "solver/pressure/linsolve/",
        "solver/pressure/linsolve/base.py",
        "solver/pressure/linsolve/cg.py",
    ]


def _first_code_block(text: str) -> list[str]:
    """The commands of the README's first fenced code block (comments stripped)."""
    block = re.search(r"```[a-z]*\n(.*?)```", text, flags=re.S).group(1)
    return [line.split("#", 1)[0].strip() for line in block.splitlines() if line.strip()]


def test_the_first_code_block_sets_up_runs_the_study_and_tests():
    commands = _first_code_block(README.read_text(encoding="utf-8"))
    assert commands == ["pip install -r environment.txt && snakemake -j2", "pytest"], commands
    block = re.search(r"```[a-z]*\n(.*?)```", README.read_text(encoding="utf-8"), re.S).group(1)
    # the study's measured wall time on the 2-core machine stands beside its command
    assert re.search(r"snakemake -j2\s+#.*\d+ min", block), block


def test_ci_runs_the_readme_commands_in_a_fresh_venv():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    lines = [line.strip() for line in ci.splitlines() if not line.lstrip().startswith("#")]
    venv = lines.index("python3 -m venv .venv")
    activate = lines.index("source .venv/bin/activate")
    assert venv < activate < lines.index("pip install -r environment.txt") < lines.index("pytest")
