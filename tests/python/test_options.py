"""One option set for `graspability detect`, detect() and the JSON "parameters": the
CLI's --help, the module's keywords (its unknown-option message and its docs) and the
JSON a default detection writes list the same options with the same defaults.

Each side is read from its real output, so an option added to one of them and not
to the others fails here. CLI_ONLY and DERIVED_KEYS name the deliberate exceptions."""

import ast
import re
import subprocess

import numpy as np
import pytest

import graspability as gr
from conftest import BOX_PCD, REPO, cli_path, need, run_cli_json

# Flags of the input file, its format and the output files: the module takes arrays
# (and depth_scale= as an argument of detect_depth()) and returns the results.
CLI_ONLY = {"--help", "--hand", "--json", "--camera-image", "--ply", "--image", "--intrinsics",
            "--depth-scale", "--heightmap", "--pixel-mm", "--height-step-mm",
            "--zero-is-unknown", "--no-bank-cache"}
# Keys of "parameters" that record no option of their own: the library's version, a
# second unit of an option, and what the search derived (levels, view, axis used).
DERIVED_KEYS = {"library_version", "angle_step_rad", "levels_searched", "min_score",
                "sensor_view", "approach_axis", "approach_source", "approach_reason"}


def cli_help_options():
    """{flag: default text or None} of `graspability detect --help`."""
    out = subprocess.run([cli_path(), "detect", "--help"], check=True, capture_output=True,
                         text=True).stdout
    options = {}
    for line in out.splitlines():
        m = re.match(r"^  (-[^\s]+)(.*)$", line)
        if not m:
            continue
        spec = re.split(r"\s{2,}", m.group(2).strip())[0]  # the type and default, not the help
        default = re.search(r"=(\S+)", spec)
        for name in re.sub(r"\{[^}]*\}$", "", m.group(1)).split(","):
            if name.startswith("--"):
                options[name] = default.group(1) if default else None
    return options


def python_keywords():
    """The keywords detect() accepts, as its unknown-option message lists them."""
    with pytest.raises(TypeError) as error:
        gr.detect(np.zeros((0, 3)), no_such_option=1)
    listed = re.search(r"\(options: (.*)\)", str(error.value)).group(1)
    return listed.split(", ")


def python_doc_options(function):
    """{keyword: (default, flag text)} of the options section of a docstring."""
    doc = function.__doc__.split("Options (keyword only")[1]
    options = {}
    for line in doc.splitlines():
        m = re.match(r"^    (\w+)=(None|True|False|'[^']*'|[-+.\deinf]+): .* \((--[^()]*)\)$",
                     line)
        if m:
            options[m.group(1)] = (ast.literal_eval(m.group(2)) if m.group(2) != "inf"
                                   else float("inf"), m.group(3))
    return options


def flag_of(keyword):
    return "--" + keyword.replace("_", "-")


def test_the_cli_and_the_module_offer_the_same_options():
    cli = cli_help_options()
    keywords = python_keywords()
    assert set(cli) - CLI_ONLY == {flag_of(k) for k in keywords} | {"--no-refine"}
    assert CLI_ONLY <= set(cli)
    for function in (gr.detect, gr.detect_depth):
        doc = python_doc_options(function)
        assert list(doc) == keywords
        for keyword, (_, flags) in doc.items():
            assert flags.split(" / ")[0] == flag_of(keyword)
    assert [o["keyword"] for o in gr.detect_options()] == keywords


def test_the_cli_and_the_module_have_the_same_defaults():
    cli = cli_help_options()
    doc = python_doc_options(gr.detect)
    table = {o["keyword"]: o for o in gr.detect_options()}
    for keyword, (default, _) in doc.items():
        shown = cli[flag_of(keyword)]
        if isinstance(default, float) or type(default) is int:  # the docs show "%g"
            assert default == pytest.approx(table[keyword]["default"], rel=1e-6), keyword
        else:
            assert default == table[keyword]["default"], keyword
        if table[keyword]["type"] == "switch":
            assert shown is None  # a CLI flag shows no value; the JSON test checks refine's
        elif default is None:
            assert shown is None, keyword
        elif isinstance(default, str):
            assert shown == default, keyword
        else:
            assert float(shown) == pytest.approx(default, rel=1e-6), keyword


def recorded_value(option):
    """What the JSON "parameters" record holds for an option at its default."""
    default = option["default"]
    if option["record_choices"]:
        return option["record_choices"][option["choices"].index(default)]
    if isinstance(default, bool) or isinstance(default, str):
        return default
    return default * option["record_scale"]


def test_the_json_parameters_record_the_options_at_their_defaults():
    doc, text = run_cli_json(need(BOX_PCD).relative_to(REPO))
    parameters = doc["parameters"]
    result = gr.detect(gr.load_pcd(str(BOX_PCD)))
    assert result.to_json(doc["input"]) == text  # the module's record is the CLI's
    recorded = {o["record_key"]: o for o in gr.detect_options() if o["record_key"]}
    assert set(parameters) == set(recorded) | DERIVED_KEYS
    for key, option in recorded.items():
        if option["record_resolved"]:  # e.g. threads=0: the threads the search started
            assert parameters[key] is not None, key
            continue
        expected = recorded_value(option)
        if isinstance(expected, float):
            assert parameters[key] == pytest.approx(expected, rel=1e-12), key
        else:
            assert parameters[key] == expected, key


def test_the_ranges_in_messages_are_the_table_ranges():
    table = {o["keyword"]: o for o in gr.detect_options()}
    cli = subprocess.run([cli_path(), "detect", "--help"], check=True, capture_output=True,
                         text=True).stdout
    for keyword, option in table.items():
        if option["min"] is None:
            continue
        low, high = option["min"], option["max"]
        flag = re.search(re.escape(flag_of(keyword)) + r" \w+:\w+ in \[(\S+) - (\S+)\]", cli)
        assert flag, keyword
        assert float(flag.group(1)) == pytest.approx(low, rel=1e-5), keyword
        assert float(flag.group(2)) == pytest.approx(high, rel=1e-5), keyword
        too_low = low - max(1.0, abs(low))
        with pytest.raises(ValueError, match=re.escape(f"{keyword}=")):
            gr.detect(np.zeros((0, 3)), **{keyword: too_low})
