"""The graph of a scenario without a YAML library: reads the flow-style rows
of the `graph:` block (adjacency and pinning), as the Kairos scenarios write them."""
import re


def graph_of(path):
    text = open(path).read()
    block = text[text.index("\ngraph:"):]
    adj_text = block[block.index("adjacency:"):block.index("pinning:")]
    rows = [[float(x) for x in r.split(",")] for r in re.findall(r"\[([^\[\]]+)\]", adj_text)]
    pin = block[block.index("pinning:"):].split("\n", 1)[0]
    pinning = [float(x) for x in re.search(r"\[([^\]]+)\]", pin).group(1).split(",")]
    return rows, pinning
