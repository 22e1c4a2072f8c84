"""What the repository ships from the studies: the reference cards, the exported models and the
figures the tables link. These are files a fresh clone relies on, so they are checked as files."""

import re
from pathlib import Path

import pytest
from huggingface_hub import ModelCard

from weaklfd.reproduce import VARIANTS

ROOT = Path(__file__).resolve().parents[2]
TASKS = ("dabbing", "pouring")


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_every_reference_card_is_committed_and_parses_with_its_eval_results(task, variant):
    path = ROOT / "model_cards" / f"{task}-{variant}.md"
    assert path.is_file(), f"{path.name} is missing"
    card = ModelCard.load(path)
    assert card.data.library_name == "weaklfd" and task in card.data.tags and variant in card.data.tags
    results = card.data.eval_results
    assert results, "no eval results in the model-index"
    names = {r.metric_name for r in results}
    assert any("composition" in n for n in names) and any("mig" in n.lower() for n in names)
    assert all(r.metric_value is None or 0.0 <= float(r.metric_value) <= 1.0 or "mse" in r.metric_type.lower() for r in results)
    assert "SIMULATED" in card.text or "simulated" in card.text


def _linked(markdown: Path) -> list[Path]:
    return [markdown.parent / m for m in re.findall(r"\]\(([^)\s]+\.png)\)", markdown.read_text())]


@pytest.mark.parametrize("markdown", sorted(ROOT.glob("results/**/*.md")), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_figure_a_results_page_links_is_committed(markdown):
    missing = [str(p.relative_to(ROOT)) for p in _linked(markdown) if not p.is_file()]
    assert not missing, f"{markdown.name} links figures that are not there: {missing[:5]}"


@pytest.mark.parametrize("task", TASKS)
def test_the_committed_export_of_each_task_is_small_and_loads(task):
    from weaklfd import WeakLabelModel

    folder = ROOT / "models" / task
    assert (folder / "model.safetensors").stat().st_size < 5 * 2**20
    model = WeakLabelModel.from_pretrained(folder)
    assert model.schema.task == task
    ModelCard.load(folder / "README.md")
