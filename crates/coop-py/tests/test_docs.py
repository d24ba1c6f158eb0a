"""What the docs tell a user to type works: each snippet runs after the
install line beside it, and every "needs X" hint names an install that
works from a checkout (`coop-sim` is not on the package index, so
`pip install "coop-sim[pandas]"` fails)."""

from __future__ import annotations

import importlib
import re
import sys
import sysconfig
import textwrap
from pathlib import Path

import pytest

import coop

from conftest import REPO, run_child, scenario_path

DOCS = [REPO / "README.md", REPO / "docs" / "python.md", REPO / "docs" / "rl.md", REPO / "crates" / "coop-py" / "README.md"]
SOURCES = sorted((REPO / "crates" / "coop-py" / "python" / "coop").glob("*.py")) + sorted(
    (REPO / "crates" / "coop-py" / "src").glob("*.rs")
)
# What a snippet uses, and the extra that installs it.
EXTRAS = {"to_pandas": "pandas", "coop.plot": "plot", "coop.env": "rl", "coop.distributed": "dask"}


def python_blocks(markdown: str):
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.S)


def check_hint(message: str, module: str, extra: str) -> None:
    assert "coop-sim[" not in message, message
    assert f"pip install {module}" in message, message
    assert f"pip install './crates/coop-py[{extra}]'" in message, message


def test_no_doc_or_hint_names_an_extra_of_the_unpublished_distribution():
    for path in DOCS + SOURCES:
        text = path.read_text()
        assert "coop-sim[" not in text, f"{path.relative_to(REPO)} names coop-sim[...], which pip cannot find"


def test_the_readme_snippet_runs_after_its_install_line():
    readme = (REPO / "README.md").read_text()
    section = readme[readme.index("## Python") :]
    install = re.search(r"`(pip install [^`]+)`", section).group(1)
    snippet = python_blocks(section)[0]
    for use, extra in EXTRAS.items():
        if use in snippet:
            assert f"[{extra}]" in install, f"the snippet uses {use}; `{install}` does not install it"
    run_child(snippet)


def test_the_summary_snippet_runs_the_installed_coop():
    # It used to run `cargo run -p coop-cli` (a debug build of minutes).
    doc = (REPO / "docs" / "python.md").read_text()
    (snippet,) = [b for b in python_blocks(doc) if "r.summary() == json.loads" in b]
    assert "cargo" not in snippet
    scripts = sysconfig.get_path("scripts")
    # The `r` of the snippets before it, with the wheel's scripts on PATH.
    setup = textwrap.dedent(
        f"""
        import os
        os.environ["PATH"] = {scripts!r} + os.pathsep + os.environ["PATH"]
        import coop
        s = coop.load({scenario_path("low_uncertainty")!r})
        r = coop.run(s, seed=3, steps=100)
        """
    )
    run_child(setup + snippet)


@pytest.fixture
def without(monkeypatch):
    """Makes `import NAME` fail, as where it is not installed."""

    def hide(*names: str) -> None:
        for name in names:
            monkeypatch.setitem(sys.modules, name, None)

    return hide


def test_to_pandas_without_pandas_names_an_install_that_works(without):
    without("pandas")
    r = coop.run(scenario_path("swarm_async"), steps=3)
    table = coop.sweep(scenario_path("swarm_async"), [0], steps=3)
    for call in (r.to_pandas, r.final_to_pandas, r[r.variants[0]].to_pandas, table.to_pandas):
        with pytest.raises(ImportError) as e:
            call()
        check_hint(str(e.value), "pandas", "pandas")


@pytest.mark.parametrize(
    "module,needs,extra",
    [("coop.plot", ("matplotlib", "matplotlib.figure"), "plot"), ("coop.env", ("gymnasium", "gymnasium.spaces"), "rl")],
)
def test_optional_modules_without_their_dependency_name_an_install_that_works(without, monkeypatch, module, needs, extra):
    pytest.importorskip(needs[0])
    monkeypatch.delitem(sys.modules, module, raising=False)
    without(*needs)
    with pytest.raises(ImportError) as e:
        importlib.import_module(module)
    check_hint(str(e.value), needs[0], extra)
