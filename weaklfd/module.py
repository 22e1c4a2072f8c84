"""The LightningModule of every variant: one conditional VAE, one training step.

Variants are configuration (``recipes/*.yaml``): the latent regulariser (VAE: ``GaussianKL``; AAE:
``AdversarialUniform``, trained with two optimisers; GS: ``GumbelSoftmaxGroups``) and the loss
weights (gamma = 0 for the variants without weak labels).

Loss (paper, eq. 5): alpha * MSE + beta * R + gamma * sum_j 1[y_j present] CE_j, where MSE is summed
over the T x 14 normalised values and averaged over the batch, R is the regulariser's term (KL, or
the encoder's adversarial loss) summed over latent dimensions and averaged over the batch, and CE is
averaged over the samples that carry a label (a batch with none contributes 0). Beyond the paper,
each off by default so the paper's recipes (``recipes/paper/``) are the paper's loss exactly:

- ``beta_unaligned``: the KL of the axes tied to no concept group weighs ``beta_unaligned``, not ``beta``;
- ``scene_weight * S``: S, the squared error of a linear head on the image code i predicting the
  objects' segmented pixel positions (the scene's landmark, as the heuristics find it);
- ``position_adversary * A``: A, minus the error of an adversary predicting those positions from c
  (capped at chance), so c cannot carry what the image shows; the adversary learns its own error;
- GS-weak: the categoricals' logits get the weak labels' cross-entropy too (``label_logits``);
- ``peak_weight * P``: P, the squared error of every channel's maximum and minimum over time
  (:func:`~weaklfd.nn.losses.extremes_loss`). The summed MSE weighs a press's peak as one step of 240, so
  reconstructions flatten it, and the force label is its height (``diagnosis/effort_groups.txt``
  in ``results/conditioning``: hard demos reconstructed hard 0.63-0.77 against 0.86).
- ``timing_weight * W``: W, the squared error of when each channel peaks and dips (a softmax over time,
  :func:`~weaklfd.nn.losses.timing_loss`) as a fraction of T. The extremes term matches a peak's height, not its time, and
  the speed label is when the press peaks (fast demos reconstructed fast 0.73-0.79 against 0.92).
- ``label_entropy_weight * H``: H, the heads' entropy on the groups a sample carries no label for
  (:func:`~weaklfd.nn.heads.unlabelled_entropy`, heads held fixed), summed over groups, averaged over the batch.
- ``transport_weight * D``: D, the squared error of the dab decoded from a sample's c in another sample's
  scene against the sample's own dab moved with the cube (:meth:`~weaklfd.loss_terms.LossTerms._transported`).
- ``press_transport_weight * F``: F, the squared error of the force the tool applies in that trajectory (solved from its
  efforts through the PR2 arm's torque model) against the sample's own.
"""

from __future__ import annotations

import warnings

import lightning as L
import numpy as np
import torch

from weaklfd.conditioning import DEFAULT_SAMPLER, SAMPLERS, LabelGaussians, sample_composition, sample_conditional, sample_product, sample_single
from weaklfd.errors import TrainingDiverged
from weaklfd.label_mixtures import LabelMixtures, NoDemoCodes
from weaklfd.metrics.label_accuracy import LabelAccuracy
from weaklfd.nn import GaussianKL, ImageEncoder, LabelHeads, LatentRegularizer, PosteriorMLP, TCNDecoder, TrajectoryEncoder
from weaklfd.loss_terms import LossTerms
from weaklfd.nn.heads import masked_cross_entropy
from weaklfd.nn.keypoints import KeypointImageEncoder
from weaklfd.nn.physics import FORCE_CHANNELS, PhysicsEfforts
from weaklfd.nn.regularizers import _noise
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import IMAGE, LABELS, N_JOINTS, TRAJECTORY, task_schema

STAGES = ("train", "val", "test", "disc", "train_swap", "val_swap", "test_swap", "train_shuffle", "val_shuffle", "test_shuffle",
          "train_transport", "val_transport", "test_transport")  # append only: an index seeds a stream
SHUFFLE_PAIRINGS = ("random", "nearest")  # scene_shuffle_pairing
SCENE_TO_EFFORTS = ("decoder", "linear", "physics", "physics_residual", "physics_c")  # scene_to_efforts
SPATIAL_MODES = ("train", "detach")  # scene_shuffle_spatial, independence_spatial
DIVERGED_HINT = "any checkpoint written holds the last finite epoch"  # what both TrainingDiverged lines tell the user


class WeakLabelModule(LossTerms, L.LightningModule):
    """Image-conditioned trajectory and label model (CVAE) with weakly supervised latent axes.

    Args:
        task: dataset config the model is trained on (linked from the DataModule).
        group_sizes: labels per concept group (linked from the DataModule).
        group_axes: latent axis tied to each group (linked from the DataModule).
        trajectory_shape: (T, channels) of the normalised trajectories (linked from the DataModule).
        regularizer: the latent family (GaussianKL, AdversarialUniform, GumbelSoftmaxGroups); its
            config() dict (class_path, init_args) is accepted too, as stored in checkpoints.
        latent_dim: |c| (paper: 8).
        image_code_dim: |i| (paper: 4).
        trajectory_code_dim: |tau| (paper: 32).
        alpha: weight of the trajectory MSE.
        beta: weight of the regulariser's term.
        beta_unaligned: weight of the KL of the latent axes tied to no concept group (default:
            ``beta``); larger is a tighter information bottleneck there, so what the labels' axes
            and the image code carry is not duplicated on free axes (Gaussian families only).
        image_encoder: ``conv`` (the paper's table) or ``keypoints`` (a spatial-softmax encoder,
            :class:`~weaklfd.nn.keypoints.KeypointImageEncoder`).
        scene_weight: weight of an auxiliary loss that makes the image code predict the objects'
            segmented pixel positions (a linear head on i); 0 (the paper) adds no head.
        image_code_norm: standardise the image code over the batch (a BatchNorm without affine parameters at
            the image encoder's output), so i cannot stay small. Its evaluation statistics are the mean and
            variance of the code over every training sample, recomputed with the epoch's final weights after
            its last batch (:meth:`refresh_image_code_statistics`), not BatchNorm's moving average: the raw
            code's std is ~3e-4 around a mean of ~0.05, so the moving average's lag alone put the validation
            scene loss at 0.17 and 4.9 where the recomputed statistics give 0.0008 and 0.0004 (two 30-epoch
            checkpoints, ``results/conditioning/README.md``, section 16). In 13 of
            the 18 runs of the six-variant study the scene loss stayed at chance past epoch 5 (to epoch 8-41,
            or all 100) while i's std was 0.03-0.10 at epoch 2, although the keypoints already tracked the
            cube. With it every seed's scene loss fell below 0.02 by epoch 2-4, but the compositions did not
            change (``results/conditioning/README.md``, section 13). False (the paper) adds none.
        keypoint_weight: weight of a cross-entropy that puts keypoint map o's attention on object o's
            segmented position (:func:`~weaklfd.nn.keypoints.keypoint_loss`; the keypoint encoder only).
            It makes the map track the cube within 2 epochs, but did not make a late seed's scene loss
            fall (section 13: the stall is after the keypoints); 0 (the paper) adds none.
        image_code_noise: std of Gaussian noise added to the image code i where the decoder reads it, as
            a fraction of each dimension's std over the batch (so the encoder cannot outgrow it), in
            training only (the scene loss and the posterior see i itself); 0 (the paper) adds none. With
            one demonstration per scene the decoder can tell the demonstrations apart by i, and take
            how each was done from i instead of from c; the noise blurs that.
        position_adversary: weight of an adversary that predicts the objects' segmented positions
            from c (as in domain-adversarial training, Ganin & Lempitsky 2015): the encoder is
            trained to defeat it, so c cannot carry what the image shows and the decoder must read
            the scene from i. 0 (the paper) adds no adversary.
        effort_weight: weight of the 7 effort channels in the reconstruction error, relative to the 7 joint
            positions (1, the paper: every channel alike). The effort heuristics (force, duration, speed)
            read only the efforts.
        peak_weight: weight of the squared error of each channel's extremes over time
            (:func:`~weaklfd.nn.losses.extremes_loss`); 0 (the paper) adds none.
        timing_weight: weight of the squared error of when each channel peaks and dips
            (:func:`~weaklfd.nn.losses.timing_loss`); 0 (the paper) adds none.
        timing_temperature: softmax temperature of that term, in normalised units (the data span [-1, 1]);
            0.05 was too soft to see a long press's slight decay over its hold, 0.02 saw it (more-scenes study).
        swap_weight: weight of a consistency term on recombined codes (:meth:`~weaklfd.loss_terms.LossTerms._swap_consistency`): each
            concept axis of c is shuffled across the batch on its own, the recombined code is decoded in
            each demonstration's scene, and the re-encoded trajectory must give back the shuffled values on
            those axes. It asks the decoder to honour every concept axis whatever the others hold (a
            composition such as hard + short is then decoded as both); 0 (the paper) adds none.
        scene_shuffle_weight: weight of a reconstruction term for the efforts alone, decoded from each
            demonstration's c with another demonstration's image code (shuffled across the batch, and
            detached, so this term cannot make i constant). With one demonstration per scene the decoder
            can recognise a demonstration by i and take how hard or long it pressed from there
            (``results/conditioning/diagnosis/scene_swap.py``); this term asks c to carry it. The
            pose-dependent part of the efforts makes it a biased target: at 1 the lateral axis took over
            the efforts that differ between dabs left and right of the cube, and 0.3 was too weak to
            close the leak (``results/conditioning/README.md``, section 12); 0 (the paper) adds none.
        scene_shuffle_pairing: which other scene the scene-shuffle term decodes each c in. ``random``: a
            random permutation of the batch. ``nearest``: the demonstration whose objects' segmented
            positions are nearest to the row's, among the batch and the latest image code of every
            training demonstration seen (:meth:`~weaklfd.loss_terms.LossTerms._nearest_scene_codes`; another demonstration, never the
            row's own). A nearby scene puts the arm in nearly the same pose, so the own efforts are a
            nearly unbiased target there, while a decoder that tells demonstrations apart by i is
            still contradicted by its neighbour.
        scene_shuffle_spatial: what the scene-shuffle term may do to the spatial concept axes (the groups
            of ``modality`` spatial: dabbing's lateral and depth). ``train``: it trains them as every other
            axis. ``detach``: it reads them detached, so it cannot make them carry efforts (at weight 1
            with random pairing the lateral axis took over the efforts that differ between dabs left and
            right of the cube, and stopped moving the dab); the decoder may still read them.
        scene_to_efforts: how the image code reaches the 7 effort channels. ``decoder`` (the paper): one
            decoder reads [c; i] for every channel. ``linear``: the joint positions are decoded from
            [c; i] as before, the efforts by a decoder of their own from c alone, plus a linear function
            of i at each time step and channel (the arm pose's share of the torques: gravity, and the
            lever the press acts through). With one demonstration per scene a decoder that reads i can
            recognise the demonstration and take how hard or long it pressed from there
            (``results/conditioning/diagnosis/composition_codes.py``); a linear function of a 2-dimensional
            code cannot tell 100 scenes apart, so the press must come from c. The same press replayed in
            another scene is judged the same (``diagnosis/press_replay.txt``), so c alone can carry it.
            ``physics``: the decoder gives the joint positions and the force the tool applies (3 channels,
            :mod:`weaklfd.nn.physics`), and the efforts are the PR2 arm model's gravity - counterbalance +
            J_v(q)^T f at the decoded (detached) pose: the scene's share of the torques is computed, not
            learned. ``physics_residual``: the same plus a decoded residual per joint (for a real arm's
            model error). On simulated data this is the simulator's own effort model. ``physics_c``: as
            ``physics``, but the force is decoded from c alone, by a decoder of its own: the scene reaches the
            efforts only through the arm's pose, so how hard, how long and when the tool presses cannot be
            read from which scene it is (with ``physics`` the force decoder read [c; i], and the press leaked
            into i as with the paper's decoder: ``results/conditioning/README.md``, sections 10 and 14).
        independence_weight: weight of the concept axes' dependence, the normalised HSIC of every pair of
            them averaged (:mod:`weaklfd.nn.independence`), over the batch's posterior means and the latest
            detached mean of every other training demonstration (:meth:`~weaklfd.loss_terms.LossTerms._axis_dependence`). The Gaussian KL
            does not change under a rotation of the code and a head only asks its axis to separate its
            labelled demonstrations, so the encoder put hard-and-long presses far out on both the force and
            the duration axes and hard-and-short ones near the middle (``diagnosis/axis_dependence.txt``);
            the intents are independent and two-valued, so only unmixed axes are independent.
        independence_groups: the concept groups whose axes that term reads (at least two); None: all.
        independence_spatial: ``train``: that term moves the spatial axes as every other; ``detach``: it reads
            them detached, so the other axes must become independent of them and they keep their place (at
            weight 1000 the lateral axis lost the dab's side: ``diagnosis/lateral.txt``).
        label_entropy_weight: weight of the heads' entropy on the groups a demonstration carries no label for
            (:func:`~weaklfd.nn.heads.unlabelled_entropy`; the heads' parameters held fixed, so only the code
            moves, away from the head's boundary). A head learns from the fifth of the demonstrations that
            carry its group's label, and only those were pushed out on its axis: unlabelled dabs right of
            the cube sat near the middle of the lateral axis, and the decoder took the side from elsewhere
            (``diagnosis/lateral.txt``); every demonstration has a value in every group. 0 (the paper) adds none.
        transport_weight: weight of the dab moved with the cube (dabbing only;
            :meth:`~weaklfd.loss_terms.LossTerms._transported`): each demonstration's posterior mean is
            decoded with another demonstration's image code (a random permutation of the batch; i detached,
            in the posterior too), and the
            decoded dab (the tool's lowest point, in the image) must sit where the demonstration's own dab
            sits relative to its cube, relative to the other scene's cube (squared error in the landmarks'
            [-1, 1] units). With one demonstration per scene the decoder could take the dab's side from
            which scene it is in, and c then held no side at all (``diagnosis/lateral_probe.txt``: the side
            read from c by nearest neighbours at chance while the reconstructions had it right); this
            asks c to carry where the dab is relative to the cube. 0 (the paper) adds none.
        press_transport_weight: weight of the press moved to another scene (dabbing only; the same decode
            as ``transport_weight``'s, :meth:`~weaklfd.loss_terms.LossTerms._transported`): the force the
            tool applies in that trajectory, solved from its efforts through the PR2 arm's torque model
            (:meth:`~weaklfd.nn.physics.PhysicsEfforts.contact_force`), must be the demonstration's own
            (squared error in units of 20 N, summed over time and x, y, z). The decoder took how hard and
            how long a demonstration pressed from which scene it was in (``results/conditioning/README.md``,
            section 10); the efforts themselves are a biased target in another scene (their pose share
            differs), the force is not. 0 (the paper) adds none.
        decoder_width: channels of the TCN decoder's hidden blocks (paper: 20).
        time_features: Fourier features of time fed to the decoder (paper: 0, the time channel only).
        gamma: weight of the weak-label cross-entropy; 0 trains without labels.
        lr: Adam learning rate of the autoencoder.
        betas: Adam betas.
        eps: Adam epsilon.
        weight_decay: Adam weight decay.
        discriminator_lr: Adam learning rate of the AAE's discriminator.
        noise_seed: seed of the reparameterisation, Gumbel and prior draws of training.
    """

    def __init__(
        self,
        task: str = "dabbing",
        group_sizes: list[int] = (2, 2, 2, 2, 2),
        group_axes: list[int] = (0, 1, 2, 3, 4),
        trajectory_shape: tuple[int, int] = (240, 14),
        regularizer: LatentRegularizer | None = None,
        latent_dim: int = 8,
        image_code_dim: int = 4,
        trajectory_code_dim: int = 32,
        alpha: float = 1.0,
        effort_weight: float = 1.0,
        beta: float = 0.1,
        gamma: float = 10.0,
        beta_unaligned: float | None = None,
        image_encoder: str = "conv",
        scene_weight: float = 0.0,
        image_code_noise: float = 0.0,
        keypoint_weight: float = 0.0,
        image_code_norm: bool = False,
        decoder_width: int = 20,
        time_features: int = 0,
        position_adversary: float = 0.0,
        peak_weight: float = 0.0,
        timing_weight: float = 0.0,
        timing_temperature: float = 0.02,
        swap_weight: float = 0.0,
        scene_shuffle_weight: float = 0.0,
        scene_shuffle_pairing: str = "random",
        scene_shuffle_spatial: str = "train",
        scene_to_efforts: str = "decoder",
        independence_weight: float = 0.0,
        independence_groups: list[str] | None = None,
        independence_spatial: str = "train",
        label_entropy_weight: float = 0.0,
        transport_weight: float = 0.0,
        press_transport_weight: float = 0.0,
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
        weight_decay: float = 0.0,
        discriminator_lr: float = 1e-3,
        noise_seed: int = 0,
    ):
        super().__init__()
        if isinstance(regularizer, dict):  # from a checkpoint's hyper-parameters
            regularizer = LatentRegularizer.from_config(regularizer)
        with warnings.catch_warnings():  # the regulariser is an nn.Module: stored as its config below
            warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`")
            self.save_hyperparameters()
        if isinstance(self.hparams.get("regularizer"), torch.nn.Module):
            self.hparams["regularizer"] = regularizer.config()  # checkpoints hold no pickled objects
        self.schema = task_schema(task)
        group_sizes, group_axes = list(group_sizes), list(group_axes)
        if max(group_axes) >= latent_dim:
            raise ValueError(f"group axes {group_axes} do not fit in a latent of {latent_dim} dimensions")
        steps, channels = trajectory_shape
        encoders = {"conv": ImageEncoder, "keypoints": KeypointImageEncoder}
        if image_encoder not in encoders:
            raise ValueError(f"image_encoder must be one of {', '.join(encoders)}, got {image_encoder!r}")
        if not keypoint_weight >= 0 or (keypoint_weight > 0 and image_encoder != "keypoints"):
            raise ValueError(f"keypoint_weight must be >= 0, and needs image_encoder keypoints (got {keypoint_weight}, {image_encoder!r})")
        if not image_code_noise >= 0:
            raise ValueError(f"image_code_noise must be >= 0, got {image_code_noise}")
        if not effort_weight > 0:
            raise ValueError(f"effort_weight must be > 0, got {effort_weight}")
        if not timing_temperature > 0:
            raise ValueError(f"timing_temperature must be > 0, got {timing_temperature}")
        if not swap_weight >= 0:
            raise ValueError(f"swap_weight must be >= 0, got {swap_weight}")
        if not label_entropy_weight >= 0:
            raise ValueError(f"label_entropy_weight must be >= 0, got {label_entropy_weight}")
        if not transport_weight >= 0 or (transport_weight > 0 and task != "dabbing"):
            raise ValueError(f"transport_weight must be >= 0, and is for dabbing (got {transport_weight}, task {task!r})")
        if not press_transport_weight >= 0 or (press_transport_weight > 0 and task != "dabbing"):
            raise ValueError(f"press_transport_weight must be >= 0, and is for dabbing (got {press_transport_weight}, task {task!r})")
        if not independence_weight >= 0:
            raise ValueError(f"independence_weight must be >= 0, got {independence_weight}")
        if independence_spatial not in SPATIAL_MODES:
            raise ValueError(f"independence_spatial must be one of {', '.join(SPATIAL_MODES)}, got {independence_spatial!r}")
        if not scene_shuffle_weight >= 0:
            raise ValueError(f"scene_shuffle_weight must be >= 0, got {scene_shuffle_weight}")
        if scene_shuffle_spatial not in SPATIAL_MODES:
            raise ValueError(f"scene_shuffle_spatial must be one of {', '.join(SPATIAL_MODES)}, got {scene_shuffle_spatial!r}")
        if scene_to_efforts not in SCENE_TO_EFFORTS:
            raise ValueError(f"scene_to_efforts must be one of {', '.join(SCENE_TO_EFFORTS)}, got {scene_to_efforts!r}")
        if scene_shuffle_pairing not in SHUFFLE_PAIRINGS:
            raise ValueError(f"scene_shuffle_pairing must be one of {', '.join(SHUFFLE_PAIRINGS)}, got {scene_shuffle_pairing!r}")
        self.image_encoder = encoders[image_encoder](image_code_dim)
        if image_code_norm:
            self.image_encoder = torch.nn.Sequential(self.image_encoder, torch.nn.BatchNorm1d(image_code_dim, affine=False))
        self.trajectory_encoder = TrajectoryEncoder(channels, steps, trajectory_code_dim)
        self.posterior_mlp = PosteriorMLP(image_code_dim + trajectory_code_dim, latent_dim)
        hidden = (decoder_width, decoder_width)
        if scene_to_efforts == "decoder":
            self.decoder = TCNDecoder(latent_dim + image_code_dim, steps, channels=(*hidden, channels), time_features=time_features)
        elif scene_to_efforts == "physics_c":  # positions from [c; i], the force from c alone
            self.decoder = TCNDecoder(latent_dim + image_code_dim, steps, channels=(*hidden, N_JOINTS), time_features=time_features)
            self.force_decoder = TCNDecoder(latent_dim, steps, channels=(*hidden, FORCE_CHANNELS), time_features=time_features)
            self._physics = PhysicsEfforts()
        elif scene_to_efforts.startswith("physics"):  # positions, force (and residual efforts) from [c; i]
            residual = channels - N_JOINTS if scene_to_efforts == "physics_residual" else 0
            self.decoder = TCNDecoder(latent_dim + image_code_dim, steps, channels=(*hidden, N_JOINTS + FORCE_CHANNELS + residual), time_features=time_features)
            self._physics = PhysicsEfforts()
        else:  # positions from [c; i]; efforts from c, plus a linear function of i per step and channel
            self.decoder = TCNDecoder(latent_dim + image_code_dim, steps, channels=(*hidden, N_JOINTS), time_features=time_features)
            self.effort_decoder = TCNDecoder(latent_dim, steps, channels=(*hidden, channels - N_JOINTS), time_features=time_features)
            self.scene_efforts = torch.nn.Linear(image_code_dim, steps * (channels - N_JOINTS))
        self.heads = LabelHeads(group_sizes, group_axes)
        if scene_weight > 0:  # i -> (u, v) of every object, the target of the scene loss
            self.scene_head = torch.nn.Linear(image_code_dim, 2 * len(self.schema.objects))
        if position_adversary > 0:  # c -> (u, v) of every object, the adversary c must defeat
            self.adversary = torch.nn.Sequential(
                torch.nn.Linear(latent_dim, 64), torch.nn.ReLU(), torch.nn.Linear(64, 2 * len(self.schema.objects))
            )
        self.regularizer = regularizer if regularizer is not None else GaussianKL()
        self.regularizer.build(latent_dim, group_sizes, group_axes)
        if beta_unaligned is not None:
            if beta <= 0:
                raise ValueError(f"beta_unaligned needs beta > 0 (it is set relative to it), got beta {beta}")
            weights = torch.full((latent_dim,), beta_unaligned / beta)
            weights[group_axes] = 1.0
            self.regularizer.set_axis_weights(weights)
        self.automatic_optimization = not self.regularizer.adversarial
        # state that travels in every checkpoint: the data's channel ranges and the label Gaussians
        n_labels = max(group_sizes)
        self.register_buffer("channel_min", torch.zeros(channels))
        self.register_buffer("channel_max", torch.ones(channels))
        weights = torch.ones(channels)
        weights[channels // 2:] = effort_weight  # positions first, then efforts
        self.register_buffer("channel_weights", weights, persistent=False)  # from the hyper-parameters
        spatial = torch.zeros(latent_dim, dtype=torch.bool)
        spatial[[a for a, g in zip(group_axes, self.schema.groups) if g.modality == "spatial"]] = True
        self.register_buffer("spatial_axes", spatial, persistent=False)  # from the schema and group_axes
        names = [g.name for g in self.schema.groups]
        unknown = sorted(set(independence_groups or ()) - set(names))
        if unknown or (independence_groups is not None and len(independence_groups) < 2):
            raise ValueError(f"independence_groups must name at least two of {', '.join(names)}, got {independence_groups}")
        self._independent_axes = [a for a, n in zip(group_axes, names) if independence_groups is None or n in independence_groups]
        self.register_buffer("gauss_means", torch.zeros(len(group_sizes), n_labels, latent_dim))
        self.register_buffer("gauss_covariances", torch.eye(latent_dim).repeat(len(group_sizes), n_labels, 1, 1))
        self.register_buffer("gauss_counts", torch.zeros(len(group_sizes), n_labels))
        # the codes and weak labels of the demonstrations those Gaussians were fitted to, for the
        # ``mixture`` sampler (:mod:`weaklfd.label_mixtures`); (0, ...) until the first fit
        self.register_buffer("demo_codes", torch.zeros(0, latent_dim))
        self.register_buffer("demo_labels", torch.zeros(0, len(group_sizes), dtype=torch.long))
        self.metrics = torch.nn.ModuleDict({s: LabelAccuracy(self.schema) for s in ("train_acc", "val_acc", "test_acc")})
        self._epoch_sums: dict[str, tuple[torch.Tensor, torch.Tensor]] = {}  # key -> (sum of value * batch, batch count)
        # demo id -> (objects' positions (2 O,), detached image code (I,)) of its latest training sample:
        # the candidates of scene_shuffle_pairing "nearest"; not in checkpoints (a resumed fit refills it)
        self._scene_bank: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}
        # demo id -> detached posterior mean (Z,) of its latest training sample: the rest of the
        # sample independence_weight measures the concept axes' dependence on; not in checkpoints
        self._code_bank: dict[int, torch.Tensor] = {}
        if transport_weight > 0:  # the dab's pixel, as the heuristics find it (the default arm and camera)
            arm = PR2Arm(dtype=torch.float32)
            self._dab_geometry = (arm, Kinect2Camera(), SerialArmKinematics(arm))
        if press_transport_weight > 0:  # the arm's torque model, to solve a trajectory's efforts for its force
            self._press_physics = PhysicsEfforts()

    # ----------------------------------------------------------------------------- model
    def encode(self, image: torch.Tensor, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(B, 3, H, W), (B, T, C) -> image code i (B, I), posterior mean and log-variance (B, Z)."""
        i = self.image_encoder(image)
        return (i, *self._posterior(i, trajectory))

    def _posterior(self, i: torch.Tensor, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, I) image code, (B, T, C) trajectory -> posterior mean and log-variance (B, Z)."""
        return self.posterior_mlp(torch.cat([i, self.trajectory_encoder(trajectory)], dim=-1))

    def decode(self, c: torch.Tensor, i: torch.Tensor) -> torch.Tensor:
        """(B, Z), (B, I) -> normalised trajectory (B, T, C)."""
        if self.hparams.scene_to_efforts == "decoder":
            return self.decoder(torch.cat([c, i], dim=-1))
        if self.hparams.scene_to_efforts == "physics_c":
            positions = self.decoder(torch.cat([c, i], dim=-1))  # (B, T, 7)
            efforts = self._physics(positions, self.force_decoder(c), self.channel_min, self.channel_max)
            return torch.cat([positions, efforts], dim=-1)
        if self.hparams.scene_to_efforts.startswith("physics"):
            out = self.decoder(torch.cat([c, i], dim=-1))  # (B, T, 7 positions + 3 force [+ 7 residual])
            positions, force = out[..., :N_JOINTS], out[..., N_JOINTS:N_JOINTS + FORCE_CHANNELS]
            efforts = self._physics(positions, force, self.channel_min, self.channel_max)  # (B, T, 7)
            if self.hparams.scene_to_efforts == "physics_residual":
                efforts = efforts + out[..., N_JOINTS + FORCE_CHANNELS:]
            return torch.cat([positions, efforts], dim=-1)
        positions = self.decoder(torch.cat([c, i], dim=-1))  # (B, T, N_JOINTS)
        efforts = self.effort_decoder(c) + self.scene_efforts(i).view(len(i), positions.shape[1], -1)
        return torch.cat([positions, efforts], dim=-1)

    def forward(self, image: torch.Tensor, trajectory: torch.Tensor, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        extra_out = {}
        if self.hparams.keypoint_weight > 0:  # the same code, and the keypoint maps for their loss
            keypoints = self.image_encoder[0] if self.hparams.image_code_norm else self.image_encoder
            i, extra_out["log_attention"] = keypoints.forward_with_attention(image)
            i = self.image_encoder[1](i) if self.hparams.image_code_norm else i
            mean, logvar = self._posterior(i, trajectory)
        else:
            i, mean, logvar = self.encode(image, trajectory)
        c, reg, extra = self.regularizer.sample(mean, logvar, self.global_step, generator)
        i_seen = i
        if self.training and self.hparams.image_code_noise > 0:  # drawn after c's noise: c's draws are unchanged
            scale = i.detach().std(0, keepdim=True) if len(i) > 1 else i.detach().abs()  # relative: a larger i cannot outgrow it
            i_seen = i + self.hparams.image_code_noise * scale * _noise(i.shape, i, generator)
        return {"i": i, "c": c, "mean": mean, "reg": reg, "recon": self.decode(c, i_seen), "logits": self.heads(c), **extra, **extra_out}

    # ----------------------------------------------------------------------------- training
    def _noise(self, stage: str, batch_idx: int) -> torch.Generator:
        """The generator of one step's random draws: a pure function of (seed, stage, step, batch,
        rank), so `--ckpt_path last` continues exactly the same random stream."""
        key = [self.hparams.noise_seed, STAGES.index(stage), self.global_step, batch_idx, self.global_rank]
        return torch.Generator().manual_seed(int(np.random.SeedSequence(key).generate_state(1, np.uint64)[0] >> 1))

    def _losses(self, batch: dict, stage: str, batch_idx: int = 0) -> tuple[torch.Tensor, dict]:
        out = self(batch[IMAGE], batch[TRAJECTORY], self._noise(stage, batch_idx))
        error = (out["recon"] - batch[TRAJECTORY]).pow(2)
        mse = error.sum(dim=(1, 2)).mean()  # logged unweighted: comparable across recipes
        recon = mse if self.hparams.effort_weight == 1.0 else (error * self.channel_weights).sum(dim=(1, 2)).mean()
        ce = masked_cross_entropy(out["logits"], batch[LABELS])
        if "group_logits" in out:  # GS: supervise q(y_j | x, i) itself, not only the head reading c_j
            ce = ce + masked_cross_entropy(out["group_logits"], batch[LABELS])
        hp = self.hparams
        loss = hp.alpha * recon + hp.beta * out["reg"] + hp.gamma * ce
        logs = {f"{stage}/loss": loss, f"{stage}/mse": mse, f"{stage}/reg": out["reg"], f"{stage}/ce": ce}
        loss = self._optional_terms(out, batch, stage, batch_idx, loss, logs)
        if len(out["i"]) > 1:  # a constant image code (the model ignores the scene) shows as ~0
            logs[f"{stage}/image_code_std"] = out["i"].detach().std(0).mean()
        if "tau" in out:
            logs[f"{stage}/tau"] = torch.tensor(out["tau"])
        pred = torch.stack([lg.argmax(-1) for lg in out["logits"]], dim=1)  # (B, G)
        self.metrics[f"{stage}_acc"].update(pred, batch[LABELS])
        return loss, {**logs, "_c": out["c"]}

    def _log(self, logs: dict, batch_size: int) -> None:
        """Accumulate a step's values for their epoch means (logged by ``_log_epoch_means``).

        ``self.log(..., on_epoch=True)`` per step costs Lightning's result bookkeeping, about a tenth
        of a training step here (``weaklfd bench train``); the sums below are exactly what that
        bookkeeping computes (float32 sum of value * batch_size over int64 sum of batch sizes), so
        the logged epoch values are the same.
        """
        for key, value in logs.items():
            if key.startswith("_"):
                continue
            value = value.detach() if isinstance(value, torch.Tensor) else torch.tensor(value)
            if value.dtype not in (torch.float32, torch.float64):
                value = value.to(torch.get_default_dtype())
            total, count = self._epoch_sums.get(key, (torch.tensor(0.0), torch.tensor(0)))
            self._epoch_sums[key] = (total + value * batch_size, count + batch_size)

    def _log_epoch_means(self, stage: str) -> None:
        prefix = f"{stage}/"
        means = {k: total / count for k, (total, count) in self._epoch_sums.items() if k.startswith(prefix)}
        for key in means:
            del self._epoch_sums[key]
        if means:
            self.log_dict(means, prog_bar=False, on_epoch=True, on_step=False)

    def _check_finite(self, loss: torch.Tensor, what: str = "loss") -> None:
        """Stop a diverged fit at once rather than train on NaN (a GS-weak fit once ran 46 epochs on
        NaN, and its last.ckpt was NaN): the checkpoints keep the last finite epoch."""
        if not bool(torch.isfinite(loss)):
            raise TrainingDiverged(
                f"training diverged: the {what} is {float(loss.detach())} at epoch {self.current_epoch}, step {self.global_step}; "
                f"{DIVERGED_HINT} (lower --model.lr, or try another seed)"
            )

    def training_step(self, batch: dict, batch_idx: int):
        loss, logs = self._losses(batch, "train", batch_idx)
        self._check_finite(loss)
        if self.regularizer.adversarial:
            opt_ae, opt_disc = self.optimizers()
            opt_ae.zero_grad()
            self.manual_backward(loss)
            opt_ae.step()
            disc_loss, disc_acc = self.regularizer.discriminator_loss(logs["_c"], self._noise("disc", batch_idx))
            self._check_finite(disc_loss, "discriminator loss")
            opt_disc.zero_grad()
            self.manual_backward(disc_loss)
            opt_disc.step()
            logs.update({"train/disc_loss": disc_loss, "train/disc_acc": disc_acc})
        self._log(logs, len(batch[LABELS]))
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        _, logs = self._losses(batch, "val", batch_idx)
        self._log(logs, len(batch[LABELS]))

    def test_step(self, batch: dict, batch_idx: int) -> None:
        _, logs = self._losses(batch, "test", batch_idx)
        self._log(logs, len(batch[LABELS]))

    def _log_accuracy(self, stage: str) -> None:
        metric = self.metrics[f"{stage}_acc"]
        values = metric.compute()
        per_label = {f"{stage}/acc/{k}": v for k, v in metric.as_dict(values).items() if v == v}  # drop NaN
        if per_label:
            self.log_dict(per_label)
            self.log(f"{stage}/acc", torch.tensor(list(per_label.values())).mean())
        metric.reset()

    @torch.no_grad()
    def refresh_image_code_statistics(self, dataset, batch_size: int = 64) -> None:
        """Set ``image_code_norm``'s evaluation statistics to the unbiased mean and variance of the raw
        image code over every sample of ``dataset`` (augmented copies included, as training sees them),
        with the current weights. Not ``torch.optim.swa_utils.update_bn``: it averages per-batch
        variances, and a DemoDataset's copy-major order puts a few demonstrations in each batch."""
        if not self.hparams.image_code_norm:
            return
        encoder, norm = self.image_encoder
        was_training = encoder.training
        encoder.eval()
        loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size)
        codes = torch.cat([encoder(batch[IMAGE].to(self.device)) for batch in loader]).double()
        encoder.train(was_training)
        norm.running_mean.copy_(codes.mean(0))
        norm.running_var.copy_(codes.var(0) if len(codes) > 1 else torch.ones_like(norm.running_var))
        self._image_code_statistics_step = self.global_step

    def _refresh_image_code_statistics_if_stale(self) -> None:
        trainer = self._trainer
        if not self.hparams.image_code_norm or trainer is None or trainer.state.fn != "fit":
            return
        if getattr(self, "_image_code_statistics_step", None) == self.global_step:
            return
        dataset = getattr(trainer.train_dataloader, "dataset", None)
        if dataset is None and trainer.datamodule is not None:
            dataset = getattr(trainer.datamodule, "train_set", None)
        if dataset is not None:
            self.refresh_image_code_statistics(dataset)

    def on_train_batch_end(self, outputs, batch, batch_idx: int) -> None:
        last = self.trainer.is_last_batch or 0 < self.trainer.max_steps <= self.global_step
        if last:  # before validation, the epoch-end callbacks and the checkpoints
            self._refresh_image_code_statistics_if_stale()

    def on_validation_epoch_start(self) -> None:  # a validation that is not at an epoch's end
        self._refresh_image_code_statistics_if_stale()

    def on_train_epoch_end(self) -> None:
        # before the checkpoint callbacks (Lightning runs them after this hook): no NaN weights in last.ckpt
        bad = next((name for name, p in self.named_parameters() if not bool(torch.isfinite(p).all())), None)
        if bad is not None:
            raise TrainingDiverged(f"training diverged: {bad} is not finite at the end of epoch {self.current_epoch}; {DIVERGED_HINT}")
        self._log_epoch_means("train")
        self._log_accuracy("train")

    def on_validation_epoch_end(self) -> None:
        self._log_epoch_means("val")
        self._log_accuracy("val")

    def on_test_epoch_end(self) -> None:
        self._log_epoch_means("test")
        self._log_accuracy("test")

    def optimised_parameters(self) -> list[list[torch.nn.Parameter]]:
        """The parameters of each optimiser: the autoencoder's, then the discriminator's (AAE only).

        Lists in the modules' order, never a set: a resumed fit matches the saved optimiser state to
        the parameters by position, and a set's order changes from one process to the next (before
        3e72528 an AAE resumed with its discriminator's Adam moments on the wrong tensors, and crashed).
        """
        disc = list(self.regularizer.discriminator.parameters()) if self.regularizer.adversarial else []
        ids = {id(p) for p in disc}
        ae = [p for p in self.parameters() if id(p) not in ids]
        return [ae, disc] if disc else [ae]

    def configure_optimizers(self):
        hp = self.hparams
        ae, *disc = self.optimised_parameters()  # disc: [] or [the discriminator's parameters]
        # fused: one kernel for every parameter's update instead of a Python loop of ~10 ops per tensor;
        # the same update (a training step is faster: weaklfd bench speedups)
        fused = all(p.device.type in ("cpu", "cuda") for p in self.parameters())
        opt = torch.optim.Adam(ae, lr=hp.lr, betas=tuple(hp.betas), eps=hp.eps, weight_decay=hp.weight_decay, fused=fused)
        if not disc:
            return opt
        return opt, torch.optim.Adam(disc[0], lr=hp.discriminator_lr, betas=tuple(hp.betas), eps=hp.eps, fused=fused)

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        task = checkpoint.get("hyper_parameters", {}).get("task")
        if task is not None and task != self.hparams.task:
            from weaklfd.checkpoint import CheckpointError

            raise CheckpointError(f"the checkpoint is a {task} model; this run is {self.hparams.task}")
        self._check_optimiser_state(checkpoint.get("optimizer_states", []))

    def _check_optimiser_state(self, saved: list[dict]) -> None:
        """CheckpointError where a saved optimiser's moments do not have its parameters' shapes (an AAE
        checkpoint written before 3e72528 kept its discriminator's in a process-dependent order):
        resuming from it would step on the wrong tensors, or crash."""
        from weaklfd.checkpoint import CheckpointError

        for k, (params, opt) in enumerate(zip(self.optimised_parameters(), saved)):
            state = opt.get("state", {})
            bad = [i for i, p in enumerate(params) if "exp_avg" in state.get(i, {}) and tuple(state[i]["exp_avg"].shape) != tuple(p.shape)]
            if bad:
                raise CheckpointError(
                    f"the checkpoint's optimiser {k} state does not fit its parameters ({len(bad)} of {len(params)} tensors have other shapes; "
                    "an AAE checkpoint saved before weaklfd 3e72528): it cannot be resumed; start the fit afresh or load its weights only"
                )

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        """As torch's, but the demonstration codes take the stored size, and a state saved before they
        existed loads without them (the ``mixture`` sampler then says so)."""
        state = dict(state_dict)
        for name in ("demo_codes", "demo_labels"):
            buffer = getattr(self, name)
            value = state.setdefault(name, buffer.new_zeros((0, *buffer.shape[1:])))
            if value.shape[1:] == buffer.shape[1:]:  # else torch's own shape error names it
                setattr(self, name, buffer.new_zeros(value.shape))
        return super().load_state_dict(state, strict=strict, assign=assign)

    def setup(self, stage: str) -> None:
        datamodule = getattr(self.trainer, "datamodule", None)
        if datamodule is not None and stage == "fit":  # keep the data's channel ranges with the weights
            normalizer = datamodule.normalizer
            self.channel_min.copy_(normalizer.minimum)
            self.channel_max.copy_(normalizer.maximum)

    # ----------------------------------------------------------------------------- generation
    @property
    def label_gaussians(self) -> LabelGaussians:
        return LabelGaussians(
            self.gauss_means, self.gauss_covariances, self.gauss_counts,
            tuple(self.hparams.group_sizes), tuple(self.hparams.group_axes),
        )

    def set_label_gaussians(self, fitted: LabelGaussians) -> None:
        self.gauss_means.copy_(fitted.means)
        self.gauss_covariances.copy_(fitted.covariances)
        self.gauss_counts.copy_(fitted.counts)

    def set_demo_codes(self, codes: torch.Tensor, labels: torch.Tensor) -> None:
        """Keep (N, Z) codes and (N, G) weak labels of the demonstrations the label Gaussians were fitted to."""
        self.demo_codes = codes.detach().to(self.demo_codes)
        self.demo_labels = labels.detach().to(self.demo_labels)

    @property
    def label_mixtures(self) -> LabelMixtures:
        """The ``mixture`` sampler's labels (:mod:`weaklfd.label_mixtures`); RuntimeError for a model
        whose checkpoint predates them."""
        if len(self.demo_codes) == 0:
            raise NoDemoCodes("this model keeps no demonstration codes (saved before weaklfd had the mixture sampler): "
                              "use another --sampler, or refit its label Gaussians")
        return LabelMixtures(self.demo_codes, self.demo_labels, tuple(self.hparams.group_sizes), tuple(self.hparams.group_axes))

    @property
    def has_demo_codes(self) -> bool:
        return len(self.demo_codes) > 0

    @property
    def has_label_gaussians(self) -> bool:
        return bool((self.gauss_counts > 0).all())

    def denormalize(self, trajectory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., T, 14) in [-1, 1] -> joint positions (rad) and efforts (N m), each (..., T, 7)."""
        span = self.channel_max - self.channel_min
        x = (trajectory + 1.0) / 2.0 * span + self.channel_min
        return x[..., :N_JOINTS], x[..., N_JOINTS:]

    @torch.no_grad()
    def generate(
        self, image: torch.Tensor, spec: dict[int, int], n: int = 1, seed: int = 0, sampler: str = DEFAULT_SAMPLER,
        spread: float = 1.0, emphasis: float = 1.0,
    ) -> dict[str, torch.Tensor]:
        """Trajectories for one scene and a user specification (Algorithms 1 and 2 of the paper).

        Args:
            image: (3, H, W) float in [0, 1].
            spec: group index -> label index within the group. One label: every latent dimension is
                drawn from that label's Gaussian (Algorithm 1). Several: each specified group's axis
                from its label's Gaussian, the prior elsewhere (Algorithm 2, ``sampler="paper"``).
                None: the prior.
            n: trajectories to draw.
            seed: seed of the latent draws.
            sampler: how a composition (several labels) is sampled, one of
                :data:`~weaklfd.conditioning.SAMPLERS`: ``paper`` (Algorithm 2), ``conditional``
                (the other axes from the aggregate posterior given the specified ones), ``product``
                (the product of the labels' Gaussians), ``mixture`` (each label as a mixture over its
                training demonstrations' codes, :mod:`weaklfd.label_mixtures`; one label too).
            spread: scale of the latent draws' deviation from their Gaussian's mean
                (:mod:`weaklfd.conditioning`): 1 the fitted Gaussians (the paper), 0 their means.
            emphasis: how far each specified label is pushed along its group's axis away from the
                group's other labels (:mod:`weaklfd.conditioning`): 1 not at all (the paper).

        Returns:
            ``positions`` (n, T, 7) rad, ``efforts`` (n, T, 7) N m, ``normalized`` (n, T, 14), ``c`` (n, Z).
        """
        if sampler not in SAMPLERS:
            raise ValueError(f"unknown sampler {sampler!r}; samplers are: {', '.join(SAMPLERS)}")
        if spec and not self.has_label_gaussians:
            raise RuntimeError("this model has no label Gaussians yet: train it at least one epoch")
        was_training = self.training
        self.eval()
        generator = torch.Generator().manual_seed(seed)
        if sampler == "mixture" and spec:
            c = self.label_mixtures.sample(spec, n, generator, spread, emphasis)
        elif len(spec) == 1:
            (group, label), = spec.items()
            c = sample_single(self.label_gaussians, group, label, n, generator, spread, emphasis)
        elif sampler == "paper" or not spec:
            c = sample_composition(self.label_gaussians, spec, n, self.regularizer.prior, generator, spread, emphasis)
        elif sampler == "conditional":
            c = sample_conditional(self.label_gaussians, spec, n, generator, spread, emphasis)
        else:
            c = sample_product(self.label_gaussians, spec, n, generator, spread, emphasis)
        c = c.to(self.device, self.channel_min.dtype)
        i = self.image_encoder(image[None].to(self.device, c.dtype)).expand(n, -1)
        normalized = self.decode(c, i)
        positions, efforts = self.denormalize(normalized)
        self.train(was_training)
        return {"positions": positions, "efforts": efforts, "normalized": normalized, "c": c}
