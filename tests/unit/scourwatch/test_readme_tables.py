"""The README's and the docs pages' generated blocks are their sources' (the contract, the
parameter table, the committed reports and benchmark, the packages' docstrings; regenerate with
`python -m tools.docs`)."""

import re

from msgs_schema import contract, params
from tools.docs import PAGES, README, param_table, render, topic_table


def test_every_generated_block_is_its_sources():
    for page, names in PAGES.items():
        text = page.read_text()
        assert render(text, names) == text, f"{page.name} drifted: run python -m tools.docs"


def test_every_generated_file_is_its_sources():
    from tools.docs import generated_files

    for path, text in generated_files().items():
        assert path.read_text(encoding="utf-8") == text, f"{path.name} drifted: run python -m tools.docs"


def test_the_readme_is_a_manual_its_links_resolve_and_it_names_no_issue():
    text = README.read_text()
    assert len(text.splitlines()) <= 400
    assert not re.search(r"issue [0-9]", text, re.IGNORECASE)
    for page in [README, *README.parent.glob("docs/*.md")]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.name}: link to {target} is broken"


def test_user_facing_text_cites_no_file_a_user_does_not_have():
    """SPEC.md is the developers' brief, not in the repository: the README, the docs pages and
    every command's --help point to docs/ instead."""
    from scourwatch.cli.main import build_parser

    pages = [README, *README.parent.glob("docs/*.md")]
    for page in pages:
        assert "SPEC" not in page.read_text(), f"{page.name} cites SPEC"
    parser = build_parser()
    helps = [parser.format_help()]
    for action in parser._actions:  # argparse lists its subcommands only there
        if isinstance(action.choices, dict):
            helps += [sub.format_help() for sub in action.choices.values()]
    assert len(helps) > 10
    assert not [h.splitlines()[0] for h in helps if "SPEC" in h]


def test_the_tables_name_every_topic_and_parameter():
    topics = topic_table()
    for t in contract.all_topics(("Sx",)):
        assert f"| `{t.name}` |" in topics
    rows = param_table()
    for node, table in params.NODES.items():
        for name in table:
            assert f"| {node} | `{name}` |" in rows


def test_the_committed_benchmark_lost_nothing_where_the_sim_outran_the_graph():
    """The sim's default pace (40×) may be above what the graph takes on a given machine (the
    committed benchmark measures its highest lossless pace): the sim is then held back by
    its readers' flow reports. The committed benchmark ran the graph unpaced — the sim asking for
    more than any pace — and must show nothing lost, for passes and for a stream."""
    import json

    from tools.docs import BENCH_RESULTS

    bench = json.loads(BENCH_RESULTS.read_text())
    assert bench["graph_highest_lossless_pace_x"] is not None and bench["graph_blocks_lost"] == 0, bench[
        "graph"
    ]
    assert bench["stream_graph_messages_lost"] == 0, bench["stream_graph"]
    assert bench["commit"].startswith("commit ") and bench["machine"]["cores"]
