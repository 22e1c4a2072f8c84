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


def _relative_links(markdown: Path) -> list[str]:
    return [m.split("#")[0] for m in re.findall(r"\]\(([^)\s]+)\)", markdown.read_text()) if "://" not in m and not m.startswith("#")]


@pytest.mark.parametrize("markdown", sorted(ROOT.glob("results/**/*.md")), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_of_a_results_page_resolves(markdown):
    missing = [link for link in _relative_links(markdown) if not (markdown.parent / link).exists()]
    assert not missing, f"{markdown.name} links paths that are not there: {missing[:5]}"


# results/ keeps what a reader of the tables needs: the tables, the metrics and the figures they link
# (checkpoints, run folders, logs, recipe copies and scripts stay in the git history)
STUDIES = ("dabbing", "pouring", "paper/dabbing", "paper/pouring")


def test_results_hold_only_tables_metrics_and_figures_and_stay_small():
    files = [p for p in (ROOT / "results").rglob("*") if p.is_file() or p.is_symlink()]
    odd = [str(p.relative_to(ROOT)) for p in files if p.is_symlink() or p.suffix not in {".md", ".json", ".png"}]
    assert not odd, f"not a table, metrics file or figure: {odd[:5]}"
    assert sum(p.stat().st_size for p in files) < 15 * 2**20
    studies = {str(p.parent.relative_to(ROOT / "results")) for p in (ROOT / "results").rglob("tables.md")}
    assert studies == set(STUDIES)


@pytest.mark.parametrize("study", STUDIES)
def test_each_study_keeps_its_metrics_and_only_the_figures_its_pages_link(study):
    folder = ROOT / "results" / study
    assert (folder / "metrics.json").is_file() and list(folder.glob("eval/*/seed_*/metrics.json"))
    linked = {p.resolve() for page in folder.glob("*.md") for p in _linked(page)}
    unlinked = [p.name for p in folder.glob("figures/*") if p.resolve() not in linked]
    assert not unlinked, f"figures no page links: {unlinked[:5]}"


def test_the_hub_models_evaluation_is_committed():
    # models/dabbing's card cites these numbers
    assert (ROOT / "results" / "dabbing" / "hub_model" / "metrics.json").is_file()


@pytest.mark.parametrize("task", TASKS)
def test_the_committed_export_of_each_task_is_small_and_loads(task):
    from weaklfd import WeakLabelModel

    folder = ROOT / "models" / task
    assert (folder / "model.safetensors").stat().st_size < 5 * 2**20
    model = WeakLabelModel.from_pretrained(folder)
    assert model.schema.task == task
    ModelCard.load(folder / "README.md")
