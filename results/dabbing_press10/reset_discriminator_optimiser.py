"""One-off repair of AAE seed 0's last.ckpt (epoch 41), written before 3e72528 put the discriminator's
parameters in module order: its discriminator's Adam moments are stored in the order of a Python set in
the process that saved them, which cannot be recovered (two of its six tensors share a shape), so
resuming from it stepped on the wrong tensors and crashed. This empties the discriminator optimiser's
state (Adam restarts for it, with its bias correction, from epoch 42); the autoencoder's optimiser, the
weights and everything else are kept. Run once, before the fit resumes:

    python results/dabbing_press10/reset_discriminator_optimiser.py results/dabbing_press10/runs/aae/seed_0/checkpoints/last.ckpt
"""

from __future__ import annotations

import io
import sys

import torch

from weaklfd.atomic import atomic_write_bytes

path = sys.argv[1]
ckpt = torch.load(path, map_location="cpu", weights_only=True)
disc = ckpt["optimizer_states"][1]
print(f"epoch {ckpt['epoch']}, step {ckpt['global_step']}: discriminator Adam state of {len(disc['state'])} tensors emptied")
disc["state"] = {}
buffer = io.BytesIO()
torch.save(ckpt, buffer)
atomic_write_bytes(path, buffer.getvalue())
