"""The methods: each a skill objective and its exploration term on one SAC core, with a skill
set (paper Eq. 4: r = r_skill + r_explore). One module per method; this registry names them.

Adding a method: write ``methods/<name>.py`` with a ``Method`` subclass and ``METHOD`` (see
``methods/base.py``), list it here, and give it a page in docs/algorithms/. A method defined
outside the package joins with ``register(METHOD)``.
"""

from __future__ import annotations

import difflib

from discodance.core.errors import ConfigError
from discodance.methods import (aps, diayn, disco_dance, disdain, lsd, lsd_disco, metra, metra_disco, random_policy,
                                smm, upside)
from discodance.methods.base import Method

REGISTRY: dict[str, Method] = {m.METHOD.name: m.METHOD for m in
                               (disco_dance, diayn, disdain, smm, aps, lsd, lsd_disco, upside, metra, metra_disco,
                                random_policy)}
METHODS = tuple(REGISTRY)


def register(method: Method) -> Method:
    """Add ``method`` to the registry under its ``name``: the configuration, the command line,
    sweeps, tables and the Python API then find it as they find the built-in ones."""
    global METHODS
    if not method.name or method.name in REGISTRY or "+" in method.name or "." in method.name:
        raise ConfigError(f"a method needs a name of its own without '+' or '.' (got {method.name!r}; taken: "
                          f"{', '.join(METHODS)})")
    REGISTRY[method.name] = method
    METHODS = tuple(REGISTRY)
    return method


def get(name: str) -> Method:
    """The method called ``name``; a ConfigError naming the closest ones if there is none."""
    if name not in REGISTRY:
        close = difflib.get_close_matches(name, tuple(REGISTRY), n=2)
        hint = f" Did you mean {' or '.join(close)}?" if close else ""
        raise ConfigError(f"unknown method {name!r}.{hint} Known: {', '.join(REGISTRY)}")
    return REGISTRY[name]


def table() -> str:
    """The methods as a Markdown table: skills | r_skill | r_explore | skill set."""
    rows = ["| method | skills | r_skill | r_explore | skill set |", "|---|---|---|---|---|"]
    rows += [f"| {m.name} | " + " | ".join(part.replace("|", "\\|") for part in m.summary) + " |"
             for m in REGISTRY.values()]
    return "\n".join(rows)
