"""The checks of a command's options, the way :mod:`~openmm_shell.run.schema` checks a scene's keys:
every option's limits are declared once, where the command adds the option, stated in its
``--help`` and checked before any work, with one line naming the option (exit status 2).

A numeric option is added with ``action=Checked, check=Number(...)`` (or :class:`Numbers` for a
comma-separated list, :class:`Text` for a path): argparse then refuses a value outside the
limits with ``openmm-shell fdt: error: --window = 1e12: must be a finite number in (0, 10000] time
units``, and the option's help ends with the limits. A check that joins several options, or needs
the scene, raises :class:`OptionError` from the command; the command line prints it the same way.
:class:`CommandParser` makes every argparse error one line (no usage; ``--help`` shows it).
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass
from typing import Any, NoReturn

from openmm_shell.run import resources
from openmm_shell.run.schema import Scene, encodable, show


class OptionError(ValueError):
    """Options that cannot run together (or with the scene); the message names the options and is
    one line."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).splitlines()))


class CommandParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``PROG: error: MESSAGE``, exit status 2 (the
    usage is left to ``--help``; a value quoted in the message keeps its line breaks escaped)."""

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE`` on one line to stderr and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {' '.join(message.splitlines())}\n")


def bound(x: float) -> str:
    """A limit as ``--help`` and the messages show it (six digits, a short exponent): ``2``,
    ``0.5``, ``10000``, ``1e6``, ``1e-9``."""
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


@dataclass(frozen=True)
class Number:
    """An integer (``kind=int``) or a finite float in [low, high] (``(low, high]`` with
    ``low_open``), in ``unit``; calling it on an option's text returns the number or raises
    ValueError saying what the option must be."""

    kind: type
    low: float
    high: float
    low_open: bool = False
    unit: str = ""

    def __str__(self) -> str:
        what = "an integer" if self.kind is int else "a finite number"
        text = f"{what} in {'(' if self.low_open else '['}{bound(self.low)}, {bound(self.high)}]"
        return f"{text} {self.unit}" if self.unit else text

    def __call__(self, text: str) -> int | float:
        try:
            value = self.kind(text)
        except (ValueError, OverflowError):  # not a number, or an int of more digits than Python reads
            raise ValueError(f"must be {self}") from None
        if not (math.isfinite(value) and (value > self.low if self.low_open else value >= self.low)
                and value <= self.high):
            raise ValueError(f"must be {self}")
        return value


@dataclass(frozen=True)
class Numbers:
    """At most ``most`` comma-separated :class:`Number` values (a list)."""

    item: Number
    most: int

    def __str__(self) -> str:
        return f"up to {self.most} comma-separated values, each {self.item}"

    def __call__(self, text: str) -> list[int | float]:
        parts = text.split(",")
        if len(parts) > self.most:
            raise ValueError(f"must be {self} (got {len(parts)} values)")
        if len(parts) == 1:
            return [self.item(text)]
        values = []
        for part in parts:
            try:
                values.append(self.item(part))
            except ValueError:
                raise ValueError(f"{shown(part)} must be {self.item}") from None
        return values


@dataclass(frozen=True)
class Text:
    """A path or name: any text but an empty one (which would mean the working directory), one
    holding a NUL character (which no file name can) or one that is not Unicode (bytes undecodable
    as UTF-8 arrive as lone surrogates, which no message can print)."""

    def __str__(self) -> str:
        return ""  # nothing to state in --help

    def __call__(self, text: str) -> str:
        if not text or "\0" in text or not encodable(text):
            raise ValueError("must be a path: not empty, UTF-8 text without NUL")
        return text


#: An option's text shown bare in a message when it is one token of these characters (a number, a
#: name, a path or an address), else quoted.
_BARE = re.compile(r"[\w.+\-:/\[\]@]{1,200}")


def shown(text: Any) -> str:
    """An option's value for a message: ``1e12`` as typed, anything else quoted (one line)."""
    return text if isinstance(text, str) and _BARE.fullmatch(text) else show(text)


class Checked(argparse.Action):
    """An argparse action that converts and checks each value with ``check`` (a :class:`Number`,
    :class:`Numbers` or :class:`Text`, or anything callable that raises ValueError saying what
    the value must be), refuses more than ``most`` values of an ``nargs`` option, and appends the
    limits to the option's help."""

    def __init__(self, option_strings: list[str], dest: str, check: Any, most: int | None = None,
                 help: str | None = None, **kwargs: Any) -> None:
        limits = str(check) + (f"; at most {most} values" if most else "")
        if help is not None and limits:
            help = f"{help}; {limits}"
        super().__init__(option_strings, dest, help=help, **kwargs)
        self.check, self.most = check, most

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        name = option_string or self.metavar or self.dest
        items = values if isinstance(values, list) else [values]
        if self.most is not None and len(items) > self.most:
            parser.error(f"{name}: at most {self.most} values, got {len(items)}")
        checked = []
        for item in items:
            try:
                checked.append(self.check(item))
            except ValueError as exc:
                parser.error(f"{name} = {shown(item)}: {exc}")
        setattr(namespace, self.dest, checked if isinstance(values, list) else checked[0])


def refuse_unless_it_fits(option: str, value: Any, scene: Scene, replicas: float) -> None:
    """:class:`OptionError` naming ``option`` when ``replicas`` shells of ``scene`` would not fit in
    this machine's memory: the estimate by which a scene's run.replicas is refused
    (:func:`~openmm_shell.run.resources.run_bytes`)."""
    size = resources.network_size(scene.network)
    need, available = resources.run_bytes(scene, size, replicas), resources.available_bytes()
    if need > available:
        per_shell = resources.run_bytes(scene, size, 1) - resources.FIXED_BYTES
        raise OptionError(f"{option} = {shown(str(value))}: {bound(replicas)} shells need about {resources.gib(need)} "
                          f"({resources.mib(per_shell)} each), this machine has {resources.gib(available)} available")
