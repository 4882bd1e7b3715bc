"""Export a tree to the formats robotics people run, and import it back.

- ``btcpp``: BehaviorTree.CPP v4 XML (Groot-ready), exported and imported;
- ``pytrees``: a py_trees Sequence of swarm action leaves, or a standalone script;
- ``dot``: Graphviz;
- ``json``: our JSON (``Tree.to_json``), exported and imported.
"""

from swarmrules.export.btcpp import CAMEL_NAMES, camel_name, from_btcpp, to_btcpp
from swarmrules.export.dot import to_dot
from swarmrules.export.formats import (
    FORMATS,
    SUFFIXES,
    Source,
    export_tree,
    load_source,
    parse_source_text,
    to_json_text,
)
from swarmrules.export.pytrees import build_pytrees, sensing_ranges, to_pytrees_script
from swarmrules.export.pytrees_leaves import LEAF_CLASSES, SwarmAction, SwarmController

__all__ = [
    "CAMEL_NAMES",
    "FORMATS",
    "LEAF_CLASSES",
    "SUFFIXES",
    "Source",
    "SwarmAction",
    "SwarmController",
    "build_pytrees",
    "camel_name",
    "export_tree",
    "from_btcpp",
    "load_source",
    "parse_source_text",
    "sensing_ranges",
    "to_btcpp",
    "to_dot",
    "to_json_text",
    "to_pytrees_script",
]
