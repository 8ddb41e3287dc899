"""Command-line usage errors (a bad option value, a missing argument, an unknown option or
command) as one line in the form of a design error, exit code 2, for every command at once:
``error: laminate simulate: option --task: 'cirle' is not one of step, sine, circle (did you mean
'circle'?)``. The :class:`UsageErrorsGroup` is the typer app's group class; click would print a
usage box instead."""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Sequence
from typing import Any

import typer
from typer.core import TyperGroup

from laminate.app.cli.common import fail
from laminate.design.suggest import did_you_mean, values_of

errors = importlib.import_module(typer.BadParameter.__module__)
"""The exceptions of the click typer runs on (recent typer releases carry their own copy of
click, ``typer._click``: found through typer's public ``BadParameter``, which works with either)."""

ARGV_KEY = "laminate.argv"
"""Where the group keeps the words it was given (``ctx.meta``, shared with every sub-context), so
an error about a value can name the value."""


def _given_value(opts: Sequence[str], argv: Sequence[str]) -> str | None:
    """The last value given to the option called any of ``opts`` (``--task x`` or ``--task=x``)."""
    value = None
    for i, word in enumerate(argv):
        name, equals, rest = word.partition("=")
        if name in opts:
            value = rest if equals else argv[i + 1] if i + 1 < len(argv) else None
    return value


def _choices(ctx: Any, param: Any) -> list[Any]:
    """The values the command's parameter takes where its annotation is an enum or a Literal."""
    try:
        annotation = inspect.signature(ctx.command.callback, eval_str=True).parameters[param.name].annotation
    except (TypeError, ValueError, NameError, KeyError):
        return []
    return values_of(annotation)


def _name(param: Any) -> str:
    if param.param_type_name == "option":
        return "option " + max(param.opts, key=len)
    return f"argument {getattr(param, 'metavar', None) or str(param.name).upper()}"


def _options(ctx: Any) -> list[str]:
    return [] if ctx is None else [o for p in ctx.command.params for o in (*p.opts, *p.secondary_opts) if o.startswith("-")]


def _plain(message: str) -> str:
    """click's sentence as a clause: no capital, no full stop, no pydantic prefix."""
    message = message.strip().rstrip(".").removeprefix("Value error, ")
    return message[:1].lower() + message[1:]


def one_line(err: Any, argv: Sequence[str], ctx: Any = None) -> str:
    """``<command path>: <option or argument>: <what is wrong>``, with the closest allowed word
    (``ctx``: the context the error was raised in, where it carries none)."""
    where = "laminate" if ctx is None else ctx.command_path
    if err.ctx is not None:
        ctx, where = err.ctx, err.ctx.command_path
    elif getattr(ctx, "invoked_subcommand", None):  # the command's parser failed before its context was made
        where += f" {ctx.invoked_subcommand}"
    param = getattr(err, "param", None)
    if isinstance(err, errors.MissingParameter) and param is not None:
        return f"{where}: {_name(param)}: missing (required)"
    if isinstance(err, errors.BadParameter) and param is not None:
        message = _plain(err.message)
        choices = [str(c) for c in _choices(err.ctx, param)]
        value = _given_value(param.opts, argv) if param.param_type_name == "option" else None
        if choices and value is not None and value not in choices:
            message = f"{value!r} is not one of {', '.join(choices)}{did_you_mean(value, choices)}"
        return f"{where}: {_name(param)}: {message}"
    if isinstance(err, errors.NoSuchOption):
        return f"{where}: option {err.option_name}: no such option{did_you_mean(err.option_name, _options(err.ctx))}"
    if isinstance(err, errors.BadOptionUsage):
        said = _plain(err.message).replace(f"option {err.option_name!r} ", "")  # the option is named already
        return f"{where}: option {err.option_name}: {said}"
    return f"{where}: {_plain(err.message)}"


class UsageErrorsGroup(TyperGroup):
    """The ``laminate`` group: its own and its commands' usage errors as :func:`one_line`."""

    def make_context(self, info_name: str | None, args: list[str], parent: Any = None, **extra: Any) -> Any:
        argv = list(args)  # click's parser consumes the list
        try:
            ctx = super().make_context(info_name, args, parent, **extra)
        except errors.NoArgsIsHelpError:
            raise
        except errors.UsageError as err:
            raise fail(one_line(err, argv, parent)) from None
        ctx.meta[ARGV_KEY] = argv
        return ctx

    def resolve_command(self, ctx: Any, args: list[str]) -> Any:
        try:
            return super().resolve_command(ctx, args)
        except errors.NoSuchOption:
            raise
        except errors.UsageError:
            name = args[0] if args else ""
            raise errors.UsageError(f"no such command {name!r}{did_you_mean(name, self.commands)}", ctx) from None

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except errors.NoArgsIsHelpError:
            raise
        except errors.UsageError as err:
            raise fail(one_line(err, ctx.meta.get(ARGV_KEY, ()), ctx)) from None
