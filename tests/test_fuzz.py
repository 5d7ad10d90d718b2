"""Bad input, fuzzed (hypothesis): broken scenes through the CLI, broken study configurations.

Each broken input must give exit code 2 (CLI) or a :class:`StudyConfigError` (study
configuration) with one line that names a key, and never a traceback.  A mutation that happens
to stay valid is discarded (``assume``), so every counted example is a broken input; the
``max_examples`` below are the number of broken cases tried per run (400 scenes through the
CLI, 300 study configurations).  ``tests/test_scene.py`` fuzzes ``load_scene`` itself.
"""

import contextlib
import copy
import io
import math
import re
import tempfile
from pathlib import Path

import pytest
import yaml
from conftest import config_node, config_paths
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from solver.cli import EXIT_BAD_INPUT, main
from solver.scene import load_scene
from solver.schema import ConfigError
from study.config_check import StudyConfigError, validate_study_config

ROOT = Path(__file__).resolve().parents[1]
SCENE = yaml.safe_load((ROOT / "data" / "scenes" / "dambreak.yaml").read_text())
STUDY = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())

_bad_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e-300, 1e300, 1e9]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
)
_bad_values = st.recursive(
    _bad_scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=2)
    ),
    max_leaves=4,
)
_keys = st.text(min_size=1, max_size=8) | st.integers(-3, 3)


def _mutate(data, document):
    """1 to 3 random edits: replace a value, delete a key, or add an unknown key."""
    document = copy.deepcopy(document)
    for _ in range(data.draw(st.integers(1, 3))):
        paths = [p for p, _ in config_paths(document) if p]
        path = data.draw(st.sampled_from(paths))
        parent = config_node(document, path[:-1])
        action = data.draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = data.draw(_bad_values)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(target := config_node(document, path), dict):
            target[data.draw(_keys)] = data.draw(_bad_values)
        else:
            parent[path[-1]] = data.draw(_bad_values)
    return document


def _fuzz(examples):
    return settings(
        max_examples=examples,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


#: "scene: <key> ..." where <key> is a dotted path (or the whole scene)
ONE_LINE_SCENE = re.compile(r"^scene: (\S+)")


@_fuzz(400)
@given(st.data())
def test_broken_scene_exits_2_with_one_line(data):
    scene = _mutate(data, SCENE)
    try:
        load_scene(scene)
    except ConfigError:
        pass
    else:
        assume(False)  # still a valid scene: not a broken input
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "scene.yaml"
        path.write_text(yaml.safe_dump(scene, allow_unicode=True))
        out = Path(folder) / "run.nc"
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr):
            code = main(["run", str(path), "--out", str(out), "--quiet"])
        assert not out.exists()
    assert code == EXIT_BAD_INPUT
    err = stderr.getvalue().strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: scene: ")
    assert ONE_LINE_SCENE.match(err[0].removeprefix("error: ")), err[0]
    assert "Traceback" not in err[0]


@_fuzz(300)
@given(st.data())
def test_broken_study_config_gives_one_line(data):
    config = _mutate(data, STUDY)
    try:
        validate_study_config(copy.deepcopy(config))
    except StudyConfigError as error:
        message = str(error)
        assert message.startswith("config error: ")
        assert "\n" not in message
    else:
        assume(False)


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda c: c.update(study="nope"), "nope"),
        (lambda c: c.update(bogus=1), "bogus"),
        (lambda c: c["variants"]["quick"].update(methods=["magic"]), "magic"),
        (lambda c: c["variants"]["quick"].update(threads=0), "0"),
    ],
)
def test_study_config_error_names_the_value(edit, key):
    config = copy.deepcopy(STUDY)
    edit(config)
    with pytest.raises(StudyConfigError, match=re.escape(key)):
        validate_study_config(config)


def test_shipped_study_config_is_valid():
    validate_study_config(copy.deepcopy(STUDY))
