"""Jobs and core-hours of the paper-scale runs, from rates measured on this machine.

Run through `experiments/paper/estimate` (it sets up the venv with pyarrow). It runs
`experiments/paper/rates.yaml` (paper-scale settings, a few units each) on a store of its own,
one instance at a time, reads each instance's time from the progress lines and its units from
its outputs (environment steps from history.csv and eval.parquet, gradient steps from the
params), and prices every instance of the given specs' `paper` profile (`mmots status --json`).
Environment steps are priced at `max_steps` per episode: an upper bound, since games that end
early (a capture, a crash) cost less.
"""

import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import pyarrow.parquet as pq

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def mmots(binary, args, cwd, env=None):
    p = subprocess.run([binary] + args, cwd=cwd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"mmots {' '.join(args)} failed:\n{p.stdout}\n{p.stderr}")
    return p


def measure(binary):
    """Per-unit seconds, measured on a fresh store."""
    work = tempfile.mkdtemp(prefix="mmots-rates.")
    shutil.copy(os.path.join(ROOT, "experiments/paper/rates.yaml"), work)
    places = ["--store", os.path.join(work, "store"), "--registry", os.path.join(work, "reg")]
    env = dict(os.environ)
    env.pop("MMOTS_NUMERIC", None)
    print(f"measuring: mmots run rates.yaml --jobs 1 in {work} (several minutes)", file=sys.stderr)
    p = mmots(binary, ["run", "rates.yaml", "--jobs", "1", "--reports", os.path.join(work, "reports")] + places, work, env)
    secs = {}
    for line in p.stderr.splitlines():
        m = re.match(r"\[mmots\] (\S+) ran \(([0-9.]+) s\)", line)
        if m:
            secs[m.group(1)] = float(m.group(2))
    files = {}
    for line in mmots(binary, ["outputs", "rates.yaml"] + places, work).stdout.splitlines():
        f = line.split()
        files[(f[0], f[1])] = f[3]

    def history_steps(inst):
        with open(files[(inst, "history.csv")]) as fh:
            return sum(int(r["steps"]) for r in csv.DictReader(fh))

    def eval_steps(inst):
        return sum(pq.read_table(files[(inst, "eval.parquet")]).column("steps").to_pylist())

    rates = {
        # Seconds per environment step once the warm-up (1000 steps without updates) is over,
        # every vehicle of the stage-1 game (2 pursuers, 2 evaders) learning.
        "maisac_step": secs["maisac"] / (history_steps("maisac") - 1000),
        "maisac_learners": 4,
        "ippo_step": secs["ippo"] / history_steps("ippo"),
        "maidt_step": (secs["maidt-long"] - secs["maidt-short"]) / 40,
        "bc_step": (secs["bc-long"] - secs["bc-short"]) / 400,
        "cql_step": (secs["cql-long"] - secs["cql-short"]) / 40,
        # Seconds per game step with 4 pursuers.
        "sac_game_step": secs["eval-sac"] / eval_steps("eval-sac"),
        "dt_game_step": secs["eval-dt"] / eval_steps("eval-dt"),
        "filter_game_step": secs["eval-filter"] / eval_steps("eval-filter"),
        "measured": {k: secs[k] for k in sorted(secs)},
    }
    shutil.rmtree(work, ignore_errors=True)
    return rates


def price(inst, by_id, r):
    """Estimated seconds of one instance."""
    k, p = inst["kind"], inst["params"]
    if k == "maisac":
        learners = p.get("pursuers", 2) * (2 if p.get("learn_evaders") and p.get("stage", 1) == 1 else 1)
        return p["episodes"] * p["max_steps"] * r["maisac_step"] * learners / r["maisac_learners"]
    if k == "ippo":
        return p["episodes"] * p["max_steps"] * r["ippo_step"]
    if k == "offline":
        roles = len(p.get("roles") or ["pursuer"])
        return p["steps"] * r[f"{p['algo']}_step"] * roles
    if k in ("evaluate", "rollout"):
        model = (inst.get("inputs") or {}).get("model") or []
        dt = any(by_id[m]["kind"] == "offline" and by_id[m]["params"].get("algo") == "maidt" for m in model)
        per = r["dt_game_step"] if dt else r["sac_game_step"]
        if p.get("filter"):
            per += r["filter_game_step"]
        steps = p.get("max_steps") or 6000
        return p["episodes"] * steps * per
    return 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("specs", nargs="+")
    ap.add_argument("--profile", default="paper")
    ap.add_argument("--rates", help="a rates JSON written by an earlier run (--save-rates) instead of measuring")
    ap.add_argument("--save-rates", help="write the measured rates here")
    a = ap.parse_args()
    binary = os.environ.get("MMOTS_BIN") or os.path.join(os.environ["CARGO_TARGET_DIR"], "release", "mmots")
    if a.rates:
        with open(a.rates) as fh:
            rates = json.load(fh)
    else:
        rates = measure(binary)
        if a.save_rates:
            with open(a.save_rates, "w") as fh:
                json.dump(rates, fh, indent=1)
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"rates measured on {cpu}, one thread, numeric mode reproducible:")
    for k in ("maisac_step", "ippo_step", "sac_game_step", "dt_game_step", "filter_game_step"):
        print(f"- {k}: {rates[k] * 1e3:.3f} ms")
    for k in ("maidt_step", "bc_step", "cql_step"):
        print(f"- {k}: {rates[k] * 1e3:.1f} ms")
    print()
    print("| spec | jobs | core-hours (upper bound) | longest job (h) | of which trainings (h) |")
    print("|---|---|---|---|---|")
    total_jobs, total_h = 0, 0.0
    for spec in a.specs:
        st = mmots(binary, ["status", spec, "--profile", a.profile, "--json", "--store", "/nonexistent-mmots-store"], os.getcwd())
        insts = [json.loads(l) for l in st.stdout.splitlines() if l.startswith("{")]
        by_id = {i["id"]: i for i in insts}
        costs = [price(i, by_id, rates) for i in insts]
        train = sum(c for c, i in zip(costs, insts) if i["kind"] in ("maisac", "ippo", "offline"))
        h = sum(costs) / 3600
        total_jobs += len(insts)
        total_h += h
        print(f"| {spec} | {len(insts)} | {h:.1f} | {max(costs) / 3600:.1f} | {train / 3600:.1f} |")
    print(f"| all | {total_jobs} | {total_h:.1f} | | |")


if __name__ == "__main__":
    main()
