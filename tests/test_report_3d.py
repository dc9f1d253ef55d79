"""The results page's "Three dimensions" section: ours beside PUBLISHED_3D, source status, verdicts."""
import json

from trackbench.compare import report
from trackbench.flows.published import published_3d


def _rows(tmp_path, name, rows):
    (tmp_path / name).write_text(json.dumps({"case": "leveque-deformation", "errors": rows}))


def _row(tracker, n, e, **params):
    return {"tracker": tracker, "params": params, "n": n, "time": 3.0, "l1_error_abs": e, "volume_error": 1e-16,
            "runtime_s": 1.0}


def _tables(blocks):
    return [b for b in blocks if b.kind == "table"]


def test_three_d_section_sets_ours_beside_the_published_values(tmp_path):
    lvira = [p for p in published_3d("leveque-deformation", 128) if p.method.startswith("LVIRA")][0]
    youngs = [p for p in published_3d("leveque-deformation", 128) if p.tracker == "youngs"][0]
    _rows(tmp_path, "vof3d_leveque.json", [_row("youngs", 128, youngs.value * 1.5, normal="youngs"),
                                           _row("youngs", 128, lvira.value * 0.5, normal="myc")])
    _rows(tmp_path, "vof3d_leveque_more.json", [_row("fct", 128, 1e-2), _row("youngs", 128, 9.0, normal="myc")])
    blocks = report.three_d_blocks(str(tmp_path))
    assert blocks[0].text == "Three dimensions"
    ours_tables = [t for t in _tables(blocks) if t.header[0] == "tracker"]
    (published_table,) = [t for t in _tables(blocks) if t.header[0] == "method"]
    (table,) = ours_tables  # only 128^3 has rows; 32^3 and 64^3 say "Not run"
    rows = {r[0]: r for r in table.items}
    assert set(rows) == {"youngs", "youngs normal=myc", "fct"}  # the first file's myc row wins
    # the counterpart in one cell: method, value, ours / published, verdict
    assert rows["youngs"][4] == f"{youngs.method}: {youngs.value:.3e}, 1.50, missed by 50%"
    myc = rows["youngs normal=myc"][4]
    assert myc.startswith(lvira.method) and myc.endswith(", 0.50, met")
    assert rows["fct"][4] == ""
    text = " ".join(b.text for b in blocks)
    # every published value once, in one table over the grids, with its source status
    listed = {r[0]: r for r in published_table.items}
    for p in published_3d("leveque-deformation", 128):
        assert listed[p.method][3] == f"{p.value:.3e}" and listed[p.method][-1] == (
            "verified" if p.verified else "second-hand")
    assert text.count("Not run at this grid") == 2 and "Not run at 128^3" not in text
    _rows(tmp_path, "vof3d_leveque_more.json", [_row("fct", 64, 1e-2)])
    text = " ".join(b.text for b in report.three_d_blocks(str(tmp_path)))
    assert "Not run at 64^3: youngs, youngs normal=myc." in text
    at64, at128 = report.verdict_rows_3d(str(tmp_path))
    assert at64[0] == "leveque-deformation, n = 64^3" and at64[2] == "fct 1.000e-02" and at64[4] == "none"
    assert at128[0] == "leveque-deformation, n = 128^3" and "youngs normal=myc met (0.50" in at128[4]


def test_three_d_section_without_results_says_how_to_make_them(tmp_path):
    blocks = report.three_d_blocks(str(tmp_path))
    assert "Not run" in blocks[-1].text and "benchmarks.vof3d" in blocks[-1].text
    assert report.verdict_rows_3d(str(tmp_path)) == []
