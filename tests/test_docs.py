"""The documentation states the current truth: the site builds with --strict (no broken link, anchor or API
reference), every figure in docs/figures is shown by some page and every picture a page shows exists, and every
command in a shell block of README.md and docs/ still composes or parses."""

import importlib.util
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser

from deepcurrents.cli import canonical_overrides, parse_key_values

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
# Fenced blocks holding commands a reader types.
SHELL_BLOCK = re.compile(r"```(?:bash|sh|shell|console)\n(.*?)```", re.DOTALL)
# Words of a command that stand for something the reader fills in (a run folder, more options).
PLACEHOLDER = re.compile(r"^(…|\.\.\.|\$\w+|\$\{\w+\})$")


def _commands() -> list[tuple[str, str]]:
    """(page, command) for every command line of every shell block: continuations joined, prompts dropped."""
    out = []
    for page in PAGES:
        for block in SHELL_BLOCK.findall(page.read_text()):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.strip().removeprefix("$ ").strip()
                if line and not line.startswith("#"):
                    out.append((str(page.relative_to(ROOT)), line))
    return out


def _words(command: str) -> list[str]:
    words = [w for w in shlex.split(command, comments=True) if not PLACEHOLDER.match(w)]
    if words and words[-1] == "&":  # run in the background, beside the next line
        words = words[:-1]
    while words and re.match(r"^[A-Z_]+=", words[0]):  # VAR=value before the command
        words = words[1:]
    return words


def _first_of_each_sweep(overrides: list[str]) -> list[str]:
    """A multirun's overrides with each swept value (a,b / range / choice) replaced by its first value."""
    out = []
    for o, parsed in zip(overrides, OverridesParser.create().parse_overrides(overrides)):
        if parsed.is_sweep_override():
            first = next(iter(parsed.sweep_string_iterator()))
            out.append(f"{parsed.get_key_element()}={first}")
        else:
            out.append(o)
    return out


def _compose(config_dir: Path, config_name: str, overrides: list[str], search: Path | None = None):
    GlobalHydra.instance().clear()
    extra = [f"hydra.searchpath=[file://{search}]"] if search else []
    with initialize_config_dir(config_dir=str(config_dir), version_base="1.3"):
        return compose(config_name, overrides=[*overrides, *extra])


def _check_train(args: list[str]) -> None:
    flags = {"-m", "--multirun"}
    config_dir, config_name, overrides, i = ROOT / "conf", "train", [], 0
    while i < len(args):
        a = args[i]
        if a in flags or a.startswith("--cfg"):
            i += 2 if a == "--cfg" else 1
        elif a in ("--config-dir", "--config-name"):
            config_dir, config_name = (Path(args[i + 1]) if a == "--config-dir" else config_dir,
                                       args[i + 1] if a == "--config-name" else config_name)
            i += 2
        else:
            overrides.append(a)
            i += 1
    config_dir = config_dir if config_dir.is_absolute() else ROOT / config_dir
    overrides = _first_of_each_sweep(canonical_overrides(overrides))
    search = ROOT / "conf" if config_dir != ROOT / "conf" else None
    cfg = _compose(config_dir, config_name, overrides, search)
    from deepcurrents.validation import validate_config

    validate_config(cfg)


def _check_script(script: Path, args: list[str]) -> None:
    """A key=value script's arguments: every key known and every value of its kind (files are not opened)."""
    spec = importlib.util.spec_from_file_location(f"docs_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if hasattr(module, "KEYS"):
        parse_key_values([a for a in args if "=" in a], module.KEYS, (), f"python {script.name}")


def _check(command: str) -> None:
    words = _words(command)
    if not words:
        return
    if words[0] == "make":
        makefile = (ROOT / "Makefile").read_text()
        for target in [w for w in words[1:] if "=" not in w and not w.startswith("-")]:
            assert re.search(rf"^{re.escape(target)}:", makefile, re.MULTILINE), f"make {target}: no such target"
        return
    if words[0] not in ("python", "python3"):
        return  # pip, git, cd, ...: not ours to check
    if words[1] == "-m":
        module = words[2]
        if module == "data_prep":
            name = next((w.split("=", 1)[1] for w in words if w.startswith("--config-name")), "prep")
            if "--config-name" in words:
                name = words[words.index("--config-name") + 1]
            overrides = [w for w in words[3:] if "=" in w and not w.startswith("-")]
            _compose(ROOT / "conf" / "prep", name, overrides)
        else:
            assert importlib.util.find_spec(module) is not None, f"python -m {module}: no such module"
        return
    script = ROOT / words[1]
    assert script.is_file(), f"{words[1]}: no such script"
    if script.name == "train.py":
        _check_train(words[2:])
    else:
        _check_script(script, words[2:])


def test_the_documentation_site_builds_strictly(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir",
                        str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stderr[-3000:]


def test_every_figure_is_shown_and_every_picture_shown_exists():
    figures = {p.name for p in (DOCS / "figures").glob("*") if p.is_file()}
    shown = set()
    for page in PAGES:
        for ref in re.findall(r"figures/([\w.\-]+\.(?:png|jpg|gif|svg))", page.read_text()):
            shown.add(ref)
            assert ref in figures, f"{page.relative_to(ROOT)} shows figures/{ref}, which does not exist"
    assert figures <= shown, f"figures no page shows: {sorted(figures - shown)}"


def test_the_checks_refuse_a_stale_command():
    """The command check itself: a removed experiment, an unknown key, a script option that is gone, and a make
    target that does not exist are each caught."""
    for stale in ("python src/train.py exp=no_such_experiment", "python src/train.py exp=hands data.eval_samples=5",
                  "python src/interpolate.py ckpt=x.ckpt steps=5", "make no-such-target",
                  "python src/no_such_script.py"):
        with pytest.raises(Exception):  # noqa: B017 - each raises its own kind (Hydra's, ConfigError, assert)
            _check(stale)


COMMANDS = _commands()


@pytest.mark.parametrize("page,command", COMMANDS, ids=[f"{p}:{c[:60]}" for p, c in COMMANDS])
def test_every_command_in_the_docs_is_current(page, command):
    _check(command)
