"""Compare two lockfiles of one spec instance by instance (id): whether the keys are the same,
whether the output digests are, and which output files differ.

    scripts/py experiments/tools/lock-compare.py A.lock B.lock
"""
import json
import sys


def main(a_path, b_path):
    a = {i["id"]: i for i in json.load(open(a_path))["instances"]}
    b = {i["id"]: i for i in json.load(open(b_path))["instances"]}
    counts = {"same key, same output": 0, "other key, same output": 0}
    for k in sorted(set(a) | set(b)):
        if k not in a or k not in b:
            print(f"only in {a_path if k in a else b_path}: {k}")
            continue
        x, y = a[k], b[k]
        same_key = x["key"] == y["key"]
        if x["output_digest"] == y["output_digest"]:
            counts["same key, same output" if same_key else "other key, same output"] += 1
            continue
        files = sorted(
            f
            for f in set(x["outputs"]) | set(y["outputs"])
            if x["outputs"].get(f, {}).get("sha256") != y["outputs"].get(f, {}).get("sha256")
        )
        print(f"{k}: {'same' if same_key else 'other'} key, other output: {', '.join(files)}")
    for what, n in counts.items():
        print(f"{what}: {n}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
