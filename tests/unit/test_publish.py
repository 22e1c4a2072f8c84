"""weaklfd publish with a recorded (never a real) Hub client; the token never shows."""

from __future__ import annotations

import json
import logging
import shutil

import huggingface_hub
import pytest
from exports import export_once, fixture_metrics
from huggingface_hub.errors import OfflineModeIsEnabled
from test_hub import _http_error

from weaklfd.cli import main
from weaklfd.errors import WeakLFDError
from weaklfd.model_card import write_card
from weaklfd.publish import push_model

SECRET = "hf_SECRETtokenFORtests1234567890"


@pytest.fixture(scope="module")
def folder(smoke_ckpt, dataset_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("publish")
    export = export_once(smoke_ckpt, dataset_dir, root, "float32")
    model = root / "weaklfd-dabbing"
    shutil.copytree(export, model)
    metrics = root / "metrics.json"
    metrics.write_text(json.dumps(fixture_metrics(export)))
    write_card(model, metrics, model / "README.md")
    return model


@pytest.fixture
def token(monkeypatch):
    monkeypatch.setenv("HF_TOKEN", SECRET)
    return SECRET


@pytest.fixture
def calls(monkeypatch):
    recorded = []

    def create_repo(self, repo_id, **kwargs):
        recorded.append(("create_repo", repo_id, kwargs, self.token))
        return huggingface_hub.RepoUrl(f"https://huggingface.co/{repo_id}")

    def upload_folder(self, **kwargs):
        files = {p.name: p.read_bytes() for p in __import__("pathlib").Path(kwargs["folder_path"]).rglob("*") if p.is_file()}
        recorded.append(("upload_folder", kwargs["repo_id"], kwargs, self.token, files))

    monkeypatch.setattr(huggingface_hub.HfApi, "create_repo", create_repo)
    monkeypatch.setattr(huggingface_hub.HfApi, "upload_folder", upload_folder)
    return recorded


def test_publish_uploads_the_folder_with_its_card(folder, token, calls, capsys, caplog):
    caplog.set_level(logging.DEBUG)
    assert main(["publish", "--model", str(folder), "--repo-id", "me/weaklfd-dabbing", "--private"]) == 0
    out = capsys.readouterr()
    assert "https://huggingface.co/me/weaklfd-dabbing" in out.out
    (create, upload) = calls
    assert create == ("create_repo", "me/weaklfd-dabbing", {"repo_type": "model", "exist_ok": True, "private": True}, SECRET)
    assert upload[2]["repo_type"] == "model" and upload[3] == SECRET
    files = upload[4]
    assert {"README.md", "config.json", "model.safetensors", "recipe.yaml"} <= set(files)
    assert files["README.md"] == (folder / "README.md").read_bytes()
    seen = out.out + out.err + caplog.text + "".join(p.read_text(errors="ignore") for p in folder.rglob("*") if p.is_file())
    assert SECRET not in seen and all(SECRET.encode() not in b for b in files.values())


def test_a_card_given_apart_is_published_as_readme(folder, token, calls, tmp_path):
    bare = tmp_path / "bare"
    shutil.copytree(folder, bare)
    card = tmp_path / "dabbing-vae_weak.md"
    (bare / "README.md").rename(card)
    with pytest.raises(WeakLFDError, match="no model card .*weaklfd card --model"):
        push_model(bare, "me/x")
    assert calls == []
    push_model(bare, "me/x", card=card)
    assert calls[1][4]["README.md"] == card.read_bytes()


def test_without_a_token_one_line_and_exit_2(folder, calls, monkeypatch, capsys):
    monkeypatch.delenv("HF_TOKEN", raising=False)
    monkeypatch.setattr(huggingface_hub, "get_token", lambda: None)
    assert main(["publish", "--model", str(folder), "--repo-id", "me/x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["weaklfd: error: no Hugging Face token to publish me/x with (set HF_TOKEN or run `hf auth login`, and check the network)"]
    assert calls == []


@pytest.mark.parametrize(
    "error, match",
    [
        (OfflineModeIsEnabled("offline mode is enabled"), "cannot reach the Hugging Face Hub: offline mode is enabled"),
        (ConnectionError("Network is unreachable"), "cannot reach the Hugging Face Hub: Network is unreachable"),
        (_http_error(403), r"the Hugging Face Hub refused publishing me/x \(HTTP 403\)"),
        # a server that echoed the token back: blanked in our message
        (ConnectionError(f"proxy rejected Authorization: Bearer {SECRET}"), r"Bearer \*\*\*"),
    ],
)
def test_network_failures_are_one_line_without_the_token(folder, token, monkeypatch, capsys, error, match):
    def create_repo(self, repo_id, **kwargs):
        raise error

    monkeypatch.setattr(huggingface_hub.HfApi, "create_repo", create_repo)
    monkeypatch.setattr(huggingface_hub.HfApi, "upload_folder", lambda self, **kw: pytest.fail("uploaded"))
    assert main(["publish", "--model", str(folder), "--repo-id", "me/x"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("weaklfd: error: ")
    assert __import__("re").search(match, lines[0]) and SECRET not in captured.err + captured.out


def test_an_incomplete_folder_is_not_published(folder, token, calls, tmp_path, capsys):
    bad = tmp_path / "bad"
    shutil.copytree(folder, bad)
    (bad / "model.safetensors").unlink()
    assert main(["publish", "--model", str(bad), "--repo-id", "me/x"]) == 2
    assert "has no model.safetensors" in capsys.readouterr().err
    (bad / "README.md").write_text("---\nlicense: [unclosed\n---\n")
    shutil.copyfile(folder / "model.safetensors", bad / "model.safetensors")
    assert main(["publish", "--model", str(bad), "--repo-id", "me/x"]) == 2
    assert "does not parse" in capsys.readouterr().err
    assert calls == []
    assert main(["publish", "--model", str(folder)]) == 2  # --repo-id is required


def test_a_symbolic_link_in_the_folder_is_refused(folder, token, calls, tmp_path, capsys):
    outside = tmp_path / "secret.txt"
    outside.write_text("not part of the model")
    linked = tmp_path / "linked"
    shutil.copytree(folder, linked)
    (linked / "examples" / "notes.txt").symlink_to(outside)
    assert main(["publish", "--model", str(linked), "--repo-id", "me/x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("weaklfd: error: ") and "is a symbolic link" in err[0]
    (linked / "examples" / "notes.txt").unlink()
    (linked / "more").symlink_to(tmp_path, target_is_directory=True)  # a linked folder, too
    assert main(["publish", "--model", str(linked), "--repo-id", "me/x"]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert calls == []


def test_a_card_of_another_model_is_refused(folder, token, calls, tmp_path, capsys):
    import re

    other = tmp_path / "other"
    shutil.copytree(folder, other)
    text = (other / "README.md").read_text()
    sha = re.search(r"weights_sha256: ([0-9a-f]{64})", text).group(1)
    (other / "README.md").write_text(text.replace(sha, "f" * 64))  # the card of other weights
    assert main(["publish", "--model", str(other), "--repo-id", "me/x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is of another model: it names model.safetensors sha256 ffffffffffff..." in err[0]
    config = json.loads((other / "config.json").read_text())  # the right weights, another config
    (other / "README.md").write_text(text)
    config["variant"] = "aae_weak"
    (other / "config.json").write_text(json.dumps(config))
    assert main(["publish", "--model", str(other), "--repo-id", "me/x"]) == 2
    assert "it names config.json sha256" in capsys.readouterr().err
    shutil.copyfile(folder / "config.json", other / "config.json")
    (other / "README.md").write_text(re.sub(r"weaklfd:\n(  .*\n)+", "", text))  # a card that names no model
    assert main(["publish", "--model", str(other), "--repo-id", "me/x"]) == 2
    assert "does not name the model's weights" in capsys.readouterr().err
    assert calls == []
