"""Model references: NAME[:VARIANT], .py files, model files, and entry-point discovery."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from conftest import DATA, THIRD_PARTY
from hybrid.automaton import HybridAutomaton
from hybrid.errors import HybridError, ModelError, ModelNotFound, StructureError
from hybrid.model_json import dump
from hybrid.registry import available_models, load_model

BUILT_IN = {"bouncing_ball", "thermostat", "water_tank"}

def _write(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# -- registered models -------------------------------------------------------------------
def test_the_built_in_models_are_registered():
    models = available_models()
    assert BUILT_IN <= set(models)
    info = models["bouncing_ball"]
    assert (info.module, info.variants) == ("models.bouncing_ball", ("default",))
    assert info.summary.startswith("Bouncing ball:")


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_a_name_loads_the_registered_model(name):
    H = load_model(name)
    assert isinstance(H, HybridAutomaton) and H.name == name


def test_name_and_variant():
    assert load_model("bouncing_ball:default") == load_model("bouncing_ball")


def test_a_directory_named_like_a_model_does_not_shadow_it(tmp_path, monkeypatch):
    # regression: any existing path was taken as a model file, even a directory
    (tmp_path / "thermostat").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_model("thermostat").name == "thermostat"


def test_unknown_variant_lists_the_variants():
    with pytest.raises(ModelNotFound, match=r"model 'thermostat': no variant 'cold' "
                                            r"\(variants: default\)"):
        load_model("thermostat:cold")


def test_unknown_name_lists_the_registered_models():
    with pytest.raises(ModelNotFound) as info:
        load_model("pendulum")
    message = str(info.value)
    assert message.startswith("unknown model 'pendulum' (registered: ")
    assert all(name in message for name in BUILT_IN)
    assert isinstance(info.value, LookupError) and isinstance(info.value, HybridError)


@pytest.mark.parametrize("reference", ["", None])
def test_empty_reference_is_refused(reference):
    with pytest.raises(ModelNotFound, match="empty model reference"):
        load_model(reference)


# -- third-party models through the entry-point group --------------------------------------
def test_a_third_party_model_is_found_through_the_entry_point_group(third_party):
    models = available_models()
    assert models["gear"].variants == ("slow", "fast")
    assert models["gear"].summary.startswith("Gear: a third-party model")
    assert BUILT_IN <= set(models)
    assert load_model("gear").parameter("k").value == 1.0
    H = load_model("gear:fast")
    assert (H.variant, H.parameter("k").value) == ("fast", 10.0)
    with pytest.raises(ModelNotFound, match=r"variants: slow, fast"):
        load_model("gear:medium")


def test_a_broken_third_party_model_does_not_hide_the_others(third_party):
    models = available_models()
    assert models["broken_gear"].summary.startswith("(unusable: ")
    assert "no_such_module_xyz" in models["broken_gear"].summary
    assert {"gear", *BUILT_IN} <= set(models)
    with pytest.raises(ModelNotFound, match="cannot be imported"):
        load_model("broken_gear")


# -- .py files ---------------------------------------------------------------------------
def test_a_python_file_with_build(tmp_path):
    path = tmp_path / "gear_model.py"
    path.write_text(THIRD_PARTY)
    assert load_model(str(path)).parameter("k").value == 1.0
    assert load_model(f"{path}:fast").parameter("k").value == 10.0
    with pytest.raises(ModelNotFound, match="no variant 'medium'"):
        load_model(f"{path}:medium")


@pytest.mark.parametrize("source, error, match", [
    ("x = 1\n", ModelNotFound, "defines no build() function"),
    ("def build(:\n", ModelError, "cannot be imported: line 1: invalid syntax"),
    ("raise RuntimeError('boom')\n", ModelError, "cannot be imported: RuntimeError: boom"),
    ("def build():\n    return {}\n", ModelError, "build() returned dict, not a HybridAutomaton"),
    ("def build():\n    return 1 / 0\n", ModelError,
     "build() raised ZeroDivisionError: division by zero"),
])
def test_a_bad_python_file_is_one_clear_error_naming_the_file(tmp_path, source, error, match):
    path = _write(tmp_path / "bad_model.py", source)
    with pytest.raises(error) as info:
        load_model(str(path))
    message = str(info.value)
    assert message.startswith(str(path)) and match in message and "\n" not in message


def test_structural_problems_of_a_python_model_stay_a_structure_error(tmp_path):
    path = _write(tmp_path / "broken_model.py", """\
        from hybrid import ModelBuilder

        def build():
            b = ModelBuilder("broken")
            x = b.variable("x")
            b.mode("m", flow={})
            b.initial("m", {x: 0})
            return b.build()
        """)
    with pytest.raises(StructureError, match="no flow for variable 'x'"):
        load_model(str(path))


# -- model files -------------------------------------------------------------------------
def test_a_json_file(tmp_path):
    H = load_model(str(DATA / "json" / "heater.json"))
    assert H.name == "heater"
    path = tmp_path / "ball.json"
    dump(load_model("bouncing_ball"), path)
    assert load_model(str(path)) == load_model("bouncing_ball")


@pytest.mark.parametrize("reference, match", [
    ("no/such/model.json", "no/such/model.json: no such file"),
    ("missing.py", "missing.py: no such file"),
])
def test_missing_files_are_named(reference, match):
    with pytest.raises(ModelNotFound, match=match):
        load_model(reference)


def test_model_files_have_no_variants():
    with pytest.raises(ModelNotFound, match="model files have no variants"):
        load_model(f"{DATA / 'json' / 'heater.json'}:fast")


def test_unknown_file_types_list_the_known_ones(tmp_path):
    path = _write(tmp_path / "model.yaml", "name: x\n")
    with pytest.raises(ModelNotFound, match=r"unknown model file type '.yaml' \(known: .py, "
                                            r".json"):
        load_model(str(path))
