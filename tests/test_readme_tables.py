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
