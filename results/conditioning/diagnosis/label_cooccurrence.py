"""For each weak label of a dabbing build, how many of its training demonstrations the simulator's hidden
intents make hard, long and fast (and how many fast ones are hard and short).

    python results/conditioning/diagnosis/label_cooccurrence.py weak-label-lfd
    python results/conditioning/diagnosis/label_cooccurrence.py /work/data-balanced   # --cooccurrence balanced
"""

import argparse

from datasets import load_dataset

from weaklfd.schema import DABBING, SIM_PREFIX

parser = argparse.ArgumentParser()
parser.add_argument("data")
args = parser.parse_args()
rows = load_dataset(args.data, "dabbing", split="train").select_columns(
    ["label"] + [SIM_PREFIX + "label_" + g.name for g in DABBING.groups]).to_dict()
truth = {g.name: [g.labels[i] for i in rows[SIM_PREFIX + "label_" + g.name]] for g in DABBING.groups}
print(f"{args.data}, training split ({len(rows['label'])} demonstrations; the DataModule holds 10 of them out for validation): for each weak label, how many of its "
      "demonstrations the simulator's hidden intents make hard, long, fast, and hard+short")
for k, label in enumerate(DABBING.labels):
    mine = [n for n, l in enumerate(rows["label"]) if l == k]
    count = {c: sum(truth[g][n] == c for n in mine) for g, c in (("force", "hard"), ("duration", "long"), ("speed", "fast"))}
    hard_short = sum(truth["force"][n] == "hard" and truth["duration"][n] == "short" for n in mine)
    print(f"  {label:7s} n={len(mine):2d}  hard {count['hard']:2d}  long {count['long']:2d}  fast {count['fast']:2d}"
          f"  hard+short {hard_short:2d}")
