"""Scene following: the metric, and that it reads 0 for a model whose image code is constant."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from weaklfd.metrics.scene_following import pearson, scene_following


def test_a_point_that_follows_the_object_scores_one_and_a_fixed_point_zero():
    cube = np.array([[40.0, 60.0], [70.0, 65.0], [55.0, 80.0], [62.0, 58.0]])
    follows = scene_following(cube + [-9.0, 1.0], cube, np.array([-9.0, 1.0]), (128, 128))
    assert follows["corr"] == pytest.approx(1.0) and follows["offset_error"] == pytest.approx(0.0)
    fixed = scene_following(np.tile([[50.0, 70.0]], (4, 1)), cube, np.array([-9.0, 1.0]), (128, 128))
    assert fixed["corr"] == 0.0 and fixed["offset_error"] > 0.05
    wrong_side = scene_following(cube + [9.0, 1.0], cube, np.array([-9.0, 1.0]), (128, 128))
    assert wrong_side["corr"] == pytest.approx(1.0) and wrong_side["offset_error"] == pytest.approx(18 / 128)


def test_pearson_and_shapes():
    assert pearson([1, 2, 3], [2, 4, 6.5]) > 0.99 and pearson([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="should both be"):
        scene_following(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros(2), (128, 128))


def test_evaluation_scores_zero_when_the_image_code_is_constant(smoke_ckpt, dataset_dir):
    from weaklfd.evaluation import held_out_scenes, image_code_std, load_demos, make_labeler, scene_following_scores

    from weaklfd.pretrained import load_model

    module = load_model(smoke_ckpt).net
    labeler = make_labeler(module)
    test = load_demos(dataset_dir, module.schema, "test", module.channel_min, module.channel_max)
    train = load_demos(dataset_dir, module.schema, "train", module.channel_min, module.channel_max)
    scenes = held_out_scenes(test, module.schema)

    class Constant(torch.nn.Module):  # what the paper's encoder learnt here: the same code for every scene
        def forward(self, image):
            return torch.zeros(len(image), module.config.image_code_dim)

    module.image_encoder = Constant()
    scores = scene_following_scores(module, labeler, scenes, train, num=4, seed=0)
    assert scores["corr"] == 0.0 and set(scores["per_label"]) == {"left", "right", "front", "behind"}
    assert image_code_std(module, train) == 0.0
