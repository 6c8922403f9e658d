"""The layout as the documents describe it matches the tree, so the next engineer can trust the map.

The map is the first fenced block under "## Layout" in README.md. Each entry starts at the beginning of a line
with a directory (ending in "/"), then the names it holds, comma-separated, then " — " and what it is for; an
indented line continues the entry above. A bare name is a module or a package inside that directory (NAME.py
or NAME/); a name with a dot (components.json) is a file there.

The checks: every listed directory and name exists; every package under engine/ and dashboard/ (a directory
with an __init__.py) has an entry; every module of such a package is named in its entry. Then the manual:
its links stay inside the repository and resolve, and the repository paths it quotes exist (outside
the changelog: a history names files as they were).
Each check returns its problems as sentences, so a failure says what to fix; the last test feeds the checks a
doctored map and tree to show they can fail.
"""
from __future__ import annotations

import re
from pathlib import Path

from conftest import REPO

SEPARATOR = " — "
PACKAGE_ROOTS = ("engine", "dashboard")
NOT_MODULES = {"__init__.py", "__main__.py"}


def layout_block(readme: str) -> str:
    """The text of the first fenced block after the '## Layout' heading."""
    after = readme.split("\n## Layout\n", 1)
    assert len(after) == 2, "README.md has no '## Layout' section"
    fenced = re.search(r"^```[^\n]*\n(.*?)^```", after[1], flags=re.S | re.M)
    assert fenced, "the Layout section has no fenced block"
    return fenced.group(1)


def parse_map(block: str) -> dict[str, list[str]]:
    """{directory: names} from the map's entries (the description after ' — ' is dropped)."""
    entries: dict[str, str] = {}
    current = None
    for number, line in enumerate(block.splitlines(), start=1):
        if not line.strip():
            continue
        if line[0].isspace():  # continues the entry above
            assert current is not None, f"map line {number} is indented but no entry comes before it"
            entries[current] += " " + line.strip()
            continue
        path, _, rest = line.partition(" ")
        assert path.endswith("/"), f"map line {number} does not start with a directory ending in '/': {line!r}"
        assert path not in entries, f"map line {number}: {path} is listed twice"
        current = path
        entries[path] = rest.strip()
    names = {}
    for path, text in entries.items():
        listed = (" " + text).split(SEPARATOR, 1)[0]  # a leading ' — ' means no names
        assert SEPARATOR in " " + text, f"map entry {path} has no '{SEPARATOR.strip()}' before its description"
        names[path] = [name.strip() for name in listed.split(",") if name.strip()]
    return names


def missing_from_tree(entries: dict[str, list[str]], root: Path) -> list[str]:
    """Directories and names the map lists that the tree does not have."""
    problems = []
    for path, names in entries.items():
        folder = root / path
        if not folder.is_dir():
            problems.append(f"{path} is in the map but is not a directory")
            continue
        for name in names:
            if "." in name:
                found = (folder / name).is_file()
            else:
                found = (folder / f"{name}.py").is_file() or (folder / name).is_dir()
            if not found:
                problems.append(f"{path}{name} is in the map but neither {name}.py nor {name}/ exists there"
                                if "." not in name else f"{path}{name} is in the map but is not a file")
    return problems


def packages(root: Path) -> list[Path]:
    """Every package directory under engine/ and dashboard/ (with an __init__.py), the roots included."""
    found = []
    for top in PACKAGE_ROOTS:
        for init in sorted((root / top).rglob("__init__.py")):
            if "__pycache__" not in init.parts:
                found.append(init.parent)
    return found


def missing_from_map(entries: dict[str, list[str]], root: Path) -> list[str]:
    """Packages without an entry, and modules of listed packages that their entry does not name."""
    problems = []
    for package in packages(root):
        path = package.relative_to(root).as_posix() + "/"
        if path not in entries:
            problems.append(f"package {path} has no line in the map")
            continue
        for module in sorted(package.glob("*.py")):
            if module.name not in NOT_MODULES and module.stem not in entries[path]:
                problems.append(f"module {path}{module.name} is not named in the map's {path} line")
    return problems


def manual_files(root: Path) -> list[Path]:
    return [root / "README.md", root / "CHANGELOG.md", *sorted((root / "docs").glob("*.md"))]


def outside_text(markdown: str) -> str:
    """The text outside fenced code blocks."""
    return re.sub(r"^```.*?^```", "", markdown, flags=re.S | re.M)


def bad_links(files: list[Path], root: Path) -> list[str]:
    """Links that leave the repository or point at nothing. Only localhost web addresses are allowed (the
    dashboard's own address): the manual must read the same in a checkout without a network."""
    problems = []
    for file in files:
        text = file.read_text(encoding="utf-8")
        for url in re.findall(r"https?://[^\s)>`\"']+", text):
            if not re.match(r"https?://localhost[:/]", url):
                problems.append(f"{file.relative_to(root)} links outside the repository: {url}")
        for target in re.findall(r"\]\(([^)\s]+)\)", outside_text(text)):
            if re.match(r"[a-z]+:", target):
                continue  # a web address, judged above
            path = target.split("#", 1)[0]
            if path and not (file.parent / path).exists():
                problems.append(f"{file.relative_to(root)} links to {target}, which does not exist")
    return problems


QUOTED_PATH = re.compile(r"`((?:engine|dashboard|tests|benchmarks|data|docs)/[\w./-]*)`")


def stale_paths(files: list[Path], root: Path) -> list[str]:
    """Repository paths quoted in backticks in the manual's prose that do not exist."""
    problems = []
    for file in files:
        for path in QUOTED_PATH.findall(outside_text(file.read_text(encoding="utf-8"))):
            if not (root / path).exists():
                problems.append(f"{file.relative_to(root)} names {path}, which does not exist")
    return problems


def readme_map() -> dict[str, list[str]]:
    return parse_map(layout_block((REPO / "README.md").read_text(encoding="utf-8")))


def test_every_directory_and_name_in_the_map_exists():
    """Each directory of the README's layout map is a directory, and each name in it a module, package or
    file there."""
    assert missing_from_tree(readme_map(), REPO) == []


def test_every_package_and_module_is_in_the_map():
    """Each package under engine/ and dashboard/ has a line in the map, and that line names each module."""
    assert missing_from_map(readme_map(), REPO) == []


def test_the_manual_links_only_inside_the_repository():
    """README.md, CHANGELOG.md and docs/*.md link to nothing outside the repository but the local dashboard,
    and each relative link resolves."""
    assert bad_links(manual_files(REPO), REPO) == []


def test_paths_quoted_in_the_manual_exist():
    """Every `engine/...`, `tests/...` (and the like) path quoted in the manual's prose exists. The changelog
    is left out: a history names files as they were."""
    current = [file for file in manual_files(REPO) if file.name != "CHANGELOG.md"]
    assert stale_paths(current, REPO) == []


def test_the_checks_can_fail(tmp_path):
    """A made-up module, a missing package line, an unnamed module, an outside link and a stale path are each
    reported (so the tests above pass because the map is right, not because the checks are blind)."""
    block = ("engine/      case, no_such_module — the edges\n"
             "engine/well/ trajectory,\n"
             "             string — the well\n"
             "nowhere/     — not a directory\n")
    entries = parse_map(block)
    assert entries["engine/well/"] == ["trajectory", "string"]
    assert missing_from_tree(entries, REPO) == [
        "engine/no_such_module is in the map but neither no_such_module.py nor no_such_module/ exists there",
        "nowhere/ is in the map but is not a directory",
    ]
    unmapped = missing_from_map(entries, REPO)
    assert "package engine/td/ has no line in the map" in unmapped
    assert "module engine/well/mud.py is not named in the map's engine/well/ line" in unmapped
    assert "module engine/limits.py is not named in the map's engine/ line" in unmapped

    page = tmp_path / "page.md"
    page.write_text("See [dask](https://distributed.dask.org), [gone](docs/gone.md), "
                    "[ok](page.md) and http://localhost:5006/dashboard; `engine/gone.py` moved.\n")
    assert bad_links([page], tmp_path) == [
        "page.md links outside the repository: https://distributed.dask.org",
        "page.md links to docs/gone.md, which does not exist",
    ]
    assert stale_paths([page], tmp_path) == ["page.md names engine/gone.py, which does not exist"]
