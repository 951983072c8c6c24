"""Issue 16: the README's topic and parameter tables are the contract's and the parameter table's
(regenerate with `python -m scourwatch.docs`)."""

from msgs_schema import contract, params
from scourwatch.docs import README, param_table, render, topic_table


def test_readme_tables_are_generated_from_the_contract_and_the_parameter_table():
    text = README.read_text()
    assert render(text) == text, "README tables drifted: run python -m scourwatch.docs"


def test_the_tables_name_every_topic_and_parameter():
    topics = topic_table()
    for t in contract.all_topics(("Sx",)):
        assert f"| `{t.name}` |" in topics
    rows = param_table()
    for node, table in params.NODES.items():
        for name in table:
            assert f"| {node} | `{name}` |" in rows


def test_the_sims_default_pace_is_below_the_committed_lossless_pace():
    """The sim's default pace must be one the graph takes without loss on the benchmark's machine
    (docs/bench/results.json: the whole graph unpaced, held back only by its readers)."""
    import json

    from scourwatch.docs import BENCH_RESULTS

    bench = json.loads(BENCH_RESULTS.read_text())
    lossless = bench["graph_highest_lossless_pace_x"]
    assert lossless is not None and bench["graph_blocks_lost"] == 0, bench["graph"]
    assert params.NODES["scour_sim"]["realtime_factor"].default <= lossless
