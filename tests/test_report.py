"""REPORT.md: verdicts come from the checks, one row per claim, links that resolve."""

import json
import re
import subprocess
from pathlib import Path

import pytest

from workbench.claims import CELL_LIMIT, CLAIMS, Check, ClaimResult, verdict
from workbench.cli import main
from workbench.report import claims_data, links, publish, render_report

ROOT = Path(__file__).resolve().parents[1]


def _check(measured, comparison="<=", threshold=0.05, case="kelvin_voigt"):
    return Check(case, "max |f − f_d| / f_d", measured, comparison, threshold)


def _result(claim="C2", checks=None, links=(), ours="max |f − f_d| = 3.6 % of f_d"):
    return ClaimResult(
        claim=claim,
        ours=ours,
        criterion="force error under 5 %",
        checks=checks or [_check(0.036)],
        detail="the long account",
        links=list(links),
        note="why",
    )


@pytest.mark.parametrize(
    "comparison, threshold, passes, fails",
    [
        ("<=", 0.05, [0.05, -1.0], [0.0500001]),
        ("<", 0.05, [0.049], [0.05]),
        (">=", 2.0, [2.0], [1.99]),
        (">", 0.0, [1e-9], [0.0, -1.0]),
        ("==", 0.0, [0.0], [1e-12]),
        ("in", (2.25, 3.75), [2.25, 3.0, 3.75], [2.24, 3.76]),
    ],
)
def test_a_check_compares_its_measured_value_with_its_threshold(
    comparison, threshold, passes, fails
):
    for x in passes:
        assert _check(x, comparison, threshold).passed
    for x in [*fails, float("nan")]:
        assert not _check(x, comparison, threshold).passed


def test_the_verdict_is_computed_from_the_checks():
    good, bad = _check(0.01), _check(0.2)
    assert verdict([good, good]) == "✓"
    assert verdict([bad, bad]) == "✗"
    assert verdict([good, bad]) == "~"
    assert _result(checks=[good]).verdict == "✓"
    assert _result(checks=[good, bad]).verdict == "~"


def test_a_result_needs_a_known_claim_and_a_check():
    with pytest.raises(ValueError, match="claim"):
        _result(claim="C10")
    with pytest.raises(ValueError, match="at least one check"):
        ClaimResult("C1", "x", "y", [])
    with pytest.raises(ValueError, match="low, high"):
        Check("case", "q", 1.0, "in", 2.0)


def test_the_opening_table_has_one_short_row_per_claim_with_the_checks_verdict():
    text = render_report(
        [
            ("puma-force", _result(links=["puma-force/force.png", "puma-force/summary.json"])),
            ("puma-force", _result(claim="C5 forces", checks=[_check(0.3)], ours="no | mirror")),
        ],
        quick=True,
        provenance={"drake": "x", "python": "y", "git_commit": "abc"},
        studies={"puma-force": "the study"},
    )
    table = text.split("\n\n✓ every check")[0].splitlines()
    rows = [line for line in table if line.startswith("| ")][1:]
    assert [re.sub(r"\[(.+?)\]\(.*?\)", r"\1", r.split(" | ")[0][2:]) for r in rows] == list(CLAIMS)
    for row in rows:
        cells = re.split(r"(?<!\\)\|", row)[1:-1]
        assert len(cells) == 4, row  # an unescaped | would split a cell
        assert all(len(cell.strip()) < CELL_LIMIT for cell in cells[1:]), row
    c2 = next(r for r in rows if r.startswith("| [C2]"))
    assert c2.endswith("| ✓ |") and "max \\|f − f_d\\|" in c2
    assert next(r for r in rows if "C5 forces" in r).endswith("| ✗ |")
    assert sum("not checked in this run" in r for r in rows) == len(CLAIMS) - 2
    assert "![force](puma-force/force.png)" in text
    assert "[summary.json](puma-force/summary.json)" in text
    assert "*Criterion:* force error under 5 %" in text and "the long account" in text
    assert "| kelvin_voigt | max \\|f − f_d\\| / f_d | 0.036 | ≤ 0.05 |  | ✓ |" in text


def test_a_claim_backed_by_two_studies_has_one_row_over_both_studies_checks():
    text = render_report(
        [
            ("snake-tunnel", _result(claim="C9 lab", checks=[_check(0.01)], ours="runs: 37")),
            ("snake-links", _result(claim="C9 lab", checks=[_check(0.9)], ours="sweep: 40")),
        ],
        quick=False,
        provenance={},
        studies={},
    )
    rows = [line for line in text.splitlines() if line.startswith("| [C9 lab]")]
    assert len(rows) == 1 and "runs: 37 · sweep: 40" in rows[0] and rows[0].endswith("| ~ |")
    assert text.count("## C9 lab") == 1 and "study `snake-links`" in text


def test_every_anchor_of_the_table_names_a_section():
    text = render_report([("s", _result(claim=c)) for c in CLAIMS], quick=False, provenance={})
    anchors = re.findall(r"\]\(#([^)]+)\)", text)
    headings = {
        "".join(ch for ch in h.lower() if ch.isalnum() or ch in " -_").replace(" ", "-")
        for h in re.findall(r"^## (.+)$", text, flags=re.M)
    }
    assert len(anchors) == len(CLAIMS) and set(anchors) <= headings


def test_claims_json_holds_the_checks_and_the_same_verdict():
    results = [("a", _result(checks=[_check(0.01), _check(0.3)]))]
    data = json.loads(json.dumps(claims_data(results)))
    assert data["C2"]["verdict"] == "~" == data["C2"]["results"][0]["verdict"]
    assert [c["passed"] for c in data["C2"]["results"][0]["checks"]] == [True, False]


def test_a_published_copy_links_into_the_reports_folder(tmp_path):
    report = "![force](puma-force/force.png) [C2](#c2) [x](https://drake.mit.edu)"
    copy = publish(report, tmp_path / "reports", tmp_path / "docs" / "results.md")
    assert copy == "![force](../reports/puma-force/force.png) [C2](#c2) [x](https://drake.mit.edu)"
    assert links(copy) == ["../reports/puma-force/force.png"]


def test_report_only_needs_the_summaries(tmp_path, capsys):
    assert main(["reproduce", "--report-only", "--out", str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err
    assert not (tmp_path / "REPORT.md").exists()


@pytest.mark.parametrize(
    "flags, allowed",
    [(["--quick"], "not with --quick"), ([], "ending in .md")],
)
def test_publish_refuses_a_quick_run_or_a_non_markdown_file(tmp_path, capsys, flags, allowed):
    target = tmp_path / ("results.md" if flags else "results.txt")
    code = main(["reproduce", "--out", str(tmp_path / "r"), "--publish", str(target), *flags])
    err = capsys.readouterr().err
    assert code == 2 and "--publish" in err and allowed in err
    assert not target.exists() and not (tmp_path / "r").exists()


def test_provenance_names_the_installed_version_outside_a_checkout(tmp_path, monkeypatch):
    import workbench
    from workbench import outputs

    monkeypatch.setattr(outputs, "_git_commit", lambda: None)
    info = outputs.provenance()
    assert info["workbench"] == workbench.__version__ and info["git_commit"] is None
    text = render_report([], quick=False, provenance=info, studies={})
    header = next(line for line in text.splitlines() if line.startswith("- workbench "))
    assert header.startswith(f"- workbench {workbench.__version__}, drake ")
    assert header.endswith("commit none (an installed copy outside a git checkout)")


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="needs a git checkout")
def test_what_the_main_job_writes_is_ignored_by_git():
    written = [
        "reports/REPORT.md",
        "reports/claims.json",
        "reports/puma-force/summary.json",
        "reports/puma-force/force.png",
        "reports/snake-tunnel/series/lab.csv",
    ]
    ignored = subprocess.run(
        ["git", "check-ignore", "--no-index", *written], cwd=ROOT, capture_output=True, text=True
    ).stdout.split()
    assert ignored == written
    kept = subprocess.run(
        ["git", "check-ignore", "--no-index", "reports/README.md"], cwd=ROOT, capture_output=True
    )
    assert kept.returncode == 1  # tracked: it says what lands in the folder
