"""REPORT.md rendering: every claim has a row, results and notes land where they should."""

from workbench.claims import CLAIMS, ClaimResult
from workbench.cli import main
from workbench.report import render_report


def test_every_claim_has_one_row_and_pipes_are_escaped():
    text = render_report(
        [ClaimResult("C2", "max |f − f_d| = 3.6 % of f_d", True, ["puma-force/force.png"], "why")],
        quick=True,
        provenance={"drake": "x", "python": "y", "git_commit": "abc"},
        studies={"puma-force": "the study"},
    )
    rows = [line for line in text.splitlines() if line.startswith("| C")]
    assert [r.split("|")[1].strip() for r in rows] == list(CLAIMS)
    c2 = next(r for r in rows if r.startswith("| C2"))
    # An unescaped | would split the cell: the row keeps its five cells.
    assert c2.count(" | ") == 4 and "max \\|f − f_d\\|" in c2
    assert "| yes |" in c2 and "[force.png](puma-force/force.png)" in c2
    assert sum("not built yet" in r for r in rows) == len(CLAIMS) - 1
    assert "- **C2.** why" in text and "[`puma-force`](puma-force/summary.json)" in text


def test_report_only_needs_the_summaries(tmp_path, capsys):
    assert main(["reproduce", "--report-only", "--out", str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err
    assert not (tmp_path / "REPORT.md").exists()


def test_a_claim_backed_by_two_studies_gets_two_rows():
    text = render_report(
        [
            ClaimResult("C9", "runs: 37.2 kgf·cm", None, [], "start matters"),
            ClaimResult("C9", "sweep: n = 7 needs 40.6 kgf·cm", True, [], ""),
        ],
        quick=False,
        provenance={},
        studies={},
    )
    rows = [line for line in text.splitlines() if line.startswith("| C9")]
    assert len(rows) == 2
    assert "runs: 37.2" in rows[0] and "| see note |" in rows[0]
    assert "sweep: n = 7" in rows[1] and "| yes |" in rows[1]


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
