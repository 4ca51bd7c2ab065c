"""docs/dissertation.md documents every equation, table, figure, appendix and section of the
dissertation that the code cites.

The citations are read from the text of every Python file under the source folders (code,
comments, docstrings and strings alike) with patterns that match citations only:

* equations: a one- or two-digit number in parentheses, "(7)", not glued to a name or a closing
  bracket (so not ``range(6)``, ``np.eye(3)``, ``a(0)``), with the lists and ranges that follow
  it, "(1)–(6)", "(23), (25), (26)", "(12) and (14)"; and a bare number after eq./eqs./equation/
  formula/law, "eq. 8", "law 9–10". A handful of bare "(N)" that are vector sizes or counts,
  not equations, are listed in `NOT_CITATIONS`;
* figures "Fig. 1.20", "Fig. 1.12–1.15", "Fig. 1.16, 1.17"; tables "Table 3" (also "Table1");
  appendices "Appendix 2"; sections with three levels, "1.2.9", "§1.2.4".

The page marks what it documents in fixed places: an equation by a level-4 heading that starts
with its number(s), "#### (9) …" or "#### (16), (17), (18) …"; a table by "### Table N";
a figure by a table row starting "| Fig. X.Y |"; an appendix by "## Appendix N"; a section by a
row of the outline starting "| X.Y.Z |".
"""

import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "dissertation.md"
SOURCE_FOLDERS = ("workbench", "diagrams", "studies", "sdf", "benchmarks")

#: Bare "(N)" in the sources that are not equation numbers: (file, the text around it).
NOT_CITATIONS = {
    ("diagrams/puma_station.py", "[φ*, φ̇*] (12)"),  # port size
    ("diagrams/puma_station.py", "puma.feedforward_torque (6)"),  # port size
    ("diagrams/puma_station.py", "tool.force (1)"),  # port size
    ("workbench/systems/tool_contact_force.py", "F_W (3)"),  # vector size
    ("benchmarks/bench_sweeps.py", "recycled (20)"),  # a count of runs
}

#: The dissertation numbers its equations (1)–(34) consecutively through its three chapters.
NUMBERED_EQUATIONS = set(range(1, 35))

_NUM = r"[1-9]\d?"
_ITEM_SEPARATOR = r"\s*(?:–|-|,|and|or)\s*"
# Not glued to a name, a closing bracket, a dot or a combining accent (s̈(0)).
_FREE = r"(?<![\w)\]}.\u0300-\u036f])"
_PARENTHESISED = re.compile(rf"{_FREE}\(({_NUM})\)((?:{_ITEM_SEPARATOR}\({_NUM}\))*)", re.UNICODE)
_AFTER_KEYWORD = re.compile(
    rf"\b(?:[Ee]qs?\.?|[Ee]quations?|[Ff]ormulas?|[Ll]aws?)\s+"
    rf"({_NUM}(?!\.?\d)(?:{_ITEM_SEPARATOR}{_NUM}(?!\.?\d))*)"
)
_FIGURE = re.compile(r"\bFigs?\.\s*(\d\.\d{1,2}(?!\d)(?:\s*(?:–|-|,|and)\s*\d\.\d{1,2}(?!\d))*)")
_TABLE = re.compile(r"\bTables?\s*(\d{1,2}(?:\.\d{1,2})?)(?![\d.]\d)")
_APPENDIX = re.compile(r"\bAppendix\s+(\d)")
_SECTION = re.compile(r"(?<![\w.])§?([1-3]\.\d\.\d)(?![\w.]*\d)")


def _expand(items: str, number: str = r"\d+(?:\.\d+)?") -> list[str]:
    """'(1)–(6)' → 1 … 6; '(23), (25)' → 23, 25; '1.12–1.15' → 1.12 … 1.15."""
    out: list[str] = []
    tokens = re.findall(rf"{number}|–|-", items)
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token in "–-":
            i += 1
            continue
        if i + 2 < len(tokens) and tokens[i + 1] in "–-":
            start, end = token, tokens[i + 2]
            head, _, first = start.rpartition(".")
            last = end.rpartition(".")[2]
            prefix = head + "." if head else ""
            out += [f"{prefix}{k}" for k in range(int(first), int(last) + 1)]
            i += 3
        else:
            out.append(token)
            i += 1
    return out


def citations_in(text: str, ignore: tuple[str, ...] = ()) -> dict[str, list[tuple[int, str]]]:
    """{kind: [(line number, cited item)]} for kind in equation, figure, table, appendix,
    section."""
    found: dict[str, list[tuple[int, str]]] = {
        k: [] for k in ("equation", "figure", "table", "appendix", "section")
    }
    for number, line in enumerate(text.splitlines(), 1):
        for snippet in ignore:
            line = line.replace(snippet, " ")
        equations = set()
        for m in _PARENTHESISED.finditer(line):
            equations.update(_expand(m.group(1) + m.group(2), r"\d+"))
        for m in _AFTER_KEYWORD.finditer(line):
            equations.update(_expand(m.group(1), r"\d+"))
        found["equation"] += [(number, e) for e in sorted(equations, key=int)]
        for m in _FIGURE.finditer(line):
            found["figure"] += [(number, f) for f in _expand(m.group(1))]
        found["table"] += [(number, m.group(1)) for m in _TABLE.finditer(line)]
        found["appendix"] += [(number, m.group(1)) for m in _APPENDIX.finditer(line)]
        found["section"] += [(number, m.group(1)) for m in _SECTION.finditer(line)]
    return found


def _source_files() -> list[Path]:
    return sorted(p for folder in SOURCE_FOLDERS for p in (ROOT / folder).rglob("*.py"))


@functools.cache
def source_citations() -> dict[str, dict[str, list[str]]]:
    """{kind: {cited item: ["path:line", …]}} over every source file."""
    out: dict[str, dict[str, list[str]]] = {}
    for path in _source_files():
        relative = path.relative_to(ROOT).as_posix()
        ignore = tuple(snippet for file, snippet in NOT_CITATIONS if file == relative)
        for kind, hits in citations_in(path.read_text(encoding="utf-8"), ignore).items():
            for line, item in hits:
                out.setdefault(kind, {}).setdefault(item, []).append(f"{relative}:{line}")
    return out


@functools.cache
def documented() -> dict[str, set[str]]:
    """What the page documents, by kind (see the module docstring for where it says so)."""
    text = PAGE.read_text(encoding="utf-8")
    equations = set()
    for m in re.finditer(r"^#### ((?:\(\d+\)(?:, )?)+)", text, re.MULTILINE):
        equations.update(re.findall(r"\d+", m.group(1)))
    return {
        "equation": equations,
        "table": set(re.findall(r"^### Table (\d+)\b", text, re.MULTILINE)),
        "figure": set(re.findall(r"^\| Fig\. (\d\.\d{1,2}) \|", text, re.MULTILINE)),
        "appendix": set(re.findall(r"^## Appendix (\d)\b", text, re.MULTILINE)),
        "section": set(re.findall(r"^\| (\d\.\d\.\d) \|", text, re.MULTILINE)),
    }


@pytest.mark.parametrize(
    "text, expected",
    [
        ("FK (16)–(18) and IK (23), (25), (26)", ["16", "17", "18", "23", "25", "26"]),
        (
            "law (14); law 9–10; eq. 8; eqs (1)–(3); formula (7)",
            ["1", "2", "3", "7", "8", "9", "10", "14"],
        ),
        ("the form (12) and (14), claims '(7), (15)'", ["7", "12", "14", "15"]),
        ("range(6), np.eye(3), a(0), s̈(0), (N, T, 3), (0.1 kg), f(x) (1.5 m), (2l)", []),
    ],
)
def test_the_equation_pattern_finds_citations_only(text, expected):
    found = sorted({e for _, e in citations_in(text)["equation"]}, key=int)
    assert found == sorted(set(expected), key=int)


def test_the_other_patterns():
    found = citations_in(
        "Fig. 1.12–1.15; Fig. 1.16, 1.17; Fig. 2.{13 + i}; Table 3, Table1; Appendix 2; "
        "1.2.9, §1.2.4, version 0.2.0, 1.2.3.4, Fu §3.4"
    )
    assert [f for _, f in found["figure"]] == ["1.12", "1.13", "1.14", "1.15", "1.16", "1.17"]
    assert [t for _, t in found["table"]] == ["3", "1"]
    assert [a for _, a in found["appendix"]] == ["2"]
    assert [s for _, s in found["section"]] == ["1.2.9", "1.2.4"]


def test_the_sources_cite_what_the_patterns_expect():
    """A guard against patterns that silently stop matching: known citations are found."""
    cited = source_citations()
    assert {"1", "8", "9", "13", "14", "21", "28", "30", "34"} <= set(cited["equation"])
    assert {"1.16", "1.20", "2.14", "3.6"} <= set(cited["figure"])
    assert {"1", "2", "3"} <= set(cited["table"])
    assert {"1", "2"} <= set(cited["appendix"])
    assert {"1.2.5", "1.2.9", "3.2.3"} <= set(cited["section"])


@pytest.mark.parametrize("kind", ["equation", "table", "figure", "appendix", "section"])
def test_every_citation_in_the_code_is_documented(kind):
    cited, listed = source_citations().get(kind, {}), documented()[kind]
    missing = {item: places[:3] for item, places in cited.items() if item not in listed}
    assert not missing, f"{kind}s cited in the code but not in {PAGE.name}: {missing}"


def test_the_page_has_every_numbered_equation():
    assert {int(n) for n in documented()["equation"]} == NUMBERED_EQUATIONS


def test_the_not_citations_are_still_there():
    """NOT_CITATIONS stays a list of real lines: drop an entry once its line changes."""
    for file, snippet in NOT_CITATIONS:
        assert snippet in (ROOT / file).read_text(encoding="utf-8"), (file, snippet)


@pytest.mark.parametrize("path", [PAGE, ROOT / "README.md"])
def test_no_private_paths(path):
    text = path.read_text(encoding="utf-8")
    assert "shared/" not in text
    if path == PAGE:
        assert "digest" not in text.lower()


def test_the_readme_links_the_page():
    assert "docs/dissertation.md" in (ROOT / "README.md").read_text(encoding="utf-8")
