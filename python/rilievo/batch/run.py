"""A catalogue's run on a Dask client: each model inspected, then made with the engine's memory
estimate claimed from its worker's `memory` resource, the summary written at the end."""
import json
import os
import shutil
import sys
import time
from collections import Counter

from distributed import as_completed
from tqdm import tqdm

from . import models, summary


def _memory_offered(client):
    """The largest `memory` resource a worker offers (bytes), or None when some worker offers none."""
    workers = client.scheduler_info()["workers"].values()
    offered = [worker.get("resources", {}).get("memory") for worker in workers]
    return None if not offered or None in offered else max(offered)


def _running(job):
    """How many engines are at work: each has its staging folder."""
    try:
        return len(os.listdir(os.path.join(job.target, models.STAGING)))
    except OSError:
        return 0


def run(client, job, found, log=print):
    """The models `found` (paths relative to job.source, as models.find_models gives them) made
    into job.target on `client`'s cluster; the summary written there. Returns the summary's
    totals with its rows under "models"."""
    rows, started = {}, time.monotonic()
    memory = _memory_offered(client)
    if memory is None:
        log("rilievo-batch: the workers offer no 'memory' resource (dask worker --resources memory=BYTES): "
            "models are not held to the engine's memory estimate")
    bar = tqdm(total=len(found), unit="model", file=sys.stderr, dynamic_ncols=True, disable=None,
               bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}] {postfix}")
    made = 0

    def finish(model, line):
        nonlocal made
        rows[model] = line
        made += line["status"] == "done"
        if line["status"] != "skipped":
            tqdm.write(f"rilievo-batch: {line['status']} {model}" + (f": {line['reason']}" if line["reason"] else ""),
                       file=sys.stderr)
        bar.update(1)

    # Two inputs whose outputs would share names (cow.obj and cow.ply): the first keeps them.
    stems, pending = {}, {}
    for model in found:
        first = stems.setdefault(os.path.splitext(model)[0], model)
        if first != model:
            finish(model, summary.row(model, "failed", reason=f"its outputs would overwrite those of '{first}'"))
        else:
            pending[client.submit(models.inspect, job, model, pure=False)] = ("inspect", model)
    queue = as_completed(pending)
    while not queue.is_empty():
        finished = queue.next_batch(block=False)
        for future in finished:
            step, model = pending.pop(future)
            try:
                result = future.result()
            except Exception as error:  # a task whose workers kept dying (KilledWorker), or lost
                finish(model, summary.row(model, "failed", reason=f"{type(error).__name__}: {error}"))
                continue
            if result["status"] == "ready":
                estimate = result["estimate"]
                if memory is not None and estimate["peak_bytes"] > memory:
                    finish(model, summary.row(model, "failed", reason=(
                        f"needs about {estimate['peak_bytes'] / 1e9:.3g} GB, more than the "
                        f"{memory / 1e9:.3g} GB the largest worker offers")))
                    continue
                # The longest first, so the last to finish is a short one.
                future = client.submit(models.make, job, model, result["key"], pure=False,
                                       priority=int(estimate["seconds"] * 1000),
                                       resources={"memory": estimate["peak_bytes"]} if memory else None)
                pending[future] = ("make", model)
                queue.add(future)
            else:
                timing = {name: result[name] for name in ("started", "ended") if name in result}
                finish(model, summary.row(model, result["status"], result.get("report"), result.get("reason", ""),
                                          **timing))
        minutes = (time.monotonic() - started) / 60
        counts = Counter(line["status"] for line in rows.values())
        bar.set_postfix_str(f"done {counts['done']}, skipped {counts['skipped']}, failed {counts['failed']}, "
                            f"running {_running(job)}, "
                            f"{made / minutes if minutes > 0 else 0:.1f} models/min", refresh=True)
        if not finished:
            time.sleep(0.2)  # the bar's clock and counts move on between results
    bar.close()
    shutil.rmtree(os.path.join(job.target, models.STAGING), ignore_errors=True)

    lines = [rows[model] for model in found]
    counts = Counter(line["status"] for line in lines)
    seconds = time.monotonic() - started
    totals = {"source": job.source, "target": job.target, "total": len(lines),
              "slots": sum(client.nthreads().values()), "done": counts["done"], "skipped": counts["skipped"],
              "failed": counts["failed"], "seconds": seconds, "models_per_minute": counts["done"] / (seconds / 60),
              "settings": json.loads(job.settings), "arguments": list(job.arguments)}
    summary.write_tables(job.target, lines, totals)
    sheets = []
    if job.preview:
        sheets = summary.write_contact_sheets(
            job.target, lines, lambda model: models.outputs(job, model)["preview_front"])
    log(f"rilievo-batch: {len(lines)} models: {counts['done']} made, {counts['skipped']} skipped (up to date), "
        f"{counts['failed']} failed, in {seconds:.1f} s ({totals['models_per_minute']:.1f} made a minute); "
        f"summary in {os.path.join(job.target, 'summary.json')}"
        + (f", contact sheet {sheets[0]}" if sheets else " (no contact sheet without --preview)"))
    return {**totals, "models": lines}
