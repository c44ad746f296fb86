"""The graph of a scenario as the loader sees it, without a YAML library:
kairos-design prints nothing of it, so ask kairos-sim for a 0-step run and
read the resolved adjacency from the summary's design... simpler: parse the
two lists with a tiny reader of the `graph:` block (flow-style rows)."""
import re


def graph_of(_bin, path):
    text = open(path).read()
    block = text[text.index("\ngraph:"):]
    adj_text = block[block.index("adjacency:"):block.index("pinning:")]
    rows = [[float(x) for x in r.split(",")] for r in re.findall(r"\[([^\[\]]+)\]", adj_text)]
    pin = block[block.index("pinning:"):].split("\n", 1)[0]
    pinning = [float(x) for x in re.search(r"\[([^\]]+)\]", pin).group(1).split(",")]
    return rows, pinning
