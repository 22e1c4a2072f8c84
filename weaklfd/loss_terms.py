"""The optional loss terms of :class:`~weaklfd.module.WeakLabelModule` beyond the paper's loss (each off
by default; the Args of the module say what each is for and what was measured): the scene head and the
position adversary, the keypoint, peak and timing terms, the swap consistency, the scene shuffle, the
concept axes' independence, the heads' entropy on unlabelled groups, and the dab and the press moved to another scene.

A mixin: the methods read the module's hyper-parameters, heads, decoder and banks.
"""

from __future__ import annotations

import torch

from weaklfd.nn.heads import unlabelled_entropy
from weaklfd.nn.independence import mean_dependence
from weaklfd.nn.keypoints import keypoint_loss
from weaklfd.nn.losses import dab_landmarks, extremes_loss, scene_loss, timing_loss
from weaklfd.schema import DEMO_ID, LABELS, LANDMARKS, N_JOINTS, TRAJECTORY


class LossTerms:
    """The optional terms' arithmetic, mixed into the LightningModule."""

    def _optional_terms(self, out: dict, batch: dict, stage: str, batch_idx: int, loss: torch.Tensor, logs: dict) -> torch.Tensor:
        """``loss`` plus every optional term the hyper-parameters switch on, in a fixed order (each
        logged as ``stage/name`` into ``logs``, with the running ``stage/loss``)."""
        hp = self.hparams
        if hp.scene_weight > 0:
            scene = scene_loss(self.scene_head(out["i"]), batch[LANDMARKS])
            loss = loss + hp.scene_weight * scene
            logs.update({f"{stage}/loss": loss, f"{stage}/scene": scene})
        if hp.keypoint_weight > 0:
            keypoints = keypoint_loss(out["log_attention"], batch[LANDMARKS])
            loss = loss + hp.keypoint_weight * keypoints
            logs.update({f"{stage}/loss": loss, f"{stage}/keypoints": keypoints})
        if hp.position_adversary > 0:
            adversary, encoder_term = self._position_adversary(out["c"], batch[LANDMARKS])
            loss = loss + adversary + hp.position_adversary * encoder_term
            logs.update({f"{stage}/loss": loss, f"{stage}/position_from_c": adversary})
        if hp.peak_weight > 0:
            peak = extremes_loss(out["recon"], batch[TRAJECTORY])
            loss = loss + hp.peak_weight * peak
            logs.update({f"{stage}/loss": loss, f"{stage}/peak": peak})
        if hp.timing_weight > 0:
            timing = timing_loss(out["recon"], batch[TRAJECTORY], hp.timing_temperature)
            loss = loss + hp.timing_weight * timing
            logs.update({f"{stage}/loss": loss, f"{stage}/timing": timing})
        if hp.swap_weight > 0 and len(out["i"]) > 1:
            swap = self._swap_consistency(out["c"], out["i"], self._noise(f"{stage}_swap", batch_idx))
            loss = loss + hp.swap_weight * swap
            logs.update({f"{stage}/loss": loss, f"{stage}/swap": swap})
        if hp.scene_shuffle_weight > 0 and (hp.scene_shuffle_pairing == "nearest" or len(out["i"]) > 1):
            c = self._spatial_axes_as(out["c"], hp.scene_shuffle_spatial)
            if hp.scene_shuffle_pairing == "nearest":
                shuffled = self._nearest_scene_efforts(c, out["i"], batch, update=stage == "train")
            else:
                shuffled = self._scene_shuffled_efforts(c, out["i"], batch[TRAJECTORY], self._noise(f"{stage}_shuffle", batch_idx))
            loss = loss + hp.scene_shuffle_weight * shuffled
            logs.update({f"{stage}/loss": loss, f"{stage}/scene_shuffle": shuffled})
        if hp.independence_weight > 0:
            dependence = self._axis_dependence(out["mean"], batch[DEMO_ID], update=stage == "train")
            loss = loss + hp.independence_weight * dependence
            logs.update({f"{stage}/loss": loss, f"{stage}/dependence": dependence})
        if hp.label_entropy_weight > 0:  # the heads held fixed: a larger head weight cannot make it small
            frozen = torch.func.functional_call(self.heads, {k: v.detach() for k, v in self.heads.named_parameters()}, (out["c"],))
            entropy = unlabelled_entropy(frozen, batch[LABELS])
            loss = loss + hp.label_entropy_weight * entropy
            logs.update({f"{stage}/loss": loss, f"{stage}/label_entropy": entropy})
        if (hp.transport_weight > 0 or hp.press_transport_weight > 0) and len(out["i"]) > 1:
            terms = self._transported(out["i"], batch, self._noise(f"{stage}_transport", batch_idx))
            for name, weight in (("transport", hp.transport_weight), ("press_transport", hp.press_transport_weight)):
                if name in terms:
                    loss = loss + weight * terms[name]
                    logs.update({f"{stage}/loss": loss, f"{stage}/{name}": terms[name]})
        return loss

    def _transported(self, i: torch.Tensor, batch: dict, generator: torch.Generator) -> dict[str, torch.Tensor]:
        """Each row's posterior mean decoded with another row's image code (a random permutation of the
        batch, which may leave a row its own), and what that trajectory must keep of the row's own
        demonstration: ``transport`` (when ``transport_weight`` > 0), the squared error (landmark units,
        [-1, 1]; summed over u and v, averaged over the rows whose cubes were both found, 0 if none) of
        its dab against the row's own dab moved with the cube (its demonstration's dab, minus its cube,
        plus the other scene's cube), so where the dab lies relative to the cube comes from c, not from
        which scene it is; ``press_transport`` (when ``press_transport_weight`` > 0), the squared error of
        the force the tool applies (:meth:`~weaklfd.nn.physics.PhysicsEfforts.contact_force`, in units of
        20 N, summed over time and x, y, z, averaged over the batch) against the demonstration's own, so
        the press comes from c too: the efforts themselves differ from scene to scene with the pose (the
        scene-shuffle term's bias), the force does not.
        The image code is detached everywhere here, in the posterior too: the posterior was this term's
        only path to the image encoder, and with it open the scene loss stalled (0.04 at epoch 24 in
        two of three 30-epoch seeds, against 0.003-0.010 without the term)."""
        i = i.detach()
        c, _ = self._posterior(i, batch[TRAJECTORY])
        perm = torch.randperm(len(c), generator=generator).to(c.device)
        positions, efforts = self.denormalize(self.decode(c, i[perm]))
        own_positions, own_efforts = self.denormalize(batch[TRAJECTORY])
        terms = {}
        if self.hparams.transport_weight > 0:
            made = dab_landmarks(positions, *self._dab_geometry)
            with torch.no_grad():
                own = dab_landmarks(own_positions, *self._dab_geometry)
            cube = batch[LANDMARKS][:, 0].to(made)
            target = own - cube + cube[perm]
            found = torch.isfinite(target).all(-1)  # both cubes seen; elsewhere no target (and no NaN gradient)
            err = (made - torch.where(found[:, None], target, made.detach())).pow(2).sum(-1)
            terms["transport"] = err[found].mean() if found.any() else c.sum() * 0.0
        if self.hparams.press_transport_weight > 0:
            physics = self._press_physics
            with torch.no_grad():
                own_force = physics.contact_force(own_positions, own_efforts)
            err = (physics.contact_force(positions, efforts) - own_force) / physics.force_scale
            terms["press_transport"] = err.pow(2).sum(dim=(1, 2)).mean()
        return terms

    def _swap_consistency(self, c: torch.Tensor, i: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """Squared error, summed over the concept axes and averaged over the batch, between recombined
        codes and their re-encoding. Each concept axis of c (detached: the target is what the code
        says, not something to move) is permuted across the batch on its own, so a row mixes, say,
        one demonstration's force with another's duration; it is decoded with the row's own image code
        (detached: this term does not shape the scene code), the trajectory encoded again, and the
        regulariser's posterior draw of it compared with the recombined values on those axes."""
        axes = list(self.hparams.group_axes)
        mixed = c.detach().clone()
        for a in axes:
            mixed[:, a] = mixed[torch.randperm(len(c), generator=generator).to(c.device), a]
        i = i.detach()
        made = self.decode(mixed, i)
        again = self.regularizer.posterior(*self._posterior(i, made), 1, self.global_step, generator)[:, 0]
        return (again[:, axes] - mixed[:, axes]).pow(2).sum(-1).mean()

    def _scene_shuffled_efforts(self, c: torch.Tensor, i: torch.Tensor, target: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """The efforts' squared error, summed over time and channels and averaged over the batch, of
        each row's c decoded with another row's image code (a random permutation of the batch, which
        may leave a row its own; i detached): the efforts must come from c, not from which scene the
        demonstration was in."""
        perm = torch.randperm(len(c), generator=generator).to(c.device)
        return self._efforts_error(c, i.detach()[perm], target)

    def _efforts_error(self, c: torch.Tensor, i: torch.Tensor, target: torch.Tensor, found: torch.Tensor | None = None) -> torch.Tensor:
        """The squared error of the efforts of ``decode(c, i)`` against ``target``'s, summed over time and
        channels and averaged over the batch, or over the rows of the (B,) mask ``found`` (0 if none)."""
        err = (self.decode(c, i)[..., N_JOINTS:] - target[..., N_JOINTS:]).pow(2).sum(dim=(1, 2))
        return err.mean() if found is None else (err * found).sum() / found.sum().clamp(min=1)

    def _nearest_scene_codes(self, i: torch.Tensor, landmarks: torch.Tensor, demo_id: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, I) image codes, (B, O, 2) objects' positions, (B,) demo ids -> for each row the detached
        image code of the nearest other demonstration's scene (squared distance of the objects'
        positions), among the batch's rows and the bank of every training demonstration's latest code,
        and a (B,) mask of the rows that have one (none where a position is NaN, or no other demonstration is known)."""
        own = landmarks.reshape(len(landmarks), -1)
        keys, codes, ids = own, i.detach(), demo_id
        if self._scene_bank:
            in_batch = set(demo_id.tolist())
            bank_ids = [d for d in self._scene_bank if d not in in_batch]  # the batch holds the newer code
            if bank_ids:
                keys = torch.cat([keys, torch.stack([self._scene_bank[d][0] for d in bank_ids]).to(keys)])
                codes = torch.cat([codes, torch.stack([self._scene_bank[d][1] for d in bank_ids]).to(codes)])
                ids = torch.cat([ids, torch.tensor(bank_ids, dtype=ids.dtype, device=ids.device)])
        dist = torch.nan_to_num((own[:, None, :] - keys[None, :, :]).pow(2).sum(-1), nan=float("inf"))
        dist = dist.masked_fill(demo_id[:, None] == ids[None, :], float("inf"))  # never the row's own demonstration
        best, at = dist.min(dim=1)
        return codes[at], torch.isfinite(best)

    def _nearest_scene_efforts(self, c: torch.Tensor, i: torch.Tensor, batch: dict, update: bool) -> torch.Tensor:
        """The efforts' squared error, summed over time and channels and averaged over the rows that have
        a neighbour (0 if none), of each row's c decoded with the image code of the nearest other
        demonstration's scene (:meth:`_nearest_scene_codes`); ``update`` then stores the batch's codes in the bank."""
        other, found = self._nearest_scene_codes(i, batch[LANDMARKS], batch[DEMO_ID])
        if update:
            for d, key, code in zip(batch[DEMO_ID].tolist(), batch[LANDMARKS].reshape(len(i), -1).detach(), i.detach()):
                self._scene_bank[d] = (key, code)
        return self._efforts_error(c, other, batch[TRAJECTORY], found)

    def _spatial_axes_as(self, code: torch.Tensor, mode: str) -> torch.Tensor:
        """(B, Z) code with its spatial axes as ``mode`` says: ``train`` as they are, ``detach`` detached."""
        return code if mode == "train" else torch.where(self.spatial_axes, code.detach(), code)

    def _axis_dependence(self, mean: torch.Tensor, demo_id: torch.Tensor, update: bool) -> torch.Tensor:
        """The concept axes' mean pairwise dependence (:func:`weaklfd.nn.independence.mean_dependence`)
        over the batch's posterior means and the latest detached mean of every other training
        demonstration seen (the bank): a batch of 8 is too few to tell dependence from chance.
        ``update`` then stores the batch's means in the bank (one row per demonstration: its augmented
        copies share it)."""
        axes = self._independent_axes
        in_batch = set(demo_id.tolist())
        bank = [v for d, v in self._code_bank.items() if d not in in_batch]
        mean = self._spatial_axes_as(mean, self.hparams.independence_spatial)
        codes = mean if not bank else torch.cat([mean, torch.stack(bank).to(mean)])
        if update:
            for d, m in zip(demo_id.tolist(), mean.detach()):
                self._code_bank[d] = m
        return mean_dependence(codes[:, axes]) if len(codes) > 2 else mean.sum() * 0.0

    def _position_adversary(self, c: torch.Tensor, landmarks: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The adversary's error predicting the objects' positions from c (it descends this, c held
        fixed), and the encoder's term (c descends it, the adversary held fixed): minus that error,
        capped at the error of always predicting the mean, so c stops at carrying no position
        rather than being pushed to huge values (an uncapped reversal diverged: loss 1e12 by epoch 2)."""
        adversary_error = scene_loss(self.adversary(c.detach()), landmarks)
        frozen = torch.func.functional_call(self.adversary, {k: v.detach() for k, v in self.adversary.named_parameters()}, (c,))
        target = landmarks.reshape(len(landmarks), -1)
        # chance: always predicting the mean of the positions that were found (an unseen object is NaN)
        chance = scene_loss(torch.nan_to_num(target.nanmean(0, keepdim=True)).expand_as(target), landmarks).detach()
        return adversary_error, -torch.minimum(scene_loss(frozen, landmarks), chance)
