"""Where `fast` is lost in the reconstructions: the press's peak time, demonstration against reconstruction.

The speed heuristic (``steps_to_peak``) calls a press fast when the press signals (shoulder-lift
effort, minus upper-arm-roll effort) reach their maximum by step 80. For each checkpoint, over the
training demonstrations intended fast that the heuristic judges fast:
- the share whose reconstruction (posterior mean) is judged slow, split by the demonstration's
  duration label as the heuristic judges it (short or long);
- for those lost, how far the press signal's maximum stands above its median over the hold
  (the samples within the near-maximal band), and the peak step in demonstration and reconstruction.

    python results/conditioning/diagnosis/fast_timing.py CKPT [CKPT ...] [--data weak-label-lfd]

Beside each checkpoint's folder it draws ``fast_timing.png``: the shoulder-lift press signal of six
lost presses, demonstration against reconstruction, with the heuristic's step 80 (``DabbingThresholds``).

SIMULATED data.
"""

from __future__ import annotations

from pathlib import Path

import torch
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from weaklfd.checkpoint import load_module
from weaklfd.evaluation import load_demos, make_labeler
from weaklfd.metrics import heuristics as h

TH = h.DabbingThresholds()  # the heuristics' defaults: the near-maximal band and the fast/slow step


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m = load_module(ckpt)
    m.eval()
    s, lab = m.schema, make_labeler(m)
    train = load_demos(data, s, "train", m.channel_min, m.channel_max)
    _, mean, _ = m.encode(train.images, train.trajectories)
    recon = m.decode(mean, m.image_encoder(train.images))
    rows = torch.from_numpy(train.true_labels[:, s.group_index("speed")] == 1)
    demo_e, recon_e = (lab.normalize_efforts(m.denormalize(t[rows])[1]) for t in (train.trajectories, recon))
    demo_fast = h.speed_class(demo_e) == 1
    recon_fast = h.speed_class(recon_e) == 1
    long = h.duration_class(demo_e) == 1
    print(f"== {ckpt}")
    print(f"  demos intended fast {int(rows.sum())}, judged fast {int(demo_fast.sum())}; of those, reconstructed slow:")
    for name, part in (("short", ~long), ("long", long)):
        sel = demo_fast & part
        lost = sel & ~recon_fast
        print(f"    {name:5s} presses {int(sel.sum()):4d}  lost {int(lost.sum()):3d} ({float(lost.sum() / sel.sum().clamp(min=1)):.2f})")
    lost = demo_fast & ~recon_fast
    signal = h._press_signals(demo_e[lost])  # (L, T, P)
    top = signal.amax(1, keepdim=True)
    held = torch.where(signal >= top - TH.band, signal, torch.nan)
    margin = (top[:, 0] - held.nanmedian(dim=1).values).mean(-1)  # (L,) max above the hold's median
    if len(margin):
        q = torch.quantile(margin, torch.tensor([0.25, 0.5, 0.75], dtype=margin.dtype))
        print(f"  lost: demonstration's maximum above its hold's median (normalised effort) quartiles "
              f"{q[0]:.3f} / {q[1]:.3f} / {q[2]:.3f}")
        print(f"  lost: peak step demo median {float(h.steps_to_peak(demo_e[lost]).median()):.0f}, "
              f"reconstruction median {float(h.steps_to_peak(recon_e[lost]).median()):.0f} (fast means <= {TH.slow_steps})")
        draw(Path(ckpt).parent.parent / "fast_timing.png", signal, h._press_signals(recon_e[lost]), ckpt)


def draw(path: Path, demo: torch.Tensor, recon: torch.Tensor, title: str) -> None:
    """Six lost presses: (L, T, P) press signals of demonstrations and reconstructions, lift only."""
    fig = Figure(figsize=(12, 5.5))
    FigureCanvasAgg(fig)
    for k in range(min(6, len(demo))):
        ax = fig.add_subplot(2, 3, k + 1)
        for sig, name, colour in ((demo[k, :, 0], "demonstration", "tab:blue"), (recon[k, :, 0], "reconstruction", "tab:orange")):
            ax.plot(sig.numpy(), color=colour, label=f"{name} (peak {int(sig.argmax())})")
            ax.axvline(int(sig.argmax()), color=colour, lw=0.8, ls=":")
        ax.axvline(TH.slow_steps, color="k", lw=1.0, ls="--")
        ax.set_xlabel(f"step (fast: peak <= {TH.slow_steps}, dashed)")
        ax.set_ylabel("shoulder-lift effort (normalised)")
        ax.legend(fontsize=7)
    fig.suptitle(f"fast, long presses reconstructed slow (SIMULATED)\n{title}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    print(f"  figure {path}")


if __name__ == "__main__":
    from checkpoints_cli import run  # beside this script

    run(diagnose, __doc__)
