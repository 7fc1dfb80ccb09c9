"""The `rilievo-batch` command: its options made from the engine's parameter table, checked by
the engine itself, then the run on a local Dask cluster or on the scheduler given."""
import argparse
import contextlib
import json
import logging
import os
import subprocess
import sys
import tempfile

from .. import parameters, write_mesh
from .._cli import cli_path
from . import models

PROGRAM = "rilievo-batch"
USAGE_EXIT, FAILED_EXIT = 2, 1


def _shown(value):
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, list):
        return " ".join(f"{v:g}" for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _number(parameter, convert, kind):
    """argparse's type for a number that may also be unset ("auto")."""
    def parse(text):
        return None if parameter["unset"] and text == "auto" else convert(text)
    parse.__name__ = kind  # argparse names it in "invalid number value"
    return parse


def _switch_flag(parameter):
    """A switch's flag: the one that turns it from its default (--no-… for one that starts on)."""
    return ("--no-" + parameter["cli"][2:]) if parameter["default"] else parameter["cli"]


def _add_parameter(group, parameter):
    default = parameter["default"]
    shown = parameter["unset"] if default is None else _shown(default)
    help_text = f"{parameter['help']} (default: {shown})".replace("%", "%%")
    dest = parameter["name"]
    if parameter["kind"] == "switch":
        group.add_argument(_switch_flag(parameter), dest=dest, action="store_const", const=not default, help=help_text)
    elif parameter["kind"] == "direction":
        group.add_argument(parameter["cli"], dest=dest, nargs=3, type=float, metavar=("X", "Y", "Z"), help=help_text)
    elif parameter["kind"] == "choice":
        group.add_argument(parameter["cli"], dest=dest, choices=parameter["choices"], help=help_text)
    else:
        convert = (float, "number") if parameter["kind"] == "number" else (int, "whole number")
        group.add_argument(parameter["cli"], dest=dest, type=_number(parameter, *convert), metavar="X", help=help_text)


def parser():
    """The command's argparse parser: the folders, every parameter of the table, the outputs, the cluster."""
    commands = argparse.ArgumentParser(
        prog=PROGRAM, description="Every mesh under IN made into a relief in OUT at the same relative path, "
        "with its report beside it, on a local Dask cluster or on a scheduler's.")
    commands.add_argument("input", metavar="IN", help="a folder: its .obj, .ply, .off and .stl files, recursively")
    commands.add_argument("output", metavar="OUT", help="the folder the reliefs, reports and summary go to")
    groups = {"relief": commands.add_argument_group("relief (as the rilievo command)"),
              "print": commands.add_argument_group("ready to make (as the rilievo command)")}
    for parameter in parameters():
        _add_parameter(groups[parameter["scope"]], parameter)
    written = commands.add_argument_group("what else each model gets")
    written.add_argument("--preview", action="store_true",
                         help="NAME_front.png, NAME_side.png and NAME_angle.png, and the contact sheet")
    written.add_argument("--solid", action="store_true", help="NAME.solid.stl, the relief fused with its plate "
                         "(needs --base-mm)")
    written.add_argument("--height-map", action="store_true", help="NAME.height.png, the 16-bit height map")
    cluster = commands.add_argument_group("where it runs").add_mutually_exclusive_group()
    cluster.add_argument("--workers", type=int, metavar="N",
                         help="models at a time on a local cluster (default: the cores, %d here)" % os.cpu_count())
    cluster.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler's address (tcp://host:8786) "
                         "whose workers have the wheel and see IN and OUT at the same paths")
    commands.add_argument("--memory-gb", type=float, metavar="GB", help="the memory the local cluster's models may "
                          "hold at once (default: what is available when it starts)")
    return commands


def engine_threads(arguments):
    """The threads each engine takes when --threads is not given: on a local cluster the cores
    shared among the models made at a time (its engines would otherwise each start on every
    core, and wait on each other's); on a scheduler's, what each engine finds free (None)."""
    if arguments.scheduler:
        return None
    return max(1, os.cpu_count() // (arguments.workers or os.cpu_count()))


def job_from(arguments):
    """The run's Job: the folders, the parameters given as the rilievo command's options, and
    every parameter's value (the table's default where none was given) for the content key, but
    the threads, which change how fast a relief is made, not the relief."""
    settings, options = {}, []
    if arguments.threads is None and engine_threads(arguments) is not None:
        options += ["--threads", str(engine_threads(arguments))]
    for parameter in parameters():
        given = getattr(arguments, parameter["name"])
        if parameter["name"] != "threads":
            settings[parameter["name"]] = parameter["default"] if given is None else given
        if given is None:
            continue
        if parameter["kind"] == "switch":
            options.append(_switch_flag(parameter))
        elif parameter["kind"] == "direction":
            options += [parameter["cli"], *map(repr, given)]
        else:
            options += [parameter["cli"], repr(given) if isinstance(given, float) else str(given)]
    return models.Job(source=os.path.abspath(arguments.input), target=os.path.abspath(arguments.output),
                      arguments=tuple(options), settings=json.dumps(settings, sort_keys=True),
                      preview=arguments.preview, solid=arguments.solid, height_map=arguments.height_map)


def check_with_engine(job):
    """The options as the engine judges them, on a tetrahedron, before any model is read: its
    one-line reason when it refuses them, else None."""
    with tempfile.TemporaryDirectory() as scratch:
        probe = os.path.join(scratch, "probe.obj")
        write_mesh(probe, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                            [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
        extra = (["--solid", os.path.join(scratch, "s.stl")] if job.solid else []) + \
                (["--height-map", os.path.join(scratch, "h.png")] if job.height_map else [])
        run = subprocess.run([str(cli_path()), "--dry-run", probe, os.path.join(scratch, "relief.obj"),
                              *job.arguments, *extra], capture_output=True, text=True)
    if run.returncode == 0:
        return None
    lines = run.stderr.strip().splitlines()
    return lines[-1].removeprefix("rilievo: error: ") if lines else f"the engine exited with code {run.returncode}"


def _client(arguments, stack):
    from distributed import Client, LocalCluster

    if arguments.scheduler:
        client = stack.enter_context(Client(arguments.scheduler, timeout="30s"))
        client.wait_for_workers(1, timeout=120)
        return client
    import psutil

    memory = arguments.memory_gb * 1e9 if arguments.memory_gb else psutil.virtual_memory().available
    # One worker process (a nanny restarts it when it dies) with a thread per model at a time:
    # every model's engine is a process of its own, and the one `memory` resource makes models
    # claim the engine's estimate from the same pool, so large ones do not run side by side.
    cluster = stack.enter_context(LocalCluster(
        n_workers=1, threads_per_worker=arguments.workers or os.cpu_count(), processes=True,
        resources={"memory": memory}, memory_limit=0, dashboard_address=None, silence_logs=logging.WARNING))
    return stack.enter_context(Client(cluster))


def main(argv=None):
    """Run the command; the exit code: 0 every model made or up to date, 1 some failed, 2 bad arguments."""
    commands = parser()
    arguments = commands.parse_args(argv)
    if not os.path.isdir(arguments.input):
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: IN '{arguments.input}' is not a folder\n")
    if os.path.realpath(arguments.input) == os.path.realpath(arguments.output):
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: OUT must be another folder than IN (the reliefs keep the "
                      "inputs' names)\n")
    if arguments.workers is not None and arguments.workers < 1:
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: --workers must be at least 1\n")
    if arguments.memory_gb is not None and (arguments.scheduler or not arguments.memory_gb > 0):
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: --memory-gb is a positive size, for a local cluster\n")
    job = job_from(arguments)
    refused = check_with_engine(job)
    if refused:
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: {refused}\n")
    found = models.find_models(job.source, job.target)
    if not found:
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: no mesh files ({', '.join(models.MESH_SUFFIXES)}) under "
                      f"'{arguments.input}'\n")
    try:
        import distributed  # noqa: F401
        import PIL  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError as missing:
        commands.exit(USAGE_EXIT, f"{PROGRAM}: error: {missing.name} is missing: the batch extra installs it "
                      "(pip install 'rilievo[batch]')\n")
    from .run import run

    os.makedirs(job.target, exist_ok=True)
    try:
        with contextlib.ExitStack() as stack:
            totals = run(_client(arguments, stack), job, found, log=lambda line: print(line, file=sys.stderr))
    except OSError as error:  # a scheduler that cannot be reached, a folder that cannot be written
        commands.exit(FAILED_EXIT, f"{PROGRAM}: error: {error}\n")
    return FAILED_EXIT if totals["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
