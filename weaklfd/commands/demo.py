"""``weaklfd demo``: serve a Gradio page on localhost to try a model (the optional ``demo`` extra).

    weaklfd demo --model models/dabbing [--data weak-label-lfd] [--port 7860]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from weaklfd.commands import bounded_int


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("demo", help="serve a page on localhost: pick a scene, type a specification, see the trajectories")
    p.add_argument("--model", required=True, help="a weaklfd checkpoint (.ckpt), an export folder or a Hub repo id")
    p.add_argument("--data", type=Path, default=None, help="a dataset folder whose test scenes are offered too")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=bounded_int(1, 65535), default=7860, help="port to serve on, 1 .. 65535 (default 7860)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from weaklfd.demo import serve

    serve(args.model, args.data, args.host, args.port, block=True)
    return 0
