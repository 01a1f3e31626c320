"""No app imports another app: the ``python -m trailtr_pl.X`` entry modules are thin entries over library
modules, and library modules import no app (read from the source with ``ast``, nothing is imported)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "trailtr_pl"

# The entry modules (``python -m trailtr_pl.<app>``); ``bench`` is the package of benchmarks.
APPS = ("train", "evaluate", "predict", "evaluate_map", "prepare", "summarize", "real_report", "trail_stats",
        "show_tiles", "tune_rule_based", "gt_summary", "average_checkpoints", "bench")


def _module_name(path: Path) -> str:
    parts = ["trailtr_pl", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(text: str, name: str, *, is_package: bool = False) -> set[str]:
    """Every module the source ``text`` of module ``name`` imports, anywhere in it (also inside functions);
    ``from A import b`` gives both ``A`` and ``A.b``, since ``b`` may be a module."""
    package = name if is_package else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                source = ".".join([*parts[: len(parts) - node.level + 1], *([node.module] if node.module else [])])
            else:
                source = node.module
            found.add(source)
            found.update(f"{source}.{alias.name}" for alias in node.names)
    return found


def _app_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "trailtr_pl" and parts[1] in APPS else None


def _apps_imported(text: str, name: str, *, is_package: bool = False) -> set[str]:
    own = _app_of(name)
    return {app for module in _imported(text, name, is_package=is_package)
            if (app := _app_of(module)) is not None and app != own}


def _apps_imported_by(path: Path) -> set[str]:
    return _apps_imported(path.read_text(), _module_name(path), is_package=path.name == "__init__.py")


def _files_of(app: str) -> list[Path]:
    folder = PACKAGE / app
    return sorted(folder.rglob("*.py")) if folder.is_dir() else [PACKAGE / f"{app}.py"]


@pytest.mark.parametrize("app", APPS)
def test_no_app_imports_another_app(app):
    files = _files_of(app)
    assert all(f.is_file() for f in files) and files, f"{app}: no module at {files}"
    offending = {str(f.relative_to(PACKAGE)): sorted(apps) for f in files if (apps := _apps_imported_by(f))}
    assert not offending, f"the app {app} imports other apps: {offending}"


def test_library_modules_import_no_app():
    app_files = {f for app in APPS for f in _files_of(app)}
    offending = {str(f.relative_to(PACKAGE)): sorted(apps) for f in sorted(PACKAGE.rglob("*.py"))
                 if f not in app_files and (apps := _apps_imported_by(f))}
    assert not offending, f"library modules import apps: {offending}"


def test_every_entry_module_is_listed():
    """A module run as ``python -m`` (a ``__main__`` guard or a ``__main__.py``) is one of APPS, so that a
    new app is checked too."""
    entries = {_module_name(f) for f in PACKAGE.rglob("*.py")
               if f.name == "__main__.py" or 'if __name__ == "__main__":' in f.read_text()}
    unlisted = sorted(m for m in entries if _app_of(m) is None)
    assert not unlisted, f"entry modules missing from APPS: {unlisted}"


def test_the_check_sees_every_form_of_import():
    """Function-level, ``from trailtr_pl import app``, dotted and relative imports are all read; an app's
    own modules (``bench``'s) are not another app."""
    text = ("def f():\n    from trailtr_pl import predict\n"
            "import trailtr_pl.evaluate_map\nfrom .summarize import main\nfrom . import train\n"
            "from trailtr_pl.mapping.build import build_maps\nimport trailtr_pl.bench.cpu_time\n")
    assert _apps_imported(text, "trailtr_pl.real_report") == {"predict", "evaluate_map", "summarize", "train",
                                                                 "bench"}
    # in bench, ``.summarize`` and ``. import train`` are bench's own modules
    assert _apps_imported(text, "trailtr_pl.bench.learning") == {"predict", "evaluate_map"}
    assert _apps_imported("from ..predict import run\n", "trailtr_pl.bench.mapping") == {"predict"}
