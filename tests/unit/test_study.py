"""The study's pooling (weaklfd.study.pool_runs) and its tables.md, on synthetic metrics.json dicts of known values."""

from __future__ import annotations

import pytest

from weaklfd.schema import task_schema
from weaklfd.study import DIS_KEYS, pool_runs, tables_markdown

SCHEMA = task_schema("dabbing")
COMBOS = ["soft short slow", "soft short fast", "soft long slow", "soft long fast",
          "hard short slow", "hard short fast", "hard long slow", "hard long fast"]
REFERENCE = {
    "source": "a simulation of the same demonstrators, 50 per label (seed 7)", "rows": 500, "per_label": 50, "seed": 7,
    "labels": {l: {"share": 0.4 if l == "left" else 0.5, "rows": 50} for l in SCHEMA.labels},
    "compositions": {c: {"share": 1.0 if c == "hard long fast" else 0.5, "rows": 20} for c in COMBOS},
    "composition_spatial": {"left soft short slow": {"share": 0.25, "rows": 12}, "left hard long fast": {"share": 0.4, "rows": 9}},
}


def _acc(per_scene: list[float]) -> dict:
    return {"acc_mean": sum(per_scene) / len(per_scene), "acc_std": 0.0, "acc_per_scene": per_scene, "mae": None}


def _run(seed: int, new: bool = True) -> dict:
    """One run's metrics.json: seed 0 and seed 1 differ where the pooled numbers are checked; ``new``: with the
    demonstrators' reference, composition_spatial and the workspace scores (else as older evaluations wrote it)."""
    single = {l: _acc([1.0, 1.0]) for l in SCHEMA.labels}
    single["left"] = _acc([1.0, 0.5] if seed == 0 else [0.5, 0.0])  # pooled 0.5, share 0.4: ratio 1.25
    composition = {c: _acc([0.5, 0.5]) for c in COMBOS}  # share 0.5: ratio 1.0
    composition["hard long fast"] = _acc([1.0, 1.0] if seed == 0 else [1.0, 0.0])  # pooled 0.75, share 1: ratio 0.75
    m = {
        "single": single, "composition": composition, "composition_by_sampler": {"product": composition},
        "sampler": "product", "composition_groups": ["force", "duration", "speed"],
        "disentanglement": {**{k: 0.1 for k in DIS_KEYS}, "axis_purity": {g.name: 0.5 for g in SCHEMA.groups}},
        "reconstruction_mse": 0.03, "train_seed": seed,
    }
    if new:
        m["demonstrators"] = REFERENCE
        m["composition_spatial"] = {"left soft short slow": _acc([0.5, 0.5]), "left hard long fast": _acc([0.2, 0.2])}
        hits = [1.0, 0.6, 0.8] if seed == 0 else [0.4, 0.4, 0.4]
        worst = min(range(3), key=hits.__getitem__)
        m["workspace"] = {
            "scenes": 3, "scene_ids": [900000, 900001, 900002], "num": 10,
            "spatial": {"left": {"acc_mean": sum(hits) / 3, "acc_std": 0.0, "share_on_side": sum(hits) / 3,
                                 "worst_scene": hits[worst], "worst_scene_id": 900000 + worst, "acc_per_scene": hits}},
            "slope": {"u": 0.9, "v": 0.5} if seed == 0 else {"u": 0.7, "v": 0.3},
            "slope_per_label": {"left": {"u": 0.9, "v": 0.5} if seed == 0 else {"u": 0.7, "v": 0.3}},
        }
    return m


def _summary(variants: dict, reference: dict | None) -> dict:
    return {"task": "dabbing", "epochs": 1, "num": 10, "seeds": [0, 1], "scenes": 2, "written": "2026-01-01 00:00 UTC",
            "composition_groups": ["force", "duration", "speed"], "sampler": "product", "demonstrators": reference,
            "variants": variants}


def test_a_pair_of_runs_pools_the_ratios_against_the_demonstrators():
    pooled = pool_runs([_run(0), _run(1)])
    left = pooled["single"]["left"]
    assert (left["acc_mean"], left["demonstrators"], left["n"]) == (0.5, 0.4, 4) and left["ratio"] == pytest.approx(1.25)
    assert pooled["single"]["soft"]["ratio"] == pytest.approx(2.0)
    worst = pooled["composition"]["hard long fast"]
    assert worst["acc_mean"] == 0.75 and worst["ratio"] == pytest.approx(0.75)
    assert pooled["composition_by_sampler"]["product"]["hard long fast"]["ratio"] == pytest.approx(0.75)
    spatial = pooled["composition_spatial"]
    assert spatial["left soft short slow"]["ratio"] == pytest.approx(2.0) and spatial["left hard long fast"]["ratio"] == pytest.approx(0.5)


def test_a_pair_of_runs_pools_the_workspace():
    w = pool_runs([_run(0), _run(1)])["workspace"]
    assert (w["runs"], w["scenes"], w["num"]) == (2, 3, 10)
    left = w["spatial"]["left"]
    assert left["acc_mean"] == pytest.approx(0.6)  # the six (seed, scene) accuracies
    assert left["share_on_side"] == pytest.approx(0.6)  # (0.8 * 30 + 0.4 * 30) / 60 draws
    assert (left["worst_scene"], left["worst_scene_id"]) == (0.4, 900000)  # seed 1's worst, lower than seed 0's 0.6
    assert w["slope"]["u"] == pytest.approx({"mean": 0.8, "std": 0.1}) and w["slope"]["v"] == pytest.approx({"mean": 0.4, "std": 0.1})
    assert w["slope_per_label"]["left"]["u"]["mean"] == pytest.approx(0.8)


def test_runs_evaluated_before_the_reference_pool_without_it():
    pooled = pool_runs([_run(0, new=False), _run(1, new=False)])
    assert pooled["single"]["left"]["acc_mean"] == 0.5 and pooled["single"]["left"]["ratio"] is None
    assert pooled["composition_spatial"] == {} and pooled["workspace"] is None
    mixed = pool_runs([_run(0), _run(1, new=False)])  # a recorded run beside a re-evaluated one
    assert mixed["composition_spatial"] == {} and mixed["workspace"]["runs"] == 1
    assert mixed["single"]["left"]["ratio"] == pytest.approx(1.25)  # the study's reference holds for every run


def test_tables_show_the_ratios_the_32_compositions_and_the_workspace():
    variants = {"vae": pool_runs([_run(0, new=False), _run(1, new=False)]), "vae_weak": pool_runs([_run(0), _run(1)])}
    text = tables_markdown("dabbing", _summary(variants, REFERENCE), ["weaklfd reproduce ..."])
    lines = text.splitlines()
    assert "## Table 1: spatial labels" in text and "| hard long fast | 0.75 (0.43) | 0.75 (0.43) |" in text  # the existing tables stay
    assert "## Single labels and compositions against the demonstrators" in text and "500 demonstrations" in text
    head = next(l for l in lines if l.startswith("| Model | `left` | `right`") and "min ratio labels" in l)
    assert head.endswith("| soft short slow | soft short fast | soft long slow | soft long fast | hard short slow | hard short fast "
                         "| hard long slow | hard long fast | min ratio labels | min ratio compositions |")
    assert "| demonstrators | 0.40 | 0.50 |" in text
    weak = next(l for l in lines if l.startswith("| VAE-weak | 0.50 (1.25x) |"))
    assert weak.endswith("| 0.75 (0.75x) | 1.25x | 0.75x |")  # hard long fast last, then the minima
    plain = next(l for l in lines if l.startswith("| VAE | 0.50 (-) | 1.00 (-) |"))  # pooled without a reference
    assert plain.endswith("| - | - |")
    assert "### The 2 compositions of a spatial label with force x duration x speed" in text
    assert "| composition | demonstrators | VAE-weak |" in text  # only the weak variants
    assert "| left soft short slow | 0.25 | 0.50 (2.00x) |" in text and "| left hard long fast | 0.40 | 0.20 (0.50x) |" in text
    assert "| **min ratio** | | 0.50x |" in text and "| **mean ratio** | | 1.25x |" in text
    assert "## Workspace" in text and "3 held-out scenes" in text and "| Model | `left` | `right` | `front` | `behind` | slope u | slope v |" in text
    assert "| VAE-weak | 0.60 / 0.40 | - | - | - | 0.80 (0.10) | 0.40 (0.10) |" in text
    assert "| VAE | - | - | - | - | - | - |" in text
    assert text.index("## Single labels and compositions against") < text.index("## Workspace") < text.index("## Disentanglement")


def test_tables_of_older_runs_say_what_was_not_measured():
    variants = {"vae_weak": pool_runs([_run(0, new=False), _run(1, new=False)])}
    text = tables_markdown("dabbing", _summary(variants, None), ["weaklfd reproduce ..."])
    assert "Not measured: the runs' metrics.json carry no demonstrators' reference" in text
    assert "Not measured: the runs' metrics.json have no workspace scores" in text
    assert "x) |" not in text and "## Compositions (force x duration x speed)" in text
    old = {"single": {l: {"acc_mean": 0.5, "acc_std": 0.0, "n": 2, "mae": None} for l in SCHEMA.labels},  # a summary of before
           "composition": {c: {"acc_mean": 0.5, "acc_std": 0.0, "n": 2} for c in COMBOS},
           "disentanglement": variants["vae_weak"]["disentanglement"], "reconstruction_mse": {"mean": 0.03, "std": 0.0}}
    assert "carry no demonstrators' reference" in tables_markdown("dabbing", _summary({"vae_weak": old}, None), [])


@pytest.mark.parametrize("new", [True, False], ids=["with the reference", "older runs"])
def test_the_charts_mark_the_demonstrators_share_where_the_study_has_it(tmp_path, new):
    from PIL import Image

    from weaklfd.figures import _shares, composition_chart, single_label_chart

    variants = {"vae_weak": pool_runs([_run(0, new), _run(1, new)])}
    summary = _summary(variants, REFERENCE if new else None)
    shares = _shares(variants["vae_weak"]["single"], list(SCHEMA.labels))
    assert (shares is not None) == new and (not new or shares[0] == 0.4)
    for chart, name in ((composition_chart, "composition.png"), (single_label_chart, "single_labels.png")):
        with Image.open(chart(summary, tmp_path / name)) as image:
            assert image.size[0] > 400


SCENES = {  # the same demonstrators in the test scenes: left 0.25, hard long fast 0.5, left hard long fast 0.1
    "source": "the same demonstrators in the 2 test scenes, 3 of every label combination in each", "rows": 192, "scenes": 2,
    "labels": {l: {"share": 0.25 if l == "left" else 0.5, "rows": 96} for l in SCHEMA.labels},
    "compositions": {c: {"share": 0.5, "rows": 24} for c in COMBOS},
    "composition_spatial": {"left soft short slow": {"share": 0.5, "rows": 12}, "left hard long fast": {"share": 0.1, "rows": 12}},
}


def test_the_test_scenes_reference_adds_a_second_ratio_and_table():
    reference = {**REFERENCE, "test_scenes": SCENES}
    pooled = pool_runs([_run(0), _run(1)], reference)
    left = pooled["single"]["left"]
    assert left["ratio"] == pytest.approx(1.25) and (left["demonstrators_scenes"], left["ratio_scenes"]) == (0.25, pytest.approx(2.0))
    assert pooled["composition"]["hard long fast"]["ratio_scenes"] == pytest.approx(1.5)  # 0.75 / 0.5
    assert pooled["composition_by_sampler"]["product"]["hard long fast"]["ratio_scenes"] == pytest.approx(1.5)
    assert pooled["composition_spatial"]["left hard long fast"]["ratio_scenes"] == pytest.approx(2.0)  # 0.2 / 0.1
    text = tables_markdown("dabbing", _summary({"vae_weak": pooled}, reference), [])
    lines = text.splitlines()
    assert "### Against the same demonstrators in the test scenes" in text and "192 demonstrations" in text
    assert "| demonstrators (test scenes) | 0.25 | 0.50 |" in text
    assert next(l for l in lines if l.startswith("| VAE-weak | 0.50 (2.00x) |")).endswith("| 0.75 (1.50x) | 2.00x | 1.00x |")
    assert "| composition | demonstrators | in the test scenes | VAE-weak |" in text
    assert "| left hard long fast | 0.40 | 0.10 | 0.20 (0.50x / 2.00x) |" in text
    assert "| **min ratio, test scenes** | | | 1.00x |" in text  # left soft short slow: 0.5 / 0.5
    plain = tables_markdown("dabbing", _summary({"vae_weak": pool_runs([_run(0), _run(1)])}, REFERENCE), [])
    assert "Against the same demonstrators" not in plain and "(test scenes)" not in plain  # a build without it: as before


def test_tables_name_each_variant_s_seeds_where_a_variant_lacks_some():
    full = {"vae_weak": pool_runs([_run(0), _run(1)]), "aae_weak": pool_runs([_run(0)])}
    text = tables_markdown("dabbing", _summary(full, REFERENCE), [])
    assert "**Not every variant has every seed**; each is pooled over its own: VAE-weak 0, 1; AAE-weak 0." in text
    assert "Not every variant" not in tables_markdown("dabbing", _summary({"vae_weak": full["vae_weak"]}, REFERENCE), [])


def test_the_chart_title_points_to_the_tables_where_seeds_differ():
    from weaklfd.figures import _seeds

    full = {"vae_weak": pool_runs([_run(0), _run(1)])}
    assert _seeds(_summary(full, REFERENCE)) == "seeds [0, 1]"
    partial = {**full, "aae_weak": pool_runs([_run(0)])}
    assert _seeds(_summary(partial, REFERENCE)) == "seeds up to [0, 1] (each variant's: tables.md)"
