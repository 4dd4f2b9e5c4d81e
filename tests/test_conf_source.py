"""pipeline.setup.conf_source: conf/ read through a Hydra config source that parses each file once per
process, composing exactly what Hydra's own file source composes."""
from __future__ import annotations

import shutil

import pytest
from omegaconf import OmegaConf

from pipeline.setup import conf_source
from pipeline.setup.config import CONF_DIR, compose, to_plain
from tests.test_report import HYDRA_NODE_CASES


def _hydras_own(conf_dir, config_name, overrides):
    """Hydra's Compose API on ``conf_dir`` (a copy of conf/ elsewhere: Hydra's file source reads it)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from pipeline.setup.config import without_hydra_node

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=without_hydra_node(overrides))


@pytest.fixture(scope="module")
def conf_copy(tmp_path_factory):
    return shutil.copytree(CONF_DIR, tmp_path_factory.mktemp("conf") / "conf")


@pytest.mark.parametrize("config_name, overrides", HYDRA_NODE_CASES)
def test_the_memo_source_composes_what_hydras_file_source_composes(conf_copy, config_name, overrides):
    ours = compose(overrides, config_name=config_name)
    assert any(path == str(CONF_DIR / "config.yaml") for path, _ in conf_source._PARSED)  # conf/ went through it
    theirs = _hydras_own(conf_copy, config_name, overrides)
    assert not any(path.startswith(str(conf_copy)) for path, _ in conf_source._PARSED)  # the copy did not
    assert to_plain(ours) == to_plain(theirs)
    assert OmegaConf.to_yaml(ours) == OmegaConf.to_yaml(theirs)


def test_an_unknown_option_is_refused_with_hydras_message(conf_copy):
    with pytest.raises(Exception) as ours:
        compose(["scenario=no_such_scenario"])
    with pytest.raises(Exception) as theirs:
        _hydras_own(conf_copy, "config", ["scenario=no_such_scenario"])
    assert type(ours.value) is type(theirs.value)
    # the same options listed; only the search path's entry for conf/ names the source's scheme
    assert str(ours.value).split("Config search path")[0] == str(theirs.value).split("Config search path")[0]
    assert f"memofile://{CONF_DIR}" in str(ours.value)


def test_a_file_is_parsed_again_once_edited_and_each_load_is_a_copy(tmp_path):
    (tmp_path / "a.yaml").write_text("# @package _global_\nx: 1\nnested: {y: [1, 2]}\n")
    source = conf_source.MemoFileConfigSource("main", f"memofile://{tmp_path}")
    first = source.load_config("a")
    assert first.header["package"] == "_global_" and first.config.x == 1
    first.config.nested.y.append(3)  # what Hydra does to a loaded config must not reach the next load
    assert list(source.load_config("a").config.nested.y) == [1, 2]
    (tmp_path / "a.yaml").write_text("x: 2\n")
    again = source.load_config("a")
    assert again.config.x == 2 and "nested" not in again.config and again.header.get("package") is None
    assert source.is_config("a") and not source.is_config("b") and source.list("", None) == ["a"]


def test_a_file_that_is_not_yaml_names_its_path(tmp_path):
    import yaml

    (tmp_path / "bad.yaml").write_text("x: 1\nx: 2\n")
    with pytest.raises(yaml.YAMLError) as info:
        conf_source.MemoFileConfigSource("main", f"memofile://{tmp_path}").load_config("bad")
    assert str(tmp_path / "bad.yaml") in str(info.value)
