"""A demo page for a trained model, as models are shown on the Hub (``weaklfd demo``, Gradio).

Pick a test scene or upload a 128x128 image, type a specification ("press softly behind the cube"),
and see the generated tool paths projected on the scene with the joint rows, each sample's heuristic
verdict, and the JSON trajectory to download.

The page's work is done by :class:`DemoSession`, plain Python without Gradio (tested in the default
run); :func:`build_app` only lays out the Gradio components around it. Gradio is the optional
``demo`` extra: ``pip install -e ".[demo]"``.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import numpy as np

from weaklfd.errors import WeakLFDError
from weaklfd.images import read_scene_image
from weaklfd.pretrained import EXAMPLES_DIR, WeakLabelModel, load_model, scene_images
from weaklfd.spec import vocabulary

MAX_SAMPLES = 20
UPLOAD = "(uploaded image)"
_SCENE_FILE = re.compile(r"^(?P<task>\w+)-scene-(?P<id>\d+)\.png$")


class DemoSession:
    """What the demo page does, without the page.

    Args:
        model: the model to generate with.
        scenes: scene name -> (128, 128, 3) uint8 RGB image offered in the scene picker.
        out_dir: where each request's PNG and JSON are written (a temporary folder if None).
    """

    def __init__(self, model: WeakLabelModel, scenes: dict[str, np.ndarray] | None = None, out_dir: str | Path | None = None):
        self.model = model
        self.scenes = dict(scenes or {})
        self.out_dir = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="weaklfd-demo-"))
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._count = 0

    @classmethod
    def from_folder(cls, model: str | Path, data: str | Path | None = None, out_dir: str | Path | None = None) -> "DemoSession":
        """Load a model (:func:`~weaklfd.pretrained.load_model`: a checkpoint, export folder or Hub repo id) and
        collect its example scenes: an export's ``examples/*.png`` and, if ``data`` is given, the test scenes of
        that dataset folder."""
        loaded = load_model(model)
        scenes: dict[str, np.ndarray] = {}
        examples = Path(model) / EXAMPLES_DIR
        if examples.is_dir():
            for path in sorted(examples.glob("*.png")):
                match = _SCENE_FILE.match(path.name)
                if match and match["task"] == loaded.task:
                    scenes[f"test scene {match['id']}"] = read_scene_image(path)
        if data is not None:
            for scene_id, image in scene_images(data, loaded.task):
                scenes[f"test scene {scene_id}"] = image
        return cls(loaded, scenes, out_dir)

    @property
    def example_spec(self) -> str:
        return "press softly and slowly behind the cube" if self.model.task == "dabbing" else "pour partially into the blue cup"

    def intro(self) -> str:
        """The page's heading text (Markdown)."""
        m = self.model
        axes = ", ".join(f"c{g.axis} = {g.name} ({'/'.join(g.labels)})" for g in m.schema.groups)
        return (
            f"# weaklfd: {m.task} ({m.variant})\n\n"
            f"**Trained on SIMULATED PR2 demonstrations** (Hristov & Ramamoorthy, ICLR 2021). Pick a test scene or "
            f"upload a 128x128 scene, type a specification and press *Generate*. Latent axes: {axes}.\n\n"
            f"Words: {vocabulary(m.schema)}."
        )

    def scene(self, name: str | None, upload: np.ndarray | None = None) -> np.ndarray:
        """The chosen scene: the upload when given, else the named test scene."""
        if upload is not None:
            return np.asarray(upload)
        if not name or name not in self.scenes:
            raise WeakLFDError("pick a test scene or upload a 128x128 scene image")
        return self.scenes[name]

    def run(self, scene_name: str | None, upload: np.ndarray | None, spec: str, num: int = 5, seed: int = 0):
        """One request: generate, write the PNG and JSON, judge every sample.

        Returns:
            (figure PNG path or None, verdict table rows, JSON path or None, status line in Markdown).
            Bad input (unknown words, two labels of one group, a wrong-size image) gives no files
            and the one-line error as the status.
        """
        try:
            num = int(num)
            if not 1 <= num <= MAX_SAMPLES:
                raise WeakLFDError(f"samples must be between 1 and {MAX_SAMPLES}, got {num}")
            out = self.model.generate(self.scene(scene_name, upload), spec, num=num, seed=int(seed))
        except (WeakLFDError, ValueError) as err:
            return None, [], None, f"**error:** {' '.join(str(err).split())}"
        self._count += 1
        stem = self.out_dir / f"request-{os.getpid()}-{self._count:04d}"
        png = Path(f"{stem}.png")
        out.plot(png)
        json_path = out.to_json(Path(f"{stem}.json"))
        rows = self.verdict_rows(out)
        accuracy = out.accuracy()
        wanted = ", ".join(f"{g} = {l}" for g, l in out.labels.items())
        judged = "the heuristics cannot judge these labels here" if accuracy is None else (
            f"the heuristics agree with every judged label for {round(accuracy * len(out))} of {len(out)} samples")
        unjudged = out.unjudged()
        if unjudged:
            judged += f" ({', '.join(unjudged)} not judged: the scene's object was not found by its colour)"
        return str(png), rows, str(json_path), f"Read as **{wanted}**; {judged}."

    @staticmethod
    def verdict_rows(out) -> list[list[str]]:
        """One row per sample: its number (from 1, as the figure's marks and the CLI count), then per
        specified group ``heuristic label`` and a mark."""
        rows = []
        for k, verdict in enumerate(out.verdicts(), start=1):
            cells = [str(k)]
            for name, v in verdict.items():
                mark = "?" if v["ok"] is None else ("✓" if v["ok"] else "✗")
                cells.append(f"{v['heuristic'] or 'n/a'} {mark}")
            rows.append(cells)
        return rows

    def headers(self, spec: str) -> list[str]:
        try:
            groups = list(self.model.parse(spec))
        except (WeakLFDError, ValueError):
            groups = []
        return ["sample", *[f"{g} (heuristic)" for g in groups]]


def _gradio():
    try:
        os.environ.setdefault("GRADIO_ANALYTICS_ENABLED", "False")  # nothing leaves this machine
        import gradio as gr
    except ImportError:
        raise WeakLFDError('the demo needs Gradio: pip install -e ".[demo]" (or pip install gradio)') from None
    return gr


def build_app(session: DemoSession):
    """The Gradio Blocks page around a :class:`DemoSession`."""
    gr = _gradio()
    choices = list(session.scenes) + [UPLOAD]
    with gr.Blocks(title=f"weaklfd {session.model.task} demo", analytics_enabled=False) as app:
        gr.Markdown(session.intro())
        with gr.Row():
            with gr.Column(scale=1):
                scene = gr.Dropdown(choices, value=choices[0], label="scene", elem_id="scene")
                upload = gr.Image(type="numpy", label="or upload a 128x128 scene", sources=["upload"], height=160, elem_id="upload")
            with gr.Column(scale=1):
                spec = gr.Textbox(value=session.example_spec, label="specification", elem_id="spec")
                num = gr.Slider(1, MAX_SAMPLES, value=5, step=1, label="samples", elem_id="num")
                seed = gr.Number(value=0, precision=0, label="seed", elem_id="seed")
                button = gr.Button("Generate", variant="primary", elem_id="generate")
            with gr.Column(scale=2):
                status = gr.Markdown(elem_id="status")
                verdicts = gr.Dataframe(headers=session.headers(session.example_spec), label="heuristic verdict per sample (numbered as in the figure)",
                                        elem_id="verdicts")
                download = gr.File(label="trajectories (JSON)", elem_id="download")
        # the figure (16:6, scene and fourteen joint plots) gets the page's full width: in a column its type shrank to unreadable
        figure = gr.Image(type="filepath", label="tool paths on the scene, joint positions and efforts", show_label=False, elem_id="figure")

        def respond(scene_name, image, text, n, s):
            picked = image if scene_name == UPLOAD else None
            png, rows, json_path, message = session.run(scene_name if scene_name != UPLOAD else None, picked, text, n, s)
            table = gr.Dataframe(value=rows or None, headers=session.headers(text))
            return png, table, json_path, message

        button.click(respond, [scene, upload, spec, num, seed], [figure, verdicts, download, status])
        spec.submit(respond, [scene, upload, spec, num, seed], [figure, verdicts, download, status])
    return app


def serve(model: str | Path, data: str | Path | None = None, host: str = "127.0.0.1", port: int = 7860, block: bool = True):
    """Load the model, build the page and serve it on ``host:port`` (localhost by default).

    Returns:
        The Gradio app (already closed when ``block`` is True and the server stopped).
    """
    session = DemoSession.from_folder(model, data)
    app = build_app(session)
    app.queue()
    try:
        app.launch(server_name=host, server_port=port, share=False, prevent_thread_lock=not block, quiet=False,
                   ssr_mode=False, allowed_paths=[str(session.out_dir)], footer_links=[])
    except OSError as err:
        raise WeakLFDError(f"cannot serve the demo on {host}:{port}: {' '.join(str(err).split())[:160]}") from None
    return app
